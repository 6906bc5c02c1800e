//! `bica-motor`: the motor cortex on the AX-12A bus.
//!
//! The loop (100 Hz by default) turns the basal ganglia's choices into gestures: each new
//! `ActionSelection` starts its gesture's motion page; every tick the motion's goals are clamped
//! to the joint limits and handed to the bus thread through a lock-free queue, and the newest
//! servo states come back the same way and are published as `ServoStates`. The bus thread is
//! the only one touching the port: it sync-writes the goals, then reads the servos' state
//! round-robin in the bus time left, and reopens a port that went away. The loop never waits
//! for the bus, so a slow or dead bus cannot make it miss its deadline.
//!
//! Always on: the joint limits; the watchdog (no fresh command from the limbic daemon, whose
//! state stream is its heartbeat, for `--hold-after-ms`: hold; for `--limp-after-ms`: torque
//! off); the answers to alarms (overheating lowers that servo's torque, overload or voltage
//! stops the motion); torque off at shutdown.
//!
//! Options after `--` (`daemons.motor.args`): `--port PATH` (a USB2Dynamixel, `/dev/ttyUSB0`;
//! default `virtual`: 18 virtual servos inside this process), `--baud N`, `--urdf FILE`,
//! `--motions FILE.mtn` (pages named like the gestures replace the built-in ones),
//! `--hold-after-ms N`, `--limp-after-ms N`, `--cool-torque N`.

use std::path::PathBuf;
use std::process::ExitCode;
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};
use std::thread::JoinHandle;
use std::time::{Duration, Instant};

use anyhow::Context;
use bica_hw::bioloid::Bioloid;
use bica_hw::dynamixel::ax12::{self, registers as r};
use bica_hw::dynamixel::bus::{Bus, BusConfig};
use bica_hw::dynamixel::protocol::{BROADCAST, ErrorBits};
use bica_hw::dynamixel::virtual_bus::{VirtualBus, VirtualBusConfig};
use bica_motor::gestures::{self, Gesture};
use bica_motor::motion::Player;
use bica_motor::mtn::{MotionFile, SLOTS};
use bica_motor::safety::{Guard, Watchdog, respond};
use bica_runtime::clock::now_ns;
use bica_runtime::{DaemonSpec, FramePublisher, FrameSubscriber, Task, Tick};
use bica_shm_types::servo::SERVO_COUNT;
use bica_shm_types::{ActionSelection, LimbicState, ServoStates};
use clap::Parser;
use crossbeam_queue::ArrayQueue;

#[derive(Debug, Parser)]
#[command(
    no_binary_name = true,
    about = "bica-motor's options (after `--`, or `daemons.motor.args`)"
)]
struct Options {
    /// Serial port of the servo bus, or `virtual` for 18 virtual servos in this process.
    #[arg(long, default_value = "virtual")]
    port: String,
    /// Baud rate.
    #[arg(long, default_value_t = 1_000_000)]
    baud: u32,
    /// Robot description (URDF) with the joint limits (default: the embedded Bioloid Type A).
    #[arg(long, value_name = "FILE")]
    urdf: Option<PathBuf>,
    /// A RoboPlus motion file: its pages named like gestures replace the built-in ones.
    #[arg(long, value_name = "FILE")]
    motions: Option<PathBuf>,
    /// Hold position after this long without a fresh command.
    #[arg(long, default_value_t = 500)]
    hold_after_ms: u64,
    /// Torque off after this long without a fresh command (0: never).
    #[arg(long, default_value_t = 10_000)]
    limp_after_ms: u64,
    /// Torque limit (of 1023) of a servo that reports overheating.
    #[arg(long, default_value_t = 512)]
    cool_torque: u16,
}

/// What the loop asks of the bus.
#[derive(Debug, Clone, Copy)]
struct Command {
    goal: [u16; SERVO_COUNT],
    /// Moving speed: the planned speed to this goal, so the servo follows the motion's profile.
    speed: [u16; SERVO_COUNT],
    torque_limit: [u16; SERVO_COUNT],
    torque_on: bool,
}

/// What the bus last saw.
#[derive(Debug, Clone, Copy, Default)]
struct Seen {
    position: [u16; SERVO_COUNT],
    speed: [u16; SERVO_COUNT],
    load: [u16; SERVO_COUNT],
    voltage: [u8; SERVO_COUNT],
    temperature: [u8; SERVO_COUNT],
    error: [u8; SERVO_COUNT],
    responded: [u8; SERVO_COUNT],
}

/// Counters the bus thread keeps for the loop's health and logs.
#[derive(Debug, Default)]
struct BusHealth {
    cycles: AtomicU64,
    failures: AtomicU64,
    reopens: AtomicU64,
    /// Failed transactions (timeouts, bad replies, I/O errors).
    errors: AtomicU64,
}

struct BusThread {
    stop: Arc<AtomicBool>,
    handle: Option<JoinHandle<()>>,
    /// Kept alive with the daemon when the bus is virtual.
    _virtual: Option<VirtualBus>,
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

/// A sync write of the same `N` bytes per servo (IDs 1-18) from `address` on, built without
/// allocating.
fn sync_write_words<const N: usize>(
    bus: &mut Bus,
    address: u8,
    data: &[[u8; N]; SERVO_COUNT],
) -> Result<(), bica_hw::dynamixel::bus::BusError> {
    let entries: [(u8, &[u8]); SERVO_COUNT] = std::array::from_fn(|i| (i as u8 + 1, &data[i][..]));
    bus.sync_write(address, N as u8, &entries)
}

/// The bus thread: the only writer to the port.
fn serve_bus(
    config: BusConfig,
    period: Duration,
    commands: Arc<ArrayQueue<Command>>,
    seen: Arc<ArrayQueue<Seen>>,
    health: Arc<BusHealth>,
    stop: Arc<AtomicBool>,
) {
    let mut bus = open_bus(&config);
    let mut last_try = Instant::now();
    let mut state = Seen::default();
    let mut next_read = 0usize;
    let mut written: Option<([u16; SERVO_COUNT], bool)> = None;
    let mut command: Option<Command> = None;
    let mut alarms = [0u8; SERVO_COUNT];
    while !stop.load(Ordering::Relaxed) {
        let started = Instant::now();
        while let Some(c) = commands.pop() {
            command = Some(c);
        }
        let Some(b) = bus.as_mut() else {
            // nobody answers while the port is away
            state.responded = [0; SERVO_COUNT];
            let _ = seen.force_push(state);
            if last_try.elapsed() >= Duration::from_secs(1) {
                last_try = Instant::now();
                bus = open_bus(&config);
                if bus.is_some() {
                    health.reopens.fetch_add(1, Ordering::Relaxed);
                    written = None;
                }
            }
            std::thread::sleep(period);
            continue;
        };
        let mut failed = false;
        if let Some(c) = command {
            // torque and limits when they change, goals and speeds every cycle
            if written != Some((c.torque_limit, c.torque_on)) {
                let limits = c.torque_limit.map(u16::to_le_bytes);
                failed |= sync_write_words(b, r::TORQUE_LIMIT.address, &limits).is_err();
                failed |= b
                    .write(
                        BROADCAST,
                        r::TORQUE_ENABLE.address,
                        &[u8::from(c.torque_on)],
                    )
                    .is_err();
                written = Some((c.torque_limit, c.torque_on));
            }
            if c.torque_on {
                // goal position and moving speed are adjacent (30-33): one packet for both
                let mut both = [[0u8; 4]; SERVO_COUNT];
                for (i, b4) in both.iter_mut().enumerate() {
                    let [g0, g1] = c.goal[i].to_le_bytes();
                    let [s0, s1] = c.speed[i].to_le_bytes();
                    *b4 = [g0, g1, s0, s1];
                }
                failed |= sync_write_words(b, r::GOAL_POSITION.address, &both).is_err();
            }
        }
        // round-robin reads in the time left (keeping a fifth of the period in hand)
        let budget = period.mul_f64(0.8);
        let mut read = 0;
        while read < SERVO_COUNT && started.elapsed() < budget {
            let i = next_read;
            next_read = (next_read + 1) % SERVO_COUNT;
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
                Err(bica_hw::dynamixel::bus::BusError::Io { .. }) => {
                    state.responded[i] = 0;
                    failed = true;
                    health.errors.fetch_add(1, Ordering::Relaxed);
                    break;
                }
                Err(_) => {
                    state.responded[i] = 0;
                    failed = true;
                    health.errors.fetch_add(1, Ordering::Relaxed);
                }
            }
            // alarms are reported here, off the loop, when they change
            if state.error[i] != alarms[i] {
                if state.error[i] != 0 {
                    tracing::warn!(servo = i + 1, "servo alarm: {}", ErrorBits(state.error[i]));
                } else {
                    tracing::info!(servo = i + 1, "servo alarm cleared");
                }
                alarms[i] = state.error[i];
            }
        }
        let _ = seen.force_push(state);
        health.cycles.fetch_add(1, Ordering::Relaxed);
        if failed {
            health.failures.fetch_add(1, Ordering::Relaxed);
            // a port that errs on I/O is gone (unplugged): reopen it
            if b.counters().io_errors > 0 {
                tracing::warn!(
                    "servo bus: I/O errors on {}; reopening",
                    config.port.display()
                );
                bus = None;
                state.responded = [0; SERVO_COUNT];
                last_try = Instant::now();
            }
        }
        std::thread::sleep(period.saturating_sub(started.elapsed()));
    }
    // torque off at shutdown, twice in case one is lost
    if let Some(b) = bus.as_mut() {
        for _ in 0..2 {
            let _ = b.write(BROADCAST, r::TORQUE_ENABLE.address, &[0]);
        }
        tracing::info!("servo torque off");
    }
}

/// The moving speed of a servo holding its goal (about 11 rpm): a servo pushed away comes back
/// without a snap.
const HOLD_SPEED: u16 = 100;

struct Motor {
    robot: Bioloid,
    library: Arc<MotionFile>,
    pages: [usize; Gesture::ALL.len()],
    player: Option<Player>,
    playing: Option<Gesture>,
    watchdog: Watchdog,
    started_ns: u64,
    dt_s: f64,
    cool_torque: u16,
    goal: [u16; SERVO_COUNT],
    last_goal: [u16; SERVO_COUNT],
    torque_limit: [u16; SERVO_COUNT],
    seen: Seen,
    have_seen: bool,
    clamped: u64,
    last_action: Option<u64>,
    actions: FrameSubscriber<ActionSelection>,
    heartbeat: FrameSubscriber<LimbicState>,
    states: FramePublisher<ServoStates>,
    commands: Arc<ArrayQueue<Command>>,
    from_bus: Arc<ArrayQueue<Seen>>,
    bus: BusThread,
    health: Arc<BusHealth>,
}

impl Task for Motor {
    fn tick(&mut self, tick: &Tick) -> anyhow::Result<()> {
        let now = now_ns();
        while let Some(s) = self.from_bus.pop() {
            self.seen = s;
            if !self.have_seen && s.responded.contains(&1) {
                // start from where the servos are
                self.have_seen = true;
                for i in 0..SERVO_COUNT {
                    if s.responded[i] == 1 {
                        self.goal[i] = s.position[i];
                        self.last_goal[i] = s.position[i];
                    }
                }
            }
        }
        if self.heartbeat.latest()?.is_some() {
            self.watchdog.fresh(now);
        }
        if let Some(a) = self.actions.latest()? {
            let a = a.payload();
            if self.last_action != Some(a.tick) {
                self.last_action = Some(a.tick);
                self.watchdog.fresh(now);
                if let Some(g) = Gesture::from_limbic(a.gesture) {
                    let from = self.goals_as_slots();
                    let page = self.pages[g as usize];
                    self.player = Player::new(&self.library, page, from).ok();
                    self.playing = Some(g);
                }
            }
        }
        // alarms
        let mut stop = false;
        for i in 0..SERVO_COUNT {
            let answer = respond(ErrorBits(self.seen.error[i]), self.cool_torque);
            if let Some(t) = answer.torque_limit {
                self.torque_limit[i] = self.torque_limit[i].min(t);
            }
            stop |= answer.stop_motion;
        }
        let guard = self.watchdog.guard(now, self.started_ns);
        if stop || guard != Guard::Active {
            self.player = None;
        }
        if let Some(p) = self.player.as_mut() {
            let f = p.advance(self.dt_s);
            for i in 0..SERVO_COUNT {
                if f.enabled[i + 1] {
                    self.goal[i] = f.positions[i + 1].round().clamp(0.0, 1023.0) as u16;
                }
            }
            if f.done {
                self.player = None;
            }
        }
        let mut speed = [HOLD_SPEED; SERVO_COUNT];
        for (i, sp) in speed.iter_mut().enumerate() {
            let (c, was) = self.robot.clamp(i as u8 + 1, self.goal[i]);
            self.goal[i] = c;
            self.clamped += u64::from(was);
            // the step to this goal over one period, as a moving speed (0.111 rpm units); at
            // least the hold speed, so a servo pushed off its goal returns gently
            let step = f64::from(c.abs_diff(self.last_goal[i]));
            let rad_s = step * (300f64 / 1023.0).to_radians() / self.dt_s;
            *sp = ax12::rad_s_to_speed(rad_s.min(11.0))
                .unwrap_or(1023)
                .max(HOLD_SPEED);
        }
        self.last_goal = self.goal;
        // Nothing is commanded before the servos' positions are known: not even torque off, so
        // a robot standing under torque (a restarted daemon) keeps standing, and then holds
        // where it is.
        if self.have_seen {
            let _ = self.commands.force_push(Command {
                goal: self.goal,
                speed,
                torque_limit: self.torque_limit,
                torque_on: guard != Guard::Limp,
            });
        }
        let seen = self.seen;
        let guard = match guard {
            Guard::Active => 0,
            Guard::Holding => 1,
            Guard::Limp => 2,
        };
        let playing = self
            .playing
            .filter(|_| self.player.is_some())
            .map_or(0, |g| g as u8 + 1);
        let bus_errors = self
            .health
            .errors
            .load(Ordering::Relaxed)
            .min(u64::from(u16::MAX)) as u16;
        self.states.publish(tick.woke_ns, |s| {
            s.present_position = seen.position;
            s.present_speed = seen.speed;
            s.present_load = seen.load;
            s.voltage = seen.voltage;
            s.temperature = seen.temperature;
            s.error = seen.error;
            s.responded = seen.responded;
            s.guard = guard;
            s.playing = playing;
            s.bus_errors = bus_errors;
        })?;
        Ok(())
    }
}

impl Motor {
    fn goals_as_slots(&self) -> [f64; SLOTS] {
        let mut from = [512.0; SLOTS];
        for i in 0..SERVO_COUNT {
            from[i + 1] = f64::from(self.goal[i]);
        }
        from
    }
}

impl Drop for Motor {
    fn drop(&mut self) {
        self.bus.stop.store(true, Ordering::Relaxed);
        if let Some(h) = self.bus.handle.take() {
            let _ = h.join();
        }
        tracing::info!(
            cycles = self.health.cycles.load(Ordering::Relaxed),
            failures = self.health.failures.load(Ordering::Relaxed),
            reopens = self.health.reopens.load(Ordering::Relaxed),
            clamped = self.clamped,
            "motor stopped"
        );
    }
}

/// The gesture library with the user's pages in place of the built-in ones of the same name.
fn library(motions: Option<&std::path::Path>) -> anyhow::Result<MotionFile> {
    let mut lib = gestures::library();
    if let Some(path) = motions {
        let mine = MotionFile::read(path)?;
        let mut replaced = 0;
        for page in &mine.pages {
            if let Some(g) = Gesture::by_name(&page.name.to_lowercase()) {
                let number = g as usize + 1;
                let mut p = page.clone();
                (p.number, p.next, p.exit) = (number, 0, 0);
                lib.pages[number - 1] = p;
                replaced += 1;
            }
        }
        anyhow::ensure!(
            replaced > 0,
            "{}: no page is named like a gesture ({})",
            path.display(),
            Gesture::ALL.map(|g| g.name()).join(", ")
        );
        tracing::info!(path = %path.display(), replaced, "motion pages loaded");
    }
    Ok(lib)
}

fn main() -> ExitCode {
    bica_runtime::daemon::main(
        DaemonSpec {
            default_name: "motor",
            watches: &["limbic_state"],
        },
        |setup| {
            let options = Options::try_parse_from(setup.args)
                .map_err(|e| anyhow::anyhow!("daemons.{}.args: {e}", setup.name))?;
            let robot = match &options.urdf {
                Some(p) => Bioloid::from_file(p)?,
                None => Bioloid::embedded(),
            };
            let library = Arc::new(library(options.motions.as_deref())?);
            let pages = Gesture::ALL.map(|g| g as usize + 1);
            // every page must start: check them now, not on the loop
            for &p in &pages {
                Player::new(&library, p, [512.0; SLOTS])
                    .with_context(|| format!("motion page {p}"))?;
            }
            let (port, virtual_bus) = if options.port == "virtual" {
                let v = VirtualBus::start(VirtualBusConfig {
                    ids: (1..=SERVO_COUNT as u8).collect(),
                    baud: options.baud,
                    eeprom_file: None,
                    seed: 1,
                })?;
                tracing::info!(port = %v.path().display(), "18 virtual servos");
                (v.path().to_owned(), Some(v))
            } else {
                (PathBuf::from(&options.port), None)
            };
            let period = Duration::from_micros(setup.daemon.period_us);
            let commands = Arc::new(ArrayQueue::new(2));
            let from_bus = Arc::new(ArrayQueue::new(2));
            let health = Arc::new(BusHealth::default());
            let stop = Arc::new(AtomicBool::new(false));
            let handle = {
                let (commands, from_bus, health, stop) = (
                    commands.clone(),
                    from_bus.clone(),
                    health.clone(),
                    stop.clone(),
                );
                let config = BusConfig::new(port, options.baud);
                std::thread::Builder::new()
                    .name("servo-bus".into())
                    .spawn(move || serve_bus(config, period, commands, from_bus, health, stop))?
            };
            Ok(Motor {
                robot,
                library,
                pages,
                player: None,
                playing: None,
                watchdog: Watchdog::new(options.hold_after_ms, options.limp_after_ms),
                started_ns: now_ns(),
                dt_s: period.as_secs_f64(),
                cool_torque: options.cool_torque.min(1023),
                goal: [512; SERVO_COUNT],
                last_goal: [512; SERVO_COUNT],
                torque_limit: [1023; SERVO_COUNT],
                seen: Seen::default(),
                have_seen: false,
                clamped: 0,
                last_action: None,
                actions: setup
                    .ipc
                    .subscriber(setup.config.stream("action_selection")?)?,
                heartbeat: setup.ipc.subscriber(setup.config.stream("limbic_state")?)?,
                states: setup.ipc.publisher(setup.config.stream("servo_states")?)?,
                commands,
                from_bus,
                bus: BusThread {
                    stop,
                    handle: Some(handle),
                    _virtual: virtual_bus,
                },
                health,
            })
        },
    )
}
