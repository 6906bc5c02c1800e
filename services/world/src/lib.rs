//! The `bica-world` daemon's logic: the simulated world standing in for the robot's body and its
//! Kinect, through the interfaces the hardware uses.
//!
//! - **The physics loop** (the daemon's deadline-monitored loop, 400 Hz by default): takes the
//!   servos' latest commands from the virtual AX-12A bus, steps the body, hands the joints'
//!   senses back to the servos, and leaves a [`BodyView`] for the camera. It never waits: the
//!   bus and the camera exchange with it through lock-free single-slot queues.
//! - **The servo bus**: 18 virtual AX-12A servos on a pseudo-terminal, *driven* by the physics;
//!   its thread runs SCHED_OTHER. The motor daemon opens its port (`--port world`), which the
//!   world publishes in its [`WorldStatus`] frame.
//! - **The camera thread** (SCHED_OTHER, 30 Hz): moves the people on, renders the Kinect's colour
//!   and depth images with a rayon pool of its own (its thread i pinned to the i-th CPU the
//!   process may use: see `bica_world::render::pool`), tracks skeletons, records audio, and
//!   publishes the `KinectFrame` (written in place in shared memory), the `WorldTruth` behind it
//!   and, a few times a second, the `WorldStatus`. It reads the newest `TaskRequest` (what the
//!   people are asked to do) and `KinectCommand` (the tilt motor's target), and hears the
//!   robot's `Utterance`s: the truth names the last one (the people answer the request, not the
//!   words: the world's children do not understand speech).

#![forbid(unsafe_code)]

use std::path::PathBuf;
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, AtomicU32, Ordering};
use std::thread::JoinHandle;

use anyhow::{Context, anyhow};
use clap::Parser;
use crossbeam_queue::ArrayQueue;

use bica_hw::dynamixel::drive::DriveHandle;
use bica_hw::dynamixel::drive::MotorCommand;
use bica_hw::dynamixel::virtual_bus::{VirtualBus, VirtualBusConfig};
use bica_hw::dynamixel::virtual_servo::parse_pose;
use bica_rt_config::SystemConfig;
use bica_runtime::clock::{now_ns, sleep_until_ns};
use bica_runtime::{FramePublisher, FrameSubscriber, Ipc, Task, Tick};
use bica_shm_types::kinect::{FRAME_PERIOD_NS, KinectCommand};
use bica_shm_types::{KinectFrame, TaskRequest, Utterance, WorldStatus, WorldTruth};
use bica_world::render::pool::pinned_pool;
use bica_world::scene::{Scene, StartPose};
use bica_world::world::{BodyView, CameraSide, PhysicsSide, SERVOS, start_positions};

/// The servos' IDs on the world's bus.
pub const IDS: [u8; SERVOS] = [
    1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 11, 12, 13, 14, 15, 16, 17, 18,
];
/// The bus's rate (the AX-12A's default).
pub const BAUD: u32 = 1_000_000;
/// Camera frames between two status frames (about 3 a second).
const STATUS_EVERY: u64 = 10;
/// The first frames, not timed: they size the renderer's buffers and wake its pool.
const UNTIMED_FRAMES: u64 = 10;

/// How long the camera thread took to make each frame (render, skeletons, audio), wall clock,
/// after the first [`UNTIMED_FRAMES`].
pub struct RenderTimes {
    /// Microseconds; 1 us to 10 s, 3 significant digits (fixed memory, no allocation per frame).
    pub us: hdrhistogram::Histogram<u64>,
}

impl RenderTimes {
    fn new() -> Self {
        Self {
            us: hdrhistogram::Histogram::new_with_bounds(1, 10_000_000, 3)
                .expect("constant, valid histogram bounds"),
        }
    }

    /// One line: frames, p50, p99 and max in milliseconds.
    pub fn summary_line(&self) -> String {
        let ms = |v: u64| v as f64 / 1e3;
        format!(
            "render: {} frames timed (after the first {UNTIMED_FRAMES}), p50 {:.2} ms, p99 {:.2} ms, max {:.2} ms",
            self.us.len(),
            ms(self.us.value_at_quantile(0.5)),
            ms(self.us.value_at_quantile(0.99)),
            ms(self.us.max())
        )
    }
}

/// The world's own options (`daemons.world.args`, or `bica world run`'s).
#[derive(Debug, Clone, Parser)]
#[command(name = "bica-world", about = "the simulated world")]
pub struct Options {
    /// Scene file (TOML), instead of the embedded default scene.
    #[arg(long, value_name = "FILE")]
    pub scene: Option<PathBuf>,
    /// Seed of everything random in the world (default: the scene's).
    #[arg(long)]
    pub seed: Option<u64>,
    /// Where the robot stands at start: `standing`, `sitting`, or 18 raw positions (IDs 1-18);
    /// default: the scene's.
    #[arg(long)]
    pub pose: Option<String>,
    /// Threads the renderer uses, thread i on the i-th CPU the process may use (the machine's
    /// other daemons need their CPUs too).
    #[arg(long, default_value_t = 2)]
    pub render_threads: usize,
}

impl Options {
    /// The options from a daemon's argument list.
    pub fn from_args(args: &[String]) -> anyhow::Result<Self> {
        Options::try_parse_from(
            std::iter::once("bica-world".to_owned()).chain(args.iter().cloned()),
        )
        .map_err(|e| anyhow!("daemons.world.args: {e}"))
    }

    /// The scene these options name, seeded and posed.
    pub fn scene(&self) -> anyhow::Result<Scene> {
        let mut scene = match &self.scene {
            None => Scene::embedded(),
            Some(path) => {
                let text = bica_os::fs::read_input_text(
                    path,
                    bica_os::fs::Input {
                        what: "a scene file",
                        max_bytes: 1024 * 1024,
                    },
                )
                .with_context(|| format!("reading the scene file {}", path.display()))?;
                Scene::from_toml(&path.display().to_string(), &text)?
            }
        };
        if let Some(seed) = self.seed {
            scene = scene.with_seed(seed);
        }
        if let Some(pose) = &self.pose {
            let p = parse_pose(pose, &IDS).map_err(|e| anyhow!("--pose: {e}"))?;
            let mut raw = [0u16; SERVOS];
            raw.copy_from_slice(&p);
            scene.robot.start_pose = StartPose::Raw(raw);
        }
        anyhow::ensure!(
            (1..=64).contains(&self.render_threads),
            "--render-threads must be 1-64, got {}",
            self.render_threads
        );
        Ok(scene)
    }
}

/// What the physics loop and the camera thread share, without a lock.
pub struct Exchange {
    /// The newest body view (a single slot: the newest replaces an unread one).
    views: ArrayQueue<BodyView>,
    /// The tilt motor's target, f32 bits.
    tilt_target: AtomicU32,
    /// Set by whoever stops first.
    stop: AtomicBool,
    /// Set when the camera thread failed: the daemon ends so that it is restarted.
    camera_failed: AtomicBool,
}

impl Exchange {
    fn new(tilt_deg: f32) -> Self {
        Self {
            views: ArrayQueue::new(1),
            tilt_target: AtomicU32::new(tilt_deg.to_bits()),
            stop: AtomicBool::new(false),
            camera_failed: AtomicBool::new(false),
        }
    }
}

/// The physics loop's work, and the owner of the bus and the camera thread.
pub struct PhysicsTask {
    physics: PhysicsSide,
    drive: DriveHandle,
    exchange: Arc<Exchange>,
    steps_per_tick: u32,
    commands: [MotorCommand; SERVOS],
    camera: Option<JoinHandle<anyhow::Result<RenderTimes>>>,
    bus: Option<VirtualBus>,
}

impl PhysicsTask {
    /// The servo bus's port.
    pub fn port(&self) -> Option<&std::path::Path> {
        self.bus.as_ref().map(|b| b.path())
    }

    /// One period of the physics: commands in, steps, senses out, a view for the camera.
    pub fn step(&mut self) {
        if self.drive.commands(&mut self.commands) {
            self.physics.command(&self.commands);
        }
        self.physics.set_tilt_target(f32::from_bits(
            self.exchange.tilt_target.load(Ordering::Relaxed),
        ));
        for _ in 0..self.steps_per_tick {
            self.physics.step();
        }
        let dt = f64::from(self.physics.dt_s()) * f64::from(self.steps_per_tick);
        self.drive.sense(self.physics.senses(), dt);
        self.exchange.views.force_push(self.physics.view());
    }
}

impl PhysicsTask {
    /// One period, after checking that the camera thread still runs.
    pub fn run_once(&mut self) -> anyhow::Result<()> {
        if self.exchange.camera_failed.load(Ordering::Relaxed) {
            anyhow::bail!("the world's camera thread failed (see its log line)");
        }
        self.step();
        Ok(())
    }

    /// One line on the body: simulated time, steps, upright or fallen.
    pub fn status_line(&mut self) -> String {
        let v = self.physics.view();
        format!(
            "world: {:.1} s simulated, {} physics steps, robot {} (torso {:.0} deg from upright, {} falls)",
            v.sim_time_s,
            v.steps,
            if v.status.fallen { "fallen" } else { "upright" },
            v.status.torso_tilt_deg,
            v.status.falls
        )
    }
}

impl Task for PhysicsTask {
    fn tick(&mut self, _tick: &Tick) -> anyhow::Result<()> {
        self.run_once()
    }
}

impl PhysicsTask {
    /// Stops the camera thread and returns how long its frames took (`None` when it had
    /// already stopped, or failed).
    pub fn finish(&mut self) -> Option<RenderTimes> {
        self.exchange.stop.store(true, Ordering::Relaxed);
        let times = self.camera.take()?.join().ok()?.ok()?;
        tracing::info!("{}", times.summary_line());
        Some(times)
    }
}

impl Drop for PhysicsTask {
    fn drop(&mut self) {
        self.finish();
        drop(self.bus.take());
    }
}

/// Builds the world: the bus (its thread off the loop), the body, and the camera thread with
/// its own iceoryx2 node. `period_ns` is the physics loop's period; the body steps as many
/// Simulated seconds the robot is left to come to rest before the world starts: it lands in
/// about a quarter of a second (hw/world's `settle` test).
const SETTLE_S: f32 = 0.5;

/// times per period as its own step fits.
pub fn build(
    config: &SystemConfig,
    name: &str,
    options: &Options,
    period_ns: u64,
) -> anyhow::Result<PhysicsTask> {
    let scene = options.scene()?;
    let mut physics = PhysicsSide::new(&scene).context("building the robot's body")?;
    physics.hold_until_torque(&start_positions(&scene.robot.start_pose));
    // set down and at rest before the bus and the camera start: under load, the loop's first
    // ticks could otherwise show the motor daemon and the camera a robot still landing
    physics.settle(SETTLE_S);
    let dt_ns = (f64::from(physics.dt_s()) * 1e9).round() as u64;
    anyhow::ensure!(
        dt_ns > 0 && period_ns.is_multiple_of(dt_ns),
        "the physics loop's period ({period_ns} ns) must be a whole number of physics steps ({dt_ns} ns)"
    );
    let steps_per_tick = u32::try_from(period_ns / dt_ns).context("physics steps per tick")?;

    // the bus thread is spawned from a thread off the loop, so it does not inherit the loop's
    // real-time priority
    let positions = start_positions(&scene.robot.start_pose).to_vec();
    let bus = bica_runtime::daemon::spawn_off_loop("world-bus-start", move || {
        VirtualBus::start(VirtualBusConfig {
            positions: Some(positions),
            driven: true,
            ..VirtualBusConfig::new(IDS.to_vec(), BAUD)
        })
    })
    .context("spawning the servo bus")?
    .join()
    .map_err(|_| anyhow!("starting the servo bus panicked"))?
    .context("starting the world's servo bus")?;
    let drive = bus
        .drive()
        .ok_or_else(|| anyhow!("the servo bus was started without its drive"))?;
    let port = bus.path().display().to_string();

    let exchange = Arc::new(Exchange::new(scene.robot.kinect_tilt_deg));
    // the camera's first view is the settled robot's
    exchange.views.force_push(physics.view());
    let (ready_tx, ready_rx) = std::sync::mpsc::sync_channel::<Result<(), String>>(1);
    let camera = {
        let (config, name, exchange, threads) = (
            config.clone(),
            format!("{name}-camera"),
            exchange.clone(),
            options.render_threads,
        );
        bica_runtime::daemon::spawn_off_loop("world-camera", move || {
            let built = CameraLoop::new(&config, &name, scene, exchange.clone(), port, threads);
            let mut camera = match built {
                Ok(c) => {
                    let _ = ready_tx.send(Ok(()));
                    c
                }
                Err(e) => {
                    let _ = ready_tx.send(Err(format!("{e:#}")));
                    return Err(e);
                }
            };
            let result = camera.run();
            if let Err(e) = &result {
                tracing::error!("the world's camera stopped: {e:#}");
                exchange.camera_failed.store(true, Ordering::Relaxed);
            }
            result
        })
        .context("spawning the camera thread")?
    };
    match ready_rx.recv() {
        Ok(Ok(())) => {}
        Ok(Err(e)) => {
            let _ = camera.join();
            return Err(anyhow!("setting up the world's camera: {e}"));
        }
        Err(_) => return Err(anyhow!("the world's camera thread ended during its setup")),
    }
    tracing::info!(port = %bus.path().display(), "the world's servo bus");
    Ok(PhysicsTask {
        physics,
        drive,
        exchange,
        steps_per_tick,
        commands: [MotorCommand::default(); SERVOS],
        camera: Some(camera),
        bus: Some(bus),
    })
}

/// The camera thread: 30 Hz frames of what the Kinect on the robot's head sees and hears.
struct CameraLoop {
    camera: CameraSide,
    exchange: Arc<Exchange>,
    pool: rayon::ThreadPool,
    kinect: FramePublisher<KinectFrame>,
    truth: FramePublisher<WorldTruth>,
    status: FramePublisher<WorldStatus>,
    requests: FrameSubscriber<TaskRequest>,
    commands: FrameSubscriber<KinectCommand>,
    /// The robot's voice: the room hears what it says.
    speech: FrameSubscriber<Utterance>,
    port: String,
    _ipc: Ipc,
}

impl CameraLoop {
    fn new(
        config: &SystemConfig,
        name: &str,
        scene: Scene,
        exchange: Arc<Exchange>,
        port: String,
        threads: usize,
    ) -> anyhow::Result<Self> {
        let ipc = Ipc::new(&config.ipc, name)?;
        let pool = match pinned_pool(threads, "world-render") {
            Ok(pool) => pool,
            Err(e) => {
                // a slower frame, not a reason to stop the world
                tracing::warn!("the renderer's threads run unpinned: {e}");
                rayon::ThreadPoolBuilder::new()
                    .num_threads(threads)
                    .thread_name(|i| format!("world-render-{i}"))
                    .build()
                    .context("starting the renderer's threads")?
            }
        };
        Ok(Self {
            camera: CameraSide::new(scene).context("building the scene")?,
            exchange,
            pool,
            kinect: ipc.publisher(config.stream("kinect")?)?,
            truth: ipc.publisher(config.stream("world_truth")?)?,
            status: ipc.publisher(config.stream("world_status")?)?,
            requests: ipc.subscriber(config.stream("task_request")?)?,
            speech: ipc.subscriber(config.stream("speech")?)?,
            commands: ipc.subscriber(config.stream("kinect_command")?)?,
            port,
            _ipc: ipc,
        })
    }

    fn run(&mut self) -> anyhow::Result<RenderTimes> {
        let mut times = RenderTimes::new();
        let epoch = now_ns();
        let mut next = epoch;
        let mut view = None;
        let mut request: Option<TaskRequest> = None;
        let mut heard = (0u32, 0u32);
        let mut truth = <WorldTruth as bytemuck::Zeroable>::zeroed();
        let mut frames = 0u64;
        let mut last_fallen = false;
        while !self.exchange.stop.load(Ordering::Relaxed) {
            sleep_until_ns(next);
            while let Some(v) = self.exchange.views.pop() {
                view = Some(v);
            }
            let Some(body) = view.as_ref() else {
                next += FRAME_PERIOD_NS;
                continue;
            };
            if let Some(r) = self.requests.latest()? {
                request = Some(*r.payload());
            }
            if let Some(c) = self.commands.latest()? {
                self.exchange
                    .tilt_target
                    .store(c.payload().tilt_deg.to_bits(), Ordering::Relaxed);
            }
            let now = now_ns();
            let t_s = now.saturating_sub(epoch) as f64 / 1e9;
            let (camera, pool) = (&mut self.camera, &self.pool);
            let started = now_ns();
            let seq = self.kinect.publish(now, |frame| {
                pool.install(|| {
                    camera.capture(t_s, epoch, body, request.as_ref(), frame, &mut truth)
                })
            })?;
            if frames >= UNTIMED_FRAMES {
                // saturating: a frame beyond the histogram's 10 s counts as 10 s
                times
                    .us
                    .saturating_record(now_ns().saturating_sub(started) / 1_000);
            }
            while let Some(u) = self.speech.receive()? {
                heard = (u.payload().number, u.payload().kind);
            }
            truth.kinect_seq = seq;
            (truth.heard, truth.heard_kind) = heard;
            self.truth.publish(now, |t| *t = truth)?;
            frames += 1;
            if frames % STATUS_EVERY == 1 || body.status.fallen != last_fallen {
                last_fallen = body.status.fallen;
                let port = &self.port;
                self.status.publish(now, |s| {
                    s.servo_port.set(port);
                    s.sim_time_ns = (body.sim_time_s * 1e9) as u64;
                    s.physics_steps = body.steps;
                    s.robot_fallen = u32::from(body.status.fallen);
                    s.falls = body.status.falls;
                    s.torso_tilt_deg = body.status.torso_tilt_deg;
                })?;
            }
            next += FRAME_PERIOD_NS;
            let now = now_ns();
            if now > next {
                // late: skip the frames that are already past rather than bunch them up
                next += (now - next).div_ceil(FRAME_PERIOD_NS) * FRAME_PERIOD_NS;
            }
        }
        Ok(times)
    }
}
