//! The motor daemon's loop and bus thread in-process (no iceoryx2), against the virtual AX-12A
//! bus on a real pseudo-terminal at the factory return delay (500 us), from a sitting and a
//! standing robot: no servo is written to before it has been read, every goal written is where
//! that servo is, and nothing moves; also when replies go missing and servos are read late.

use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::{Duration, Instant};

use bica_hw::bioloid::Bioloid;
use bica_hw::dynamixel::ax12::registers as r;
use bica_hw::dynamixel::bus::BusConfig;
use bica_hw::dynamixel::virtual_bus::{Faults, VirtualBus, VirtualBusConfig};
use bica_hw::dynamixel::virtual_servo::{SITTING, STANDING};
use bica_motor::control::{self, Control, Inputs, Settings};
use bica_motor::servo_bus::{self, BusHealth, ServoBus};
use crossbeam_queue::ArrayQueue;

const PERIOD: Duration = Duration::from_millis(10);

/// The daemon's bus thread on `bus`, with the queues and flags the loop shares with it.
struct BusThread {
    commands: Arc<ArrayQueue<servo_bus::Command>>,
    seen: Arc<ArrayQueue<servo_bus::Seen>>,
    stop: Arc<AtomicBool>,
    thread: std::thread::JoinHandle<()>,
}

impl BusThread {
    fn spawn(bus: &VirtualBus) -> Self {
        let (commands, seen) = (Arc::new(ArrayQueue::new(2)), Arc::new(ArrayQueue::new(2)));
        let stop = Arc::new(AtomicBool::new(false));
        let sb = ServoBus::new(BusConfig::new(bus.path(), 1_000_000), PERIOD);
        let h = Arc::new(BusHealth::default());
        let (c, s, st) = (commands.clone(), seen.clone(), stop.clone());
        let thread = std::thread::spawn(move || servo_bus::serve(sb, c, s, h, st));
        BusThread {
            commands,
            seen,
            stop,
            thread,
        }
    }
}

fn run_start(pose: &[u16; 18], faults: Faults) {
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
            .all(|s| s.get(r::RETURN_DELAY) == 250)
    );
    let BusThread {
        commands,
        seen,
        stop,
        thread,
        ..
    } = BusThread::spawn(&bus);
    let lib = Arc::new(control::library(None).unwrap().0);
    let settings = Settings {
        period_ns: PERIOD.as_nanos() as u64,
        hold_after_ms: 5000,
        limp_after_ms: 0,
        cool_torque: 512,
    };
    let t0 = Instant::now();
    let now = || t0.elapsed().as_nanos() as u64;
    let mut control = Control::new(Bioloid::embedded(), lib, settings, now()).unwrap();
    // run until every servo is read and has held for 50 goal writes
    let until = Instant::now() + Duration::from_secs(30);
    loop {
        let mut s = None;
        while let Some(x) = seen.pop() {
            s = Some(x);
        }
        let out = control.tick(Inputs {
            now_ns: now(),
            seen: s,
            ..Inputs::default()
        });
        if let Some(c) = out.command {
            let _ = commands.force_push(c);
        }
        let rec = bus.recording();
        let held = (1..=18).all(|id| {
            rec.writes
                .iter()
                .filter(|w| w.id == id && w.goal().is_some())
                .count()
                >= 50
        });
        if held {
            break;
        }
        assert!(
            Instant::now() < until,
            "not every servo held: {:?}",
            control.known()
        );
        std::thread::sleep(PERIOD);
    }
    stop.store(true, Ordering::Relaxed);
    thread.join().unwrap();
    let rec = bus.recording();
    assert_eq!(rec.missed, 0);
    for id in 1..=18u8 {
        let first_read = rec
            .packets
            .iter()
            .find(|p| p.id == id && p.instruction == 0x02)
            .map(|p| p.at)
            .unwrap();
        for w in rec.writes.iter().filter(|w| w.id == id) {
            assert!(w.at > first_read, "servo {id} written before read: {w:?}");
            if let Some(goal) = w.goal() {
                assert_eq!(goal, w.position, "servo {id} sent from where it was");
            }
        }
        let s = bus.chain().servo(id).unwrap().get(r::PRESENT_POSITION);
        assert_eq!(s, pose[usize::from(id - 1)], "servo {id} moved");
    }
    // the shutdown turns the torque off (once the virtual bus has taken the last packets in)
    let until = Instant::now() + Duration::from_secs(10);
    while bus
        .chain()
        .servos()
        .iter()
        .any(|s| s.get(r::TORQUE_ENABLE) != 0)
    {
        assert!(Instant::now() < until, "torque still on after the shutdown");
        std::thread::sleep(Duration::from_millis(5));
    }
}

#[test]
fn a_start_on_a_sitting_robot_moves_nothing() {
    run_start(&SITTING, Faults::default());
}

#[test]
fn a_start_on_a_standing_robot_moves_nothing() {
    run_start(&STANDING, Faults::default());
}

#[test]
fn servos_read_late_are_held_from_their_own_readings() {
    run_start(
        &SITTING,
        Faults {
            drop_reply: 0.4,
            ..Faults::default()
        },
    );
}

#[test]
fn a_servo_gets_its_goal_before_its_torque() {
    // a servo whose goal register holds a stale goal (an earlier run died mid-gesture), torque
    // off: switching the torque on first would send it there
    let bus = VirtualBus::start(VirtualBusConfig {
        positions: Some(SITTING.to_vec()),
        record: 100_000,
        ..VirtualBusConfig::new((1..=18).collect(), 1_000_000)
    })
    .unwrap();
    let BusThread {
        commands,
        stop,
        thread,
        ..
    } = BusThread::spawn(&bus);
    let mut known = [false; 18];
    known[12] = true;
    let c = bica_motor::servo_bus::Command {
        goal: SITTING,
        speed: [100; 18],
        torque_limit: [1023; 18],
        torque_on: true,
        known,
    };
    let _ = commands.force_push(c);
    let until = Instant::now() + Duration::from_secs(30);
    while !bus
        .recording()
        .writes
        .iter()
        .any(|w| w.address == r::TORQUE_ENABLE.address)
    {
        assert!(Instant::now() < until, "no torque written");
        std::thread::sleep(PERIOD);
    }
    stop.store(true, Ordering::Relaxed);
    thread.join().unwrap();
    let rec = bus.recording();
    assert!(
        rec.writes.iter().all(|w| w.id == 13),
        "only servo 13 is written to"
    );
    let first_goal = rec.writes.iter().position(|w| w.goal().is_some()).unwrap();
    let first_torque = rec
        .writes
        .iter()
        .position(|w| w.address == r::TORQUE_ENABLE.address)
        .unwrap();
    assert!(first_goal < first_torque, "{:?}", rec.writes);
}
