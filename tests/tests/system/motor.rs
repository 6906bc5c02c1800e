//! `bica-motor` under the supervisor with real processes: `bica sim servos` is the robot's bus
//! on a pseudo-terminal, the test stands in for the limbic daemon and publishes the basal
//! ganglia's choices; a gesture plays on the virtual servos, a motion file's out-of-range goal
//! is clamped, torque goes off at shutdown, and an unplugged bus is survived. The start tests
//! run the virtual bus inside the test, to see every write the daemon makes.

use std::time::{Duration, Instant};

use bica_hw::bioloid::Bioloid;
use bica_hw::dynamixel::ax12::registers as r;
use bica_hw::dynamixel::virtual_bus::{Faults, VirtualBus, VirtualBusConfig};
use bica_hw::dynamixel::virtual_servo::{SITTING, STANDING};
use bica_shm_types::{ActionSelection, ServoStates};
use bica_tests::{Proc, SOON, System, daemon_in, running, wait_until};

fn config(port: &str, extra_args: &str) -> String {
    config_with(port, 5000, 0, extra_args)
}

fn config_with(port: &str, hold_ms: u64, limp_ms: u64, extra_args: &str) -> String {
    format!(
        "[supervisor]\nstatus_interval_ms = 200\n\
         [daemons.kinect]\nenabled = false\n\
         [daemons.limbic]\nenabled = false\n\
         [daemons.perception]\nenabled = false\n[daemons.scenario]\nenabled = false\n\
         [daemons.motor]\nperiod_us = 10000\n\
         args = [\"--port\", \"{port}\", \"--hold-after-ms\", \"{hold_ms}\", \"--limp-after-ms\", \"{limp_ms}\"{extra_args}]\n"
    )
}

/// `bica sim servos` linked at `dir/servos`, with extra options; returns the process and the
/// link.
fn sim_with(sys: &System, extra: &[&str]) -> (Proc, String) {
    let link = sys.dir.join("servos");
    let eeprom = sys.dir.join("servos.eeprom");
    let mut args = vec![
        "sim",
        "servos",
        "--status-every-s",
        "0",
        "--eeprom",
        eeprom.to_str().unwrap(),
        "--link",
        link.to_str().unwrap(),
    ];
    args.extend_from_slice(extra);
    let mut p = Proc::spawn(sys.bica(&args));
    p.wait_line("the port", SOON, |l| l.starts_with("/dev/"));
    (p, link.display().to_string())
}

fn sim(sys: &System) -> (Proc, String) {
    sim_with(sys, &[])
}

/// Subscribes and starts the supervisor; returns once the motor daemon runs.
fn connect(
    sys: &System,
) -> (
    Proc,
    bica_runtime::FramePublisher<ActionSelection>,
    bica_runtime::FrameSubscriber<ServoStates>,
    bica_runtime::Ipc,
) {
    let ipc = sys.ipc("test");
    let choices = ipc
        .publisher::<ActionSelection>(sys.config.stream("action_selection").unwrap())
        .unwrap();
    let states = ipc
        .subscriber::<ServoStates>(sys.config.stream("servo_states").unwrap())
        .unwrap();
    let mut sup = sys.supervisor();
    sup.wait_json("the motor daemon running", SOON, |v| {
        v["event"] == "status" && running(v, "motor")
    });
    (sup, choices, states, ipc)
}

/// [`connect`], then waits for all 18 servos answering.
fn start(
    sys: &System,
) -> (
    Proc,
    bica_runtime::FramePublisher<ActionSelection>,
    bica_runtime::FrameSubscriber<ServoStates>,
    bica_runtime::Ipc,
) {
    let (sup, choices, mut states, ipc) = connect(sys);
    wait_until("all 18 servos answering", SOON, || {
        states
            .latest()
            .unwrap()
            .is_some_and(|s| s.payload().responded.iter().all(|&r| r == 1))
    });
    (sup, choices, states, ipc)
}

/// A motion file whose `clapping` page moves only servo 13 (the right knee) through `steps`
/// (position, pause s, time s).
fn knee_file(dir: &std::path::Path, steps: &[(u16, f64, f64)]) -> std::path::PathBuf {
    let mut text = format!(
        "type=motion\nversion=1.01\nenable={}\npage_begin\nname=clapping\ncompliance={}\n\
         play_param=0 0 1 1.0 32\n",
        (0..26)
            .map(|i| if i == 13 { "1" } else { "0" })
            .collect::<Vec<_>>()
            .join(" "),
        vec!["5"; 26].join(" "),
    );
    for &(pos, pause, time) in steps {
        let mut step: Vec<String> = vec!["512".into(); 26];
        step[13] = pos.to_string();
        text.push_str(&format!("step={} {pause} {time}\n", step.join(" ")));
    }
    text.push_str("page_end\n");
    let file = dir.join("mine.mtn");
    std::fs::write(&file, text).unwrap();
    file
}

/// Stops the supervisor (it must exit cleanly), then the virtual bus.
fn stop(mut sup: Proc, mut bus: Proc) {
    sup.signal(libc::SIGINT);
    assert!(sup.wait_exit(SOON).success(), "{}", sup.transcript());
    bus.signal(libc::SIGINT);
    bus.wait_exit(SOON);
}

#[test]
fn a_chosen_gesture_plays_on_the_virtual_servos_and_torque_goes_off_at_shutdown() {
    let probe = System::new("motor-probe", "");
    let (mut bus, link) = sim(&probe);
    let sys = System::new("motor", &config(&link, ""));
    let (mut sup, mut choices, mut states, _ipc) = start(&sys);
    // a4 would hide the face; a3 opens both arms: gesture 4, the arms to the stance's shoulder
    // roll (servo 3 at 279) in 0.5 s, out to horizontal (512) by 1.3 s, held 0.8 s, then home
    let begun = Instant::now();
    choices
        .publish(0, |a| {
            a.tick = 1;
            a.action_set = 3;
            a.gesture = 4;
        })
        .unwrap();
    let (mut low, mut widest, mut half_at, mut left, mut home) = (false, 0u16, None, 0u16, false);
    wait_until("the arms open and come home", SOON, || {
        if let Some(s) = states.latest().unwrap() {
            let s = *s.payload();
            let right = s.present_position[2];
            low |= right <= 285;
            if low && right > widest {
                (widest, left) = (right, s.present_position[3]);
            }
            if low && right >= 396 && half_at.is_none() {
                half_at = Some(begun.elapsed());
            }
            home |= widest >= 505 && right <= 285;
        }
        home
    });
    // horizontal is 512 (0 degrees); the left, mirrored, goes to 511
    assert!((505..=515).contains(&widest), "widest {widest}");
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
    let file = knee_file(&probe.dir, &[(1023, 0.5, 0.5)]);
    let sys = System::new(
        "motor2",
        &config(&link, &format!(", \"--motions\", \"{}\"", file.display())),
    );
    let (sup, mut choices, mut states, _ipc) = start(&sys);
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
    // and the failed reads are counted
    wait_until("bus errors counted", SOON, || {
        states
            .latest()
            .unwrap()
            .is_some_and(|s| s.payload().bus_errors > 0)
    });
    bica_tests::stop_with_no_restart(sup, "motor");
}

#[test]
fn a_written_motion_file_plays_its_pages_on_time() {
    let probe = System::new("motor-mtn", "");
    let (bus, link) = sim(&probe);
    // from the standing pose's 240 (the virtual servos' default start), the knee bent to 400
    // in 0.5 s, held 0.5 s, back in 0.5 s
    let file = knee_file(&probe.dir, &[(400, 0.5, 0.5), (240, 0.0, 0.5)]);
    let sys = System::new(
        "motor-mtn-run",
        &config(&link, &format!(", \"--motions\", \"{}\"", file.display())),
    );
    let (sup, mut choices, mut states, _ipc) = start(&sys);
    let begun = Instant::now();
    choices.publish(0, |a| a.tick = 3).unwrap();
    let (mut reached, mut left, mut home) = (None, None, None);
    let mut playing_seen = false;
    wait_until("bent, held and home", SOON, || {
        if let Some(s) = states.latest().unwrap() {
            let s = *s.payload();
            let knee = s.present_position[12];
            playing_seen |= s.playing == 1;
            let t = begun.elapsed();
            if knee >= 398 && reached.is_none() {
                reached = Some(t);
            }
            if reached.is_some() && knee < 390 && left.is_none() {
                left = Some(t);
            }
            if left.is_some() && knee <= 242 && home.is_none() {
                home = Some(t);
            }
        }
        home.is_some()
    });
    let (reached, left) = (reached.unwrap(), left.unwrap());
    assert!(
        playing_seen,
        "the frame named the gesture playing (clapping = 1)"
    );
    // the plan: there at 0.5 s, away from 1.0 s; never sooner, a little later is the bus's lag
    assert!(
        reached >= Duration::from_millis(400),
        "reached at {reached:?}"
    );
    assert!(left >= Duration::from_millis(1000), "left at {left:?}");
    assert!(
        left - reached >= Duration::from_millis(350),
        "held {:?}",
        left - reached
    );
    stop(sup, bus);
}

#[test]
fn the_watchdog_holds_then_goes_limp_without_fresh_commands() {
    let probe = System::new("motor-dog", "");
    let (bus, link) = sim(&probe);
    // a slow knee bend from the standing pose's 240: 3 s to 500; the watchdog holds after
    // 400 ms and goes limp after 1.5 s
    let file = knee_file(&probe.dir, &[(500, 0.0, 3.0)]);
    let sys = System::new(
        "motor-dog-run",
        &config_with(
            &link,
            400,
            1500,
            &format!(", \"--motions\", \"{}\"", file.display()),
        ),
    );
    let (sup, mut choices, mut states, _ipc) = start(&sys);
    choices.publish(0, |a| a.tick = 9).unwrap();
    let mut saw = [false; 3];
    let mut held_at = None;
    wait_until("active, holding, limp", SOON, || {
        if let Some(s) = states.latest().unwrap() {
            let s = *s.payload();
            saw[usize::from(s.guard.min(2))] = true;
            if s.guard == 1 && held_at.is_none() {
                held_at = Some(s.present_position[12]);
            }
        }
        saw[2]
    });
    assert!(saw[0] && saw[1], "{saw:?}");
    // holding stopped the bend well short of 500
    let held = held_at.unwrap();
    assert!(held < 450, "held at {held}");
    let last = states.latest().unwrap().map(|s| *s.payload());
    if let Some(s) = last {
        assert_eq!(s.playing, 0, "nothing plays when limp");
    }
    // a fresh command brings it back
    choices.publish(0, |a| a.tick = 10).unwrap();
    wait_until("active again", SOON, || {
        states
            .latest()
            .unwrap()
            .is_some_and(|s| s.payload().guard == 0)
    });
    stop(sup, bus);
}

#[test]
fn corrupted_and_missing_replies_are_survived_and_counted() {
    let probe = System::new("motor-faults", "");
    let (bus, link) = sim_with(
        &probe,
        &["--drop-replies", "0.2", "--corrupt-replies", "0.2"],
    );
    let sys = System::new("motor-faults-run", &config(&link, ""));
    let (mut sup, mut choices, mut states, _ipc) = connect(&sys);
    // each servo answers now and then, and the errors are counted
    let mut answered = [false; 18];
    let mut errors = 0;
    wait_until("every servo heard from, errors counted", SOON, || {
        if let Some(s) = states.latest().unwrap() {
            let s = *s.payload();
            for (a, &r) in answered.iter_mut().zip(&s.responded) {
                *a |= r == 1;
            }
            errors = s.bus_errors;
        }
        answered.iter().all(|&a| a) && errors >= 10
    });
    // and a gesture still gets through: opening the arms moves servo 3 in to the stance's
    // 279, then out to 512
    choices
        .publish(0, |a| {
            a.tick = 1;
            a.gesture = 4;
        })
        .unwrap();
    let mut low = false;
    wait_until("the right arm in, then out", SOON, || {
        states.latest().unwrap().is_some_and(|s| {
            let right = s.payload().present_position[2];
            low |= right <= 300;
            low && right >= 480
        })
    });
    let status = sup.wait_json("a status", SOON, |v| v["event"] == "status");
    assert_eq!(
        daemon_in(&status, "motor").unwrap()["restarts"],
        0,
        "{status}"
    );
    stop(sup, bus);
}

#[test]
fn every_game_gesture_is_demonstrated_on_request_and_feedback_waits_for_it() {
    use bica_shm_types::GestureRequest;
    use bica_shm_types::task::{Gesture, Requester};
    let probe = System::new("motor-demo-probe", "");
    let (bus, link) = sim(&probe);
    // the test's requests are the only commands: a long hold keeps the watchdog out of it
    let sys = System::new("motor-demo", &config_with(&link, 60_000, 0, ""));
    let (sup, mut choices, mut states, ipc) = start(&sys);
    let mut shows = ipc
        .publisher::<GestureRequest>(sys.config.stream("gesture_request").unwrap())
        .unwrap();
    let scenario = Requester::Scenario.id() as u8 + 1;
    let mut last = None;
    // `start` read the states up to its last one: wait for the next (a CI run found none
    // there yet when it looked at once)
    wait_until("a servo state after the start", SOON, || {
        while let Some(s) = states.receive().unwrap() {
            last = Some(*s.payload());
        }
        last.is_some()
    });
    let mut newest = |states: &mut bica_runtime::FrameSubscriber<ServoStates>| {
        while let Some(s) = states.receive().unwrap() {
            last = Some(*s.payload());
        }
        last
    };
    let game = [
        Gesture::ShowChest,
        Gesture::ShowHead,
        Gesture::ShowLeg,
        Gesture::ArmsUp,
        Gesture::SitDown,
        Gesture::StandUp,
    ];
    for (k, g) in game.into_iter().enumerate() {
        let number = k as u32 + 1;
        let before = newest(&mut states).expect("states").present_position;
        shows
            .publish(0, |r| {
                r.request = number;
                r.gesture = g.id();
                r.requester = Requester::Scenario.id();
            })
            .unwrap();
        let (mut moved, mut pages) = (0u16, std::collections::BTreeSet::new());
        let mut fed_back = false;
        wait_until(&format!("{g:?} shown to its end"), SOON, || {
            let Some(s) = newest(&mut states) else {
                return false;
            };
            if s.gesture_started == number && s.gesture_ended < number {
                assert_eq!(s.playing_for, scenario, "{g:?}: {s:?}");
                pages.insert(s.playing);
                for (now, was) in s.present_position.iter().zip(&before) {
                    moved = moved.max(now.abs_diff(*was));
                }
                // the limbic system's feedback comes during the last demonstration: it waits
                if k == game.len() - 1 && !fed_back {
                    fed_back = true;
                    choices
                        .publish(0, |a| {
                            a.tick = 1;
                            a.action_set = 1;
                            a.gesture = 1;
                        })
                        .unwrap();
                }
            }
            s.gesture_ended == number
        });
        assert!(moved > 30, "{g:?}: the servos moved {moved} steps at most");
        assert_eq!(pages.len(), 1, "{g:?}: one page played: {pages:?}");
    }
    // then the feedback (a1's salute, the motor's gesture 1), asked for by the limbic system
    let limbic = Requester::Limbic.id() as u8 + 1;
    wait_until("the waiting feedback plays", SOON, || {
        newest(&mut states).is_some_and(|s| s.playing == 2 && s.playing_for == limbic)
    });
    // a gesture the robot cannot show is over at once, without moving
    shows
        .publish(0, |r| {
            r.request = 50;
            r.gesture = Gesture::Looking.id();
            r.requester = Requester::Scenario.id();
        })
        .unwrap();
    wait_until("the refused request over", SOON, || {
        newest(&mut states).is_some_and(|s| s.gesture_ended == 50 && s.gesture_started == 6)
    });
    stop(sup, bus);
}

#[test]
fn bica_motor_lists_plays_and_draws_the_gestures() {
    let sys = System::new("motor-cli", "");
    let run = |args: &[&str]| {
        let mut all = vec!["motor"];
        all.extend_from_slice(args);
        let mut p = Proc::spawn(sys.bica(&all));
        let ok = p.wait_exit(SOON).success();
        (ok, p.transcript())
    };
    let (ok, out) = run(&["gestures"]);
    assert!(ok, "{out}");
    assert_eq!(
        out.lines().filter(|l| l.contains(" page ")).count(),
        13,
        "{out}"
    );
    // the salute moves the right arm only (servos 1, 3, 5), and the CSV says so
    let (ok, out) = run(&["play", "salute"]);
    assert!(ok, "{out}");
    let ids: std::collections::BTreeSet<&str> = out
        .lines()
        .filter_map(|l| l.strip_prefix("out| "))
        .skip(1)
        .filter_map(|l| l.split(',').nth(1))
        .collect();
    assert_eq!(
        ids.into_iter().collect::<Vec<_>>(),
        ["1", "3", "5"],
        "{out}"
    );
    let png = sys.dir.join("salute.png");
    let (ok, out) = run(&["play", "salute", "--plot", png.to_str().unwrap()]);
    assert!(ok, "{out}");
    assert!(std::fs::read(&png).unwrap().starts_with(b"\x89PNG"));
    let (ok, out) = run(&["play", "moonwalk"]);
    assert!(!ok && out.contains("no page `moonwalk`"), "{out}");
}

/// The motor daemon started on a robot posed at `pose`, its bus in this process at the factory
/// return delay (500 us) with `faults`; an action selection already published when `replay`
/// (as after a restart). Checks, over the start and `holding` goal writes per servo after it:
/// no servo is written to before its position has been read, every goal written is where that
/// servo was, and no servo moved. Returns the bus.
fn start_without_moving(test: &str, pose: &[u16; 18], faults: Faults, replay: bool) -> VirtualBus {
    let bus = VirtualBus::start(VirtualBusConfig {
        positions: Some(pose.to_vec()),
        record: 1_000_000,
        ..VirtualBusConfig::new((1..=18).collect(), 1_000_000)
    })
    .unwrap();
    bus.set_faults(faults);
    assert!(
        bus.chain()
            .servos()
            .iter()
            .all(|s| s.get(r::RETURN_DELAY) == 250),
        "the factory return delay"
    );
    let sys = System::new(test, &config(&bus.path().display().to_string(), ""));
    let ipc = sys.ipc("test");
    let mut choices = ipc
        .publisher::<ActionSelection>(sys.config.stream("action_selection").unwrap())
        .unwrap();
    // the limbic daemon's last choice, there from the motor daemon's first tick on (as after
    // a restart): the salute
    let mut replay_choice = || {
        if replay {
            choices
                .publish(0, |a| {
                    a.tick = 5;
                    a.gesture = 1;
                })
                .unwrap();
        }
    };
    replay_choice();
    let mut sup = sys.supervisor();
    // every servo holding (goals written to it) for a while
    let holding = 100;
    wait_until("every servo held", SOON, || {
        replay_choice();
        let rec = bus.recording();
        (1..=18).all(|id| {
            rec.writes
                .iter()
                .filter(|w| w.id == id && w.goal().is_some())
                .count()
                >= holding
        })
    });
    let rec = bus.recording();
    sup.signal(libc::SIGINT);
    assert!(sup.wait_exit(SOON).success(), "{}", sup.transcript());
    assert_eq!(rec.missed, 0, "all recorded");
    for id in 1..=18u8 {
        let first_read = rec
            .packets
            .iter()
            .find(|p| p.id == id && p.instruction == 0x02)
            .map(|p| p.at)
            .unwrap_or_else(|| panic!("servo {id} never read"));
        for (k, w) in rec.writes.iter().filter(|w| w.id == id).enumerate() {
            assert!(
                w.at > first_read,
                "servo {id} written to before it was read: {w:?}"
            );
            // a replayed gesture moves its servos, but from where each one is
            if let (Some(goal), true) = (w.goal(), !replay || k == 0) {
                assert_eq!(goal, w.position, "servo {id} sent away from where it was");
            }
        }
        let i = usize::from(id - 1);
        let now = bus.chain().servo(id).unwrap().get(r::PRESENT_POSITION);
        if !replay {
            assert_eq!(now, pose[i], "servo {id} moved");
        }
    }
    bus
}

#[test]
fn a_replayed_gesture_starts_from_where_each_servo_is() {
    let bus = start_without_moving("motor-replay", &SITTING, Faults::default(), true);
    // and it did play: the salute swung the right arm (servo 1) away from its sitting 182
    let rec = bus.recording();
    let goals: Vec<u16> = rec
        .writes
        .iter()
        .filter(|w| w.id == 1)
        .filter_map(|w| w.goal())
        .collect();
    let far = goals.iter().map(|g| g.abs_diff(182)).max().unwrap();
    assert!(
        far > 50,
        "the salute's goals for servo 1 stay near 182: {far}"
    );
}

#[test]
fn the_daemon_starts_on_a_sitting_robot_without_moving_a_servo() {
    start_without_moving("motor-sit", &SITTING, Faults::default(), false);
}

#[test]
fn the_daemon_starts_on_a_standing_robot_without_moving_a_servo() {
    start_without_moving("motor-stand", &STANDING, Faults::default(), false);
}

#[test]
fn servos_that_answer_late_are_held_where_they_are_and_nothing_moves() {
    // a third of the replies lost: servos are read over many cycles, in no order
    start_without_moving(
        "motor-late",
        &SITTING,
        Faults {
            drop_reply: 0.35,
            ..Faults::default()
        },
        false,
    );
}
