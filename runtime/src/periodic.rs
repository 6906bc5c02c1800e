//! The deadline-monitored periodic loop.
//!
//! Wake-ups are absolute (`clock_nanosleep(TIMER_ABSTIME)` on `CLOCK_MONOTONIC`), so the loop
//! never drifts. Per tick it measures the wake-up latency (actual minus planned wake) and the
//! execution time, and counts deadline misses. After an overrun it skips to the next period
//! boundary and counts the periods it skipped, as ros2_control's controller manager does, rather
//! than firing a burst of catch-up ticks.
//!
//! Nothing in [`PeriodicLoop::run`] allocates, locks or logs: statistics leave through
//! [`crate::stats::StatsSender`], notable events through a bounded channel of plain values.

use std::sync::Arc;
use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};

use crossbeam_channel::Sender;

use bica_rt_config::OverrunPolicy;

use crate::clock::{now_ns, sleep_until_ns};
use crate::stats::StatsSender;

/// What a tick knows about itself.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Tick {
    /// 0 for the first tick.
    pub index: u64,
    /// When the tick was planned to start, ns on `CLOCK_MONOTONIC`.
    pub planned_ns: u64,
    /// When it actually started.
    pub woke_ns: u64,
}

/// Something the loop thread tells housekeeping, by value.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum LoopEvent {
    /// A tick ran past the start of the next period.
    Overrun {
        /// The tick that overran.
        tick: u64,
        /// How far past its deadline it ended, ns.
        late_ns: u64,
        /// Periods skipped to get back on the grid.
        skipped: u64,
    },
}

/// Counters the housekeeping thread reads while the loop runs (relaxed atomics: no locks).
#[derive(Debug, Default)]
pub struct LiveCounters {
    /// Ticks completed.
    pub ticks: AtomicU64,
    /// Deadline misses.
    pub misses: AtomicU64,
    /// Periods skipped after overruns.
    pub missed_periods: AtomicU64,
}

/// Why the loop ended.
#[derive(Debug, thiserror::Error)]
pub enum LoopError<E> {
    /// The tick function failed.
    #[error("tick {tick} failed: {source}")]
    Tick {
        /// The failing tick.
        tick: u64,
        /// Its error.
        source: E,
    },
    /// A tick overran and the overrun policy is `fail`.
    #[error("tick {tick} overran its period by {late_ns} ns (overrun policy: fail)")]
    Overrun {
        /// The tick that overran.
        tick: u64,
        /// How far past the deadline it ended, ns.
        late_ns: u64,
    },
}

/// A periodic loop with its timing, statistics and stop flag.
pub struct PeriodicLoop {
    period_ns: u64,
    deadline_ns: u64,
    overrun: OverrunPolicy,
    flush_every: u64,
    stats: StatsSender,
    events: Sender<LoopEvent>,
    live: Arc<LiveCounters>,
    stop: Arc<AtomicBool>,
}

impl PeriodicLoop {
    /// A loop of `period_ns` whose ticks must end within `deadline_ns` of their planned start.
    /// Statistics are handed over about every `flush_interval_ns`.
    #[allow(clippy::too_many_arguments)]
    pub fn new(
        period_ns: u64,
        deadline_ns: u64,
        overrun: OverrunPolicy,
        flush_interval_ns: u64,
        stats: StatsSender,
        events: Sender<LoopEvent>,
        live: Arc<LiveCounters>,
        stop: Arc<AtomicBool>,
    ) -> Self {
        let period_ns = period_ns.max(1);
        Self {
            period_ns,
            deadline_ns: deadline_ns.clamp(1, period_ns),
            overrun,
            flush_every: (flush_interval_ns / period_ns).max(1),
            stats,
            events,
            live,
            stop,
        }
    }

    /// Runs `tick` once per period, first at `start_ns`, until the stop flag is set or `tick`
    /// fails. Returns the number of ticks run.
    pub fn run<E>(
        &mut self,
        start_ns: u64,
        mut tick: impl FnMut(&Tick) -> Result<(), E>,
    ) -> Result<u64, LoopError<E>> {
        let mut planned = start_ns;
        let mut index = 0u64;
        while !self.stop.load(Ordering::Relaxed) {
            sleep_until_ns(planned);
            let woke = now_ns();
            let t = Tick {
                index,
                planned_ns: planned,
                woke_ns: woke,
            };
            let result = tick(&t);
            let end = now_ns();

            let stats = self.stats.current();
            stats.record(woke.saturating_sub(planned), end - woke);
            if end > planned + self.deadline_ns {
                stats.misses += 1;
                self.live.misses.fetch_add(1, Ordering::Relaxed);
            }
            self.live.ticks.fetch_add(1, Ordering::Relaxed);
            if let Err(source) = result {
                self.stats.flush();
                return Err(LoopError::Tick {
                    tick: index,
                    source,
                });
            }

            planned += self.period_ns;
            if end >= planned {
                let skipped = (end - planned) / self.period_ns + 1;
                planned += skipped * self.period_ns;
                let late_ns = end - (t.planned_ns + self.deadline_ns);
                self.stats.current().missed_periods += skipped;
                self.live
                    .missed_periods
                    .fetch_add(skipped, Ordering::Relaxed);
                let _ = self.events.try_send(LoopEvent::Overrun {
                    tick: index,
                    late_ns,
                    skipped,
                });
                if self.overrun == OverrunPolicy::Fail {
                    self.stats.flush();
                    return Err(LoopError::Overrun {
                        tick: index,
                        late_ns,
                    });
                }
            }

            index += 1;
            if index.is_multiple_of(self.flush_every) {
                self.stats.flush();
            }
        }
        self.stats.flush();
        Ok(index)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::stats::{TickStats, stats_channel};

    fn make(
        period_ns: u64,
        overrun: OverrunPolicy,
    ) -> (
        PeriodicLoop,
        crate::stats::StatsReceiver,
        crossbeam_channel::Receiver<LoopEvent>,
        Arc<AtomicBool>,
    ) {
        let (tx, rx) = stats_channel();
        let (etx, erx) = crossbeam_channel::bounded(1024);
        let stop = Arc::new(AtomicBool::new(false));
        let l = PeriodicLoop::new(
            period_ns,
            period_ns,
            overrun,
            10 * period_ns,
            tx,
            etx,
            Arc::default(),
            stop.clone(),
        );
        (l, rx, erx, stop)
    }

    #[test]
    fn ticks_follow_the_absolute_grid() {
        let (mut l, rx, events, stop) = make(2_000_000, OverrunPolicy::Skip);
        let start = now_ns() + 1_000_000;
        let mut planned = Vec::new();
        l.run::<()>(start, |t| {
            planned.push(t.planned_ns);
            if t.index == 19 {
                stop.store(true, Ordering::Relaxed);
            }
            Ok(())
        })
        .unwrap();
        assert_eq!(planned.len(), 20);
        let mut totals = TickStats::new();
        rx.drain_into(&mut totals);
        assert_eq!(totals.ticks, 20);
        // Every tick is on the absolute grid; a gap longer than one period happens only where
        // the machine delayed a tick past its period, and then exactly the counted periods
        // are skipped. (On a quiet machine there are none.)
        assert_grid(&planned, start, 2_000_000, &events);
    }

    /// Ticks on the grid `start + k period`, never closer than a period (no catch-up burst),
    /// and each longer gap exactly the periods the loop reported skipping after that tick.
    fn assert_grid(
        planned: &[u64],
        start: u64,
        period: u64,
        events: &crossbeam_channel::Receiver<LoopEvent>,
    ) {
        let mut skipped = std::collections::HashMap::new();
        while let Ok(LoopEvent::Overrun {
            tick, skipped: k, ..
        }) = events.try_recv()
        {
            skipped.insert(tick, k);
        }
        assert_eq!(planned[0], start);
        for (i, w) in planned.windows(2).enumerate() {
            assert_eq!(
                (w[1] - start) % period,
                0,
                "tick {} is off the grid: {planned:?}",
                i + 1
            );
            let expected = 1 + skipped.get(&(i as u64)).copied().unwrap_or(0);
            assert_eq!(
                (w[1] - w[0]) / period,
                expected,
                "gap after tick {i}: {planned:?}"
            );
        }
    }

    #[test]
    fn an_overrun_skips_to_the_next_boundary_without_catch_up() {
        let period = 1_000_000;
        let (mut l, rx, events, stop) = make(period, OverrunPolicy::Skip);
        let start = now_ns() + 1_000_000;
        let mut planned = Vec::new();
        l.run::<()>(start, |t| {
            planned.push(t.planned_ns);
            if t.index == 2 {
                // overrun by about 3.5 periods
                sleep_until_ns(t.planned_ns + 3 * period + period / 2);
            }
            if t.index == 4 {
                stop.store(true, Ordering::Relaxed);
            }
            Ok(())
        })
        .unwrap();
        // tick 3 lands on a boundary after the overrun ended, never in the past
        assert!(planned[3] >= planned[2] + 4 * period, "{planned:?}");
        let mut totals = TickStats::new();
        rx.drain_into(&mut totals);
        assert!(totals.misses >= 1 && totals.missed_periods >= 3);
        let gap = (planned[3] - planned[2]) / period;
        assert!(gap >= 4, "tick 2 overran 3.5 periods: gap {gap}");
        assert_grid(&planned, start, period, &events);
    }

    #[test]
    fn the_fail_policy_ends_the_loop_on_overrun() {
        let period = 1_000_000;
        let (mut l, _rx, _e, _stop) = make(period, OverrunPolicy::Fail);
        let r = l.run::<()>(now_ns(), |t| {
            sleep_until_ns(t.planned_ns + 2 * period);
            Ok(())
        });
        assert!(
            matches!(r, Err(LoopError::Overrun { tick: 0, .. })),
            "{r:?}"
        );
    }

    #[test]
    fn a_failing_tick_ends_the_loop_with_its_error() {
        let (mut l, _rx, _e, _stop) = make(1_000_000, OverrunPolicy::Skip);
        let r = l.run(now_ns(), |t| {
            if t.index == 3 {
                Err("sensor gone")
            } else {
                Ok(())
            }
        });
        assert!(
            matches!(
                r,
                Err(LoopError::Tick {
                    tick: 3,
                    source: "sensor gone"
                })
            ),
            "{r:?}"
        );
    }
}
