//! `bica run`: the supervisor.
//!
//! It starts every enabled daemon as a child process in dependency order (each one only after
//! the ones it names in `after` publish health), watches them by process exit and by health-frame
//! liveness (a daemon whose health frames stop, or whose tick count stops rising, is hung),
//! restarts them with exponential back-off within a budget (n restarts within a window), removes
//! a dead process's iceoryx2 resources before restarting it, and on SIGINT/SIGTERM/SIGHUP stops
//! everything in reverse order, each daemon with a deadline before SIGKILL. It never waits on one
//! child: a killed process that takes long to die is reaped when it has, meanwhile the others
//! stay supervised.
//!
//! The effective configuration goes to the daemons in a private run directory inside `ipc.root`
//! (see [`rundir`]), removed on every way out.
//!
//! Exit: 0 after a requested shutdown; non-zero if a daemon exhausted its restart budget or the
//! system could not start.

#![forbid(unsafe_code)]

mod backoff;
mod managed;
mod process;
mod progress;
mod report;
pub mod rundir;

pub use backoff::Backoff;

use std::path::PathBuf;
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::{Duration, Instant};

use anyhow::{Context, bail};

use bica_rt_config::{SchedPolicy, SystemConfig};
use bica_runtime::ipc::{Ipc, list_nodes};
use bica_shm_types::{HealthFrame, ScenarioState};

use managed::{Managed, Phase};
use report::Reporter;

/// How often the supervisor looks at its children and the health stream.
const POLL: Duration = Duration::from_millis(10);
/// The supervisor's own iceoryx2 node name.
pub const NODE_NAME: &str = "supervisor";

/// Options of `bica run`.
#[derive(Debug, Clone, Default)]
pub struct Options {
    /// Print machine-readable JSON lines instead of the human status.
    pub json: bool,
    /// Stop by itself after this long (as if SIGTERM had arrived).
    pub duration: Option<Duration>,
    /// Where `bica` lives (daemon binaries are looked up next to it first).
    pub exe_dir: Option<PathBuf>,
}

/// Runs the system described by `config` until a signal, `duration`, or an exhausted restart
/// budget. Returns whether every daemon stayed within its budget.
pub fn run(config: SystemConfig, options: Options) -> anyhow::Result<bool> {
    let term = Arc::new(AtomicBool::new(false));
    // SIGHUP (the terminal went away) stops the system like SIGTERM; left at its default it
    // would end the supervisor at once, leaving the daemons running and the run directory behind.
    for signal in [
        signal_hook::consts::SIGTERM,
        signal_hook::consts::SIGINT,
        signal_hook::consts::SIGHUP,
    ] {
        signal_hook::flag::register(signal, term.clone()).context("installing signal handlers")?;
    }
    let mut report = Reporter::new(options.json);

    // Refuse to run twice on one system; clean what a crashed run left behind.
    if let Some(other) = list_nodes(&config.ipc)?
        .iter()
        .find(|(n, alive)| n == NODE_NAME && *alive)
    {
        bail!(
            "another `bica run` is active on this system ({} in {}, prefix {:?}); stop it first",
            other.0,
            config.ipc.root,
            config.ipc.prefix
        );
    }
    // iceoryx2 also removes dead nodes when a node is created, so count them before and after.
    let dead = |ipc_cfg| -> anyhow::Result<u64> {
        Ok(list_nodes(ipc_cfg)?
            .iter()
            .filter(|(_, alive)| !alive)
            .count() as u64)
    };
    let stale = dead(&config.ipc)?;
    let ipc = Ipc::new(&config.ipc, NODE_NAME)?;
    ipc.cleanup_dead_nodes();
    let remaining = dead(&config.ipc)?;
    report.stale_cleanup(stale.saturating_sub(remaining), remaining);

    warn_once_about_privileges(&config, &mut report);

    let order = config.start_order();
    let mut daemons = Vec::with_capacity(order.len());
    for name in &order {
        let d = &config.daemons[name];
        let program = process::find_program(name, d, options.exe_dir.as_deref())?;
        daemons.push(Managed::new(
            name.clone(),
            d.clone(),
            program,
            &config.supervisor,
        ));
    }
    // Dropped (and removed) on every return from here on.
    let run_dir = rundir::RunDir::create(std::path::Path::new(&config.ipc.root))?;
    let config_file = process::write_effective_config(&config, &run_dir)?;
    let health_stream = config.stream("health")?;
    let mut health = ipc.subscriber::<HealthFrame>(health_stream)?;
    // the session's progress, when a scenario daemon plays one
    let mut session = match config.daemons.get("scenario") {
        Some(d) if d.enabled => Some((
            ipc.subscriber::<ScenarioState>(config.stream("scenario_state")?)?,
            progress::Progress::default(),
        )),
        _ => None,
    };

    let started = Instant::now();
    let deadline = options.duration.map(|d| started + d);
    let mut exhausted: Option<String> = None;
    let mut last_status = Instant::now();
    let status_every = Duration::from_millis(config.supervisor.status_interval_ms);
    let stop_timeout = Duration::from_millis(config.supervisor.stop_timeout_ms);

    while !term.load(Ordering::Relaxed) && deadline.is_none_or(|d| Instant::now() < d) {
        let now = Instant::now();
        // 1. health frames
        loop {
            match health.receive() {
                Ok(Some(sample)) => {
                    let frame = *sample.payload();
                    if let Some(m) = daemons.iter_mut().find(|m| m.name == frame.name.as_str()) {
                        m.on_health(&frame, now);
                    }
                }
                Ok(None) => break,
                Err(e) => {
                    report.warn(&format!("health stream: {e}"));
                    break;
                }
            }
        }
        // 2. exits, hangs, restarts, starts in order
        for i in 0..daemons.len() {
            let deps_up = daemons[i].config.after.iter().all(|dep| {
                daemons
                    .iter()
                    .find(|m| &m.name == dep)
                    .is_none_or(|m| m.is_up())
            });
            let m = &mut daemons[i];
            let dying = m.dying_pid();
            if let Some(dying_for) = m.reap(now, stop_timeout) {
                report.slow_death(m, dying, dying_for);
            }
            if let Some(failure) = m.check(now) {
                m.kill(now);
                m.note_failure(&failure);
                let (cleaned, _) = ipc.cleanup_dead_nodes();
                report.failure(m, &failure, cleaned);
                if !m.schedule_restart(now) {
                    exhausted = Some(format!(
                        "{} exhausted its restart budget ({}); last failure: {failure}",
                        m.name,
                        m.budget()
                    ));
                }
            }
            if exhausted.is_some() {
                break;
            }
            if m.due(now) && deps_up {
                match m.spawn(&config_file) {
                    Ok(()) => report.started(m),
                    Err(e) => {
                        report.warn(&format!("{}: {e:#}", m.name));
                        if !m.schedule_restart(now) {
                            exhausted = Some(format!("{} could not be started: {e:#}", m.name));
                        }
                    }
                }
            }
        }
        if exhausted.is_some() {
            break;
        }
        if let Some((states, progress)) = session.as_mut() {
            match states.latest() {
                Ok(Some(s)) => {
                    for news in progress.follow(s.payload()) {
                        report.session(&news);
                    }
                }
                Ok(None) => {}
                Err(e) => report.warn(&format!("scenario state stream: {e}")),
            }
        }
        if now.duration_since(last_status) >= status_every {
            last_status = now;
            report.status(&daemons, now);
        }
        std::thread::sleep(POLL);
    }

    // Shutdown in reverse start order.
    for m in daemons.iter_mut().rev() {
        if !m.reap_at_shutdown(stop_timeout) {
            report.warn(&format!(
                "{}: pid {} still has not died after SIGKILL: left to the kernel",
                m.name,
                m.dying_pid().map_or("-".into(), |p| p.to_string())
            ));
        }
        if m.phase == Phase::Stopped || m.child.is_none() {
            continue;
        }
        report.stopping(m);
        let how = m.stop(stop_timeout);
        report.stopped(m, how);
    }
    let (cleaned, _) = ipc.cleanup_dead_nodes();
    if cleaned > 0 {
        report.stale_cleanup(cleaned, 0);
    }
    drop(run_dir);
    report.summary(&daemons, started.elapsed(), exhausted.as_deref());
    Ok(exhausted.is_none())
}

/// Says once, for the whole system, what real-time settings cannot be applied.
fn warn_once_about_privileges(config: &SystemConfig, report: &mut Reporter) {
    let privs = bica_rt_config::privileges();
    let mut fifo = Vec::new();
    let mut lock = Vec::new();
    for name in config.start_order() {
        let d = &config.daemons[&name];
        if d.sched == SchedPolicy::Fifo && !privs.may_fifo(d.priority) {
            fifo.push(name.clone());
        }
        if d.lock_memory && !privs.may_lock_all() {
            lock.push(name);
        }
    }
    let mut parts = Vec::new();
    if !fifo.is_empty() {
        parts.push(format!("SCHED_FIFO not allowed (no CAP_SYS_NICE, RLIMIT_RTPRIO = {}): {} run under SCHED_OTHER", privs.rtprio_limit, fifo.join(", ")));
    }
    if !lock.is_empty() {
        parts.push(format!("memory locking not allowed (no CAP_IPC_LOCK, RLIMIT_MEMLOCK = {} bytes): {} run unlocked", privs.memlock_limit, lock.join(", ")));
    }
    if !parts.is_empty() {
        report.warn(&format!(
            "running without real-time privileges, best-effort timing: {}; run as root or grant CAP_SYS_NICE and CAP_IPC_LOCK for deterministic timing",
            parts.join("; ")
        ));
    }
}
