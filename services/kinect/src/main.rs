//! `bica-kinect`: publishes one Kinect frame per period on the `kinect` stream.
//!
//! Until the device driver lands, the frames come from the simulated world
//! ([`bica_hw::kinect::SimulatedKinect`]). Each frame is written straight into iceoryx2's loaned
//! shared memory: 1.5 MB per frame, no copy.

use std::process::ExitCode;

use bica_hw::kinect::{KinectSource, SimulatedKinect};
use bica_runtime::clock::now_ns;
use bica_runtime::{DaemonSpec, FramePublisher, Task, Tick};
use bica_shm_types::KinectFrame;

struct Kinect {
    source: SimulatedKinect,
    frames: FramePublisher<KinectFrame>,
}

impl Task for Kinect {
    fn tick(&mut self, _tick: &Tick) -> anyhow::Result<()> {
        let captured = now_ns();
        let mut result = Ok(());
        self.frames
            .publish(captured, |frame| result = self.source.capture(frame))?;
        Ok(result?)
    }
}

fn main() -> ExitCode {
    bica_runtime::daemon::main(
        DaemonSpec {
            default_name: "kinect",
            watches: &[],
        },
        |setup| {
            let stream = setup.config.stream("kinect")?;
            Ok(Kinect {
                source: SimulatedKinect::new(),
                frames: setup.ipc.publisher(stream)?,
            })
        },
    )
}
