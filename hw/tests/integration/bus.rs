//! The host's bus driver against the virtual AX-12A bus on a real pseudo-terminal: scans,
//! reads and writes in units, refusals, and survival of corrupted, missing and echoed replies
//! and of an unplugged adapter, each counted.

use bica_hw::units;
use std::time::{Duration, Instant};

use bica_hw::dynamixel::ax12::{self, registers as r};
use bica_hw::dynamixel::bus::{Bus, BusConfig, BusError};
use bica_hw::dynamixel::protocol::{ErrorBits, Packet};
use bica_hw::dynamixel::virtual_bus::{Faults, VirtualBus, VirtualBusConfig};

fn robot() -> VirtualBus {
    VirtualBus::start(VirtualBusConfig {
        seed: 3,
        ..VirtualBusConfig::new((1..=18).collect(), 1_000_000)
    })
    .unwrap()
}

/// A bus on the virtual one that allows a second per reply: a loaded test machine can stall the
/// virtual servos' replies (CI saw one stall past 20 ms and one past 250), which a test counting
/// replies, timeouts or bad checksums would take for a fault.
fn connect(v: &VirtualBus) -> Bus {
    Bus::open(BusConfig {
        host_allowance_us: 1_000_000,
        ..BusConfig::new(v.path(), 1_000_000)
    })
    .unwrap()
}

#[test]
fn a_scan_finds_the_bioloids_18_servos_and_nothing_else() {
    let v = robot();
    // the absent IDs either side cost a second each
    let mut bus = connect(&v);
    assert!(bus.warnings().is_empty(), "a pty has no latency timer");
    let found = bus.scan(0..=19).unwrap();
    assert_eq!(found, (1..=18).collect::<Vec<u8>>());
    let c = bus.counters();
    assert_eq!((c.replies, c.timeouts), (18, 2), "{c:?}");
}

#[test]
fn registers_read_and_write_in_their_units_and_bad_values_never_leave() {
    let v = robot();
    let mut bus = connect(&v);
    let (model, _) = bus.read_register(5, r::MODEL_NUMBER).unwrap();
    assert_eq!(model, ax12::MODEL_NUMBER);
    let goal = units::rad_to_position(0.5).unwrap();
    bus.write_register(5, r::GOAL_POSITION, goal).unwrap();
    let until = Instant::now() + Duration::from_secs(5);
    loop {
        let (pos, _) = bus.read_register(5, r::PRESENT_POSITION).unwrap();
        if pos == goal {
            assert!((units::position_to_rad(pos) - 0.5).abs() < 0.003);
            break;
        }
        assert!(
            Instant::now() < until,
            "the servo never reached {goal}: at {pos}"
        );
        std::thread::sleep(Duration::from_millis(5));
    }
    // out of range: refused here, nothing sent
    let sent = bus.counters().sent;
    let e = bus.write_register(5, r::GOAL_POSITION, 1024).unwrap_err();
    assert!(matches!(e, BusError::Range { .. }), "{e}");
    assert_eq!(bus.counters().sent, sent);
    // beyond the servo's angle limits: the servo refuses, and says why
    bus.write_register(5, r::CCW_ANGLE_LIMIT, 800).unwrap();
    let e = bus.write_register(5, r::GOAL_POSITION, 900).unwrap_err();
    match e {
        BusError::Refused { id, errors, .. } => {
            assert_eq!((id, errors), (5, ErrorBits::ANGLE_LIMIT));
        }
        other => panic!("{other}"),
    }
    assert_eq!(bus.counters().refusals, 1);
    // sync write reaches every servo, with no reply to wait for
    let data: Vec<[u8; 2]> = (1..=18u16).map(|i| (400 + i).to_le_bytes()).collect();
    let entries: Vec<(u8, &[u8])> = (1..=18u8).zip(data.iter().map(|d| &d[..])).collect();
    bus.sync_write(r::GOAL_POSITION.address, 2, &entries)
        .unwrap();
    let until = Instant::now() + Duration::from_secs(2);
    while (1..=18u8)
        .any(|id| v.chain().servo(id).unwrap().get(r::GOAL_POSITION) != 400 + u16::from(id))
    {
        assert!(Instant::now() < until, "the sync write did not land");
        std::thread::sleep(Duration::from_millis(2));
    }
}

#[test]
fn the_timeout_is_the_wires_time_not_a_guess() {
    let v = robot();
    let bus = Bus::open(BusConfig::new(v.path(), 1_000_000)).unwrap();
    // PING: 6 bytes out, 6 back at 10 us, 500 us return delay, 2 ms for the host
    let ping = Packet::ping(1).unwrap();
    assert_eq!(
        bus.timeout_for(&ping, 0),
        Duration::from_micros(120 + 500 + 2000)
    );
    // a 2-byte READ: 8 out, 8 back
    let read = Packet::read(1, 36, 2).unwrap();
    assert_eq!(
        bus.timeout_for(&read, 2),
        Duration::from_micros(160 + 500 + 2000)
    );
    // the port is ours alone while it is open
    let e = Bus::open(BusConfig::new(v.path(), 1_000_000)).unwrap_err();
    assert!(
        e.to_string().contains(&v.path().display().to_string()),
        "{e}"
    );
    drop(bus);
    // at 57,142 baud (code 34) the wire time grows with it
    let slow = Bus::open(BusConfig::new(v.path(), 57_142)).unwrap();
    let t = slow.timeout_for(&ping, 0);
    assert_eq!(
        t,
        Duration::from_micros((12.0f64 * 10.0 * 1e6 / 57_142.0 + 2500.0).ceil() as u64)
    );
}

#[test]
fn corrupted_missing_and_echoed_replies_and_an_unplugged_port_are_survived_and_counted() {
    let v = robot();
    let mut bus = connect(&v);
    // every reply corrupted: all attempts fail on the checksum, then a timeout error
    v.set_faults(Faults {
        corrupt_reply: 1.0,
        ..Faults::default()
    });
    let e = bus.read_register(1, r::PRESENT_POSITION).unwrap_err();
    assert!(matches!(e, BusError::Timeout { attempts: 3, .. }), "{e}");
    assert_eq!(
        (bus.counters().bad_checksums, bus.counters().timeouts),
        (3, 0)
    );
    assert!(
        e.to_string().contains("servo 1") && e.to_string().contains("READ"),
        "{e}"
    );
    // a third of the replies dropped: the retries get through (the draws are seeded)
    v.set_faults(Faults {
        drop_reply: 0.3,
        ..Faults::default()
    });
    let mut patient = Bus::open(BusConfig {
        retries: 5,
        host_allowance_us: 20_000,
        ..BusConfig::new(v.path(), 1_000_000)
    });
    assert!(patient.is_err(), "one owner at a time");
    drop(bus);
    patient = Bus::open(BusConfig {
        retries: 5,
        host_allowance_us: 20_000,
        ..BusConfig::new(v.path(), 1_000_000)
    });
    let mut bus = patient.unwrap();
    for _ in 0..20 {
        bus.read_register(2, r::PRESENT_POSITION).unwrap();
    }
    let c = bus.counters();
    assert!(c.retries > 0 && c.timeouts > 0, "{c:?}");
    // an adapter that echoes: the echo is skipped, the reply taken
    v.set_faults(Faults {
        echo: true,
        ..Faults::default()
    });
    let (model, _) = bus.read_register(3, r::MODEL_NUMBER).unwrap();
    assert_eq!(model, ax12::MODEL_NUMBER);
    assert!(bus.counters().echoes >= 1);
    // an alarm comes with the reply, not as an error
    v.set_faults(Faults::default());
    v.chain()
        .servo_mut(4)
        .unwrap()
        .inject(bica_hw::dynamixel::virtual_servo::Injected {
            overheating: true,
            overload: false,
        });
    let (_, reply) = bus.read_register(4, r::PRESENT_TEMPERATURE).unwrap();
    assert_eq!(reply.alarms, ErrorBits::OVERHEATING);
    // unplugged: an I/O error or a timeout, counted, never a panic
    v.unplug();
    let e = bus.read_register(1, r::PRESENT_POSITION).unwrap_err();
    assert!(
        matches!(e, BusError::Io { .. } | BusError::Timeout { .. }),
        "{e}"
    );
    let c = bus.counters();
    assert!(c.io_errors + c.timeouts > 0, "{c:?}");
}
