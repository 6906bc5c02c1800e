//! The motor daemon's bus thread: the only user of the serial port. Each cycle it writes the
//! loop's newest command, to the servos the command names as read and no others, then reads
//! the servos' state round-robin in the bus time left, and reopens a port that went away. The
//! loop and this thread meet only in two lock-free queues, so a slow or dead bus cannot make the
//! loop miss its deadline.
//!
//! On the simulated world's bus ([`ServoBus::for_world`], [`serve_tagged`]) the port is the one
//! the world announces, and it can change: each time the bus moves to another robot (a new port
//! announced, or the world's port gone), it starts a new *epoch*: everything it had read is
//! forgotten, its readings carry the new epoch, and it takes no command built on an older one,
//! so the start rule holds for the new robot as for the first.

use std::path::PathBuf;
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};
use std::time::{Duration, Instant};

use bica_hw::dynamixel::ax12::registers as r;
use bica_hw::dynamixel::bus::{Bus, BusConfig, BusError};
use bica_hw::dynamixel::protocol::ErrorBits;
use bica_shm_types::fixed_str::FixedStr;
use bica_shm_types::servo::SERVO_COUNT;
use crossbeam_queue::ArrayQueue;

/// A port path as the world announces it ([`bica_shm_types::WorldStatus::servo_port`]).
pub type PortName = FixedStr<64>;

/// What the loop asks of the bus.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Command {
    /// Goal position per servo (IDs 1-18).
    pub goal: [u16; SERVO_COUNT],
    /// Moving speed: the planned speed to this goal, so the servo follows the motion's profile.
    pub speed: [u16; SERVO_COUNT],
    /// Torque limit (of 1023) per servo.
    pub torque_limit: [u16; SERVO_COUNT],
    /// Torque on (holding or moving) or off (limp).
    pub torque_on: bool,
    /// The servos that may be written to: those whose position has been read. No other servo
    /// gets a goal, a torque limit or a torque switch.
    pub known: [bool; SERVO_COUNT],
}

/// What the bus last saw.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct Seen {
    /// Present position (raw).
    pub position: [u16; SERVO_COUNT],
    /// Present speed (raw).
    pub speed: [u16; SERVO_COUNT],
    /// Present load (raw).
    pub load: [u16; SERVO_COUNT],
    /// Supply voltage (0.1 V).
    pub voltage: [u8; SERVO_COUNT],
    /// Temperature (degrees Celsius).
    pub temperature: [u8; SERVO_COUNT],
    /// Alarm bits of the last reply.
    pub error: [u8; SERVO_COUNT],
    /// 1 where the last read of the servo succeeded.
    pub responded: [u8; SERVO_COUNT],
    /// Which robot these readings are of: 0 on the port given at start, one more each time
    /// the bus moves to another robot (the world's bus only).
    pub epoch: u32,
}

/// Counters the bus thread keeps for the loop's health and logs.
#[derive(Debug, Default)]
pub struct BusHealth {
    /// Cycles run.
    pub cycles: AtomicU64,
    /// Cycles with a failed transaction.
    pub failures: AtomicU64,
    /// Times the port was reopened.
    pub reopens: AtomicU64,
    /// Failed transactions (timeouts, bad replies, I/O errors).
    pub errors: AtomicU64,
}

/// Opens the port, or `None` after logging why (the bus thread tries again).
fn open_bus(config: &BusConfig) -> Option<Bus> {
    match Bus::open(config.clone()) {
        Ok(bus) => {
            for w in bus.warnings() {
                tracing::warn!("{w}");
            }
            Some(bus)
        }
        Err(e) => {
            tracing::warn!("servo bus: {e}; retrying every second");
            None
        }
    }
}

/// A sync write of the same `N` bytes to each servo in `known` (IDs 1-18) from `address` on,
/// built without allocating. Nothing is sent when no servo is known.
fn sync_write_known<const N: usize>(
    bus: &mut Bus,
    address: u8,
    data: &[[u8; N]; SERVO_COUNT],
    known: &[bool; SERVO_COUNT],
) -> Result<(), BusError> {
    let mut entries: [(u8, &[u8]); SERVO_COUNT] = [(0, &[]); SERVO_COUNT];
    let mut n = 0;
    for i in (0..SERVO_COUNT).filter(|&i| known[i]) {
        entries[n] = (i as u8 + 1, &data[i][..]);
        n += 1;
    }
    if n == 0 {
        return Ok(());
    }
    bus.sync_write(address, N as u8, &entries[..n])
}

/// The bus side's state between cycles.
pub struct ServoBus {
    config: BusConfig,
    period: Duration,
    bus: Option<Bus>,
    last_try: Instant,
    state: Seen,
    next_read: usize,
    /// What torque settings were last written, and to whom.
    written: Option<([u16; SERVO_COUNT], bool, [bool; SERVO_COUNT])>,
    command: Option<Command>,
    alarms: [u8; SERVO_COUNT],
    /// The readings' epoch: see [`Seen::epoch`].
    epoch: u32,
    /// No port yet: the world has not announced one.
    parked: bool,
    /// The world's bus: a port that goes away took its robot with it.
    world: bool,
}

impl ServoBus {
    /// A bus on `config.port`, cycling every `period`; the port opens on the first cycle.
    pub fn new(config: BusConfig, period: Duration) -> Self {
        Self {
            bus: None,
            // try at once
            last_try: Instant::now() - Duration::from_secs(2),
            config,
            period,
            state: Seen::default(),
            next_read: 0,
            written: None,
            command: None,
            alarms: [0; SERVO_COUNT],
            epoch: 0,
            parked: false,
            world: false,
        }
    }

    /// A bus on the simulated world's port at `baud`, cycling every `period`: no port until
    /// [`ServoBus::switch_port`] gives one (the world announces it), and a port that goes away
    /// ends the epoch (the world's robot went with it).
    pub fn for_world(baud: u32, period: Duration) -> Self {
        Self {
            parked: true,
            world: true,
            ..Self::new(BusConfig::new(PathBuf::new(), baud), period)
        }
    }

    /// The command to carry out from the next cycle on.
    pub fn command(&mut self, c: Command) {
        self.command = Some(c);
    }

    /// The command to carry out from the next cycle on, if it was built on readings of this
    /// epoch (one built on another robot's is dropped). Returns whether it was taken.
    pub fn command_in(&mut self, epoch: u32, c: Command) -> bool {
        let take = epoch == self.epoch;
        if take {
            self.command = Some(c);
        }
        take
    }

    /// The epoch of the readings now.
    pub fn epoch(&self) -> u32 {
        self.epoch
    }

    /// Moves to the port `port` (another robot: a new epoch begins), opening it on the next
    /// cycle.
    pub fn switch_port(&mut self, port: PathBuf) {
        self.bus = None;
        self.config.port = port;
        self.parked = false;
        self.last_try = Instant::now() - Duration::from_secs(2);
        self.forget();
    }

    /// Another robot: what was read and commanded is forgotten, a new epoch begins.
    fn forget(&mut self) {
        self.epoch = self.epoch.wrapping_add(1);
        self.command = None;
        self.written = None;
        self.next_read = 0;
        self.state = Seen {
            epoch: self.epoch,
            ..Seen::default()
        };
    }

    /// One cycle: the command written, then as many reads as fit in four fifths of the period.
    /// Returns what the bus has seen.
    pub fn cycle(&mut self, health: &BusHealth) -> Seen {
        let started = Instant::now();
        if self.parked {
            return self.state;
        }
        let Some(b) = self.bus.as_mut() else {
            // nobody answers while the port is away
            self.state.responded = [0; SERVO_COUNT];
            if self.last_try.elapsed() >= Duration::from_secs(1) {
                self.last_try = Instant::now();
                self.bus = open_bus(&self.config);
                if self.bus.is_some() {
                    health.reopens.fetch_add(1, Ordering::Relaxed);
                    self.written = None;
                }
            }
            return self.state;
        };
        let mut failed = false;
        if let Some(c) = self.command {
            // goals and speeds every cycle, first: a servo whose torque comes on must already
            // have its goal (its own reading), not whatever its register held
            if c.torque_on {
                // goal position and moving speed are adjacent (30-33): one packet for both
                let mut both = [[0u8; 4]; SERVO_COUNT];
                for (i, b4) in both.iter_mut().enumerate() {
                    let [g0, g1] = c.goal[i].to_le_bytes();
                    let [s0, s1] = c.speed[i].to_le_bytes();
                    *b4 = [g0, g1, s0, s1];
                }
                failed |= sync_write_known(b, r::GOAL_POSITION.address, &both, &c.known).is_err();
            }
            // torque and limits when they change
            if self.written != Some((c.torque_limit, c.torque_on, c.known)) {
                let limits = c.torque_limit.map(u16::to_le_bytes);
                failed |= sync_write_known(b, r::TORQUE_LIMIT.address, &limits, &c.known).is_err();
                let on = [[u8::from(c.torque_on)]; SERVO_COUNT];
                failed |= sync_write_known(b, r::TORQUE_ENABLE.address, &on, &c.known).is_err();
                self.written = Some((c.torque_limit, c.torque_on, c.known));
            }
        }
        // round-robin reads in the time left (keeping a fifth of the period in hand)
        let budget = self.period.mul_f64(0.8);
        let state = &mut self.state;
        let mut read = 0;
        while read < SERVO_COUNT && started.elapsed() < budget {
            let i = self.next_read;
            self.next_read = (self.next_read + 1) % SERVO_COUNT;
            read += 1;
            match b.read(i as u8 + 1, r::PRESENT_POSITION.address, 8) {
                Ok(reply) => {
                    let p = reply.params();
                    let word = |k: usize| u16::from_le_bytes([p[k], p[k + 1]]);
                    state.position[i] = word(0);
                    state.speed[i] = word(2);
                    state.load[i] = word(4);
                    state.voltage[i] = p[6];
                    state.temperature[i] = p[7];
                    state.error[i] = reply.alarms.0;
                    state.responded[i] = 1;
                }
                Err(e) => {
                    state.responded[i] = 0;
                    failed = true;
                    health.errors.fetch_add(1, Ordering::Relaxed);
                    if matches!(e, BusError::Io { .. }) {
                        break;
                    }
                }
            }
            // alarms are reported here, off the loop, when they change
            if state.error[i] != self.alarms[i] {
                if state.error[i] != 0 {
                    tracing::warn!(servo = i + 1, "servo alarm: {}", ErrorBits(state.error[i]));
                } else {
                    tracing::info!(servo = i + 1, "servo alarm cleared");
                }
                self.alarms[i] = state.error[i];
            }
        }
        health.cycles.fetch_add(1, Ordering::Relaxed);
        if failed {
            health.failures.fetch_add(1, Ordering::Relaxed);
            // a port that errs on I/O is gone (unplugged): reopen it
            if b.counters().io_errors > 0 {
                tracing::warn!(
                    "servo bus: I/O errors on {}; reopening",
                    self.config.port.display()
                );
                self.bus = None;
                self.state.responded = [0; SERVO_COUNT];
                self.last_try = Instant::now();
                if self.world {
                    // the world that served it stopped: whatever answers there next is a new
                    // robot, read before it is moved
                    tracing::info!("servo bus: the world's port went away; its robot is forgotten");
                    self.forget();
                }
            }
        }
        self.state
    }

    /// Torque off, twice in case one is lost: the daemon is stopping. Only to the servos read
    /// (the last command's): one this run never saw is not this run's to switch.
    pub fn torque_off(&mut self) {
        let (Some(b), Some(c)) = (self.bus.as_mut(), self.command) else {
            return;
        };
        let off = [[0u8]; SERVO_COUNT];
        for _ in 0..2 {
            let _ = sync_write_known(b, r::TORQUE_ENABLE.address, &off, &c.known);
        }
        tracing::info!("servo torque off");
    }
}

/// The bus thread's body: cycles every `period` until `stop`, taking the newest command from
/// `commands` and handing what it saw to `seen`; torque off at the end.
pub fn serve(
    mut bus: ServoBus,
    commands: Arc<ArrayQueue<Command>>,
    seen: Arc<ArrayQueue<Seen>>,
    health: Arc<BusHealth>,
    stop: Arc<AtomicBool>,
) {
    while !stop.load(Ordering::Relaxed) {
        let started = Instant::now();
        while let Some(c) = commands.pop() {
            bus.command(c);
        }
        let state = bus.cycle(&health);
        let _ = seen.force_push(state);
        std::thread::sleep(bus.period.saturating_sub(started.elapsed()));
    }
    bus.torque_off();
}

/// The bus thread's body when commands carry the epoch they were built in (see
/// [`ServoBus::command_in`]), and on the world's bus when `ports` is given: each port the world
/// announces there moves the bus to it (the latest wins). Otherwise as [`serve`].
pub fn serve_tagged(
    mut bus: ServoBus,
    commands: Arc<ArrayQueue<(u32, Command)>>,
    seen: Arc<ArrayQueue<Seen>>,
    health: Arc<BusHealth>,
    stop: Arc<AtomicBool>,
    ports: Option<Arc<ArrayQueue<PortName>>>,
) {
    while !stop.load(Ordering::Relaxed) {
        let started = Instant::now();
        let mut port = None;
        while let Some(p) = ports.as_ref().and_then(|q| q.pop()) {
            port = Some(p);
        }
        if let Some(p) = port {
            tracing::info!(port = p.as_str(), "servo bus: the world's servo port");
            bus.switch_port(PathBuf::from(p.as_str()));
        }
        while let Some((epoch, c)) = commands.pop() {
            bus.command_in(epoch, c);
        }
        let state = bus.cycle(&health);
        let _ = seen.force_push(state);
        std::thread::sleep(bus.period.saturating_sub(started.elapsed()));
    }
    bus.torque_off();
}

#[cfg(test)]
mod tests {
    use super::*;
    use bica_hw::dynamixel::virtual_bus::{VirtualBus, VirtualBusConfig};

    const PERIOD: Duration = Duration::from_millis(10);

    fn robot(at: u16) -> VirtualBus {
        VirtualBus::start(VirtualBusConfig {
            positions: Some(vec![at; SERVO_COUNT]),
            record: 100_000,
            ..VirtualBusConfig::new((1..=18).collect(), 1_000_000)
        })
        .unwrap()
    }

    /// Cycles until every servo has answered (up to 30 s on a loaded box).
    fn read_all(bus: &mut ServoBus, health: &BusHealth) -> Seen {
        let until = Instant::now() + Duration::from_secs(30);
        loop {
            let s = bus.cycle(health);
            if s.responded.iter().all(|&r| r == 1) {
                return s;
            }
            assert!(Instant::now() < until, "not every servo answered: {s:?}");
        }
    }

    fn hold(at: u16) -> Command {
        Command {
            goal: [at; SERVO_COUNT],
            speed: [100; SERVO_COUNT],
            torque_limit: [1023; SERVO_COUNT],
            torque_on: true,
            known: [true; SERVO_COUNT],
        }
    }

    #[test]
    fn the_worlds_bus_waits_for_a_port_and_each_new_one_is_a_new_robot() {
        let health = BusHealth::default();
        let mut bus = ServoBus::for_world(1_000_000, PERIOD);
        // no port yet: nothing tried, nobody answers
        let s = bus.cycle(&health);
        assert_eq!((s.epoch, s.responded), (0, [0; SERVO_COUNT]));
        assert_eq!(health.reopens.load(Ordering::Relaxed), 0);
        let first = robot(300);
        bus.switch_port(first.path().to_owned());
        assert_eq!(bus.epoch(), 1);
        let s = read_all(&mut bus, &health);
        assert_eq!((s.epoch, s.position), (1, [300; SERVO_COUNT]));
        // a command built before this robot was read is not taken; one built on it is
        assert!(!bus.command_in(0, hold(512)));
        bus.cycle(&health);
        assert!(first.recording().writes.is_empty(), "nothing written");
        assert!(bus.command_in(1, hold(300)));
        bus.cycle(&health);
        assert!(
            first
                .recording()
                .writes
                .iter()
                .any(|w| w.goal() == Some(300))
        );
        // another port: a new epoch, nothing read there yet, the old command dropped
        let second = robot(700);
        bus.switch_port(second.path().to_owned());
        let s = bus.cycle(&health);
        assert_eq!(s.epoch, 2);
        assert_eq!(s.position, [0; SERVO_COUNT], "no reading carried over");
        let s = read_all(&mut bus, &health);
        assert_eq!(s.position, [700; SERVO_COUNT]);
        assert!(
            second.recording().writes.is_empty(),
            "the old robot's command went to the new one"
        );
        assert!(!bus.command_in(1, hold(300)));
        // the world's port goes away: its robot is forgotten too
        second.unplug();
        let until = Instant::now() + Duration::from_secs(30);
        while bus.epoch() == 2 {
            bus.cycle(&health);
            assert!(Instant::now() < until, "the lost port never noticed");
        }
        assert_eq!(bus.cycle(&health).responded, [0; SERVO_COUNT]);
    }

    #[test]
    fn a_plain_port_that_goes_away_keeps_its_epoch() {
        let health = BusHealth::default();
        let v = robot(400);
        let mut bus = ServoBus::new(BusConfig::new(v.path(), 1_000_000), PERIOD);
        read_all(&mut bus, &health);
        v.unplug();
        let until = Instant::now() + Duration::from_secs(30);
        while health.failures.load(Ordering::Relaxed) == 0 || bus.bus.is_some() {
            bus.cycle(&health);
            assert!(Instant::now() < until, "the lost port never noticed");
        }
        assert_eq!(bus.epoch(), 0);
    }
}
