//! `bica-limbic`: the limbic system (amygdala, hippocampus, basal ganglia and their tissue) on
//! its loop (1 ms by default). The logic is [`bica_limbic::daemon`]; this is its wiring.

#![forbid(unsafe_code)]

use std::process::ExitCode;

use bica_runtime::DaemonSpec;

fn main() -> ExitCode {
    bica_runtime::daemon::main(
        DaemonSpec {
            default_name: "limbic",
            watches: &["percept"],
        },
        bica_limbic::daemon::build,
    )
}
