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
//! Pointing: a `PointRequest` (stream `point_request`, `bica/motor/point`) asks the robot to
//! point at a place in its torso frame; the arm on that side moves to the posture the pointing
//! regression gives (`--pointing FILE`, a models file from `bica perception train-pointing`,
//! checked against the robot description's arm; the embedded default otherwise), holds, and
//! comes back ([`bica_motor::control`]).
//!
//! Demonstrations: a `GestureRequest` (stream `gesture_request`, `bica/motor/gesture`) asks
//! for a game's gesture, which is never cut short; the rule between it, pointing and the
//! limbic system's feedback is [`bica_motor::control`]'s. `ServoStates` says which request
//! started and which is over.
//!
//! Options after `--` (`daemons.motor.args`): `--port PATH` (a USB2Dynamixel, `/dev/ttyUSB0`;
//! default `virtual`: 18 virtual servos inside this process; `world`: the simulated world's
//! servo bus, see below), `--baud N`, `--urdf FILE`, `--pointing FILE`,
//! `--motions FILE.mtn` (pages named like the gestures replace the built-in ones),
//! `--hold-after-ms N`, `--limp-after-ms N`, `--cool-torque N`, `--pose standing|sitting|P,...`
//! (where the virtual servos stand at start), `--world-wait-ms N` (10000).
//!
//! `--port world`: the bus is the simulated world's (`bica-world`), whose pseudo-terminal
//! changes every start. The daemon follows the world's status stream (`world_status`, the
//! service `bica/world/status`, history 1): the bus thread opens the port the latest
//! `WorldStatus` names, and moves when a later one names another, or when the world restarted
//! (its status counts from the start again) or its port went away. Each move is to another
//! robot: the start rule applies anew (nothing is commanded until it has been read on the new
//! port). With no status naming a port within `--world-wait-ms`, the daemon stops with an error
//! that says so.
//!
//! This file is wiring: the logic is [`bica_motor::control`] (the loop) and
//! [`bica_motor::servo_bus`] (the bus thread), tested in-process.

#![forbid(unsafe_code)]

use std::path::PathBuf;
use std::process::ExitCode;
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};
use std::thread::JoinHandle;
use std::time::Duration;

use anyhow::Context as _;
use bica_hw::bioloid::Bioloid;
use bica_hw::dynamixel::bus::BusConfig;
use bica_hw::dynamixel::virtual_bus::{VirtualBus, VirtualBusConfig};
use bica_hw::dynamixel::virtual_servo::parse_pose;
use bica_hw::pointing::{Arm, EMBEDDED, PointingModels};
use bica_motor::control::{self, Control, GestureInput, Inputs, PointInput, Settings};
use bica_motor::safety::Guard;
use bica_motor::servo_bus::{self, BusHealth, Command, PortName, Seen, ServoBus};
use bica_runtime::clock::now_ns;
use bica_runtime::faults::faults;
use bica_runtime::{DaemonSpec, FramePublisher, FrameSubscriber, Task, Tick};
use bica_shm_types::servo::SERVO_COUNT;
use bica_shm_types::{
    ActionSelection, GestureRequest, LimbicState, PointRequest, ServoStates, WorldStatus,
};
use clap::Parser;
use crossbeam_queue::ArrayQueue;

#[derive(Debug, Parser)]
#[command(
    no_binary_name = true,
    about = "bica-motor's options (after `--`, or `daemons.motor.args`)"
)]
struct Options {
    /// Serial port of the servo bus, `virtual` for 18 virtual servos in this process, or
    /// `world` for the simulated world's bus (the port its status names).
    #[arg(long, default_value = "virtual")]
    port: String,
    /// With `--port world`: how long to wait for the world to name its servo port.
    #[arg(long, default_value_t = 10_000)]
    world_wait_ms: u64,
    /// Baud rate.
    #[arg(long, default_value_t = 1_000_000)]
    baud: u32,
    /// Robot description (URDF) with the joint limits (default: the embedded Bioloid Type A).
    #[arg(long, value_name = "FILE")]
    urdf: Option<PathBuf>,
    /// The pointing regression's models file (default: the embedded one).
    #[arg(long, value_name = "FILE")]
    pointing: Option<PathBuf>,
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
    /// With `--port virtual`: where the servos stand at start: `standing`, `sitting`, or 18
    /// positions `P1,...,P18`.
    #[arg(long, default_value = "standing")]
    pose: String,
}

struct BusThread {
    stop: Arc<AtomicBool>,
    handle: Option<JoinHandle<()>>,
    /// Kept alive with the daemon when the bus is virtual.
    _virtual: Option<VirtualBus>,
}

struct Motor {
    control: Control,
    actions: FrameSubscriber<ActionSelection>,
    points: FrameSubscriber<PointRequest>,
    gestures: FrameSubscriber<GestureRequest>,
    heartbeat: FrameSubscriber<LimbicState>,
    states: FramePublisher<ServoStates>,
    /// To the bus, with the epoch of the readings each was built on.
    commands: Arc<ArrayQueue<(u32, Command)>>,
    from_bus: Arc<ArrayQueue<Seen>>,
    bus: BusThread,
    health: Arc<BusHealth>,
    /// The epoch of the readings the control knows (see [`Seen::epoch`]).
    epoch: u32,
    /// On the world's bus: following its status.
    world: Option<World>,
}

/// Following the simulated world's status for its servo port.
struct World {
    status: FrameSubscriber<WorldStatus>,
    /// The port last handed to the bus (empty: none yet).
    port: PortName,
    /// The `seq` of the last status (a restarted world counts from 1 again).
    last_seq: u64,
    /// Ports for the bus thread.
    to_bus: Arc<ArrayQueue<PortName>>,
    /// Until when a first port may take.
    deadline_ns: u64,
    wait_ms: u64,
    service: String,
}

impl World {
    /// Hands the bus a port the world names for the first time, or again after a restart.
    /// Never allocates (but for the error, which stops the daemon).
    fn poll(&mut self, now_ns: u64) -> anyhow::Result<()> {
        if let Some(frame) = self.status.latest()? {
            let s = frame.payload();
            let restarted = s.header.seq <= self.last_seq;
            self.last_seq = s.header.seq;
            if !s.servo_port.is_empty() && (s.servo_port != self.port || restarted) {
                self.port = s.servo_port;
                let _ = self.to_bus.force_push(s.servo_port);
            }
        }
        if self.port.is_empty() && now_ns > self.deadline_ns {
            anyhow::bail!(
                "--port world: no WorldStatus naming a servo port on `{}` (stream world_status) \
                 within {} ms: is the world daemon (bica-world) running on this system?",
                self.service,
                self.wait_ms
            );
        }
        Ok(())
    }
}

impl Task for Motor {
    fn tick(&mut self, tick: &Tick) -> anyhow::Result<()> {
        let now = now_ns();
        if let Some(w) = self.world.as_mut() {
            w.poll(now)?;
        }
        let mut seen = None;
        while let Some(s) = self.from_bus.pop() {
            seen = Some(s);
        }
        if let Some(s) = &seen
            && s.epoch != self.epoch
        {
            // another robot on the bus: the start rule again
            self.control.restart();
            self.epoch = s.epoch;
        }
        let inputs = Inputs {
            now_ns: now,
            seen,
            heartbeat: self.heartbeat.latest()?.is_some(),
            action: self
                .actions
                .latest()?
                .map(|a| (a.payload().tick, a.payload().gesture)),
            point: self.points.latest()?.map(|p| {
                let p = p.payload();
                PointInput {
                    number: p.request,
                    target_m: p.target_m,
                    hold_ms: p.hold_ms,
                    requester: p.requester,
                }
            }),
            gesture: self.gestures.latest()?.map(|g| {
                let g = g.payload();
                GestureInput {
                    number: g.request,
                    gesture: g.gesture,
                    requester: g.requester,
                }
            }),
        };
        let out = self.control.tick(inputs);
        if let Some(why) = out.refused {
            faults().refused_input(why);
        }
        if let Some(c) = out.command {
            let _ = self.commands.force_push((self.epoch, c));
        }
        let seen = *self.control.seen();
        let guard = match out.guard {
            Guard::Active => 0,
            Guard::Holding => 1,
            Guard::Limp => 2,
        };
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
            s.playing = out.playing;
            s.bus_errors = bus_errors;
            s.gesture_started = out.gesture_started;
            s.gesture_ended = out.gesture_ended;
            s.playing_for = out.playing_for.map_or(0, |r| r.id() as u8 + 1);
        })?;
        Ok(())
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
            clamped = self.control.clamped(),
            superseded = self.control.arbitration().superseded,
            dropped = self.control.arbitration().dropped,
            refused = self.control.arbitration().refused,
            "motor stopped"
        );
    }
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
            // the arm from the same description, read once
            let arm = Arm::of(&robot)?;
            let pointing = match &options.pointing {
                Some(p) => {
                    let text = bica_os::fs::read_input_text(
                        p,
                        bica_os::fs::Input {
                            what: "a pointing models file",
                            max_bytes: 1024 * 1024,
                        },
                    )
                    .with_context(|| format!("reading {}", p.display()))?;
                    PointingModels::from_toml(&p.display().to_string(), &text, &arm)?
                }
                None => PointingModels::from_toml("embedded pointing.toml", EMBEDDED, &arm)?,
            };
            let (library, replaced) = control::library(options.motions.as_deref())?;
            if let Some(path) = &options.motions {
                tracing::info!(path = %path.display(), replaced, "motion pages loaded");
            }
            let period = Duration::from_micros(setup.daemon.period_us);
            let control = Control::new(
                robot,
                Arc::new(library),
                Settings {
                    period_ns: u64::try_from(period.as_nanos()).map_err(|_| {
                        anyhow::anyhow!(
                            "daemons.{}.period_us = {} is too long",
                            setup.name,
                            setup.daemon.period_us
                        )
                    })?,
                    hold_after_ms: options.hold_after_ms,
                    limp_after_ms: options.limp_after_ms,
                    cool_torque: options.cool_torque,
                },
                now_ns(),
            )?
            .with_pointing(pointing);
            let ids: Vec<u8> = (1..=SERVO_COUNT as u8).collect();
            let world_mode = options.port == "world";
            let (port, virtual_bus) = if world_mode {
                if options.pose != "standing" {
                    tracing::warn!(
                        "--pose is for `--port virtual`; the world's scene poses its robot"
                    );
                }
                (PathBuf::new(), None)
            } else if options.port == "virtual" {
                let positions = parse_pose(&options.pose, &ids)
                    .map_err(|e| anyhow::anyhow!("daemons.{}.args: --pose: {e}", setup.name))?;
                let v = VirtualBus::start(VirtualBusConfig {
                    positions: Some(positions),
                    ..VirtualBusConfig::new(ids, options.baud)
                })?;
                tracing::info!(port = %v.path().display(), pose = %options.pose, "18 virtual servos");
                (v.path().to_owned(), Some(v))
            } else {
                if options.pose != "standing" {
                    tracing::warn!("--pose is for `--port virtual`; a real robot is where it is");
                }
                (PathBuf::from(&options.port), None)
            };
            let commands = Arc::new(ArrayQueue::new(2));
            let from_bus = Arc::new(ArrayQueue::new(2));
            let health = Arc::new(BusHealth::default());
            let stop = Arc::new(AtomicBool::new(false));
            let world = if world_mode {
                let stream = setup.config.stream("world_status")?;
                Some(World {
                    status: setup.ipc.subscriber(stream)?,
                    port: PortName::empty(),
                    last_seq: 0,
                    to_bus: Arc::new(ArrayQueue::new(1)),
                    deadline_ns: now_ns()
                        .saturating_add(options.world_wait_ms.saturating_mul(1_000_000)),
                    wait_ms: options.world_wait_ms,
                    service: stream.service.clone(),
                })
            } else {
                None
            };
            let handle = {
                let (commands, from_bus, health, stop) = (
                    commands.clone(),
                    from_bus.clone(),
                    health.clone(),
                    stop.clone(),
                );
                let ports = world.as_ref().map(|w| w.to_bus.clone());
                let bus = if world_mode {
                    ServoBus::for_world(options.baud, period)
                } else {
                    ServoBus::new(BusConfig::new(port, options.baud), period)
                };
                std::thread::Builder::new()
                    .name("servo-bus".into())
                    .spawn(move || {
                        servo_bus::serve_tagged(bus, commands, from_bus, health, stop, ports)
                    })?
            };
            Ok(Motor {
                control,
                actions: setup
                    .ipc
                    .subscriber(setup.config.stream("action_selection")?)?,
                points: setup
                    .ipc
                    .subscriber(setup.config.stream("point_request")?)?,
                gestures: setup
                    .ipc
                    .subscriber(setup.config.stream("gesture_request")?)?,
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
                epoch: 0,
                world,
            })
        },
    )
}
