//! The process harness every bica daemon runs in.
//!
//! Two threads:
//! - the **loop thread** gets the daemon's CPU set and scheduling policy, builds the daemon's
//!   task (its node and ports are created there, since iceoryx2 ports stay on their thread) and
//!   runs the [`PeriodicLoop`];
//! - the **housekeeping thread** (the main thread, SCHED_OTHER) handles signals, logs what the
//!   loop reports, watches input streams for silence with iceoryx2 deadlines and publishes the
//!   health frame, with the counts of bad input dropped or refused and of failed captures
//!   ([`crate::faults`]; the first of each kind is logged, once).
//!
//! A thread a task starts for work off the loop (a writer) is spawned with [`spawn_off_loop`],
//! so that it does not inherit the loop's SCHED_FIFO and CPU set.
//!
//! Under the supervisor (`BICA_SUPERVISED=1`) the daemon dies with its parent (`PR_SET_PDEATHSIG`)
//! and leaves the "no real-time privileges" warning to the supervisor, which says it once for the
//! whole system.

use std::path::PathBuf;
use std::process::ExitCode;
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::Duration;

use anyhow::{Context, anyhow};
use clap::Parser;
use iceoryx2::prelude::*;

use bica_rt_config::{DaemonConfig, RtOutcome, SystemConfig};
use bica_shm_types::health::rt_flags;
use bica_shm_types::{DaemonState, FixedStr, HealthFrame};

use crate::clock::now_ns;
use crate::faults::{FaultKind, faults};
use crate::ipc::{Ipc, Svc};
use crate::periodic::{LiveCounters, LoopEvent, PeriodicLoop, Tick};
use crate::stats::{TickStats, stats_channel, summary};

/// Environment variable the supervisor sets for its children.
pub const SUPERVISED_ENV: &str = "BICA_SUPERVISED";
/// Bytes of the loop thread's stack touched before the loop starts.
const PREFAULT_STACK: usize = 256 * 1024;
/// How long the loop thread may take to build its task.
const SETUP_TIMEOUT: Duration = Duration::from_secs(30);
/// Overrun events logged one by one before the log switches to summaries.
const OVERRUNS_LOGGED: u64 = 5;

/// What a daemon binary tells the harness about itself.
pub struct DaemonSpec {
    /// The name under `[daemons.*]` used when `--name` is not given.
    pub default_name: &'static str,
    /// Short names of the input streams whose silence the daemon reports in its health frame.
    pub watches: &'static [&'static str],
}

/// What a task is built from, on the loop thread.
pub struct Setup<'a> {
    /// The daemon's name.
    pub name: &'a str,
    /// The whole system's configuration.
    pub config: &'a SystemConfig,
    /// This daemon's section of it.
    pub daemon: &'a DaemonConfig,
    /// The daemon's iceoryx2 node.
    pub ipc: &'a Ipc,
    /// Daemon-specific arguments (`daemons.<name>.args`).
    pub args: &'a [String],
}

/// The work of one tick. It runs on the real-time thread: no allocation, no blocking I/O, no
/// locks shared with other threads, no synchronous logging.
pub trait Task {
    /// Does one period's work.
    fn tick(&mut self, tick: &Tick) -> anyhow::Result<()>;
}

/// Command line every daemon accepts.
#[derive(Debug, Parser)]
#[command(
    version,
    about = "A bica daemon; normally started by `bica run`, which passes these options."
)]
struct Args {
    /// System configuration merged over the embedded default.
    #[arg(long, value_name = "FILE")]
    config: Option<PathBuf>,
    /// Which `[daemons.*]` section this process is.
    #[arg(long)]
    name: Option<String>,
    /// Daemon-specific arguments (`daemons.<name>.args`), after `--`.
    #[arg(last = true)]
    rest: Vec<String>,
}

/// Runs a daemon to completion; use it as the whole of `main`.
pub fn main<T, F>(spec: DaemonSpec, make: F) -> ExitCode
where
    T: Task,
    F: FnOnce(&Setup) -> anyhow::Result<T> + Send + 'static,
{
    init_logging();
    let args = Args::parse();
    let name = args
        .name
        .clone()
        .unwrap_or_else(|| spec.default_name.to_owned());
    match run(&spec, &name, args.config.as_deref(), &args.rest, make) {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            tracing::error!(daemon = %name, "{e:#}");
            ExitCode::FAILURE
        }
    }
}

/// Logs to stderr, filtered by `BICA_LOG` (default `info`).
pub fn init_logging() {
    let filter = tracing_subscriber::EnvFilter::try_from_env("BICA_LOG")
        .unwrap_or_else(|_| tracing_subscriber::EnvFilter::new("info"));
    let _ = tracing_subscriber::fmt()
        .with_env_filter(filter)
        .with_writer(std::io::stderr)
        .try_init();
}

/// Loads the embedded default, or it with `path` merged over it.
pub fn load_config(path: Option<&std::path::Path>) -> anyhow::Result<SystemConfig> {
    Ok(match path {
        Some(p) => bica_rt_config::load(p)?,
        None => bica_rt_config::load_default()?,
    })
}

fn run<T, F>(
    spec: &DaemonSpec,
    name: &str,
    config_path: Option<&std::path::Path>,
    extra: &[String],
    make: F,
) -> anyhow::Result<()>
where
    T: Task,
    F: FnOnce(&Setup) -> anyhow::Result<T> + Send + 'static,
{
    let config = load_config(config_path)?;
    let daemon = config
        .daemons
        .get(name)
        .cloned()
        .ok_or_else(|| anyhow!("no [daemons.{name}] section in the configuration"))?;
    let supervised = std::env::var_os(SUPERVISED_ENV).is_some();
    if supervised {
        die_with_parent()?;
    }

    let term = Arc::new(AtomicBool::new(false));
    for signal in [signal_hook::consts::SIGTERM, signal_hook::consts::SIGINT] {
        signal_hook::flag::register(signal, term.clone()).context("installing signal handlers")?;
    }

    let mut outcome = RtOutcome::default();
    bica_rt_config::lock_memory(&daemon, &mut outcome);
    // held until the daemon returns
    let _wake_latency = bica_rt_config::request_wake_latency(&daemon, &mut outcome);

    let (stats_tx, stats_rx) = stats_channel();
    let (events_tx, events_rx) = crossbeam_channel::bounded::<LoopEvent>(256);
    let live = Arc::new(LiveCounters::default());
    let stop = Arc::new(AtomicBool::new(false));
    let (ready_tx, ready_rx) = crossbeam_channel::bounded::<Result<RtOutcome, String>>(1);

    let loop_thread = {
        let (config, daemon, name, live, stop, extra) = (
            config.clone(),
            daemon.clone(),
            name.to_owned(),
            live.clone(),
            stop.clone(),
            extra.to_vec(),
        );
        let mut outcome = outcome.clone();
        std::thread::Builder::new()
            .name(format!("rt-{name}"))
            .spawn(move || -> anyhow::Result<u64> {
                bica_rt_config::apply_thread_settings(&daemon, &mut outcome);
                bica_rt_config::prefault_stack(PREFAULT_STACK);
                let built = Ipc::new(&config.ipc, &name)
                    .map_err(anyhow::Error::from)
                    .and_then(|ipc| {
                        ipc.cleanup_dead_nodes();
                        let task = make(&Setup {
                            name: &name,
                            config: &config,
                            daemon: &daemon,
                            ipc: &ipc,
                            args: &extra,
                        })?;
                        Ok((ipc, task))
                    });
                let (_ipc, mut task) = match built {
                    Ok(v) => {
                        let _ = ready_tx.send(Ok(outcome));
                        v
                    }
                    Err(e) => {
                        let _ = ready_tx.send(Err(format!("{e:#}")));
                        return Err(e);
                    }
                };
                let period = daemon.period_ns();
                let mut periodic = PeriodicLoop::new(
                    period,
                    daemon.deadline_ns(),
                    daemon.overrun,
                    daemon.health_period_ms * 1_000_000 / 2,
                    stats_tx,
                    events_tx,
                    live,
                    stop,
                );
                // First tick one period from now: setup work must not count as latency.
                periodic
                    .run(now_ns() + period, |t| task.tick(t))
                    .map_err(|e| anyhow!("{e}"))
            })
            .context("spawning the loop thread")?
    };

    let outcome = match ready_rx.recv_timeout(SETUP_TIMEOUT) {
        Ok(Ok(o)) => o,
        Ok(Err(e)) => {
            let _ = loop_thread.join();
            return Err(anyhow!("setting up {name} failed: {e}"));
        }
        Err(_) => {
            return Err(anyhow!(
                "setting up {name} took longer than {SETUP_TIMEOUT:?}"
            ));
        }
    };
    if let Some(w) = outcome.warning() {
        if supervised {
            tracing::debug!(daemon = %name, "{w}");
        } else {
            tracing::warn!(daemon = %name, "{w}");
        }
    }
    tracing::info!(daemon = %name, period_us = daemon.period_us, fifo = outcome.fifo, "started");

    let mut hk = Housekeeping::new(&config, &daemon, name, spec, &outcome)?;
    let result = hk.run(&term, &stop, &live, &stats_rx, &events_rx, &loop_thread);
    stop.store(true, Ordering::Relaxed);
    let loop_result = loop_thread
        .join()
        .map_err(|_| anyhow!("the loop thread of {name} panicked"))?;
    result?;
    match loop_result {
        Ok(ticks) => {
            tracing::info!(daemon = %name, ticks, "stopped");
            Ok(())
        }
        Err(e) => {
            hk.publish_final(DaemonState::Failed, &format!("{e:#}"), &live, &stats_rx);
            Err(e)
        }
    }
}

/// Spawns a thread that works off the loop (a writer, a saver) from the loop thread, which is
/// where a task is built. A thread inherits its creator's scheduling class and CPU set: this one
/// first drops to SCHED_OTHER (nice 0) and takes the CPU set of the process's main thread, so
/// that its work (file I/O, fsync) never runs at the loop's real-time priority or on its CPUs.
pub fn spawn_off_loop<F, R>(name: &str, work: F) -> std::io::Result<std::thread::JoinHandle<R>>
where
    F: FnOnce() -> R + Send + 'static,
    R: Send + 'static,
{
    std::thread::Builder::new()
        .name(name.to_owned())
        .spawn(move || {
            if let Err(e) = leave_real_time() {
                tracing::warn!("a thread off the loop could not drop its real-time settings: {e}");
            }
            work()
        })
}

/// Puts the calling thread under SCHED_OTHER on the main thread's CPUs.
fn leave_real_time() -> std::io::Result<()> {
    bica_os::sched::set_other()?;
    bica_os::sched::use_main_thread_cpus()
}

/// Ends this process when the supervisor ends (SIGTERM, so the daemon still cleans up).
fn die_with_parent() -> anyhow::Result<()> {
    use bica_os::process;
    process::set_parent_death_signal(process::SIGTERM).context("prctl(PR_SET_PDEATHSIG)")?;
    if process::parent_pid() == 1 {
        return Err(anyhow!("the supervisor exited before this daemon started"));
    }
    Ok(())
}

/// The housekeeping thread's state.
struct Housekeeping<'a> {
    config: &'a SystemConfig,
    daemon: &'a DaemonConfig,
    name: &'a str,
    spec: &'a DaemonSpec,
    ipc: Ipc,
    health: crate::ipc::FramePublisher<HealthFrame>,
    totals: TickStats,
    flags: u32,
    last_error: String,
    overruns: u64,
    silences: u64,
    silent: u32,
    /// Fault kinds already logged (each is logged once, then only counted).
    faults_logged: [bool; 3],
    liveness: u64,
    last_ticks: u64,
    last_progress_ns: u64,
}

impl<'a> Housekeeping<'a> {
    fn new(
        config: &'a SystemConfig,
        daemon: &'a DaemonConfig,
        name: &'a str,
        spec: &'a DaemonSpec,
        outcome: &RtOutcome,
    ) -> anyhow::Result<Self> {
        let ipc = Ipc::new(&config.ipc, &format!("{name}.health"))?;
        let health_stream = config.stream("health")?;
        let health = ipc.publisher::<HealthFrame>(health_stream)?;
        let mut flags = 0;
        if outcome.fifo {
            flags |= rt_flags::FIFO;
        }
        if outcome.affinity {
            flags |= rt_flags::AFFINITY;
        }
        if outcome.mlock {
            flags |= rt_flags::MLOCK;
        }
        if !outcome.shortfalls.is_empty() {
            flags |= rt_flags::DEGRADED;
        }
        Ok(Self {
            config,
            daemon,
            name,
            spec,
            ipc,
            health,
            totals: TickStats::new(),
            flags,
            last_error: String::new(),
            overruns: 0,
            silences: 0,
            silent: 0,
            faults_logged: [false; 3],
            liveness: 0,
            last_ticks: 0,
            last_progress_ns: now_ns(),
        })
    }

    fn run(
        &mut self,
        term: &AtomicBool,
        stop: &AtomicBool,
        live: &LiveCounters,
        stats: &crate::stats::StatsReceiver,
        events: &crossbeam_channel::Receiver<LoopEvent>,
        loop_thread: &std::thread::JoinHandle<anyhow::Result<u64>>,
    ) -> anyhow::Result<()> {
        let health_period = Duration::from_millis(self.daemon.health_period_ms);
        let mut listeners = Vec::new();
        for (bit, short) in self.spec.watches.iter().enumerate().take(32) {
            let stream = self.config.stream(short)?;
            if stream.expected_period_us == 0 {
                continue;
            }
            let deadline = stream
                .expected_period_us
                .checked_mul(u64::from(stream.silent_after_periods))
                .map(Duration::from_micros)
                .ok_or_else(|| {
                    anyhow!(
                        "streams.{short}: expected_period_us ({}) x silent_after_periods ({}) \
                         overflows",
                        stream.expected_period_us,
                        stream.silent_after_periods
                    )
                })?;
            listeners.push((bit as u32, *short, deadline, self.ipc.listener(stream)?));
        }
        let waitset = WaitSetBuilder::new()
            .signal_handling_mode(SignalHandlingMode::Disabled)
            .create::<Svc>()
            .map_err(|e| anyhow!("creating the housekeeping wait set: {e:?}"))?;
        let _tick_guard = waitset
            .attach_interval(health_period)
            .map_err(|e| anyhow!("attaching the health interval: {e:?}"))?;
        let mut guards = Vec::new();
        for (_, _, deadline, listener) in &listeners {
            guards.push(
                waitset
                    .attach_deadline(listener, *deadline)
                    .map_err(|e| anyhow!("attaching a stream deadline: {e:?}"))?,
            );
        }

        let mut last_health = 0u64;
        loop {
            let mut fresh: u32 = 0;
            let mut missed: u32 = 0;
            let _ = waitset.wait_and_process_once_with_timeout(
                |id| {
                    for (i, guard) in guards.iter().enumerate() {
                        let bit = 1 << listeners[i].0;
                        if id.has_event_from(guard) {
                            let _ = listeners[i].3.try_wait(|_| {});
                            fresh |= bit;
                        } else if id.has_missed_deadline(guard) {
                            missed |= bit;
                        }
                    }
                    CallbackProgression::Continue
                },
                health_period,
            );
            self.update_silence(fresh, missed, &listeners);

            let stopping = term.load(Ordering::Relaxed);
            if stopping {
                stop.store(true, Ordering::Relaxed);
            }
            stats.drain_into(&mut self.totals);
            self.log_events(events);
            self.log_faults();

            let now = now_ns();
            let ticks = live.ticks.load(Ordering::Relaxed);
            if ticks != self.last_ticks {
                self.last_ticks = ticks;
                self.last_progress_ns = now;
            }
            if loop_thread.is_finished() {
                return Ok(());
            }
            if now - last_health >= self.daemon.health_period_ms * 1_000_000 * 9 / 10 {
                last_health = now;
                let state = if stopping {
                    DaemonState::Stopping
                } else if ticks == 0 {
                    DaemonState::Starting
                } else if now - self.last_progress_ns > 3 * self.daemon.period_ns() + 100_000_000 {
                    DaemonState::Stalled
                } else {
                    DaemonState::Running
                };
                self.publish(state, live)?;
            }
        }
    }

    fn update_silence(
        &mut self,
        fresh: u32,
        missed: u32,
        listeners: &[(u32, &str, Duration, iceoryx2::port::listener::Listener<Svc>)],
    ) {
        for (bit, short, deadline, _) in listeners {
            let mask = 1 << bit;
            if fresh & mask != 0 && self.silent & mask != 0 {
                self.silent &= !mask;
                tracing::info!(daemon = %self.name, stream = short, "stream is back");
            } else if missed & mask != 0 && self.silent & mask == 0 {
                self.silent |= mask;
                self.silences += 1;
                self.last_error = format!(
                    "stream {short} silent for more than {} ms",
                    deadline.as_millis()
                );
                tracing::warn!(daemon = %self.name, "{}", self.last_error);
            }
        }
    }

    fn log_events(&mut self, events: &crossbeam_channel::Receiver<LoopEvent>) {
        while let Ok(event) = events.try_recv() {
            match event {
                LoopEvent::Overrun {
                    tick,
                    late_ns,
                    skipped,
                } => {
                    self.overruns += 1;
                    self.last_error = format!(
                        "tick {tick} overran: {} us late, {skipped} period(s) skipped",
                        late_ns / 1_000
                    );
                    if self.overruns <= OVERRUNS_LOGGED || self.overruns.is_multiple_of(1000) {
                        tracing::warn!(daemon = %self.name, overruns = self.overruns, "{}", self.last_error);
                    }
                }
            }
        }
    }

    /// Logs the first fault of each kind, once; later ones are only counted.
    fn log_faults(&mut self) {
        let f = faults();
        let counts = f.counts();
        for (kind, logged) in FaultKind::ALL.iter().zip(&mut self.faults_logged) {
            if *logged || counts.of(*kind) == 0 {
                continue;
            }
            // `None` only in the instant the loop thread is still recording it: next round
            if let Some(text) = f.describe_first(*kind) {
                *logged = true;
                tracing::warn!(daemon = %self.name, "{text}");
                self.last_error = text;
            }
        }
    }

    fn publish(&mut self, state: DaemonState, live: &LiveCounters) -> anyhow::Result<()> {
        self.liveness += 1;
        let (liveness, flags, silent, silences) =
            (self.liveness, self.flags, self.silent, self.silences);
        let period_ns = self.daemon.period_ns();
        let (wake, exec) = (summary(&self.totals.wake), summary(&self.totals.exec));
        let (name, last_error) = (FixedStr::new(self.name), FixedStr::new(&self.last_error));
        let (ticks, misses, missed_periods) = (
            live.ticks.load(Ordering::Relaxed),
            live.misses.load(Ordering::Relaxed),
            live.missed_periods.load(Ordering::Relaxed),
        );
        let faults = faults().counts();
        self.health.publish(now_ns(), |h| {
            h.pid = std::process::id();
            h.state = state as u32;
            h.liveness = liveness;
            h.ticks = ticks;
            h.deadline_misses = misses;
            h.missed_periods = missed_periods;
            h.period_ns = period_ns;
            h.wake_latency = wake;
            h.exec_time = exec;
            h.rt_flags = flags;
            h.silent_streams = silent;
            h.silences = silences;
            h.dropped_frames = faults.dropped_frames;
            h.refused_inputs = faults.refused_inputs;
            h.failed_captures = faults.failed_captures;
            h.name = name;
            h.last_error = last_error;
        })?;
        Ok(())
    }

    fn publish_final(
        &mut self,
        state: DaemonState,
        error: &str,
        live: &LiveCounters,
        stats: &crate::stats::StatsReceiver,
    ) {
        stats.drain_into(&mut self.totals);
        self.log_faults();
        self.last_error = error.to_owned();
        let _ = self.publish(state, live);
    }
}
