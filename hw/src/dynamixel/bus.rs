//! The host's side of the bus: a USB2Dynamixel (or the virtual bus) through `serialport`.
//!
//! Every transaction waits exactly as long as the wire needs: the instruction's and the reply's
//! bytes at 10 bits each, the servos' return delay, and an allowance for the adapter and the
//! host (the FTDI latency timer, read from sysfs where the port is a ttyUSB, plus scheduling).
//! A missing or damaged reply is retried a bounded number of times; every error class has a
//! counter. The adapter's echo of our own transmission, garbage and replies from other IDs are
//! skipped and counted.

use std::io::{Read, Write};
use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

use super::ax12::{Register, return_delay_us};
use super::protocol::{
    BROADCAST, Decoded, Decoder, ErrorBits, Packet, PacketError, Received, wire_us,
};

/// Error bits that mean the servo refused the instruction (the others report its condition).
pub const REFUSALS: ErrorBits = ErrorBits(
    ErrorBits::ANGLE_LIMIT.0
        | ErrorBits::RANGE.0
        | ErrorBits::CHECKSUM.0
        | ErrorBits::INSTRUCTION.0,
);

/// Why a transaction failed.
#[derive(Debug, thiserror::Error)]
pub enum BusError {
    /// The port could not be opened or configured.
    #[error("serial port {port}: {why}")]
    Open {
        /// The port.
        port: String,
        /// What the system said.
        why: String,
    },
    /// Reading or writing the port failed (an unplugged adapter ends up here).
    #[error("serial port {port}: {error}")]
    Io {
        /// The port.
        port: String,
        /// What the system said.
        error: std::io::Error,
    },
    /// No good reply within the wire's time, after every retry.
    #[error(
        "servo {id}: no reply to {instruction} after {attempts} attempts ({timeout_us} us each)"
    )]
    Timeout {
        /// The servo.
        id: u8,
        /// The instruction's name.
        instruction: &'static str,
        /// Attempts made.
        attempts: u32,
        /// The wait per attempt.
        timeout_us: u64,
    },
    /// The servo answered with a refusal.
    #[error("servo {id} refused {instruction}: {errors}")]
    Refused {
        /// The servo.
        id: u8,
        /// The instruction's name.
        instruction: &'static str,
        /// Its error bits.
        errors: ErrorBits,
    },
    /// The packet could not be built.
    #[error(transparent)]
    Packet(#[from] PacketError),
    /// A value outside its register's range.
    #[error("{register} takes {lo}..={hi}, not {value}")]
    Range {
        /// The register.
        register: &'static str,
        /// The value.
        value: u16,
        /// Its lowest value.
        lo: u16,
        /// Its highest value.
        hi: u16,
    },
    /// A reply shorter than what was read.
    #[error("servo {id}: {got} bytes back for a read of {wanted}")]
    Short {
        /// The servo.
        id: u8,
        /// Bytes returned.
        got: usize,
        /// Bytes asked for.
        wanted: usize,
    },
}

/// Counts of everything that went wrong (and right), per bus.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct BusCounters {
    /// Instructions sent, retries included.
    pub sent: u64,
    /// Good replies taken.
    pub replies: u64,
    /// Attempts that timed out.
    pub timeouts: u64,
    /// Replies with a bad checksum.
    pub bad_checksums: u64,
    /// Replies from another ID than the one asked.
    pub wrong_ids: u64,
    /// Echoes of our own transmission skipped.
    pub echoes: u64,
    /// Bytes that were no packet.
    pub garbage_bytes: u64,
    /// Retries made.
    pub retries: u64,
    /// Replies with a refusal bit.
    pub refusals: u64,
    /// Replies reporting a condition (voltage, overheating, overload).
    pub alarms: u64,
    /// Read or write errors of the port.
    pub io_errors: u64,
}

/// Settings of a bus.
#[derive(Debug, Clone, PartialEq)]
pub struct BusConfig {
    /// The serial port (`/dev/ttyUSB0`, or the virtual bus's `/dev/pts/N`).
    pub port: PathBuf,
    /// The line's rate.
    pub baud: u32,
    /// The longest return delay of any servo on the bus (register 5, 2 us units): the factory
    /// 250 is 500 us.
    pub return_delay: u8,
    /// Attempts after the first for a transaction without a good reply.
    pub retries: u32,
    /// Allowance for the host and the adapter besides the latency timer, microseconds.
    pub host_allowance_us: u32,
}

impl BusConfig {
    /// A bus at `baud` on `port` with the factory return delay, 2 retries and 2 ms for the host.
    pub fn new(port: impl Into<PathBuf>, baud: u32) -> Self {
        Self {
            port: port.into(),
            baud,
            return_delay: 250,
            retries: 2,
            host_allowance_us: 2000,
        }
    }
}

/// What a good reply carried.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Reply {
    /// The servo's condition bits (voltage, overheating, overload), if any are set.
    pub alarms: ErrorBits,
    received: Received,
}

impl Reply {
    /// The reply's parameters (the bytes read, for a READ).
    pub fn params(&self) -> &[u8] {
        self.received.params()
    }
}

/// The FTDI latency timer of a ttyUSB port, in ms, when the system tells.
pub fn latency_timer_ms(port: &Path) -> Option<u32> {
    let name = std::fs::canonicalize(port).ok()?;
    let name = name.file_name()?.to_str()?.to_owned();
    if !name.starts_with("ttyUSB") {
        return None;
    }
    let path = format!("/sys/bus/usb-serial/devices/{name}/latency_timer");
    std::fs::read_to_string(path).ok()?.trim().parse().ok()
}

/// One bus.
pub struct Bus {
    config: BusConfig,
    name: String,
    port: serialport::TTYPort,
    decoder: Decoder,
    counters: BusCounters,
    latency_us: u64,
    warnings: Vec<String>,
}

impl std::fmt::Debug for Bus {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "Bus({} at {} baud)", self.name, self.config.baud)
    }
}

impl Bus {
    /// Opens the port raw at the configured rate. A slow FTDI latency timer is said in
    /// [`Bus::warnings`], with the fix.
    pub fn open(config: BusConfig) -> Result<Self, BusError> {
        let name = config.port.display().to_string();
        let port = serialport::new(&name, config.baud)
            .timeout(Duration::from_millis(10))
            .open_native()
            .map_err(|e| BusError::Open {
                port: name.clone(),
                why: e.to_string(),
            })?;
        let mut warnings = Vec::new();
        let latency_ms = latency_timer_ms(&config.port);
        if let Some(ms) = latency_ms.filter(|&ms| ms > 1) {
            let dev = std::fs::canonicalize(&config.port)
                .ok()
                .and_then(|p| p.file_name().map(|n| n.to_string_lossy().into_owned()))
                .unwrap_or_else(|| name.clone());
            warnings.push(format!(
                "{name}: the FTDI latency timer is {ms} ms, so every reply waits up to {ms} ms in \
                 the adapter; set it to 1 ms: `echo 1 > /sys/bus/usb-serial/devices/{dev}/latency_timer` \
                 (as root), or for good with a udev rule: \
                 ACTION==\"add\", SUBSYSTEM==\"usb-serial\", DRIVER==\"ftdi_sio\", ATTR{{latency_timer}}=\"1\""
            ));
        }
        Ok(Self {
            latency_us: u64::from(latency_ms.unwrap_or(0)) * 1000,
            config,
            name,
            port,
            decoder: Decoder::new(),
            counters: BusCounters::default(),
            warnings,
        })
    }

    /// What a person should know about this port (a slow latency timer).
    pub fn warnings(&self) -> &[String] {
        &self.warnings
    }

    /// The counters so far.
    pub fn counters(&self) -> BusCounters {
        self.counters
    }

    /// The settings.
    pub fn config(&self) -> &BusConfig {
        &self.config
    }

    /// How long to wait for the reply to `sent` carrying `reply_params` parameter bytes: both
    /// packets' wire time, the return delay, the adapter's latency timer and the host's
    /// allowance.
    pub fn timeout_for(&self, sent: &Packet, reply_params: usize) -> Duration {
        let c = &self.config;
        let wire = sent.wire_us(c.baud) + wire_us(6 + reply_params, c.baud);
        let us = wire
            + f64::from(return_delay_us(c.return_delay))
            + self.latency_us as f64
            + f64::from(c.host_allowance_us);
        Duration::from_micros(us.ceil() as u64)
    }

    fn io(&mut self, source: std::io::Error) -> BusError {
        self.counters.io_errors += 1;
        BusError::Io {
            port: self.name.clone(),
            error: source,
        }
    }

    fn send(&mut self, p: &Packet) -> Result<(), BusError> {
        self.counters.sent += 1;
        if let Err(e) = self.port.write_all(p.as_bytes()) {
            return Err(self.io(e));
        }
        Ok(())
    }

    /// Sends an instruction that gets no reply (broadcast, sync write).
    pub fn send_only(&mut self, p: &Packet) -> Result<(), BusError> {
        self.send(p)?;
        // the line is busy until its last byte is out
        std::thread::sleep(Duration::from_micros(
            p.wire_us(self.config.baud).ceil() as u64
        ));
        Ok(())
    }

    /// Waits for the reply to `sent` from `id` until `deadline`: `Ok(None)` on timeout.
    fn await_reply(
        &mut self,
        sent: &Packet,
        id: u8,
        deadline: Instant,
    ) -> Result<Option<Received>, BusError> {
        let mut buf = [0u8; 256];
        loop {
            while let Some(item) = self.decoder.decode() {
                match item {
                    Decoded::Packet(r) if r.is_echo_of(sent) => self.counters.echoes += 1,
                    Decoded::Packet(r) if r.id() != id => self.counters.wrong_ids += 1,
                    Decoded::Packet(r) => return Ok(Some(r)),
                    Decoded::BadChecksum { .. } => {
                        self.counters.bad_checksums += 1;
                        return Ok(None);
                    }
                    Decoded::Garbage(n) => self.counters.garbage_bytes += n as u64,
                }
            }
            let left = deadline.saturating_duration_since(Instant::now());
            if left.is_zero() {
                return Ok(None);
            }
            let _ = serialport::SerialPort::set_timeout(&mut self.port, left);
            match self.port.read(&mut buf) {
                Ok(0) => return Err(self.io(std::io::ErrorKind::UnexpectedEof.into())),
                Ok(n) => {
                    let mut rest = &buf[..n];
                    while !rest.is_empty() {
                        let took = self.decoder.push(rest);
                        rest = &rest[took..];
                        if took == 0 {
                            // full of undecodable bytes: drop them
                            self.counters.garbage_bytes += self.decoder.pending() as u64;
                            self.decoder.clear();
                        }
                    }
                }
                Err(e) if e.kind() == std::io::ErrorKind::TimedOut => return Ok(None),
                Err(e) => return Err(self.io(e)),
            }
        }
    }

    /// Sends `p` and returns the good reply with `reply_params` parameter bytes, retrying a
    /// bounded number of times; a refusal is an error, alarms come with the reply.
    pub fn transact(&mut self, p: &Packet, reply_params: usize) -> Result<Reply, BusError> {
        self.transact_from(p, p.id(), reply_params)
    }

    /// [`Bus::transact`] with the reply expected from `reply_id` (a servo given a new ID
    /// answers from it).
    fn transact_from(
        &mut self,
        p: &Packet,
        reply_id: u8,
        reply_params: usize,
    ) -> Result<Reply, BusError> {
        let (id, instruction) = (p.id(), instruction_name(p.code()));
        let timeout = self.timeout_for(p, reply_params);
        let attempts = 1 + self.config.retries;
        for attempt in 0..attempts {
            if attempt > 0 {
                self.counters.retries += 1;
            }
            // what is left of an earlier, late reply must not pass for this one's
            self.decoder.clear();
            let _ = serialport::SerialPort::clear(&self.port, serialport::ClearBuffer::Input);
            self.send(p)?;
            let bad_before = self.counters.bad_checksums;
            let Some(r) = self.await_reply(p, reply_id, Instant::now() + timeout)? else {
                // a damaged reply is counted as such, not as a timeout too
                if self.counters.bad_checksums == bad_before {
                    self.counters.timeouts += 1;
                }
                continue;
            };
            self.counters.replies += 1;
            let errors = r.error();
            if errors.0 & REFUSALS.0 != 0 {
                self.counters.refusals += 1;
                return Err(BusError::Refused {
                    id,
                    instruction,
                    errors,
                });
            }
            let alarms = ErrorBits(errors.0 & !REFUSALS.0);
            if !alarms.is_empty() {
                self.counters.alarms += 1;
            }
            return Ok(Reply {
                alarms,
                received: r,
            });
        }
        Err(BusError::Timeout {
            id,
            instruction,
            attempts,
            timeout_us: timeout.as_micros() as u64,
        })
    }

    /// PING: whether `id` answers (once, no retries: a scan asks many that are not there).
    pub fn ping(&mut self, id: u8) -> Result<Option<Reply>, BusError> {
        let p = Packet::ping(id)?;
        let retries = std::mem::replace(&mut self.config.retries, 0);
        let out = self.transact(&p, 0);
        self.config.retries = retries;
        match out {
            Ok(r) => Ok(Some(r)),
            Err(BusError::Timeout { .. }) => Ok(None),
            Err(e) => Err(e),
        }
    }

    /// The IDs in `ids` that answer a PING.
    pub fn scan(&mut self, ids: impl IntoIterator<Item = u8>) -> Result<Vec<u8>, BusError> {
        let mut found = Vec::new();
        for id in ids {
            if self.ping(id)?.is_some() {
                found.push(id);
            }
        }
        Ok(found)
    }

    /// READ `length` bytes of `id` from `address`.
    pub fn read(&mut self, id: u8, address: u8, length: u8) -> Result<Reply, BusError> {
        let r = self.transact(&Packet::read(id, address, length)?, usize::from(length))?;
        if r.params().len() != usize::from(length) {
            return Err(BusError::Short {
                id,
                got: r.params().len(),
                wanted: usize::from(length),
            });
        }
        Ok(r)
    }

    /// WRITE `data` to `id` from `address` on (broadcast: sent, not answered).
    pub fn write(&mut self, id: u8, address: u8, data: &[u8]) -> Result<(), BusError> {
        let p = Packet::write(id, address, data)?;
        if id == BROADCAST {
            return self.send_only(&p);
        }
        self.transact(&p, 0).map(|_| ())
    }

    /// REG_WRITE `data` to `id` from `address` on, carried out by [`Bus::action`].
    pub fn reg_write(&mut self, id: u8, address: u8, data: &[u8]) -> Result<(), BusError> {
        let p = Packet::reg_write(id, address, data)?;
        if id == BROADCAST {
            return self.send_only(&p);
        }
        self.transact(&p, 0).map(|_| ())
    }

    /// ACTION, to every servo.
    pub fn action(&mut self) -> Result<(), BusError> {
        self.send_only(&Packet::action(BROADCAST)?)
    }

    /// SYNC_WRITE `length` bytes from `address` on to each (ID, data).
    pub fn sync_write(
        &mut self,
        address: u8,
        length: u8,
        entries: &[(u8, &[u8])],
    ) -> Result<(), BusError> {
        self.send_only(&Packet::sync_write(address, length, entries)?)
    }

    /// One register's value.
    pub fn read_register(&mut self, id: u8, register: Register) -> Result<(u16, Reply), BusError> {
        let r = self.read(id, register.address, register.size)?;
        let p = r.params();
        let value = if register.size == 2 {
            u16::from_le_bytes([p[0], p[1]])
        } else {
            u16::from(p[0])
        };
        Ok((value, r))
    }

    /// Writes one register, refusing a value outside its range before anything is sent.
    pub fn write_register(
        &mut self,
        id: u8,
        register: Register,
        value: u16,
    ) -> Result<(), BusError> {
        let Some((bytes, n)) = register.encode(value) else {
            return Err(BusError::Range {
                register: register.name,
                value,
                lo: register.range.0,
                hi: register.range.1,
            });
        };
        if register == super::ax12::registers::ID && id != BROADCAST {
            let p = Packet::write(id, register.address, &bytes[..n])?;
            return self.transact_from(&p, bytes[0], 0).map(|_| ());
        }
        self.write(id, register.address, &bytes[..n])
    }
}

fn instruction_name(code: u8) -> &'static str {
    super::protocol::Instruction::from_code(code).map_or("an unknown instruction", |i| i.name())
}
