//! `bica-scenario`: the scenario manager on its loop, playing a session of the turn-taking
//! games and recording it. The logic is [`bica_scenario::daemon`]; this is its wiring.

#![forbid(unsafe_code)]

use std::process::ExitCode;

use bica_runtime::DaemonSpec;

fn main() -> ExitCode {
    bica_runtime::daemon::main(
        DaemonSpec {
            default_name: "scenario",
            watches: &["percept"],
        },
        bica_scenario::daemon::build,
    )
}
