//! `bica-fixture`: a test stand-in for the daemons later issues build (perception, limbic).
//!
//! A periodic daemon that reads the newest Kinect frame each tick and watches the Kinect stream
//! for silence, on the real runtime. Daemon arguments (after `--`):
//! - `--exit-after-ms N`: end with an error after N ms (to exhaust a restart budget).

use std::process::ExitCode;

use anyhow::{Context, bail};

use bica_runtime::clock::now_ns;
use bica_runtime::{DaemonSpec, FrameSubscriber, Task, Tick};
use bica_shm_types::KinectFrame;

struct Fixture {
    frames: FrameSubscriber<KinectFrame>,
    seen: u64,
    exit_at_ns: Option<u64>,
}

impl Task for Fixture {
    fn tick(&mut self, tick: &Tick) -> anyhow::Result<()> {
        if self.frames.latest()?.is_some() {
            self.seen += 1;
        }
        if self.exit_at_ns.is_some_and(|t| tick.woke_ns >= t) {
            bail!("asked to fail after a while (--exit-after-ms)");
        }
        Ok(())
    }
}

fn main() -> ExitCode {
    bica_runtime::daemon::main(
        DaemonSpec {
            default_name: "fixture",
            watches: &["kinect"],
        },
        |setup| {
            let mut exit_at_ns = None;
            let mut args = setup.args.iter();
            while let Some(a) = args.next() {
                match a.as_str() {
                    "--exit-after-ms" => {
                        let ms: u64 = args
                            .next()
                            .context("--exit-after-ms needs a value")?
                            .parse()
                            .context("--exit-after-ms")?;
                        exit_at_ns = Some(now_ns() + ms * 1_000_000);
                    }
                    other => bail!("unknown fixture argument {other:?}"),
                }
            }
            let stream = setup.config.stream("kinect")?;
            Ok(Fixture {
                frames: setup.ipc.subscriber(stream)?,
                seen: 0,
                exit_at_ns,
            })
        },
    )
}
