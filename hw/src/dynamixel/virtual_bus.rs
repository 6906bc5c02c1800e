//! A virtual AX-12A bus on a pseudo-terminal: a thread answers on the pty's master side as a
//! chain of servos would, so any program that opens the slave side (`/dev/pts/N`) talks to it as
//! to a USB2Dynamixel.
//!
//! Timing follows the wire: a packet occupies the half-duplex line for 10 bits per byte at the
//! line's baud rate (the rate the program set on its end of the pty, read back from the pty, or
//! the configured one where that is not visible), the servo answers after its return delay, and
//! its reply is handed over once its last byte would have arrived. Only servos whose baud-rate
//! register selects the line's rate (within 2 %) hear anything: a program that never set a
//! rate (a pty starts at 38,400 baud) reaches no servo at 1 Mbps, as on a real bus. EEPROMs persist in a file when one is given.
//! Faults (dropped, corrupted or delayed replies, an unplugged adapter) can be injected while it
//! runs.
//!
//! A *driven* bus ([`VirtualBusConfig::driven`]) leaves moving the servos to a simulation, which
//! takes a [`DriveHandle`] ([`VirtualBus::drive`]): the bus thread applies the latest joint
//! senses before it answers any packet (and every poll in between, so alarms act when nobody
//! reads), and publishes the servos' commands after each packet that changed them. The two meet
//! only in lock-free queues of fixed-size snapshots.

use std::io::Write;
use std::os::fd::{AsFd, BorrowedFd, OwnedFd};
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Arc, Mutex, MutexGuard};
use std::time::{Duration, Instant};

use super::ax12::{self, registers as r};
use super::drive::{Commands, DriveHandle, DriveLink, MAX_DRIVEN_SERVOS, MotorCommand};
use super::protocol::{Decoded, Decoder, wire_us};
use super::virtual_servo::VirtualChain;
use bica_os::tty::{self, Readiness};

/// Why the virtual bus could not start or persist.
#[derive(Debug, thiserror::Error)]
pub enum VirtualBusError {
    /// No pseudo-terminal could be opened.
    #[error("opening a pseudo-terminal: {0}")]
    Pty(std::io::Error),
    /// The EEPROM file could not be read or written.
    #[error("servo EEPROM file {path}: {why}")]
    Eeprom {
        /// The file.
        path: PathBuf,
        /// What went wrong.
        why: String,
    },
    /// Bad settings.
    #[error("virtual bus: {0}")]
    Config(String),
}

/// Faults to inject, changeable while the bus runs.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Faults {
    /// Probability (0-1) that a reply is not sent.
    pub drop_reply: f64,
    /// Probability (0-1) that a reply's last byte (its checksum) is flipped.
    pub corrupt_reply: f64,
    /// Extra delay before every reply, microseconds.
    pub delay_us: u32,
    /// The adapter echoes every instruction back (as half-duplex adapters without echo
    /// suppression do).
    pub echo: bool,
}

/// What the bus has done, for tests and the status line.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct BusCounters {
    /// Packets received (instructions, whole and valid).
    pub packets: u64,
    /// Replies sent.
    pub replies: u64,
    /// Packets with a bad checksum.
    pub bad_checksums: u64,
    /// Replies dropped or corrupted by injection.
    pub injected: u64,
    /// Partial packets discarded after the line fell silent mid-packet.
    pub partial_packets: u64,
}

/// One write as a servo received it (recorded when [`VirtualBusConfig::record`] allows).
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Written {
    /// When its packet had arrived whole.
    pub at: Instant,
    /// The servo written to.
    pub id: u8,
    /// The first address written.
    pub address: u8,
    /// The bytes written from there on.
    pub data: Vec<u8>,
    /// The servo's present position as the write arrived.
    pub position: u16,
}

impl Written {
    /// The goal position this write sets, if it covers both of the goal's bytes.
    pub fn goal(&self) -> Option<u16> {
        let at = usize::from(r::GOAL_POSITION.address.checked_sub(self.address)?);
        let b = self.data.get(at..at + 2)?;
        Some(u16::from_le_bytes([b[0], b[1]]))
    }

    /// Whether it turns the torque on (a goal does too, as on the servo).
    pub fn torques_on(&self) -> bool {
        let at = r::TORQUE_ENABLE.address.checked_sub(self.address);
        at.and_then(|a| self.data.get(usize::from(a)))
            .is_some_and(|&v| v != 0)
            || self.goal().is_some()
    }
}

/// A whole, valid packet as it arrived.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Arrived {
    /// When its last byte had been read off the pty.
    pub at: Instant,
    /// The ID it was addressed to.
    pub id: u8,
    /// Its instruction code.
    pub instruction: u8,
}

/// What the bus recorded: the arrival of every whole packet and every write, up to its limit.
#[derive(Debug, Clone, Default)]
pub struct Recording {
    /// The packets, in order.
    pub packets: Vec<Arrived>,
    /// The writes, one per servo reached (a sync write or broadcast makes several).
    pub writes: Vec<Written>,
    /// Entries left out once the limit was reached.
    pub missed: u64,
}

/// Settings of a virtual bus.
#[derive(Debug, Clone)]
pub struct VirtualBusConfig {
    /// The servos' IDs.
    pub ids: Vec<u8>,
    /// The line's rate when the pty does not tell (and every servo's initial baud-rate code is
    /// set to select it).
    pub baud: u32,
    /// Where the servos' EEPROMs persist (`None`: they start from the factory every time).
    pub eeprom_file: Option<PathBuf>,
    /// Seed of the injected faults' draws.
    pub seed: u64,
    /// Where the servos stand at power-on, one position per ID of `ids` in order (`None`: the
    /// Bioloid's standing pose, [`super::virtual_servo::pose`]).
    pub positions: Option<Vec<u16>>,
    /// How many packets and writes to record (0: none), for tests and benchmarks.
    pub record: usize,
    /// Driven by a simulation through [`VirtualBus::drive`] (at most
    /// [`MAX_DRIVEN_SERVOS`] servos); `false`: the servos move themselves.
    pub driven: bool,
}

impl VirtualBusConfig {
    /// `ids` at `baud`, standing, no EEPROM file, nothing recorded.
    pub fn new(ids: Vec<u8>, baud: u32) -> Self {
        Self {
            ids,
            baud,
            eeprom_file: None,
            seed: 1,
            positions: None,
            record: 0,
            driven: false,
        }
    }
}

struct Shared {
    chain: Mutex<VirtualChain>,
    faults: Mutex<Faults>,
    counters: Mutex<BusCounters>,
    recording: Mutex<Recording>,
    record: usize,
    stop: AtomicBool,
    /// The exchange with the simulation, when driven.
    drive: Option<Arc<DriveLink>>,
}

/// A running virtual bus. Dropping it stops the thread and closes the pty (the adapter is
/// unplugged).
pub struct VirtualBus {
    path: PathBuf,
    shared: Arc<Shared>,
    thread: Option<std::thread::JoinHandle<()>>,
    /// The slave side, held open so that the line stays up between clients.
    _slave: OwnedFd,
}

impl std::fmt::Debug for VirtualBus {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "VirtualBus({})", self.path.display())
    }
}

impl VirtualBus {
    /// Opens a pty and starts answering on it.
    pub fn start(config: VirtualBusConfig) -> Result<Self, VirtualBusError> {
        if config.ids.is_empty() {
            return Err(VirtualBusError::Config("no servo IDs".into()));
        }
        if config.driven && config.ids.len() > MAX_DRIVEN_SERVOS {
            return Err(VirtualBusError::Config(format!(
                "{} servos on a driven bus (at most {MAX_DRIVEN_SERVOS})",
                config.ids.len()
            )));
        }
        let mut seen = [false; 256];
        for &id in &config.ids {
            if id > super::protocol::MAX_ID || std::mem::replace(&mut seen[usize::from(id)], true) {
                return Err(VirtualBusError::Config(format!(
                    "servo ID {id} is out of 0-253 or given twice"
                )));
            }
        }
        let Some(code) = ax12::code_of_baud(config.baud) else {
            return Err(VirtualBusError::Config(format!(
                "{} baud is not an AX-12A rate (2,000,000 / (n + 1), within 2 %)",
                config.baud
            )));
        };
        let positions = match &config.positions {
            Some(p) if p.len() != config.ids.len() => {
                return Err(VirtualBusError::Config(format!(
                    "{} start positions for {} servos",
                    p.len(),
                    config.ids.len()
                )));
            }
            Some(p) => p.clone(),
            None => super::virtual_servo::pose(&config.ids, &super::virtual_servo::STANDING),
        };
        if let Some(&p) = positions.iter().find(|&&p| p > 1023) {
            return Err(VirtualBusError::Config(format!(
                "start position {p} is beyond 0-1023"
            )));
        }
        let mut chain = VirtualChain::new(&config.ids);
        chain.set_driven(config.driven);
        for (s, &p) in chain.servos_mut().iter_mut().zip(&positions) {
            s.place(p);
        }
        for s in chain.servos_mut() {
            let mut e = s.eeprom().to_vec();
            e[usize::from(r::BAUD_RATE.address)] = code;
            s.set_eeprom(&e);
        }
        if let Some(path) = &config.eeprom_file {
            load_eeproms(path, &mut chain)?;
        }
        let (master, slave, path) = tty::open_raw_pty().map_err(VirtualBusError::Pty)?;
        let shared = Arc::new(Shared {
            chain: Mutex::new(chain),
            faults: Mutex::new(Faults::default()),
            counters: Mutex::new(BusCounters::default()),
            recording: Mutex::new(Recording::default()),
            record: config.record,
            stop: AtomicBool::new(false),
            drive: config
                .driven
                .then(|| Arc::new(DriveLink::new(config.ids.len()))),
        });
        let thread = {
            let shared = shared.clone();
            let (baud, file, seed) = (config.baud, config.eeprom_file.clone(), config.seed);
            std::thread::Builder::new()
                .name("virtual-ax12".into())
                .spawn(move || serve(master, &shared, baud, file.as_deref(), seed))
                .map_err(VirtualBusError::Pty)?
        };
        Ok(Self {
            path,
            shared,
            thread: Some(thread),
            _slave: slave,
        })
    }

    /// The port to open (`/dev/pts/N`).
    pub fn path(&self) -> &Path {
        &self.path
    }

    /// The chain, to look at or change (hold it briefly: the bus waits for it).
    pub fn chain(&self) -> MutexGuard<'_, VirtualChain> {
        lock(&self.shared.chain)
    }

    /// The simulation's end of a driven bus: `None` when the bus is not driven, or while
    /// another handle is alive (one simulation drives a bus).
    pub fn drive(&self) -> Option<DriveHandle> {
        let link = self.shared.drive.as_ref()?;
        if link.taken.swap(true, Ordering::AcqRel) {
            return None;
        }
        let mut now = Commands {
            commands: [MotorCommand::default(); MAX_DRIVEN_SERVOS],
        };
        lock(&self.shared.chain).commands(&mut now.commands[..link.servos]);
        Some(DriveHandle::new(link.clone(), now))
    }

    /// Sets the faults to inject from now on.
    pub fn set_faults(&self, faults: Faults) {
        *lock(&self.shared.faults) = faults;
    }

    /// What the bus has done so far.
    pub fn counters(&self) -> BusCounters {
        *lock(&self.shared.counters)
    }

    /// What was recorded so far (see [`VirtualBusConfig::record`]).
    pub fn recording(&self) -> Recording {
        lock(&self.shared.recording).clone()
    }

    /// Unplugs the adapter: stops answering and closes the pty, so the port's users get errors.
    pub fn unplug(mut self) {
        self.stop();
    }

    fn stop(&mut self) {
        self.shared.stop.store(true, Ordering::Relaxed);
        if let Some(t) = self.thread.take() {
            let _ = t.join();
        }
    }
}

impl Drop for VirtualBus {
    fn drop(&mut self) {
        self.stop();
    }
}

/// A poisoned lock still holds a usable chain: a panicking test must not hide the state.
fn lock<T>(m: &Mutex<T>) -> MutexGuard<'_, T> {
    m.lock().unwrap_or_else(|p| p.into_inner())
}

/// A small seeded generator for the fault draws (splitmix64).
struct Draws(u64);

impl Draws {
    fn uniform(&mut self) -> f64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        ((z ^ (z >> 31)) >> 11) as f64 / (1u64 << 53) as f64
    }
}

/// The bus thread: reads instructions off the master, answers them on the wire's schedule, and
/// moves the servos in between.
fn serve(master: OwnedFd, shared: &Shared, baud: u32, eeprom_file: Option<&Path>, seed: u64) {
    let mut file = std::fs::File::from(master);
    let mut decoder = Decoder::new();
    let mut draws = Draws(seed);
    let mut buf = [0u8; 512];
    let mut last = Instant::now();
    // when the half-duplex line is next free
    let mut line_free = Instant::now();
    // when the last byte came, and the line's rate then
    let (mut last_byte, mut line_baud) = (Instant::now(), baud);
    let mut exchange = shared.drive.as_deref().map(Exchange::new);
    while !shared.stop.load(Ordering::Relaxed) {
        let ready = poll_readable(file.as_fd(), 2);
        let now = Instant::now();
        {
            let mut chain = lock(&shared.chain);
            chain.advance(now.duration_since(last).as_secs_f64());
            if let Some(x) = exchange.as_mut() {
                x.run(&mut chain);
            }
        }
        last = now;
        if !ready {
            // a packet cut off by line silence will never be completed: drop it, or it would
            // swallow the packets that follow
            if decoder.pending() > 0 && now.duration_since(last_byte) >= silence(line_baud) {
                decoder.clear();
                lock(&shared.counters).partial_packets += 1;
            }
            continue;
        }
        let n = match std::io::Read::read(&mut file, &mut buf) {
            Ok(0) => continue,
            Ok(n) => n,
            // EIO while no client has the slave open: nothing to read yet
            Err(_) => {
                std::thread::sleep(Duration::from_millis(2));
                continue;
            }
        };
        last_byte = Instant::now();
        line_baud = tty::output_baud(file.as_fd()).unwrap_or(baud);
        let code = ax12::code_of_baud(line_baud);
        let mut rest = &buf[..n];
        while !rest.is_empty() {
            let took = decoder.push(rest);
            rest = &rest[took..];
            while let Some(item) = decoder.decode() {
                let arrived = Instant::now();
                let bytes = match &item {
                    Decoded::Packet(p) => p.packet().as_bytes().len(),
                    _ => 0,
                };
                // the instruction's own time on the wire
                let end = arrived.max(line_free) + micros(wire_us(bytes, line_baud));
                line_free = end;
                if let (true, Decoded::Packet(p)) = (lock(&shared.faults).echo, &item) {
                    let _ = file.write_all(p.packet().as_bytes());
                }
                let handled = {
                    let mut chain = lock(&shared.chain);
                    // only servos at the line's rate hear it; at no AX-12A rate, none do
                    chain.set_line(Some(code.unwrap_or(u8::MAX)));
                    // the joints' latest state before the servos answer
                    if let Some(x) = exchange.as_mut() {
                        x.apply_senses(&mut chain);
                    }
                    if let (true, Decoded::Packet(p)) = (shared.record > 0, &item) {
                        record(shared, &chain, p, arrived);
                    }
                    let h = chain.handle(&item);
                    // and what the servos now command, to the simulation
                    if let Some(x) = exchange.as_mut() {
                        x.publish_commands(&chain);
                    }
                    let mut counters = lock(&shared.counters);
                    match item {
                        Decoded::Packet(_) => counters.packets += 1,
                        Decoded::BadChecksum { .. } => counters.bad_checksums += 1,
                        Decoded::Garbage(_) => {}
                    }
                    h
                };
                if handled.eeprom_changed
                    && let Some(path) = eeprom_file
                {
                    let chain = lock(&shared.chain);
                    if let Err(e) = save_eeproms(path, &chain) {
                        eprintln!("virtual bus: {e}");
                    }
                }
                let Some(reply) = handled.reply else {
                    continue;
                };
                let faults = *lock(&shared.faults);
                if draws.uniform() < faults.drop_reply {
                    lock(&shared.counters).injected += 1;
                    continue;
                }
                let mut bytes = [0u8; super::protocol::MAX_PACKET];
                let len = reply.as_bytes().len();
                bytes[..len].copy_from_slice(reply.as_bytes());
                if draws.uniform() < faults.corrupt_reply {
                    bytes[len - 1] ^= 0xFF;
                    lock(&shared.counters).injected += 1;
                }
                let delay = {
                    let chain = lock(&shared.chain);
                    chain
                        .servo(reply.id())
                        .map_or(0, |s| ax12::return_delay_us(s.get(r::RETURN_DELAY) as u8))
                };
                let done = end
                    + Duration::from_micros(u64::from(delay) + u64::from(faults.delay_us))
                    + micros(reply.wire_us(line_baud));
                let wait = done.saturating_duration_since(Instant::now());
                if !wait.is_zero() {
                    std::thread::sleep(wait);
                }
                line_free = done;
                if file.write_all(&bytes[..len]).is_ok() {
                    lock(&shared.counters).replies += 1;
                }
            }
        }
    }
}

/// The bus thread's side of the exchange with the simulation.
struct Exchange<'a> {
    link: &'a DriveLink,
    /// The simulated time of the last senses applied.
    applied_s: f64,
    /// The commands last published (`None`: none yet).
    published: Option<Commands>,
    scratch: Commands,
}

impl<'a> Exchange<'a> {
    fn new(link: &'a DriveLink) -> Self {
        let none = Commands {
            commands: [MotorCommand::default(); MAX_DRIVEN_SERVOS],
        };
        Self {
            link,
            applied_s: 0.0,
            published: None,
            scratch: none,
        }
    }

    /// Applies the latest senses, then publishes the commands if they changed.
    fn run(&mut self, chain: &mut VirtualChain) {
        self.apply_senses(chain);
        self.publish_commands(chain);
    }

    /// The latest senses to the servos, over the simulated time since the last applied.
    fn apply_senses(&mut self, chain: &mut VirtualChain) {
        let mut latest = None;
        while let Some(s) = self.link.senses.pop() {
            latest = Some(s);
        }
        if let Some(s) = latest {
            let dt = (s.time_s - self.applied_s).max(0.0);
            self.applied_s = s.time_s;
            chain.sense(&s.senses[..self.link.servos], dt);
        }
    }

    /// The servos' commands to the simulation, when they differ from those last published
    /// (a write, a RESET, or an alarm's shutdown changed them).
    fn publish_commands(&mut self, chain: &VirtualChain) {
        chain.commands(&mut self.scratch.commands[..self.link.servos]);
        if self.published != Some(self.scratch) {
            let _ = self.link.commands.force_push(self.scratch);
            self.published = Some(self.scratch);
        }
    }
}

/// How long the line must be quiet before a packet begun is given up: 2 ms, or 20 bytes' time
/// at a slow rate (a host writes a packet in one go; a gap that long mid-packet is a cut).
fn silence(baud: u32) -> Duration {
    micros(wire_us(20, baud.max(1))).max(Duration::from_millis(2))
}

/// Records the arrival of `p` and the writes it makes, as far as the limit allows.
fn record(shared: &Shared, chain: &VirtualChain, p: &super::protocol::Received, at: Instant) {
    use super::protocol::{BROADCAST, Instruction};
    let mut rec = lock(&shared.recording);
    let room = |rec: &mut Recording| {
        let full = rec.packets.len() + rec.writes.len() >= shared.record;
        rec.missed += u64::from(full);
        !full
    };
    if room(&mut rec) {
        rec.packets.push(Arrived {
            at,
            id: p.id(),
            instruction: p.error().0,
        });
    }
    let params = p.params();
    let write = |rec: &mut Recording, id: u8, address: u8, data: &[u8]| {
        let Some(s) = chain.servo(id).filter(|s| chain.hears_line(s)) else {
            return;
        };
        if room(rec) {
            rec.writes.push(Written {
                at,
                id,
                address,
                data: data.to_vec(),
                position: s.get(r::PRESENT_POSITION),
            });
        }
    };
    match Instruction::from_code(p.error().0) {
        Some(Instruction::Write) => {
            let Some((&address, data)) = params.split_first() else {
                return;
            };
            if p.id() == BROADCAST {
                for s in chain.servos() {
                    write(&mut rec, s.id(), address, data);
                }
            } else {
                write(&mut rec, p.id(), address, data);
            }
        }
        Some(Instruction::SyncWrite) if params.len() >= 2 && params[1] > 0 => {
            let (address, n) = (params[0], usize::from(params[1]));
            for e in params[2..].chunks_exact(n + 1) {
                write(&mut rec, e[0], address, &e[1..]);
            }
        }
        _ => {}
    }
}

fn micros(us: f64) -> Duration {
    Duration::from_nanos((us * 1000.0) as u64)
}

/// Waits up to `ms` for the pty master to be readable.
fn poll_readable(fd: BorrowedFd<'_>, ms: u64) -> bool {
    match tty::poll_readable(fd, Duration::from_millis(ms)) {
        Readiness::Readable => true,
        Readiness::Timeout => false,
        Readiness::HungUp => {
            // no client has the slave open; don't spin on the hangup
            std::thread::sleep(Duration::from_millis(ms));
            false
        }
    }
}

/// Reads persisted EEPROMs: one line per servo, its position in the chain and 48 hex digits.
fn load_eeproms(path: &Path, chain: &mut VirtualChain) -> Result<(), VirtualBusError> {
    let bad = |why: String| VirtualBusError::Eeprom {
        path: path.to_owned(),
        why,
    };
    let text = match bica_os::fs::read_input_text(
        path,
        bica_os::fs::Input {
            what: "a virtual servos file",
            max_bytes: 1024 * 1024,
        },
    ) {
        Ok(t) => t,
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => return Ok(()),
        Err(e) => return Err(bad(e.to_string())),
    };
    // the line that set each servo's EEPROM
    let mut set_on: Vec<Option<usize>> = vec![None; chain.servos().len()];
    for (n, line) in text
        .lines()
        .enumerate()
        .filter(|(_, l)| !l.trim().is_empty())
    {
        let mut parts = line.split_whitespace();
        let (Some(index), Some(hex), None) = (parts.next(), parts.next(), parts.next()) else {
            return Err(bad(format!(
                "line {}: expected `<servo> <48 hex digits>`",
                n + 1
            )));
        };
        let index: usize = index
            .parse()
            .map_err(|_| bad(format!("line {}: `{index}` is not a servo number", n + 1)))?;
        let bytes: Option<Vec<u8>> = (0..hex.len() / 2)
            .map(|i| {
                hex.get(2 * i..2 * i + 2)
                    .and_then(|b| u8::from_str_radix(b, 16).ok())
            })
            .collect();
        let servo = chain
            .servos_mut()
            .get_mut(index)
            .ok_or_else(|| bad(format!("line {}: no servo {index} in this chain", n + 1)))?;
        match bytes {
            Some(b) if hex.len() == 48 && servo.set_eeprom(&b) => {}
            _ => return Err(bad(format!("line {}: not 24 sound EEPROM bytes", n + 1))),
        }
        if let Some(first) = set_on[index].replace(n + 1) {
            return Err(bad(format!(
                "line {}: servo {index} again (first on line {first})",
                n + 1
            )));
        }
    }
    // two servos with one ID garble each other's replies: no real chain works like that
    let servos = chain.servos();
    for (j, b) in servos.iter().enumerate() {
        if let Some((i, _)) = servos[..j]
            .iter()
            .enumerate()
            .find(|(_, a)| a.id() == b.id())
        {
            let line = set_on[j].or(set_on[i]).unwrap_or(0);
            return Err(bad(format!(
                "line {line}: servo {j} has ID {}, as servo {i} does (one ID per servo)",
                b.id()
            )));
        }
    }
    Ok(())
}

/// Writes the EEPROMs (privately: a new 0600 temporary file, never through a link, renamed over
/// the old one).
fn save_eeproms(path: &Path, chain: &VirtualChain) -> Result<(), VirtualBusError> {
    let mut text = String::new();
    for (i, s) in chain.servos().iter().enumerate() {
        text.push_str(&i.to_string());
        text.push(' ');
        for b in s.eeprom() {
            text.push_str(&format!("{b:02x}"));
        }
        text.push('\n');
    }
    bica_os::fs::write_private_atomically(path, text.as_bytes()).map_err(|e| {
        VirtualBusError::Eeprom {
            path: path.to_owned(),
            why: e.to_string(),
        }
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::dynamixel::bus::{Bus, BusConfig};
    use crate::dynamixel::drive::JointSense;

    /// Waits up to 10 s (a loaded 2-core box) for `cond`.
    fn eventually(what: &str, mut cond: impl FnMut() -> bool) {
        let until = Instant::now() + Duration::from_secs(10);
        while !cond() {
            assert!(Instant::now() < until, "timed out waiting for {what}");
            std::thread::sleep(Duration::from_millis(2));
        }
    }

    fn driven(ids: Vec<u8>) -> VirtualBus {
        VirtualBus::start(VirtualBusConfig {
            driven: true,
            positions: Some(vec![300; ids.len()]),
            ..VirtualBusConfig::new(ids, 1_000_000)
        })
        .unwrap()
    }

    fn connect(v: &VirtualBus) -> Bus {
        Bus::open(BusConfig {
            host_allowance_us: 1_000_000,
            ..BusConfig::new(v.path(), 1_000_000)
        })
        .unwrap()
    }

    #[test]
    fn a_goal_written_on_the_wire_reaches_the_handle_and_a_sensed_position_comes_back_on_it() {
        let v = driven(vec![1, 2, 3]);
        let mut d = v.drive().expect("a driven bus has a handle");
        assert!(v.drive().is_none(), "one handle at a time");
        assert_eq!(d.servos(), 3);
        let mut out = [MotorCommand::default(); 3];
        // the first call gives the power-on commands: torque off, goals where they stand
        assert!(d.commands(&mut out));
        assert!(out.iter().all(|c| !c.torque_on && c.goal == 300.0));
        assert!(!d.commands(&mut out), "nothing new");
        // a goal to servo 2 over the wire: its command has it, torque on; the others unchanged
        let mut bus = connect(&v);
        bus.write(2, r::GOAL_POSITION.address, &700u16.to_le_bytes())
            .unwrap();
        eventually("the new commands", || d.commands(&mut out));
        assert!(out[1].torque_on && out[1].goal == 700.0, "{:?}", out[1]);
        assert!(!out[0].torque_on && !out[2].torque_on);
        // the driven bus does not move servo 2 by itself
        std::thread::sleep(Duration::from_millis(50));
        let (pos, _) = bus.read_register(2, r::PRESENT_POSITION).unwrap();
        assert_eq!(pos, 300);
        // the joint moved it: the next read on the wire says where, with its speed and load
        let senses = [
            JointSense {
                position_units: 300.0,
                ..JointSense::default()
            },
            JointSense {
                position_units: 456.4,
                velocity_units_s: 227.1,
                effort_nm: -0.75,
            },
            JointSense {
                position_units: 300.0,
                ..JointSense::default()
            },
        ];
        d.sense(&senses, 0.005);
        let reply = bus.read(2, r::PRESENT_POSITION.address, 8).unwrap();
        let p = reply.params();
        let word = |k: usize| u16::from_le_bytes([p[k], p[k + 1]]);
        assert_eq!(word(0), 456);
        assert!((i32::from(word(2)) - 100).abs() <= 1, "speed {}", word(2));
        assert_eq!(word(4) & 0x400, 0x400, "a clockwise load");
        assert!((i32::from(word(4) & 0x3FF) - 512).abs() <= 1);
        // the chain's current (0.75 N*m is 0.75 A, plus 3 x 50 mA) sags everyone's supply
        assert_eq!(p[6], 118);
        // torque off on the wire: the handle sees it
        bus.write(2, r::TORQUE_ENABLE.address, &[0]).unwrap();
        eventually("torque off", || d.commands(&mut out) && !out[1].torque_on);
        // a handle dropped frees the bus for another, which starts from the commands now
        drop(d);
        let mut e = v.drive().expect("a handle again");
        assert!(e.commands(&mut out));
        assert!(!out[1].torque_on && out[1].goal == 700.0);
    }

    #[test]
    fn a_bus_that_is_not_driven_has_no_handle_and_a_driven_one_is_bounded() {
        let v = VirtualBus::start(VirtualBusConfig::new(vec![1], 1_000_000)).unwrap();
        assert!(v.drive().is_none());
        let many = VirtualBus::start(VirtualBusConfig {
            driven: true,
            ..VirtualBusConfig::new((1..=40).collect(), 1_000_000)
        });
        assert!(
            matches!(&many, Err(VirtualBusError::Config(m)) if m.contains("at most 32")),
            "{many:?}"
        );
    }

    #[test]
    fn the_alarm_of_a_hot_stalled_servo_acts_without_any_read() {
        let v = driven(vec![7]);
        let mut d = v.drive().unwrap();
        let mut out = [MotorCommand::default(); 1];
        let mut bus = connect(&v);
        bus.write(7, r::GOAL_POSITION.address, &600u16.to_le_bytes())
            .unwrap();
        eventually("torque on", || d.commands(&mut out) && out[0].torque_on);
        // ten minutes of simulated stall in one sense: past the 70 C limit
        let stall = [JointSense {
            position_units: 300.0,
            velocity_units_s: 0.0,
            effort_nm: 1.5,
        }];
        d.sense(&stall, 600.0);
        eventually("the shutdown", || d.commands(&mut out) && !out[0].torque_on);
        assert_eq!(out[0].torque_fraction, 0.0);
        let (t, reply) = bus.read_register(7, r::PRESENT_TEMPERATURE).unwrap();
        assert!(t > 70, "{t}");
        assert!(reply.alarms.0 & 0x04 != 0, "overheating reported");
    }
}
