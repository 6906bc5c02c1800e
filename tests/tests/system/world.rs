//! The simulated world under `bica run`, through real processes: the world daemon serves the
//! servo bus on a pseudo-terminal and publishes the Kinect's frames, the motor daemon opens the
//! world's port (`--port world`), and the robot neither falls nor is moved by the motor
//! daemon's start, standing or sitting. And a child answers a request.

use std::time::{Duration, Instant};

use bica_hw::dynamixel::virtual_servo::{SITTING, STANDING};
use bica_shm_types::header::producer_id;
use bica_shm_types::kinect::{self, KinectFrame};
use bica_shm_types::task::{Asker, Game, Gesture};
use bica_shm_types::{ServoStates, TaskRequest, WorldStatus, WorldTruth};
use bica_tests::{Proc, System, running};

/// The world builds its body and scene at start, and a busy 2-core box is slow.
const START: Duration = Duration::from_secs(60);

/// The newest frame of a subscriber, waiting up to `timeout` for one that satisfies `pred`.
/// (The sample is returned, not its payload: a Kinect frame is too big for a test's stack.)
fn wait_frame<T: bica_shm_types::Frame + std::fmt::Debug>(
    what: &str,
    timeout: Duration,
    sub: &mut bica_runtime::FrameSubscriber<T>,
    mut pred: impl FnMut(&T) -> bool,
) -> bica_runtime::ipc::FrameSample<T> {
    let until = Instant::now() + timeout;
    let mut last = None;
    while Instant::now() < until {
        while let Some(s) = sub.receive().expect("receive") {
            if pred(s.payload()) {
                return s;
            }
            last = Some(s.payload().header().seq);
        }
        std::thread::sleep(Duration::from_millis(10));
    }
    panic!("timed out after {timeout:?} waiting for {what} (last frame seq {last:?})");
}

fn start(sys: &System, with: &[&str]) -> Proc {
    let mut sup = sys.supervisor();
    sup.wait_json("the daemons running", START, |v| {
        v["event"] == "status" && with.iter().all(|d| running(v, d))
    });
    sup
}

/// Watches the servo states for `seconds` once all 18 servos answer; returns each servo's
/// largest distance from `pose`.
fn deviation_from(
    states: &mut bica_runtime::FrameSubscriber<ServoStates>,
    pose: &[u16; 18],
    seconds: f64,
) -> [u16; 18] {
    wait_frame("all 18 servos answering", START, states, |s| {
        s.responded.iter().all(|&r| r == 1)
    });
    let mut worst = [0u16; 18];
    let until = Instant::now() + Duration::from_secs_f64(seconds);
    let mut seen = 0;
    while Instant::now() < until {
        while let Some(s) = states.receive().expect("receive") {
            let s = s.payload();
            for i in 0..18 {
                if s.responded[i] == 1 {
                    worst[i] = worst[i].max(s.present_position[i].abs_diff(pose[i]));
                }
            }
            seen += 1;
        }
        std::thread::sleep(Duration::from_millis(20));
    }
    assert!(seen > 10, "only {seen} servo state frames in {seconds} s");
    worst
}

/// A loaded AX-12A settles below its goal by up to its compliance slope (32 units by default):
/// the robot's weight on its knees is such a load, so readings may differ by that much from the
/// pose without anything having moved the robot.
const SAG: u16 = 32;

/// The camera's height and the direction of its optical axis, from a truth frame.
fn camera_of(t: &WorldTruth) -> (f32, glam::Vec3) {
    let p = &t.camera_pose;
    (p[11], glam::Vec3::new(p[6], p[7], p[8]))
}

/// Asserts that the camera on the robot's head moved less than 3 cm and 6 degrees between two
/// truth frames: the robot kept its posture (its knees' sag under its weight, up to [`SAG`],
/// turns a sitting robot's head by about 5 degrees).
fn assert_still(before: &WorldTruth, after: &WorldTruth) {
    let ((h0, a0), (h1, a1)) = (camera_of(before), camera_of(after));
    assert!(
        (h1 - h0).abs() < 0.015,
        "the head moved from {h0:.3} m to {h1:.3} m high"
    );
    let angle = a0.angle_between(a1).to_degrees();
    assert!(angle < 6.0, "the head turned by {angle:.1} degrees");
}

/// Watches the robot through the motor daemon's start: every servo stays within [`SAG`] of
/// `pose`, the head keeps its posture, and the robot does not fall. `what` names the pose.
fn assert_the_start_keeps(
    what: &str,
    pose: &[u16; 18],
    states: &mut bica_runtime::FrameSubscriber<ServoStates>,
    truth: &mut bica_runtime::FrameSubscriber<WorldTruth>,
    status: &mut bica_runtime::FrameSubscriber<WorldStatus>,
) {
    let before = *wait_frame("the world's truth", START, truth, |_| true).payload();
    let worst = deviation_from(states, pose, 5.0);
    assert!(
        worst.iter().all(|&d| d <= SAG),
        "the motor daemon's start moved the {what} robot: largest deviations {worst:?}"
    );
    let after = *wait_frame("a later truth", START, truth, |_| true).payload();
    assert_still(&before, &after);
    let s = *wait_frame("the world's status", START, status, |_| true).payload();
    assert_eq!(
        s.falls, 0,
        "the {what} robot fell (torso {} deg)",
        s.torso_tilt_deg
    );
    assert_eq!(s.robot_fallen, 0);
}

/// Stops the system; it must exit cleanly.
fn stop(mut sup: Proc) {
    sup.signal(bica_os::process::SIGTERM);
    assert!(
        sup.wait_exit(Duration::from_secs(30)).success(),
        "{}",
        sup.transcript()
    );
}

/// What the world's Kinect shows: a colour image with something in it, depth readings in the
/// Kinect's valid range, the simulated flag.
fn assert_a_real_view(f: &KinectFrame) {
    assert_ne!(f.flags & kinect::flags::SIMULATED, 0);
    let lit = f
        .rgb
        .chunks(3)
        .filter(|p| p.iter().any(|&c| c > 20))
        .count();
    assert!(
        lit > f.rgb.len() / 3 / 2,
        "the colour image is mostly black: {lit} lit pixels"
    );
    let valid = f
        .depth
        .iter()
        .filter(|&&d| d < kinect::DEPTH_NO_READING)
        .count();
    assert!(valid > f.depth.len() / 4, "only {valid} depth readings");
    assert!(
        f.depth.iter().all(|&d| d <= kinect::DEPTH_NO_READING),
        "a depth value beyond 11 bits"
    );
    let g = glam::Vec3::from_array(f.accel).length();
    assert!(
        (8.0..11.5).contains(&g),
        "accelerometer {g} m/s^2 is not gravity"
    );
}

#[test]
fn bica_run_runs_the_world_and_the_motor_daemon_holds_the_standing_robot() {
    // no session: nothing but the motor daemon's hold moves the robot
    let sys = System::new(
        "world-default",
        "[supervisor]\nstatus_interval_ms = 200\n[daemons.scenario]\nenabled = false\n",
    );
    let ipc = sys.ipc("test");
    let mut frames = sys.subscriber::<KinectFrame>(&ipc, "kinect");
    let mut status = sys.subscriber::<WorldStatus>(&ipc, "world_status");
    let mut states = sys.subscriber::<ServoStates>(&ipc, "servo_states");
    let mut truth = sys.subscriber::<WorldTruth>(&ipc, "world_truth");
    let sup = start(&sys, &["world", "limbic", "motor"]);

    let world = producer_id("world-camera");
    let f = wait_frame("a Kinect frame from the world", START, &mut frames, |f| {
        f.header.producer == world && f.skeleton_count >= 1
    });
    assert_a_real_view(f.payload());
    drop(f);
    let s = *wait_frame("the world's status", START, &mut status, |s| {
        !s.servo_port.is_empty()
    })
    .payload();
    assert!(
        s.servo_port.as_str().starts_with("/dev/pts/"),
        "{}",
        s.servo_port.as_str()
    );
    assert_the_start_keeps("standing", &STANDING, &mut states, &mut truth, &mut status);
    stop(sup);
}

#[test]
fn a_robot_that_starts_sitting_stays_sitting_through_the_motor_start() {
    let sys = System::new(
        "world-sitting",
        "[supervisor]\nstatus_interval_ms = 200\n\
         [daemons.world]\nargs = [\"--pose\", \"sitting\"]\n\
         [daemons.limbic]\nenabled = false\n\
         [daemons.perception]\nenabled = false\n[daemons.scenario]\nenabled = false\n",
    );
    let ipc = sys.ipc("test");
    let mut status = sys.subscriber::<WorldStatus>(&ipc, "world_status");
    let mut states = sys.subscriber::<ServoStates>(&ipc, "servo_states");
    let mut truth = sys.subscriber::<WorldTruth>(&ipc, "world_truth");
    let sup = start(&sys, &["world", "motor"]);
    assert_the_start_keeps("sitting", &SITTING, &mut states, &mut truth, &mut status);
    stop(sup);
}

#[test]
fn the_child_answers_a_request_and_the_truth_says_so() {
    let sys = System::new(
        "world-request",
        "[supervisor]\nstatus_interval_ms = 200\n\
         [daemons.limbic]\nenabled = false\n\
         [daemons.perception]\nenabled = false\n[daemons.scenario]\nenabled = false\n\
         [daemons.motor]\nenabled = false\n",
    );
    let ipc = sys.ipc("test");
    let mut requests = ipc
        .publisher::<TaskRequest>(sys.config.stream("task_request").unwrap())
        .unwrap();
    let mut truth = sys.subscriber::<WorldTruth>(&ipc, "world_truth");
    let sup = start(&sys, &["world"]);
    wait_frame("the world's truth", START, &mut truth, |t| {
        t.person_count >= 1
    });

    // ask, again and again, until the child has answered one request with the asked gesture:
    // a child of the default profile does not always do what is asked
    let mut answered = None;
    let until = Instant::now() + Duration::from_secs(120);
    let mut n = 0;
    while answered.is_none() && Instant::now() < until {
        n += 1;
        requests
            .publish(bica_runtime::clock::now_ns(), |r| {
                *r = TaskRequest::none();
                r.requested_ns = bica_runtime::clock::now_ns();
                r.request = n;
                r.game = Game::JustImitate.id();
                r.gesture = Gesture::ArmsUp.id();
                r.asker = Asker::Robot.id();
                r.timeout_ms = 8000;
            })
            .unwrap();
        let deadline = Instant::now() + Duration::from_secs(12);
        while answered.is_none() && Instant::now() < deadline {
            while let Some(t) = truth.receive().unwrap() {
                let child = t.payload().people[0];
                if child.answering == n && child.answered_ns > 0 && child.answer_correct == 1 {
                    answered = Some(*t.payload());
                }
            }
            std::thread::sleep(Duration::from_millis(20));
        }
    }
    answered.expect("the child never raised its arms when asked");
    // arms up: both hands above the head, in the world's truth, within the gesture's time
    let above = |t: &WorldTruth| {
        let c = &t.people[0];
        let z = |j: kinect::JointId| c.joints_world[j as usize][2];
        Gesture::from_id(c.gesture) == Some(Gesture::ArmsUp)
            && z(kinect::JointId::HandLeft) > z(kinect::JointId::Head)
            && z(kinect::JointId::HandRight) > z(kinect::JointId::Head)
    };
    wait_frame(
        "both hands above the head",
        Duration::from_secs(10),
        &mut truth,
        above,
    );
    stop(sup);
}

#[test]
fn bica_world_render_draws_the_robots_view_into_a_private_directory_only() {
    use std::os::unix::fs::PermissionsExt;
    let sys = System::new("world-render", "");
    let out = sys.dir.join("view");
    let run = sys
        .bica(&[
            "world",
            "render",
            "--at",
            "0.5",
            "--out",
            out.to_str().unwrap(),
        ])
        .output()
        .unwrap();
    assert!(
        run.status.success(),
        "{}",
        String::from_utf8_lossy(&run.stderr)
    );
    let mode = |p: &std::path::Path| std::fs::metadata(p).unwrap().permissions().mode() & 0o777;
    assert_eq!(mode(&out), 0o700);
    for name in ["colour.png", "depth.png", "skeleton.png"] {
        let p = out.join(name);
        let bytes = std::fs::read(&p).unwrap_or_else(|e| panic!("{}: {e}", p.display()));
        assert_eq!(&bytes[..8], b"\x89PNG\r\n\x1a\n", "{name} is not a PNG");
        // 640 wide: the IHDR's width field
        assert_eq!(
            u32::from_be_bytes(bytes[16..20].try_into().unwrap()),
            640,
            "{name}"
        );
        assert_eq!(mode(&p), 0o600, "{name}");
    }
    let said = String::from_utf8_lossy(&run.stderr);
    assert!(
        said.contains("4 of 4 blocks in view") && said.contains("1 skeleton(s) tracked"),
        "{said}"
    );

    // a directory reached through a symbolic link is refused, its target left alone
    let target = sys.dir.join("elsewhere");
    std::fs::create_dir(&target).unwrap();
    let link = sys.dir.join("link");
    std::os::unix::fs::symlink(&target, &link).unwrap();
    let run = sys
        .bica(&[
            "world",
            "render",
            "--at",
            "0",
            "--out",
            link.to_str().unwrap(),
        ])
        .output()
        .unwrap();
    assert!(!run.status.success());
    assert!(
        String::from_utf8_lossy(&run.stderr).contains("symbolic link"),
        "{}",
        String::from_utf8_lossy(&run.stderr)
    );
    assert_eq!(
        std::fs::read_dir(&target).unwrap().count(),
        0,
        "something was written through the link"
    );
}
