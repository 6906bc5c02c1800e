//! What the supervisor tells people (status lines, events, a summary table) and scripts (`--json`:
//! one JSON object per line on stdout).

use std::io::{IsTerminal, Write};
use std::time::{Duration, Instant};

use serde_json::json;

use bica_shm_types::health::rt_flags;

use crate::managed::{Ended, Managed};
use crate::progress::News;

pub struct Reporter {
    json: bool,
    tty: bool,
}

impl Reporter {
    pub fn new(json: bool) -> Self {
        Self {
            json,
            tty: std::io::stdout().is_terminal(),
        }
    }

    fn emit(&self, value: serde_json::Value) {
        let mut out = std::io::stdout().lock();
        let _ = writeln!(out, "{value}");
        let _ = out.flush();
    }

    /// A warning for a person: said once, in the chosen output form.
    pub fn warn(&mut self, message: &str) {
        if self.json {
            self.emit(json!({"event": "warning", "message": message}));
        } else {
            tracing::warn!("{message}");
        }
    }

    pub fn stale_cleanup(&mut self, cleaned: u64, failed: u64) {
        if cleaned == 0 && failed == 0 {
            return;
        }
        if self.json {
            self.emit(json!({"event": "stale_cleanup", "cleaned": cleaned, "failed": failed}));
        }
        tracing::info!(
            cleaned,
            failed,
            "removed shared-memory resources of dead processes"
        );
    }

    pub fn started(&mut self, m: &Managed) {
        if self.json {
            self.emit(
                json!({"event": "started", "daemon": m.name, "pid": m.pid, "restarts": m.restarts}),
            );
        }
        tracing::info!(daemon = %m.name, pid = m.pid, restarts = m.restarts, "started");
    }

    pub fn failure(&mut self, m: &Managed, why: &str, cleaned: u64) {
        if self.json {
            self.emit(json!({"event": "failed", "daemon": m.name, "pid": m.pid, "reason": why, "cleaned_nodes": cleaned}));
        }
        tracing::warn!(daemon = %m.name, pid = m.pid, cleaned_nodes = cleaned, "{why}");
    }

    pub fn stopping(&mut self, m: &Managed) {
        if self.json {
            self.emit(json!({"event": "stopping", "daemon": m.name, "pid": m.pid}));
        }
    }

    pub fn stopped(&mut self, m: &Managed, how: Ended) {
        let (clean, code) = match how {
            Ended::Clean(code) => (true, code),
            Ended::Killed | Ended::Undead => (false, None),
        };
        let undead = how == Ended::Undead;
        if self.json {
            self.emit(json!({"event": "stopped", "daemon": m.name, "pid": m.pid, "clean": clean, "code": code, "undead": undead}));
        }
        match how {
            Ended::Clean(_) => tracing::info!(daemon = %m.name, "stopped"),
            Ended::Killed => tracing::warn!(daemon = %m.name, "did not stop in time: killed"),
            Ended::Undead => tracing::warn!(
                daemon = %m.name,
                pid = m.pid,
                "did not die after SIGKILL (uninterruptible sleep?): left to the kernel"
            ),
        }
    }

    /// A killed process that has not died for `dying_for`; the others are still supervised.
    pub fn slow_death(&mut self, m: &Managed, pid: Option<u32>, dying_for: Duration) {
        let message = format!(
            "{}: pid {} has not died {} ms after SIGKILL (uninterruptible sleep?); it is restarted once it is gone, the other daemons stay supervised",
            m.name,
            pid.map_or("-".into(), |p| p.to_string()),
            dying_for.as_millis()
        );
        if self.json {
            self.emit(json!({"event": "slow_death", "daemon": m.name, "pid": pid, "ms": dying_for.as_millis() as u64, "message": message}));
        }
        tracing::warn!("{message}");
    }

    /// A trial finished, or the session's end.
    pub fn session(&mut self, news: &News) {
        match news {
            News::Trial(t) if self.json => self.emit(t.json()),
            News::Trial(t) => {
                let mut out = std::io::stdout().lock();
                let _ = writeln!(out, "{}", t.text());
                let _ = out.flush();
            }
            News::Done { session, score } if self.json => {
                self.emit(json!({"event": "session_done", "session": session, "score": score}))
            }
            News::Done { session, score } => {
                let mut out = std::io::stdout().lock();
                let _ = writeln!(
                    out,
                    "session {session} played to its end: {} correct, {} incorrect, {} time-outs",
                    score[0], score[1], score[2]
                );
                let _ = out.flush();
            }
        }
    }

    pub fn status(&mut self, daemons: &[Managed], now: Instant) {
        if self.json {
            let list: Vec<_> = daemons.iter().map(|m| status_json(m, now)).collect();
            self.emit(json!({"event": "status", "daemons": list}));
            return;
        }
        let mut out = std::io::stdout().lock();
        if self.tty {
            let _ = writeln!(out, "\x1b[2m--\x1b[0m");
        }
        for m in daemons {
            let _ = writeln!(out, "{}", status_line(m, now));
        }
        let _ = out.flush();
    }

    pub fn summary(&mut self, daemons: &[Managed], ran: Duration, exhausted: Option<&str>) {
        if self.json {
            let list: Vec<_> = daemons
                .iter()
                .map(|m| status_json(m, Instant::now()))
                .collect();
            self.emit(json!({"event": "summary", "seconds": ran.as_secs_f64(), "ok": exhausted.is_none(), "error": exhausted, "daemons": list}));
            return;
        }
        let mut out = std::io::stdout().lock();
        let _ = writeln!(out, "\nbica ran {:.1} s", ran.as_secs_f64());
        let _ = writeln!(
            out,
            "{:<12} {:>8} {:>8} {:>10} {:>8} {:>10} {:>10} {:>10}  last failure",
            "daemon", "restarts", "ticks", "misses", "skipped", "wake p99", "wake max", "exec p99"
        );
        for m in daemons {
            let h = m.last_health;
            let _ = writeln!(
                out,
                "{:<12} {:>8} {:>8} {:>10} {:>8} {:>10} {:>10} {:>10}  {}",
                m.name,
                m.restarts,
                h.map_or(0, |h| h.ticks),
                h.map_or(0, |h| h.deadline_misses),
                h.map_or(0, |h| h.missed_periods),
                us(h.map_or(0, |h| h.wake_latency.p99_ns)),
                us(h.map_or(0, |h| h.wake_latency.max_ns)),
                us(h.map_or(0, |h| h.exec_time.p99_ns)),
                m.last_failure.as_deref().unwrap_or("-"),
            );
        }
        if let Some(e) = exhausted {
            let _ = writeln!(out, "error: {e}");
        }
        let _ = out.flush();
    }
}

fn us(ns: u64) -> String {
    format!("{:.1} us", ns as f64 / 1_000.0)
}

fn rt_label(flags: u32) -> &'static str {
    if flags & rt_flags::FIFO != 0 {
        "fifo"
    } else if flags & rt_flags::DEGRADED != 0 {
        "best-effort"
    } else {
        "other"
    }
}

fn status_line(m: &Managed, now: Instant) -> String {
    let h = m.last_health;
    format!(
        "{:<12} {:<9} pid {:<7} up {:>7.1} s  restarts {:<2} {:>7.1} Hz  misses {:<5} wake p99 {:>9}  exec p99 {:>9}  {:<11} {}",
        m.name,
        m.phase.as_str(),
        m.pid.map_or("-".into(), |p| p.to_string()),
        m.uptime(now).as_secs_f64(),
        m.restarts,
        m.tick_rate_hz,
        h.map_or(0, |h| h.deadline_misses),
        us(h.map_or(0, |h| h.wake_latency.p99_ns)),
        us(h.map_or(0, |h| h.exec_time.p99_ns)),
        h.map_or("-", |h| rt_label(h.rt_flags)),
        match h.map(|h| h.last_error) {
            Some(e) if !e.is_empty() => format!("last: {e}"),
            _ => String::new(),
        }
    )
}

fn status_json(m: &Managed, now: Instant) -> serde_json::Value {
    let h = m.last_health;
    json!({
        "name": m.name,
        "state": m.phase.as_str(),
        "reported_state": h.and_then(|h| h.daemon_state()).map(|s| s.as_str()),
        "pid": m.pid,
        "restarts": m.restarts,
        "uptime_s": m.uptime(now).as_secs_f64(),
        "tick_hz": m.tick_rate_hz,
        "ticks": h.map(|h| h.ticks),
        "deadline_misses": h.map(|h| h.deadline_misses),
        "missed_periods": h.map(|h| h.missed_periods),
        "wake_p50_ns": h.map(|h| h.wake_latency.p50_ns),
        "wake_p99_ns": h.map(|h| h.wake_latency.p99_ns),
        "wake_max_ns": h.map(|h| h.wake_latency.max_ns),
        "exec_p99_ns": h.map(|h| h.exec_time.p99_ns),
        "rt": h.map(|h| rt_label(h.rt_flags)),
        "silent_streams": h.map(|h| h.silent_streams),
        "dropped_frames": h.map(|h| h.dropped_frames),
        "refused_inputs": h.map(|h| h.refused_inputs),
        "failed_captures": h.map(|h| h.failed_captures),
        "last_error": h.map(|h| h.last_error.to_string()),
        "last_failure": m.last_failure,
    })
}
