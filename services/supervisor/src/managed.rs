//! One supervised daemon: its process, what its health says, and its restart state.

use std::collections::VecDeque;
use std::os::unix::process::{CommandExt, ExitStatusExt};
use std::path::{Path, PathBuf};
use std::process::{Child, Command, ExitStatus, Stdio};
use std::time::{Duration, Instant};

use bica_os::process;
use bica_rt_config::{DaemonConfig, SupervisorConfig};
use bica_runtime::daemon::SUPERVISED_ENV;
use bica_shm_types::HealthFrame;

use crate::backoff::Backoff;

/// Where a daemon is in the supervisor's eyes.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Phase {
    /// Not started yet (waiting for its turn or its dependencies).
    Waiting,
    /// Started; no health frame yet.
    Starting,
    /// Publishing health.
    Running,
    /// Died or hung; waiting out the back-off before a restart.
    Backoff,
    /// Out of restarts.
    Failed,
    /// Stopped at shutdown.
    Stopped,
}

impl Phase {
    pub fn as_str(self) -> &'static str {
        match self {
            Phase::Waiting => "waiting",
            Phase::Starting => "starting",
            Phase::Running => "running",
            Phase::Backoff => "backoff",
            Phase::Failed => "failed",
            Phase::Stopped => "stopped",
        }
    }
}

/// How a daemon ended at shutdown.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Ended {
    /// Exited by itself after SIGTERM.
    Clean(Option<i32>),
    /// Needed SIGKILL after the stop deadline.
    Killed,
    /// Still not dead a stop deadline after SIGKILL (uninterruptible sleep): left to the kernel.
    Undead,
}

pub struct Managed {
    pub name: String,
    pub config: DaemonConfig,
    program: PathBuf,
    pub phase: Phase,
    pub child: Option<Child>,
    pub pid: Option<u32>,
    /// Restarts since `bica run` started (all of them, for the reports).
    pub restarts: u32,
    max_restarts: u32,
    /// When the restarts of the current budget window happened, oldest first.
    recent_restarts: VecDeque<Instant>,
    window: Duration,
    /// A killed process that has not been reaped yet, and when it was killed: the daemon is not
    /// restarted before it is gone, but nothing waits for it.
    dying: Option<(Child, Instant)>,
    /// Whether the slow death of `dying` has been reported.
    dying_reported: bool,
    backoff: Backoff,
    next_start: Instant,
    spawned_at: Instant,
    pub last_health: Option<HealthFrame>,
    last_health_at: Instant,
    last_progress_at: Instant,
    rate_base: Option<(u64, Instant)>,
    pub tick_rate_hz: f64,
    health_timeout: Duration,
    progress_timeout: Duration,
    start_timeout: Duration,
    pub last_failure: Option<String>,
}

impl Managed {
    pub fn new(name: String, config: DaemonConfig, program: PathBuf, s: &SupervisorConfig) -> Self {
        let ms = Duration::from_millis;
        let now = Instant::now();
        let health_timeout = ms(s.health_timeout_ms);
        // A slow loop legitimately goes a period between ticks.
        let progress_timeout = health_timeout + 2 * Duration::from_nanos(config.period_ns());
        Self {
            name,
            program,
            phase: Phase::Waiting,
            child: None,
            pid: None,
            restarts: 0,
            max_restarts: s.restart.max_restarts,
            recent_restarts: VecDeque::new(),
            window: ms(s.restart.window_ms),
            dying: None,
            dying_reported: false,
            backoff: Backoff::new(
                ms(s.restart.backoff_initial_ms),
                ms(s.restart.backoff_max_ms),
                ms(s.restart.backoff_reset_ms),
            ),
            next_start: now,
            spawned_at: now,
            last_health: None,
            last_health_at: now,
            last_progress_at: now,
            rate_base: None,
            tick_rate_hz: 0.0,
            health_timeout,
            progress_timeout,
            start_timeout: ms(s.start_timeout_ms),
            last_failure: None,
            config,
        }
    }

    /// True once the daemon publishes health (what its dependents wait for).
    pub fn is_up(&self) -> bool {
        self.phase == Phase::Running
    }

    /// True when the daemon should be (re)started now: its turn has come and its previous
    /// process is gone.
    pub fn due(&self, now: Instant) -> bool {
        matches!(self.phase, Phase::Waiting | Phase::Backoff)
            && now >= self.next_start
            && self.dying.is_none()
    }

    /// Takes a health frame that names this daemon. Frames of an earlier incarnation (another
    /// pid) are ignored.
    pub fn on_health(&mut self, frame: &HealthFrame, now: Instant) {
        if self.pid != Some(frame.pid) || self.child.is_none() {
            return;
        }
        let progressed = self.last_health.is_none_or(|h| frame.ticks > h.ticks);
        if progressed {
            self.last_progress_at = now;
        }
        self.last_health_at = now;
        match self.rate_base {
            Some((ticks, at)) if now.duration_since(at) >= Duration::from_millis(500) => {
                self.tick_rate_hz =
                    frame.ticks.saturating_sub(ticks) as f64 / now.duration_since(at).as_secs_f64();
                self.rate_base = Some((frame.ticks, now));
            }
            None => self.rate_base = Some((frame.ticks, now)),
            _ => {}
        }
        self.last_health = Some(*frame);
        if self.phase == Phase::Starting {
            self.phase = Phase::Running;
        }
    }

    /// A reason to restart the daemon, if it has died or hung.
    pub fn check(&mut self, now: Instant) -> Option<String> {
        let child = self.child.as_mut()?;
        if let Ok(Some(status)) = child.try_wait() {
            return Some(describe_exit(status));
        }
        match self.phase {
            Phase::Starting if now.duration_since(self.spawned_at) > self.start_timeout => {
                Some(format!(
                    "published no health within {} ms of starting",
                    self.start_timeout.as_millis()
                ))
            }
            Phase::Running if now.duration_since(self.last_health_at) > self.health_timeout => {
                Some(format!(
                    "hung: no health frame for {} ms",
                    now.duration_since(self.last_health_at).as_millis()
                ))
            }
            Phase::Running if now.duration_since(self.last_progress_at) > self.progress_timeout => {
                Some(format!(
                    "hung: its loop has not ticked for {} ms",
                    now.duration_since(self.last_progress_at).as_millis()
                ))
            }
            _ => None,
        }
    }

    /// Sends SIGKILL to the process (unless it has exited) without waiting for it: a process in
    /// uninterruptible sleep can take many seconds to die, and the other daemons must stay
    /// supervised meanwhile. [`Managed::reap`] collects it later.
    pub fn kill(&mut self, now: Instant) {
        if let Some(mut child) = self.child.take()
            && !matches!(child.try_wait(), Ok(Some(_)))
        {
            let _ = child.kill(); // SIGKILL also ends a stopped (SIGSTOP) process
            self.dying = Some((child, now));
            self.dying_reported = false;
        }
    }

    /// Reaps a killed process if it has died. Returns how long it has been dying when that is
    /// longer than `patience`, once, for a warning.
    pub fn reap(&mut self, now: Instant, patience: Duration) -> Option<Duration> {
        let (child, since) = self.dying.as_mut()?;
        if !matches!(child.try_wait(), Ok(None)) {
            self.dying = None;
            return None;
        }
        let dying_for = now.duration_since(*since);
        if dying_for > patience && !self.dying_reported {
            self.dying_reported = true;
            return Some(dying_for);
        }
        None
    }

    /// The pid of a killed process not reaped yet.
    pub fn dying_pid(&self) -> Option<u32> {
        self.dying.as_ref().map(|(c, _)| c.id())
    }

    /// Books a failure: schedules a restart after the back-off, or marks the daemon failed when
    /// `max_restarts` restarts already happened within the budget's window. Returns false in
    /// the latter case.
    pub fn schedule_restart(&mut self, now: Instant) -> bool {
        while self
            .recent_restarts
            .front()
            .is_some_and(|&at| now.duration_since(at) >= self.window)
        {
            self.recent_restarts.pop_front();
        }
        if self.recent_restarts.len() >= self.max_restarts as usize {
            self.phase = Phase::Failed;
            return false;
        }
        self.recent_restarts.push_back(now);
        self.restarts += 1;
        let uptime = now.duration_since(self.spawned_at);
        self.next_start = now + self.backoff.delay(uptime);
        self.phase = Phase::Backoff;
        true
    }

    /// Records why the daemon is being restarted.
    pub fn note_failure(&mut self, why: &str) {
        self.last_failure = Some(why.to_owned());
    }

    /// Starts the process.
    pub fn spawn(&mut self, config_file: &Path) -> std::io::Result<()> {
        let child = Command::new(&self.program)
            .arg("--config")
            .arg(config_file)
            .arg("--name")
            .arg(&self.name)
            .arg("--")
            .args(&self.config.args)
            .env(SUPERVISED_ENV, "1")
            .stdin(Stdio::null())
            // Its own process group: a terminal's Ctrl-C reaches only the supervisor, which then
            // stops the daemons in order.
            .process_group(0)
            .spawn()
            .map_err(|e| {
                std::io::Error::new(
                    e.kind(),
                    format!("cannot start {}: {e}", self.program.display()),
                )
            })?;
        let now = Instant::now();
        self.pid = Some(child.id());
        self.child = Some(child);
        self.spawned_at = now;
        self.last_health = None;
        self.last_health_at = now;
        self.last_progress_at = now;
        self.rate_base = None;
        self.tick_rate_hz = 0.0;
        self.phase = Phase::Starting;
        Ok(())
    }

    /// The restart budget, for messages: `max_restarts` within the window.
    pub fn budget(&self) -> String {
        format!(
            "{} restarts within {} s",
            self.max_restarts,
            self.window.as_secs_f64()
        )
    }

    /// SIGTERM, then SIGKILL if the daemon has not exited within `timeout`; after another
    /// `timeout` a process that still has not died is left to the kernel (and reported).
    pub fn stop(&mut self, timeout: Duration) -> Ended {
        self.phase = Phase::Stopped;
        let Some(mut child) = self.child.take() else {
            return Ended::Clean(None);
        };
        if let Ok(Some(status)) = child.try_wait() {
            return Ended::Clean(status.code());
        }
        // our unreaped child: its pid cannot have been reused (a failure means it just exited)
        let _ = process::kill(child.id() as i32, process::SIGTERM);
        let until = Instant::now() + timeout;
        while Instant::now() < until {
            if let Ok(Some(status)) = child.try_wait() {
                return Ended::Clean(status.code());
            }
            std::thread::sleep(Duration::from_millis(5));
        }
        let _ = child.kill();
        let until = Instant::now() + timeout;
        while Instant::now() < until {
            if !matches!(child.try_wait(), Ok(None)) {
                return Ended::Killed;
            }
            std::thread::sleep(Duration::from_millis(5));
        }
        Ended::Undead
    }

    /// Waits up to `timeout` for a killed, not yet reaped process; true if it is gone.
    pub fn reap_at_shutdown(&mut self, timeout: Duration) -> bool {
        let until = Instant::now() + timeout;
        loop {
            match self.dying.as_mut().map(|(c, _)| c.try_wait()) {
                None => return true,
                Some(Ok(None)) if Instant::now() < until => {
                    std::thread::sleep(Duration::from_millis(5))
                }
                Some(Ok(None)) => return false,
                Some(_) => {
                    self.dying = None;
                    return true;
                }
            }
        }
    }

    /// Seconds since the current process started (0 when not running).
    pub fn uptime(&self, now: Instant) -> Duration {
        if self.child.is_some() {
            now.duration_since(self.spawned_at)
        } else {
            Duration::ZERO
        }
    }
}

fn describe_exit(status: ExitStatus) -> String {
    match (status.code(), status.signal()) {
        (Some(code), _) => format!("exited with status {code}"),
        (None, Some(sig)) => match process::signal_name(sig) {
            Some(name) => format!("killed by signal {sig} ({name})"),
            None => format!("killed by signal {sig}"),
        },
        _ => "ended".to_owned(),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Issue 25's probe: a daemon that died of SIGBUS (a full /dev/shm) was reported with its
    /// number only.
    #[test]
    fn a_death_by_signal_is_reported_with_the_signals_name() {
        let bus = ExitStatus::from_raw(process::SIGBUS);
        assert_eq!(
            describe_exit(bus),
            format!("killed by signal {} (SIGBUS)", process::SIGBUS)
        );
        let kill = ExitStatus::from_raw(process::SIGKILL);
        assert!(describe_exit(kill).ends_with("(SIGKILL)"));
        assert_eq!(
            describe_exit(ExitStatus::from_raw(3 << 8)),
            "exited with status 3"
        );
        assert_eq!(
            describe_exit(ExitStatus::from_raw(40)),
            "killed by signal 40"
        );
    }

    fn daemon(max_restarts: u32, window_ms: u64) -> Managed {
        let mut c = bica_rt_config::load_default().unwrap();
        c.supervisor.restart.max_restarts = max_restarts;
        c.supervisor.restart.window_ms = window_ms;
        let d = c.daemons["kinect"].clone();
        Managed::new(
            "kinect".into(),
            d,
            PathBuf::from("/nonexistent"),
            &c.supervisor,
        )
    }

    #[test]
    fn the_budget_is_a_window_rare_crashes_never_use_it_up() {
        let day = Duration::from_secs(86_400);
        let mut m = daemon(5, 600_000);
        let t0 = Instant::now();
        // a crash a day for a month: each restart is the only one in its window
        for n in 0..30 {
            assert!(m.schedule_restart(t0 + day * n), "crash on day {n}");
        }
        assert_eq!(m.restarts, 30);
    }

    #[test]
    fn more_than_max_restarts_within_the_window_is_refused() {
        let s = Duration::from_secs;
        let mut m = daemon(2, 60_000);
        let t0 = Instant::now();
        assert!(m.schedule_restart(t0));
        assert!(m.schedule_restart(t0 + s(10)));
        // a third within 60 s of the first two: the budget is spent
        assert!(!m.schedule_restart(t0 + s(20)));
        assert_eq!(m.phase, Phase::Failed);

        let mut m = daemon(2, 60_000);
        assert!(m.schedule_restart(t0));
        assert!(m.schedule_restart(t0 + s(10)));
        // the first has left the window: one slot is free again, and only one
        assert!(m.schedule_restart(t0 + s(61)));
        assert!(!m.schedule_restart(t0 + s(62)));
    }
}
