//! The robot points at a block it sees, through real processes under `bica run`: perception
//! finds the table's blocks in the world's Kinect frames and gives each its place in the
//! robot's torso frame; the test, as an operator, asks the motor daemon to point at one of them
//! (a `PointRequest`); the motor daemon moves the arm
//! on that side over the world's servo bus, and the arm's ray, from the servos' own readings,
//! passes by the block's true centre (the world's truth), then the arm comes back.

use std::time::{Duration, Instant};

use bica_hw::pointing::{Arm, KinectMount};
use bica_shm_types::task::Requester;
use bica_shm_types::{PerceptFrame, PointRequest, ServoStates, WorldTruth};
use bica_tests::{System, running};
use glam::Vec3;

/// The world builds its body and scene at start, and a busy 2-core box is slow.
const START: Duration = Duration::from_secs(90);
/// How long the arm holds the posture.
const HOLD_MS: u32 = 4000;
/// How near the block's centre the arm's ray passes: the regression's half a block
/// (`robot_pointing::HIT_M`, on its own kinematics) plus what perception's place adds (the
/// points seen are the block's near faces, a couple of centimetres off its centre) and the
/// simulated servos' compliance (an arm held out sags by a step or two, 0.3 degree each). The
/// held arm's ray passed 1.8 cm from it.
const MISS_M: f32 = 0.04;

/// The newest of a subscriber's frames, if any came.
fn newest<T: bica_shm_types::Frame + Copy>(
    sub: &mut bica_runtime::FrameSubscriber<T>,
) -> Option<T> {
    let mut out = None;
    while let Some(s) = sub.receive().expect("receive") {
        out = Some(*s.payload());
    }
    out
}

#[test]
fn the_robot_points_at_a_block_it_sees_and_brings_its_arm_back() {
    let sys = System::new(
        "pointing",
        "[supervisor]\nstatus_interval_ms = 200\n\
         [daemons.world]\nargs = [\"--seed\", \"12\"]\n\
         [daemons.scenario]\nenabled = false\n\
         [daemons.motor]\nargs = [\"--port\", \"world\", \"--limp-after-ms\", \"0\"]\n",
    );
    let ipc = sys.ipc("test");
    let mut percepts = sys.subscriber::<PerceptFrame>(&ipc, "percept");
    let mut servos = sys.subscriber::<ServoStates>(&ipc, "servo_states");
    let mut truths = sys.subscriber::<WorldTruth>(&ipc, "world_truth");
    let mut requests = ipc
        .publisher::<PointRequest>(sys.config.stream("point_request").unwrap())
        .unwrap();
    let mut sup = sys.supervisor();
    sup.wait_json("the daemons running", START, |v| {
        v["event"] == "status"
            && ["world", "perception", "limbic", "motor"]
                .iter()
                .all(|d| running(v, d))
    });

    // a percept with the table's blocks, and the truth of a frame
    let (mut percept, mut truth, mut rest) = (None, None, None);
    let until = Instant::now() + START;
    while percept.is_none() || truth.is_none() || rest.is_none() {
        assert!(
            Instant::now() < until,
            "no percept with blocks, truth or servo states"
        );
        if let Some(p) = newest(&mut percepts).filter(|p| p.object_count >= 3) {
            percept = Some(p);
        }
        truth = newest(&mut truths).or(truth);
        rest = newest(&mut servos)
            .filter(|s| s.responded.iter().all(|&r| r == 1))
            .or(rest);
        std::thread::sleep(Duration::from_millis(20));
    }
    let (percept, truth, rest) = (percept.unwrap(), truth.unwrap(), rest.unwrap());

    // the block to point at: the largest seen, matched to the world's block nearest to where
    // perception placed it, both in the torso frame
    let mount = KinectMount::embedded();
    let seen = &percept.objects[0];
    let target = Vec3::from_array(seen.target_m);
    let centre = truth.objects[..truth.object_count as usize]
        .iter()
        .map(|o| mount.to_torso(Vec3::from_array(o.camera), truth.tilt_deg))
        .min_by(|a, b| a.distance(target).total_cmp(&b.distance(target)))
        .expect("the world has blocks");
    assert!(
        centre.distance(target) < 0.04,
        "perception placed the block at {target}, its centre is at {centre}"
    );
    let right = target.y < 0.0;
    let arm = Arm::embedded();
    let start_miss = arm.ray_of_raw(&rest.present_position, right).miss(centre);

    requests
        .publish(0, |r| {
            r.request = 1;
            r.target_m = target.to_array();
            r.hold_ms = HOLD_MS;
            r.requester = Requester::Operator.id();
        })
        .unwrap();

    // the arm's ray, from the servos' readings, comes to pass by the block's centre ...
    let mut best = f32::INFINITY;
    let until = Instant::now() + Duration::from_secs(30);
    while best > MISS_M {
        assert!(
            Instant::now() < until,
            "the arm never pointed at {centre}: its ray passed {best:.3} m from it at best \
             ({start_miss:.3} m at rest)"
        );
        if let Some(s) = newest(&mut servos) {
            best = best.min(arm.ray_of_raw(&s.present_position, right).miss(centre));
        }
        std::thread::sleep(Duration::from_millis(10));
    }
    // ... having not pointed there before
    assert!(
        start_miss > 3.0 * MISS_M,
        "the arm at rest already points there"
    );

    // and comes back to where it started once it has held the posture
    let side = if right { [0, 2, 4] } else { [1, 3, 5] };
    let until = Instant::now() + Duration::from_secs(30);
    loop {
        let back = newest(&mut servos).is_some_and(|s| {
            side.iter()
                .all(|&i| s.present_position[i].abs_diff(rest.present_position[i]) <= 8)
        });
        if back {
            break;
        }
        assert!(Instant::now() < until, "the arm did not come back");
        std::thread::sleep(Duration::from_millis(20));
    }
    eprintln!(
        "pointed at {centre} (seen at {target}) within {best:.3} m; {start_miss:.3} m at rest"
    );

    sup.signal(bica_os::process::SIGTERM);
    assert!(
        sup.wait_exit(Duration::from_secs(30)).success(),
        "{}",
        sup.transcript()
    );
}
