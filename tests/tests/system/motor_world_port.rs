//! `bica-motor --port world` under the supervisor, with real processes over real iceoryx2: the
//! test stands in for the world daemon, serving a virtual AX-12A bus on a real pseudo-terminal
//! in this process (recording every packet and write) and announcing its path in a
//! `WorldStatus` frame. The daemon opens the port the world names; the start rule holds there
//! (a robot sitting or standing is not moved by the daemon's start); a world restarted on
//! another port, or on the same one, is followed, and its robot too is read before anything is
//! written to it; no world at all stops the daemon with an error that says what it waited for.

use std::time::{Duration, Instant};

use bica_hw::dynamixel::ax12::registers as r;
use bica_hw::dynamixel::virtual_bus::{VirtualBus, VirtualBusConfig};
use bica_hw::dynamixel::virtual_servo::{SITTING, STANDING};
use bica_runtime::FramePublisher;
use bica_shm_types::WorldStatus;
use bica_tests::{Line, Proc, SOON, System, running, stop_with_no_restart, wait_until};

fn config(extra_args: &str) -> String {
    format!(
        "[supervisor]\nstatus_interval_ms = 200\n\
         [daemons.kinect]\nenabled = false\n\
         [daemons.world]\nenabled = false\n\
         [daemons.limbic]\nenabled = false\n\
         [daemons.perception]\nenabled = false\n[daemons.scenario]\nenabled = false\n\
         [daemons.motor]\nperiod_us = 10000\n\
         args = [\"--port\", \"world\", \"--hold-after-ms\", \"5000\", \"--limp-after-ms\", \"0\"{extra_args}]\n"
    )
}

/// A world's servo bus: 18 servos posed at `pose`, every packet and write recorded.
fn world_bus(pose: &[u16; 18], driven: bool) -> VirtualBus {
    VirtualBus::start(VirtualBusConfig {
        positions: Some(pose.to_vec()),
        record: 1_000_000,
        driven,
        ..VirtualBusConfig::new((1..=18).collect(), 1_000_000)
    })
    .unwrap()
}

/// The world's status stream, as the world daemon publishes it.
fn world_status(sys: &System, ipc: &bica_runtime::Ipc) -> FramePublisher<WorldStatus> {
    ipc.publisher::<WorldStatus>(sys.config.stream("world_status").unwrap())
        .unwrap()
}

/// Announces `bus`'s port, as the world does after its start.
fn announce(status: &mut FramePublisher<WorldStatus>, bus: &VirtualBus) {
    let path = bus.path().display().to_string();
    status
        .publish(0, |s| {
            s.servo_port.set(&path);
            s.sim_time_ns = 1_000_000;
        })
        .unwrap();
}

/// Goal writes each servo of `bus` has received.
fn goal_writes(bus: &VirtualBus) -> [usize; 18] {
    let mut n = [0; 18];
    for w in bus.recording().writes.iter().filter(|w| w.goal().is_some()) {
        if let Some(c) = n.get_mut(usize::from(w.id).wrapping_sub(1)) {
            *c += 1;
        }
    }
    n
}

/// Waits until every servo of `bus` has been held (sent a goal) `times` times, announcing
/// `bus` on `status` meanwhile every 100 ms, as the world repeats its status a few times a
/// second (iceoryx2 hands a late subscriber the history on the publisher's next send).
fn wait_held(bus: &VirtualBus, times: usize, status: &mut FramePublisher<WorldStatus>) {
    let mut last = Instant::now();
    wait_until(&format!("every servo held {times} times"), SOON, || {
        if last.elapsed() >= Duration::from_millis(100) {
            announce(status, bus);
            last = Instant::now();
        }
        goal_writes(bus).iter().all(|&n| n >= times)
    });
}

/// The start rule on `bus`, posed at `pose`: no servo written to before it was read there,
/// every goal written is where that servo was, and no servo moved.
fn assert_not_moved(bus: &VirtualBus, pose: &[u16; 18]) {
    let rec = bus.recording();
    assert_eq!(rec.missed, 0, "all recorded");
    for id in 1..=18u8 {
        let first_read = rec
            .packets
            .iter()
            .find(|p| p.id == id && p.instruction == 0x02)
            .map(|p| p.at)
            .unwrap_or_else(|| panic!("servo {id} never read"));
        let i = usize::from(id - 1);
        for w in rec.writes.iter().filter(|w| w.id == id) {
            assert!(
                w.at > first_read,
                "servo {id} written to before it was read: {w:?}"
            );
            if let Some(goal) = w.goal() {
                assert_eq!(goal, w.position, "servo {id} sent away from where it was");
                assert_eq!(goal, pose[i], "servo {id} sent to another robot's pose");
            }
        }
        let now = bus.chain().servo(id).unwrap().get(r::PRESENT_POSITION);
        assert_eq!(now, pose[i], "servo {id} moved");
    }
}

/// The motor daemon started on a world whose robot stands at `pose`, announced before the
/// daemon starts (history 1 hands it the last status).
fn start_on_the_world(test: &str, pose: &[u16; 18], driven: bool) {
    let bus = world_bus(pose, driven);
    let sys = System::new(test, &config(""));
    let ipc = sys.ipc("world");
    let mut status = world_status(&sys, &ipc);
    announce(&mut status, &bus);
    let sup = sys.supervisor();
    wait_held(&bus, 100, &mut status);
    stop_with_no_restart(sup, "motor");
    assert_not_moved(&bus, pose);
}

#[test]
fn on_the_worlds_port_a_sitting_robot_is_not_moved_by_the_start() {
    start_on_the_world("world-sit", &SITTING, false);
}

#[test]
fn on_the_worlds_port_a_standing_robot_is_not_moved_by_the_start() {
    start_on_the_world("world-stand", &STANDING, true);
}

#[test]
fn a_world_restarted_on_a_new_port_is_followed_and_its_robot_read_before_it_is_moved() {
    let sys = System::new("world-move", &config(""));
    let ipc = sys.ipc("world");
    let mut status = world_status(&sys, &ipc);
    // the daemon is up before the world names a port: it waits for it
    let mut sup = sys.supervisor();
    sup.wait_json("the motor daemon running", SOON, |v| {
        v["event"] == "status" && running(v, "motor")
    });
    let first = world_bus(&SITTING, true);
    announce(&mut status, &first);
    wait_held(&first, 20, &mut status);
    // the world restarts: its new bus is up (on another pty) before the old one goes, the
    // robot now standing
    let second = world_bus(&STANDING, true);
    assert_ne!(first.path(), second.path());
    announce(&mut status, &second);
    let moved_at = Instant::now();
    wait_held(&second, 50, &mut status);
    // the old bus hears nothing more once the daemon has moved
    let before = first.recording().packets.len();
    std::thread::sleep(Duration::from_millis(300));
    assert_eq!(
        first.recording().packets.len(),
        before,
        "the old port is still in use {:?} after the move",
        moved_at.elapsed()
    );
    drop(first);
    stop_with_no_restart(sup, "motor");
    // every goal the new robot got is its own reading, none the sitting robot's
    assert_not_moved(&second, &STANDING);
}

#[test]
fn a_world_restarted_on_the_same_port_is_read_anew_before_it_is_moved() {
    let sys = System::new("world-again", &config(""));
    let ipc = sys.ipc("world");
    let first = world_bus(&SITTING, true);
    let mut status = world_status(&sys, &ipc);
    announce(&mut status, &first);
    let sup = sys.supervisor();
    wait_held(&first, 20, &mut status);
    let old_path = first.path().to_owned();
    // the world stops (its pty and its status publisher go) and starts again: the kernel
    // hands out the lowest free pty, so the new bus most likely has the old path
    drop(status);
    drop(first);
    let second = world_bus(&STANDING, true);
    let mut status = world_status(&sys, &ipc);
    announce(&mut status, &second);
    wait_held(&second, 50, &mut status);
    stop_with_no_restart(sup, "motor");
    assert_not_moved(&second, &STANDING);
    eprintln!(
        "the restarted world's port: {} (before: {})",
        second.path().display(),
        old_path.display()
    );
}

#[test]
fn without_a_world_the_daemon_stops_saying_what_it_waited_for() {
    let sys = System::new("world-none", "");
    // the daemon alone, its options on its command line as the supervisor passes them
    let mut cmd = std::process::Command::new(bica_tests::bin("bica-motor"));
    cmd.arg("--config")
        .arg(&sys.config_file)
        .args([
            "--name",
            "motor",
            "--",
            "--port",
            "world",
            "--world-wait-ms",
            "300",
        ])
        .env("XDG_STATE_HOME", sys.dir.join("state"))
        .stdin(std::process::Stdio::null());
    let mut motor = Proc::spawn(cmd);
    let exit = motor.wait_exit(SOON);
    assert!(!exit.success(), "{}", motor.transcript());
    let said = motor.seen.iter().any(|l| {
        matches!(l, Line::Err(t) if t.contains("no WorldStatus naming a servo port")
            && t.contains("bica/world/status")
            && t.contains("300 ms"))
    });
    assert!(said, "{}", motor.transcript());
}
