//! `bica-motor` under the supervisor with real processes: `bica sim servos` is the robot's bus
//! on a pseudo-terminal, the test stands in for the limbic daemon and publishes the basal
//! ganglia's choices; a gesture plays on the virtual servos, a motion file's out-of-range goal
//! is clamped, torque goes off at shutdown, and an unplugged bus is survived.

use std::time::{Duration, Instant};

use bica_hw::bioloid::Bioloid;
use bica_shm_types::{ActionSelection, ServoStates};
use bica_tests::{Proc, SOON, System, daemon_in, wait_until};

fn config(port: &str, extra_args: &str) -> String {
    format!(
        "[supervisor]\nstatus_interval_ms = 200\n\
         [daemons.kinect]\nenabled = false\n\
         [daemons.limbic]\nenabled = false\n\
         [daemons.motor]\nperiod_us = 10000\n\
         args = [\"--port\", \"{port}\", \"--hold-after-ms\", \"5000\", \"--limp-after-ms\", \"0\"{extra_args}]\n"
    )
}

/// `bica sim servos` linked at `dir/servos`; returns the process and the link.
fn sim(sys: &System) -> (Proc, String) {
    let link = sys.dir.join("servos");
    let mut p = Proc::spawn(sys.bica(&[
        "sim",
        "servos",
        "--status-every-s",
        "0",
        "--eeprom",
        sys.dir.join("servos.eeprom").to_str().unwrap(),
        "--link",
        link.to_str().unwrap(),
    ]));
    p.wait_line("the port", SOON, |l| l.starts_with("/dev/"));
    (p, link.display().to_string())
}

fn running(status: &serde_json::Value, name: &str) -> bool {
    daemon_in(status, name).is_some_and(|d| d["state"] == "running")
}

#[test]
fn a_chosen_gesture_plays_on_the_virtual_servos_and_torque_goes_off_at_shutdown() {
    let probe = System::new("motor-probe", "");
    let (mut bus, link) = sim(&probe);
    let sys = System::new("motor", &config(&link, ""));
    let ipc = sys.ipc("test");
    let mut choices = ipc
        .publisher::<ActionSelection>(sys.config.stream("action_selection").unwrap())
        .unwrap();
    let mut states = ipc
        .subscriber::<ServoStates>(sys.config.stream("servo_states").unwrap())
        .unwrap();
    let mut sup = sys.supervisor();
    sup.wait_json("the motor daemon running", SOON, |v| {
        v["event"] == "status" && running(v, "motor")
    });
    let mut last = None;
    wait_until("all 18 servos answering", SOON, || {
        if let Some(s) = states.latest().unwrap() {
            last = Some(*s.payload());
        }
        last.is_some_and(|s| s.responded.iter().all(|&r| r == 1))
    });
    // a4 would hide the face; a3 opens both arms: gesture 4, shoulder roll (servos 3 and 4)
    // out by 1.3 rad from 0.5 s to 1.3 s, held 0.8 s, then home
    let start = Instant::now();
    choices
        .publish(0, |a| {
            a.tick = 1;
            a.action_set = 3;
            a.gesture = 4;
        })
        .unwrap();
    let (mut widest, mut half_at, mut left) = (0u16, None, 1023u16);
    wait_until("the arms open and come home", SOON, || {
        if let Some(s) = states.latest().unwrap() {
            let s = *s.payload();
            let right = s.present_position[2];
            widest = widest.max(right);
            if right >= 512 + 126 && half_at.is_none() {
                half_at = Some(start.elapsed());
            }
            left = left.min(s.present_position[3]);
            widest > 700 && right < 530
        } else {
            false
        }
    });
    // 1.3 rad is 253 positions past the middle: 765; the left, mirrored, goes to 258
    assert!((750..=770).contains(&widest), "widest {widest}");
    assert!(
        (i32::from(left) + i32::from(widest) - 1023).abs() <= 3,
        "{left} / {widest}"
    );
    // the plan: halfway out at 0.5 s + half of 0.8 s; never sooner (later is the bus's lag)
    let half_at = half_at.unwrap();
    assert!(
        half_at >= Duration::from_millis(850),
        "halfway before its time: {half_at:?}"
    );

    // shutdown: the supervisor stops the daemon, the daemon turns the torque off
    sup.signal(libc::SIGINT);
    assert!(sup.wait_exit(SOON).success(), "{}", sup.transcript());
    let mut dxl = Proc::spawn(probe.bica(&["dxl", "read", "-p", &link, "3", "torque_enable"]));
    assert!(dxl.wait_exit(SOON).success(), "{}", dxl.transcript());
    assert!(
        dxl.transcript().contains("torque_enable: 0"),
        "{}",
        dxl.transcript()
    );
    bus.signal(libc::SIGINT);
    bus.wait_exit(SOON);
}

#[test]
fn an_out_of_range_goal_is_clamped_and_an_unplugged_bus_is_survived() {
    let probe = System::new("motor-probe2", "");
    let (mut bus, link) = sim(&probe);
    // a motion file whose clapping page sends the right knee (servo 13) to 1023
    let mut step: Vec<String> = vec!["512".into(); 26];
    step[13] = "1023".into();
    let mtn = format!(
        "type=motion\nversion=1.01\nenable={}\npage_begin\nname=clapping\ncompliance={}\n\
         play_param=0 0 1 32 32\nstep={} 0.5 0.5\npage_end\n",
        (0..26)
            .map(|i| if i == 13 { "1" } else { "0" })
            .collect::<Vec<_>>()
            .join(" "),
        vec!["5"; 26].join(" "),
        step.join(" ")
    );
    let file = probe.dir.join("mine.mtn");
    std::fs::write(&file, mtn).unwrap();
    let sys = System::new(
        "motor2",
        &config(&link, &format!(", \"--motions\", \"{}\"", file.display())),
    );
    let ipc = sys.ipc("test");
    let mut choices = ipc
        .publisher::<ActionSelection>(sys.config.stream("action_selection").unwrap())
        .unwrap();
    let mut states = ipc
        .subscriber::<ServoStates>(sys.config.stream("servo_states").unwrap())
        .unwrap();
    let mut sup = sys.supervisor();
    sup.wait_json("the motor daemon running", SOON, |v| {
        v["event"] == "status" && running(v, "motor")
    });
    let mut last = None;
    wait_until("all 18 servos answering", SOON, || {
        if let Some(s) = states.latest().unwrap() {
            last = Some(*s.payload());
        }
        last.is_some_and(|s| s.responded.iter().all(|&r| r == 1))
    });
    choices
        .publish(0, |a| {
            a.tick = 7;
            a.gesture = 0;
        })
        .unwrap();
    let limit = Bioloid::embedded().joint(13).unwrap().upper;
    let mut top = 0;
    let until = Instant::now() + Duration::from_secs(3);
    while Instant::now() < until {
        if let Some(s) = states.latest().unwrap() {
            top = top.max(s.payload().present_position[12]);
        }
        std::thread::sleep(Duration::from_millis(10));
    }
    assert_eq!(top, limit, "the knee stops at its limit");

    // the bus goes away: the daemon keeps running (no restart) and says nobody answers
    bus.signal(libc::SIGKILL);
    bus.wait_exit(SOON);
    wait_until("no servo answering", SOON, || {
        states
            .latest()
            .unwrap()
            .is_some_and(|s| s.payload().responded.iter().all(|&r| r == 0))
    });
    let status = sup.wait_json("a status", SOON, |v| v["event"] == "status");
    assert!(running(&status, "motor"), "{status}");
    assert_eq!(
        daemon_in(&status, "motor").unwrap()["restarts"],
        0,
        "{status}"
    );
    sup.signal(libc::SIGINT);
    assert!(sup.wait_exit(SOON).success(), "{}", sup.transcript());
}
