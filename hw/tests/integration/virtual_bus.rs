//! The virtual AX-12A bus on a real pseudo-terminal, spoken to through the slave side's file
//! as any program would: replies come on the wire's schedule, faults are injected, EEPROMs
//! persist, and unplugging closes the line.

use std::io::{Read, Write};
use std::os::fd::AsFd;
use std::time::{Duration, Instant};

use bica_hw::dynamixel::ax12::registers as r;
use bica_hw::dynamixel::protocol::{Decoded, Decoder, ErrorBits, Packet, Received};
use bica_hw::dynamixel::virtual_bus::{Faults, VirtualBus, VirtualBusConfig};
use bica_os::tty::{self, Readiness};

fn config(ids: &[u8]) -> VirtualBusConfig {
    VirtualBusConfig::new(ids.to_vec(), 1_000_000)
}

fn open(bus: &VirtualBus) -> std::fs::File {
    std::fs::OpenOptions::new()
        .read(true)
        .write(true)
        .open(bus.path())
        .expect("the pty's slave side")
}

/// Sends `p` and waits up to `timeout` for one decoded item back.
fn transact(port: &mut std::fs::File, p: &Packet, timeout: Duration) -> Option<Decoded> {
    // an unplugged line refuses the write
    port.write_all(p.as_bytes()).ok()?;
    let until = Instant::now() + timeout;
    let mut d = Decoder::new();
    let mut buf = [0u8; 256];
    loop {
        if let Some(item) = d.decode() {
            return Some(item);
        }
        let left = until.saturating_duration_since(Instant::now());
        if left.is_zero() {
            return None;
        }
        if tty::poll_readable(port.as_fd(), left.max(Duration::from_millis(1)))
            != Readiness::Readable
        {
            continue;
        }
        match port.read(&mut buf) {
            Ok(n) if n > 0 => {
                d.push(&buf[..n]);
            }
            _ => return None,
        }
    }
}

/// Whether a PING to `id` goes unanswered (50 ms: far beyond any reply's wire time).
fn silent(port: &mut std::fs::File, id: u8) -> bool {
    transact(port, &Packet::ping(id).unwrap(), Duration::from_millis(50)).is_none()
}

/// A new test directory: 0700, of an unpredictable name (kept afterwards, for a look).
fn private_dir(prefix: &str) -> std::path::PathBuf {
    tempfile::Builder::new()
        .prefix(prefix)
        .tempdir()
        .unwrap()
        .keep()
}

/// Sets the port's line rate, as a serial library does (termios2, any rate).
fn set_baud(port: &std::fs::File, baud: u32) {
    tty::set_baud(port.as_fd(), baud).unwrap();
}

fn packet(item: Option<Decoded>) -> Received {
    match item {
        Some(Decoded::Packet(r)) => r,
        other => panic!("expected a status packet, got {other:?}"),
    }
}

#[test]
fn it_answers_on_the_pty_after_the_return_delay_and_wire_time() {
    let bus = VirtualBus::start(config(&[1, 2, 3])).unwrap();
    let mut port = open(&bus);
    set_baud(&port, 1_000_000);
    let sent = Instant::now();
    let pong = packet(transact(
        &mut port,
        &Packet::ping(2).unwrap(),
        Duration::from_secs(2),
    ));
    let took = sent.elapsed();
    assert_eq!((pong.id(), pong.error()), (2, ErrorBits(0)));
    // 6 bytes out and 6 back at 10 us each, and the factory return delay of 500 us
    assert!(took >= Duration::from_micros(500 + 120), "{took:?}");
    // nobody at ID 9: no reply
    assert!(silent(&mut port, 9));
    // a goal written over the pty moves the virtual servo
    let ack = packet(transact(
        &mut port,
        &Packet::write(3, r::GOAL_POSITION.address, &600u16.to_le_bytes()).unwrap(),
        Duration::from_secs(2),
    ));
    assert_eq!(ack.error(), ErrorBits(0));
    let until = Instant::now() + Duration::from_secs(5);
    while bus.chain().servo(3).unwrap().get(r::PRESENT_POSITION) != 600 {
        assert!(Instant::now() < until, "the servo never got there");
        std::thread::sleep(Duration::from_millis(5));
    }
    assert!(bus.counters().packets >= 3);
}

#[test]
fn injected_faults_drop_and_corrupt_replies_and_unplugging_closes_the_line() {
    let bus = VirtualBus::start(config(&[1])).unwrap();
    let mut port = open(&bus);
    // a pty starts at 38,400 baud: no servo understands that
    assert!(silent(&mut port, 1));
    set_baud(&port, 1_000_000);
    bus.set_faults(Faults {
        drop_reply: 1.0,
        ..Faults::default()
    });
    assert!(silent(&mut port, 1));
    bus.set_faults(Faults {
        corrupt_reply: 1.0,
        ..Faults::default()
    });
    let got = transact(&mut port, &Packet::ping(1).unwrap(), Duration::from_secs(2));
    assert_eq!(got, Some(Decoded::BadChecksum { id: 1 }));
    assert_eq!(bus.counters().injected, 2);
    bus.set_faults(Faults::default());
    packet(transact(
        &mut port,
        &Packet::ping(1).unwrap(),
        Duration::from_secs(2),
    ));
    // a corrupted instruction: the servo names the checksum error
    let mut bytes = Packet::write(1, 25, &[1]).unwrap().as_bytes().to_vec();
    bytes[5] ^= 0x01;
    port.write_all(&bytes).unwrap();
    let reply = packet(transact(
        &mut port,
        &Packet::ping(1).unwrap(),
        Duration::from_secs(2),
    ));
    assert_eq!(reply.error(), ErrorBits::CHECKSUM);
    bus.unplug();
    // the line is gone: reads fail or end, nothing answers
    assert!(silent(&mut port, 1));
}

#[test]
fn eeproms_persist_across_runs_and_the_line_rate_decides_who_hears() {
    let dir = private_dir("bica-vbus-");
    let file = dir.join("servos.eeprom");
    let cfg = VirtualBusConfig {
        eeprom_file: Some(file.clone()),
        ..config(&[1, 2])
    };
    {
        let bus = VirtualBus::start(cfg.clone()).unwrap();
        let mut port = open(&bus);
        set_baud(&port, 1_000_000);
        let ack = packet(transact(
            &mut port,
            &Packet::write(2, r::ID.address, &[7]).unwrap(),
            Duration::from_secs(2),
        ));
        assert_eq!(ack.id(), 7, "the reply comes from the new ID");
        // servo 1 to 500 kbps (code 3): it answers at the old rate, then hears no more of it
        packet(transact(
            &mut port,
            &Packet::write(1, r::BAUD_RATE.address, &[3]).unwrap(),
            Duration::from_secs(2),
        ));
        assert!(silent(&mut port, 1));
    }
    // the EEPROMs are the owner's only
    use std::os::unix::fs::PermissionsExt;
    let mode = std::fs::metadata(&file).unwrap().permissions().mode() & 0o777;
    assert_eq!(mode, 0o600, "{mode:o}");
    let bus = VirtualBus::start(cfg).unwrap();
    let mut port = open(&bus);
    set_baud(&port, 1_000_000);
    assert!(bus.chain().servo(7).is_some(), "the new ID survived");
    packet(transact(
        &mut port,
        &Packet::ping(7).unwrap(),
        Duration::from_secs(2),
    ));
    assert!(silent(&mut port, 1));
    set_baud(&port, 500_000);
    let found = packet(transact(
        &mut port,
        &Packet::ping(1).unwrap(),
        Duration::from_secs(2),
    ));
    assert_eq!(found.id(), 1, "at 500 kbps it answers");
    // a damaged file is refused by name
    std::fs::write(&file, "0 zz\n").unwrap();
    let e = VirtualBus::start(VirtualBusConfig {
        eeprom_file: Some(file.clone()),
        ..config(&[1, 2])
    })
    .unwrap_err()
    .to_string();
    assert!(e.contains("servos.eeprom") && e.contains("line 1"), "{e}");
    std::fs::remove_dir_all(dir).unwrap();
}

#[test]
fn a_packet_cut_off_by_line_silence_is_dropped_counted_and_the_next_ping_answered() {
    let bus = VirtualBus::start(config(&[1])).unwrap();
    let mut port = open(&bus);
    set_baud(&port, 1_000_000);
    // a header and an ID, then nothing; then a header whose length byte (255) promises 251
    // parameters that never come
    for (k, cut) in [&[0xFF, 0xFF, 0x05][..], &[0xFF, 0xFF, 0x01, 0xFF]]
        .into_iter()
        .enumerate()
    {
        port.write_all(cut).unwrap();
        // the line falls silent until the bus has given the bytes up
        let until = Instant::now() + Duration::from_secs(10);
        while bus.counters().partial_packets <= k as u64 {
            assert!(
                Instant::now() < until,
                "the partial packet {cut:02x?} was kept"
            );
            std::thread::sleep(Duration::from_millis(1));
        }
        let pong = packet(transact(
            &mut port,
            &Packet::ping(1).unwrap(),
            Duration::from_secs(2),
        ));
        assert_eq!(
            (pong.id(), pong.error()),
            (1, ErrorBits(0)),
            "after {cut:02x?}"
        );
    }
    assert_eq!(bus.counters().partial_packets, 2);
}

#[test]
fn the_servos_start_where_they_were_posed_and_writes_are_recorded() {
    // no pose given: the Bioloid standing, never all at the middle
    let standing = VirtualBus::start(config(&[1, 2, 13])).unwrap();
    let at = |bus: &VirtualBus, id| bus.chain().servo(id).unwrap().get(r::PRESENT_POSITION);
    assert_eq!(
        [at(&standing, 1), at(&standing, 2), at(&standing, 13)],
        [235, 788, 240]
    );
    drop(standing);
    let bus = VirtualBus::start(VirtualBusConfig {
        positions: Some(vec![182, 841, 71]),
        record: 100,
        ..config(&[1, 2, 13])
    })
    .unwrap();
    assert_eq!([at(&bus, 1), at(&bus, 2), at(&bus, 13)], [182, 841, 71]);
    assert_eq!(
        bus.chain().servo(13).unwrap().get(r::GOAL_POSITION),
        71,
        "its goal where it is"
    );
    let mut port = open(&bus);
    set_baud(&port, 1_000_000);
    let entries: [(u8, &[u8]); 2] = [(1, &[0x00, 0x01, 0, 0]), (13, &[71, 0, 0, 0])];
    port.write_all(Packet::sync_write(30, 4, &entries).unwrap().as_bytes())
        .unwrap();
    packet(transact(
        &mut port,
        &Packet::ping(2).unwrap(),
        Duration::from_secs(2),
    ));
    let rec = bus.recording();
    assert_eq!(rec.packets.len(), 2, "the sync write and the ping");
    let w: Vec<_> = rec
        .writes
        .iter()
        .map(|w| (w.id, w.goal(), w.position))
        .collect();
    assert_eq!(w, [(1, Some(256), 182), (13, Some(71), 71)]);
    assert!(rec.writes.iter().all(|w| w.torques_on()));
    // bad poses are refused by name
    for bad in [vec![1, 2], vec![1, 2, 1024]] {
        let e = VirtualBus::start(VirtualBusConfig {
            positions: Some(bad),
            ..config(&[1, 2, 13])
        })
        .unwrap_err();
        assert!(e.to_string().contains("position"), "{e}");
    }
}

#[test]
fn a_duplicate_servo_or_id_in_the_eeprom_file_is_refused_with_its_line() {
    let dir = private_dir("bica-vbus-dup-");
    let file = dir.join("servos.eeprom");
    let eeprom = |id: u8| {
        let mut e = bica_hw::dynamixel::virtual_servo::VirtualServo::new(id)
            .eeprom()
            .to_vec();
        e[usize::from(r::BAUD_RATE.address)] = 1;
        e.iter().map(|b| format!("{b:02x}")).collect::<String>()
    };
    let start = |text: String| {
        std::fs::write(&file, text).unwrap();
        VirtualBus::start(VirtualBusConfig {
            eeprom_file: Some(file.clone()),
            ..config(&[1, 2, 3])
        })
    };
    // sound: three lines, three IDs
    start(format!(
        "0 {}\n1 {}\n2 {}\n",
        eeprom(1),
        eeprom(2),
        eeprom(3)
    ))
    .unwrap();
    // servo 2 given the ID servo 0 has
    let e = start(format!(
        "0 {}\n1 {}\n2 {}\n",
        eeprom(1),
        eeprom(2),
        eeprom(1)
    ))
    .unwrap_err()
    .to_string();
    assert!(e.contains("line 3") && e.contains("ID 1"), "{e}");
    // one servo twice
    let e = start(format!(
        "0 {}\n1 {}\n1 {}\n",
        eeprom(1),
        eeprom(2),
        eeprom(2)
    ))
    .unwrap_err()
    .to_string();
    assert!(e.contains("line 3") && e.contains("servo 1 again"), "{e}");
    std::fs::remove_dir_all(dir).unwrap();
}

#[test]
fn the_ptys_descriptors_close_on_exec() {
    let bus = VirtualBus::start(config(&[1])).unwrap();
    let mut pty_fds = 0;
    for entry in std::fs::read_dir("/proc/self/fd").unwrap() {
        let entry = entry.unwrap();
        let Ok(target) = std::fs::read_link(entry.path()) else {
            continue;
        };
        let t = target.to_string_lossy();
        if !(t == bus.path().to_string_lossy() || t.ends_with("ptmx")) {
            continue;
        }
        let fd: i32 = entry.file_name().to_string_lossy().parse().unwrap();
        // the kernel's own account of the descriptor: `flags:` in octal, O_CLOEXEC = 0o2000000
        let info = std::fs::read_to_string(format!("/proc/self/fdinfo/{fd}")).unwrap();
        let flags = info
            .lines()
            .find_map(|l| l.strip_prefix("flags:"))
            .map(|f| u32::from_str_radix(f.trim(), 8).unwrap())
            .unwrap();
        assert_ne!(flags & 0o2000000, 0, "fd {fd} ({t}) lacks O_CLOEXEC");
        pty_fds += 1;
    }
    assert!(pty_fds >= 2, "master and slave found: {pty_fds}");
}
