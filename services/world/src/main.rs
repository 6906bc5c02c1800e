//! `bica-world`: the simulated world as a daemon. The logic is [`bica_world_daemon`]; this is
//! its wiring. Its own options go after `--` (`daemons.world.args`): `--scene FILE`, `--seed N`,
//! `--pose standing|sitting|P1,...,P18`, `--render-threads N`.

#![forbid(unsafe_code)]

use std::process::ExitCode;

use bica_runtime::DaemonSpec;
use bica_world_daemon::{Options, build};

fn main() -> ExitCode {
    bica_runtime::daemon::main(
        DaemonSpec {
            default_name: "world",
            watches: &[],
        },
        |setup| {
            let options = Options::from_args(setup.args)?;
            build(setup.config, setup.name, &options, setup.daemon.period_ns())
        },
    )
}
