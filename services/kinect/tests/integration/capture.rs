//! The Kinect task over real iceoryx2, in process: a capture that fails is never published,
//! only counted, and a device that keeps failing ends the loop.

use bica_hw::kinect::{KinectError, KinectSource, SimulatedKinect};
use bica_kinect::{Kinect, MAX_FAILURES_IN_A_ROW};
use bica_runtime::faults::faults;
use bica_runtime::{Ipc, Task, Tick};
use bica_shm_types::KinectFrame;

/// The simulated Kinect, except that every capture `fail(n)` picks (n counting from 0) fails
/// half-way: the colour image scribbled over, then an error.
struct Flaky<F: Fn(u64) -> bool> {
    sim: SimulatedKinect,
    n: u64,
    fail: F,
}

impl<F: Fn(u64) -> bool> KinectSource for Flaky<F> {
    fn capture(&mut self, frame: &mut KinectFrame) -> Result<(), KinectError> {
        let n = self.n;
        self.n += 1;
        if (self.fail)(n) {
            frame.rgb[..1000].fill(0xAB);
            return Err(KinectError::Device("USB transfer stalled".into()));
        }
        self.sim.capture(frame)
    }
}

fn tick(index: u64) -> Tick {
    Tick {
        index,
        planned_ns: 0,
        woke_ns: 0,
    }
}

#[test]
fn failed_captures_are_counted_not_published_and_a_dead_device_ends_the_loop() {
    let config = bica_rt_config::load_str(
        "t",
        &format!(
            "[ipc]\nprefix = \"kc{}_\"\n[streams.kinect]\nsubscriber_buffer = 16\n",
            std::process::id()
        ),
    )
    .unwrap();
    let ipc = Ipc::new(&config.ipc, "kinect-capture-test").unwrap();
    let stream = config.stream("kinect").unwrap();
    let mut frames = ipc.subscriber::<KinectFrame>(stream).unwrap();
    let source = Flaky {
        sim: SimulatedKinect::new(),
        n: 0,
        fail: |n| n % 3 == 1,
    };
    let mut kinect = Kinect::new(source, ipc.publisher(stream).unwrap());
    let before = faults().counts().failed_captures;

    // 12 ticks, 4 of them failing: 8 frames out, each one whole, numbered without gaps
    let mut seqs = Vec::new();
    for i in 0..12 {
        kinect.tick(&tick(i)).unwrap();
        while let Some(s) = frames.receive().unwrap() {
            let f = s.payload();
            SimulatedKinect::verify(f.header.seq - 1, f)
                .unwrap_or_else(|e| panic!("tick {i}: a broken frame was published: {e}"));
            seqs.push(f.header.seq);
        }
    }
    assert_eq!(seqs, (1..=8).collect::<Vec<u64>>());
    assert_eq!(faults().counts().failed_captures - before, 4);

    drop(kinect);
    // a device that fails every capture: counted, until MAX_FAILURES_IN_A_ROW ends the loop
    let dead = Flaky {
        sim: SimulatedKinect::new(),
        n: 0,
        fail: |_| true,
    };
    let mut kinect = Kinect::new(dead, ipc.publisher(stream).unwrap());
    for i in 1..u64::from(MAX_FAILURES_IN_A_ROW) {
        kinect.tick(&tick(i)).unwrap();
    }
    let e = kinect.tick(&tick(0)).unwrap_err().to_string();
    assert!(
        e.contains("in a row") && e.contains("USB transfer stalled"),
        "{e}"
    );
    assert!(frames.receive().unwrap().is_none(), "nothing was published");
}
