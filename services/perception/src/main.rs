//! `bica-perception`: the Kinect frames through the thalamus, visual cortex, temporal and
//! parietal lobes and the gesture stage on the 30 Hz path, percepts out. The logic is
//! [`bica_perception::daemon`]; this is its wiring.

#![forbid(unsafe_code)]

use std::process::ExitCode;

use bica_runtime::DaemonSpec;

fn main() -> ExitCode {
    bica_runtime::daemon::main(
        DaemonSpec {
            default_name: "perception",
            watches: &["kinect"],
        },
        bica_perception::daemon::build,
    )
}
