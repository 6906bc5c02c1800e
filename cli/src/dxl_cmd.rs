//! `bica sim servos`: a virtual AX-12A bus on a pseudo-terminal, until stopped.
//! `bica dxl`: a Dynamixel tool in the spirit of ROBOTIS's Wizard, against a real port or the
//! virtual bus: scan, ping, read, write, set-id, set-baud, monitor.

use bica_hw::units;
use std::path::PathBuf;
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::{Duration, Instant};

use anyhow::{Context, bail};
use bica_hw::dynamixel::ax12::{self, Register, registers as r};
use bica_hw::dynamixel::bus::{Bus, BusConfig};
use bica_hw::dynamixel::ids::parse_ids;
use bica_hw::dynamixel::virtual_bus::{Faults, VirtualBus, VirtualBusConfig};
use bica_hw::dynamixel::virtual_servo::parse_pose;

/// What `bica sim` runs.
#[derive(Debug, clap::Subcommand)]
pub enum SimCommand {
    /// A chain of virtual AX-12A servos on a pseudo-terminal. Prints the port to open (on
    /// stdout, alone on its line) and answers on it as a real bus would until Ctrl-C.
    Servos {
        /// Servo IDs: `1-18` (the Bioloid), `1,3,5-7`.
        #[arg(long, default_value = "1-18")]
        ids: String,
        /// Baud rate of the servos (an AX-12A rate: 2,000,000 / (n + 1)).
        #[arg(long, default_value_t = 1_000_000)]
        baud: u32,
        /// Where the servos' EEPROMs persist (default: $XDG_STATE_HOME/bica/virtual-servos.eeprom).
        #[arg(long, value_name = "FILE")]
        eeprom: Option<PathBuf>,
        /// Also make this path a symbolic link to the port (a stable name for configs).
        #[arg(long, value_name = "PATH")]
        link: Option<PathBuf>,
        /// Seconds between status lines on stderr (0: none).
        #[arg(long, default_value_t = 5.0)]
        status_every_s: f64,
        /// Fault injection: the probability (0-1) that a reply is not sent.
        #[arg(long, default_value_t = 0.0)]
        drop_replies: f64,
        /// Fault injection: the probability (0-1) that a reply's checksum is corrupted.
        #[arg(long, default_value_t = 0.0)]
        corrupt_replies: f64,
        /// Fault injection: extra delay before every reply, microseconds.
        #[arg(long, default_value_t = 0)]
        delay_us: u32,
        /// Fault injection: echo every instruction back, as adapters without echo suppression do.
        #[arg(long)]
        echo: bool,
        /// Where the servos stand at start: `standing` (the Bioloid's stance), `sitting`, or
        /// one position (0-1023) per ID, comma-separated.
        #[arg(long, default_value = "standing")]
        pose: String,
    },
}

/// The port options every `bica dxl` command takes.
#[derive(Debug, clap::Args)]
pub struct PortArgs {
    /// Serial port: /dev/ttyUSB0 for a USB2Dynamixel, or the path `bica sim servos` prints.
    #[arg(long, short)]
    port: PathBuf,
    /// Baud rate.
    #[arg(long, short, default_value_t = 1_000_000)]
    baud: u32,
    /// Milliseconds allowed for the host per reply, on top of the wire's time and the
    /// adapter's latency timer. Raise it on a busy machine or behind a slow USB hub; each
    /// absent ID in a scan costs one wait.
    #[arg(long, default_value_t = 20, value_parser = clap::value_parser!(u32).range(1..=10_000))]
    wait_ms: u32,
}

/// What `bica dxl` does.
#[derive(Debug, clap::Subcommand)]
pub enum DxlCommand {
    /// Find the servos: PING every ID, at the given baud rate or at every AX-12A rate.
    Scan {
        #[command(flatten)]
        port: PortArgs,
        /// IDs to try.
        #[arg(long, default_value = "0-253")]
        ids: String,
        /// Try the usual AX-12A rates (1 M, 500 k, 400 k, 250 k, 200 k, 117,647, 57,142, 19,230,
        /// 9,615) instead of --baud alone.
        #[arg(long)]
        all_bauds: bool,
    },
    /// PING one servo.
    Ping {
        #[command(flatten)]
        port: PortArgs,
        /// The servo.
        id: u8,
    },
    /// Read a register (by name, e.g. present_position, or address) and show it in its units.
    Read {
        #[command(flatten)]
        port: PortArgs,
        /// The servo.
        id: u8,
        /// Register name or address.
        register: String,
    },
    /// Write a register's raw value (checked against its range first).
    Write {
        #[command(flatten)]
        port: PortArgs,
        /// The servo.
        id: u8,
        /// Register name or address.
        register: String,
        /// Raw value.
        value: u16,
    },
    /// Give a servo a new ID.
    SetId {
        #[command(flatten)]
        port: PortArgs,
        /// Its ID now.
        id: u8,
        /// Its new ID (0-253).
        new_id: u8,
    },
    /// Set a servo's baud rate (it answers at the new rate from then on).
    SetBaud {
        #[command(flatten)]
        port: PortArgs,
        /// The servo.
        id: u8,
        /// The new rate (an AX-12A rate: 2,000,000 / (n + 1)).
        new_baud: u32,
    },
    /// Live positions, speeds, loads, voltages and temperatures, a line per servo per interval.
    Monitor {
        #[command(flatten)]
        port: PortArgs,
        /// Servos to watch.
        #[arg(long, default_value = "1-18")]
        ids: String,
        /// Milliseconds between rounds (1 to 3,600,000).
        #[arg(long, default_value_t = 500, value_parser = clap::value_parser!(u64).range(1..=3_600_000))]
        interval_ms: u64,
        /// Stop after this many rounds (0: until Ctrl-C).
        #[arg(long, default_value_t = 0)]
        count: u64,
    },
}

/// The usual AX-12A rates, fastest first.
const BAUDS: [u32; 9] = [
    1_000_000, 500_000, 400_000, 250_000, 200_000, 117_647, 57_142, 19_230, 9_615,
];

fn default_eeprom_path() -> PathBuf {
    bica_runtime::paths::state_dir().join("virtual-servos.eeprom")
}

fn stop_flag() -> anyhow::Result<Arc<AtomicBool>> {
    let stop = Arc::new(AtomicBool::new(false));
    for s in [signal_hook::consts::SIGINT, signal_hook::consts::SIGTERM] {
        signal_hook::flag::register(s, stop.clone()).context("installing signal handlers")?;
    }
    Ok(stop)
}

pub fn run_sim(command: SimCommand) -> anyhow::Result<()> {
    let SimCommand::Servos {
        ids,
        baud,
        eeprom,
        link,
        status_every_s,
        drop_replies,
        corrupt_replies,
        delay_us,
        echo,
        pose,
    } = command;
    for (name, p) in [
        ("--drop-replies", drop_replies),
        ("--corrupt-replies", corrupt_replies),
    ] {
        anyhow::ensure!(
            (0.0..=1.0).contains(&p),
            "{name} is a probability (0-1), got {p}"
        );
    }
    let ids = parse_ids(&ids).map_err(|e| anyhow::anyhow!("--ids: {e}"))?;
    let positions = parse_pose(&pose, &ids).map_err(|e| anyhow::anyhow!("--pose: {e}"))?;
    anyhow::ensure!(
        status_every_s.is_finite() && status_every_s >= 0.0,
        "--status-every-s must be 0 or more seconds, got {status_every_s}"
    );
    let eeprom = eeprom.unwrap_or_else(default_eeprom_path);
    if let Some(dir) = eeprom.parent().filter(|d| !d.as_os_str().is_empty()) {
        // the file is written 0600 and atomically; its directory, made 0700 if missing, may
        // be the caller's own 0755 one
        bica_os::fs::create_private_dir_all(dir)
            .with_context(|| format!("creating {}", dir.display()))?;
    }
    let stop = stop_flag()?;
    let bus = VirtualBus::start(VirtualBusConfig {
        eeprom_file: Some(eeprom.clone()),
        positions: Some(positions),
        ..VirtualBusConfig::new(ids.clone(), baud)
    })?;
    bus.set_faults(Faults {
        drop_reply: drop_replies,
        corrupt_reply: corrupt_replies,
        delay_us,
        echo,
    });
    if let Some(link) = &link {
        // an old link (a bus that was stopped) is replaced; anything else is the user's file
        match std::fs::symlink_metadata(link) {
            Ok(m) if m.file_type().is_symlink() => std::fs::remove_file(link)
                .with_context(|| format!("replacing the old link {}", link.display()))?,
            Ok(_) => anyhow::bail!(
                "--link {}: a file that is not a symbolic link is already there; \
                 choose another path",
                link.display()
            ),
            Err(_) => {}
        }
        std::os::unix::fs::symlink(bus.path(), link)
            .with_context(|| format!("linking {} to {}", link.display(), bus.path().display()))?;
    }
    if let Err(e) = outln!("{}", bus.path().display()) {
        if let Some(link) = &link {
            let _ = std::fs::remove_file(link);
        }
        return Err(e.into());
    }
    eprintln!(
        "virtual AX-12A bus: {} servos (IDs {}) at {baud} baud on {}{}; EEPROMs in {}; Ctrl-C stops",
        ids.len(),
        describe(&ids),
        bus.path().display(),
        link.as_ref()
            .map_or(String::new(), |l| format!(" (linked from {})", l.display())),
        eeprom.display()
    );
    let mut last = Instant::now();
    while !stop.load(Ordering::Relaxed) {
        std::thread::sleep(Duration::from_millis(50));
        if status_every_s > 0.0 && last.elapsed().as_secs_f64() >= status_every_s {
            last = Instant::now();
            let c = bus.counters();
            eprintln!(
                "virtual bus: {} packets, {} replies, {} bad checksums, {} partial packets dropped",
                c.packets, c.replies, c.bad_checksums, c.partial_packets
            );
        }
    }
    if let Some(link) = &link {
        let _ = std::fs::remove_file(link);
    }
    eprintln!("virtual bus stopped");
    Ok(())
}

/// `1-18` for a run, else the list.
fn describe(ids: &[u8]) -> String {
    let run = ids.windows(2).all(|w| w[1] == w[0] + 1);
    match (ids.first(), ids.last()) {
        (Some(a), Some(b)) if run && ids.len() > 2 => format!("{a}-{b}"),
        _ => ids.iter().map(u8::to_string).collect::<Vec<_>>().join(","),
    }
}

/// A person's tool can wait (`--wait-ms`, 20 ms by default, against the daemon's 2 ms), so a
/// loaded machine neither turns a late reply into a retry that reaches a servo the first
/// attempt already changed, nor a scan into one that misses a servo (each absent ID costs one
/// wait: 5 s for all 254 at the default).
fn open(port: &PortArgs, baud: u32) -> anyhow::Result<Bus> {
    let bus = Bus::open(BusConfig {
        host_allowance_us: port.wait_ms * 1000,
        ..BusConfig::new(&port.port, baud)
    })?;
    for w in bus.warnings() {
        eprintln!("warning: {w}");
    }
    Ok(bus)
}

/// Whether `id` answers one of 3 PINGs: a free-ID check that one late reply could fool would
/// give two servos one ID.
fn answers(bus: &mut Bus, id: u8) -> anyhow::Result<bool> {
    for _ in 0..3 {
        if bus.ping(id)?.is_some() {
            return Ok(true);
        }
    }
    Ok(false)
}

fn register(name: &str) -> anyhow::Result<Register> {
    let found = match name.parse::<u8>() {
        Ok(a) => Register::at(a),
        Err(_) => Register::by_name(name),
    };
    found.ok_or_else(|| {
        let names: Vec<&str> = r::ALL.iter().map(|r| r.name).collect();
        anyhow::anyhow!(
            "no AX-12A register `{name}`; registers: {}",
            names.join(", ")
        )
    })
}

/// A register's value with its unit, where it has one.
fn in_units(reg: Register, raw: u16) -> String {
    match reg.name {
        "goal_position" | "present_position" | "cw_angle_limit" | "ccw_angle_limit" => {
            format!(
                "{raw} ({:+.1} deg)",
                units::position_to_rad(raw).to_degrees()
            )
        }
        "moving_speed" if raw == 0 => "0 (no limit)".into(),
        "moving_speed" => format!("{raw} ({:.2} rad/s)", units::speed_to_rad_s(raw)),
        "present_speed" => format!("{raw} ({:+.2} rad/s)", units::present_speed_to_rad_s(raw)),
        "present_load" => format!("{raw} ({:+.1} %)", 100.0 * units::load_to_fraction(raw)),
        "present_voltage" | "min_voltage" | "max_voltage" => {
            format!("{raw} ({:.1} V)", units::volts(raw as u8))
        }
        "present_temperature" | "temperature_limit" => format!("{raw} ({raw} C)"),
        "baud_rate" => format!("{raw} ({} baud)", ax12::baud_of_code(raw as u8)),
        "return_delay" => format!("{raw} ({} us)", ax12::return_delay_us(raw as u8)),
        _ => raw.to_string(),
    }
}

/// Runs one `bica dxl` command; what it finds goes to stdout, progress to stderr.
pub fn run_dxl(command: DxlCommand) -> anyhow::Result<()> {
    match command {
        DxlCommand::Scan {
            port,
            ids,
            all_bauds,
        } => scan(&port, &ids, all_bauds),
        DxlCommand::Ping { port, id } => ping(&port, id),
        DxlCommand::Read { port, id, register } => read(&port, id, &register),
        DxlCommand::Write {
            port,
            id,
            register,
            value,
        } => write(&port, id, &register, value),
        DxlCommand::SetId { port, id, new_id } => set_id(&port, id, new_id),
        DxlCommand::SetBaud { port, id, new_baud } => set_baud(&port, id, new_baud),
        DxlCommand::Monitor {
            port,
            ids,
            interval_ms,
            count,
        } => monitor(&port, &ids, interval_ms, count),
    }
}

fn scan(port: &PortArgs, ids: &str, all_bauds: bool) -> anyhow::Result<()> {
    let ids = parse_ids(ids).map_err(|e| anyhow::anyhow!("--ids: {e}"))?;
    let bauds = if all_bauds {
        BAUDS.to_vec()
    } else {
        vec![port.baud]
    };
    let mut total = 0;
    for baud in bauds {
        eprint!("scanning {} IDs at {baud} baud ... ", ids.len());
        let mut bus = open(port, baud)?;
        let found = bus.scan(ids.iter().copied())?;
        eprintln!("done");
        total += found.len();
        if !found.is_empty() {
            outln!("{baud} baud: {}", describe(&found))?;
        }
    }
    if total == 0 {
        bail!("no servo answered on {}", port.port.display());
    }
    Ok(())
}

fn ping(port: &PortArgs, id: u8) -> anyhow::Result<()> {
    let mut bus = open(port, port.baud)?;
    let Some(reply) = bus.ping(id)? else {
        bail!("servo {id}: no answer at {} baud", port.baud);
    };
    let (model, _) = bus.read_register(id, r::MODEL_NUMBER)?;
    let alarms = if reply.alarms.is_empty() {
        String::new()
    } else {
        format!(", alarms: {}", reply.alarms)
    };
    outln!("servo {id}: answers, model {model}{alarms}")?;
    Ok(())
}

fn read(port: &PortArgs, id: u8, name: &str) -> anyhow::Result<()> {
    let reg = register(name)?;
    let mut bus = open(port, port.baud)?;
    let (raw, reply) = bus.read_register(id, reg)?;
    outln!("servo {id} {}: {}", reg.name, in_units(reg, raw))?;
    if !reply.alarms.is_empty() {
        eprintln!("servo {id} alarms: {}", reply.alarms);
    }
    Ok(())
}

fn write(port: &PortArgs, id: u8, name: &str, value: u16) -> anyhow::Result<()> {
    let reg = register(name)?;
    anyhow::ensure!(reg.writable, "{} is read-only", reg.name);
    let mut bus = open(port, port.baud)?;
    bus.write_register(id, reg, value)?;
    outln!("servo {id} {}: {}", reg.name, in_units(reg, value))?;
    Ok(())
}

fn set_id(port: &PortArgs, id: u8, new_id: u8) -> anyhow::Result<()> {
    let mut bus = open(port, port.baud)?;
    anyhow::ensure!(
        !answers(&mut bus, new_id)?,
        "ID {new_id} is taken on this bus: two servos with one ID garble each other"
    );
    bus.write_register(id, r::ID, u16::from(new_id))?;
    anyhow::ensure!(
        answers(&mut bus, new_id)?,
        "servo {id} did not answer as {new_id}"
    );
    outln!("servo {id} is now {new_id}")?;
    Ok(())
}

fn set_baud(port: &PortArgs, id: u8, new_baud: u32) -> anyhow::Result<()> {
    let Some(code) = ax12::code_of_baud(new_baud) else {
        bail!(
            "{new_baud} baud is not an AX-12A rate; rates are 2,000,000 / (n + 1), e.g. {BAUDS:?}"
        );
    };
    let mut bus = open(port, port.baud)?;
    bus.write_register(id, r::BAUD_RATE, u16::from(code))?;
    drop(bus);
    let mut again = open(port, new_baud)?;
    anyhow::ensure!(
        answers(&mut again, id)?,
        "servo {id} did not answer at {new_baud} baud"
    );
    outln!("servo {id} now talks at {new_baud} baud")?;
    Ok(())
}

fn monitor(port: &PortArgs, ids: &str, interval_ms: u64, count: u64) -> anyhow::Result<()> {
    let ids = parse_ids(ids).map_err(|e| anyhow::anyhow!("--ids: {e}"))?;
    let stop = stop_flag()?;
    let mut bus = open(port, port.baud)?;
    let mut rounds = 0;
    while !stop.load(Ordering::Relaxed) && (count == 0 || rounds < count) {
        let started = Instant::now();
        for &id in &ids {
            // present position .. present temperature in one read (36-43)
            match bus.read(id, r::PRESENT_POSITION.address, 8) {
                Ok(reply) => outln!("servo {id:>3}  {}", state_line(&reply))?,
                Err(e) => outln!("servo {id:>3}  {e}")?,
            }
        }
        rounds += 1;
        let c = bus.counters();
        eprintln!(
            "-- round {rounds}: {} replies, {} timeouts, {} bad checksums",
            c.replies, c.timeouts, c.bad_checksums
        );
        std::thread::sleep(Duration::from_millis(interval_ms).saturating_sub(started.elapsed()));
    }
    Ok(())
}

/// A servo's registers 36-43 (position .. temperature) in their units, and its alarms.
fn state_line(reply: &bica_hw::dynamixel::bus::Reply) -> String {
    let p = reply.params();
    let word = |i: usize| u16::from_le_bytes([p[i], p[i + 1]]);
    format!(
        "pos {:+7.1} deg  speed {:+6.2} rad/s  load {:+6.1} %  {:4.1} V  {:3} C{}",
        units::position_to_rad(word(0)).to_degrees(),
        units::present_speed_to_rad_s(word(2)),
        100.0 * units::load_to_fraction(word(4)),
        units::volts(p[6]),
        p[7],
        if reply.alarms.is_empty() {
            String::new()
        } else {
            format!("  ALARM {}", reply.alarms)
        }
    )
}
