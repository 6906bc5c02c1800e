//! Tick-latency statistics and how they leave the real-time thread without allocation or locks.
//!
//! The loop thread records into a [`TickStats`] it owns. Every so often it swaps that box for an
//! empty one taken from a pool and hands the full one to the housekeeping thread over a bounded
//! crossbeam channel; housekeeping folds it into its running totals, clears it and returns it to
//! the pool. The boxes are allocated once, before the loop starts, and there are fewer of them
//! than either channel's capacity, so a send never finds a channel full.
//!
//! The housekeeping side only ever polls (`try_recv`), never blocks on these channels: a blocked
//! receiver would make the loop thread's send take crossbeam's waker lock.

use crossbeam_channel::{Receiver, Sender, TrySendError, bounded};
use hdrhistogram::Histogram;

use bica_shm_types::LatencySummary;

/// Highest latency a histogram tracks; larger values are clamped to it (60 s).
pub const MAX_TRACKABLE_NS: u64 = 60_000_000_000;
/// Significant decimal digits of the histograms (0.1% resolution).
const SIGFIG: u8 = 3;
/// Boxes in circulation per loop.
const POOL: usize = 3;

/// Wake-up latency and execution-time histograms plus counters of one loop.
#[derive(Debug, Clone)]
pub struct TickStats {
    /// Actual wake-up minus planned wake-up, ns.
    pub wake: Histogram<u64>,
    /// Time from wake-up to the end of the tick, ns.
    pub exec: Histogram<u64>,
    /// Ticks recorded.
    pub ticks: u64,
    /// Ticks that ended after their deadline.
    pub misses: u64,
    /// Periods skipped after overruns.
    pub missed_periods: u64,
}

impl TickStats {
    /// Empty statistics with fixed bounds (recording never allocates).
    pub fn new() -> Self {
        let h = || {
            Histogram::new_with_bounds(1, MAX_TRACKABLE_NS, SIGFIG)
                .expect("constant histogram bounds are valid")
        };
        Self {
            wake: h(),
            exec: h(),
            ticks: 0,
            misses: 0,
            missed_periods: 0,
        }
    }

    /// Records one tick.
    #[inline]
    pub fn record(&mut self, wake_ns: u64, exec_ns: u64) {
        self.wake.saturating_record(wake_ns.min(MAX_TRACKABLE_NS));
        self.exec.saturating_record(exec_ns.min(MAX_TRACKABLE_NS));
        self.ticks += 1;
    }

    /// Adds `other` into `self`.
    pub fn absorb(&mut self, other: &TickStats) {
        // Same bounds on both sides, so `add` cannot fail.
        let _ = self.wake.add(&other.wake);
        let _ = self.exec.add(&other.exec);
        self.ticks += other.ticks;
        self.misses += other.misses;
        self.missed_periods += other.missed_periods;
    }

    /// Clears everything, keeping the allocation.
    pub fn clear(&mut self) {
        self.wake.reset();
        self.exec.reset();
        self.ticks = 0;
        self.misses = 0;
        self.missed_periods = 0;
    }
}

impl Default for TickStats {
    fn default() -> Self {
        Self::new()
    }
}

/// p50 / p99 / p99.9 / max of a histogram (zeros when empty).
pub fn summary(h: &Histogram<u64>) -> LatencySummary {
    if h.is_empty() {
        return LatencySummary::default();
    }
    LatencySummary {
        p50_ns: h.value_at_quantile(0.50),
        p99_ns: h.value_at_quantile(0.99),
        p999_ns: h.value_at_quantile(0.999),
        max_ns: h.max(),
    }
}

/// The loop thread's end of the hand-over.
pub struct StatsSender {
    current: Box<TickStats>,
    full: Sender<Box<TickStats>>,
    empty: Receiver<Box<TickStats>>,
    parked: Option<Box<TickStats>>,
}

/// The housekeeping thread's end of the hand-over.
pub struct StatsReceiver {
    full: Receiver<Box<TickStats>>,
    empty: Sender<Box<TickStats>>,
}

/// Allocates the pool and both ends of the hand-over.
pub fn stats_channel() -> (StatsSender, StatsReceiver) {
    let (full_tx, full_rx) = bounded(POOL + 1);
    let (empty_tx, empty_rx) = bounded(POOL + 1);
    for _ in 1..POOL {
        empty_tx
            .send(Box::new(TickStats::new()))
            .expect("fresh channel has room");
    }
    (
        StatsSender {
            current: Box::new(TickStats::new()),
            full: full_tx,
            empty: empty_rx,
            parked: None,
        },
        StatsReceiver {
            full: full_rx,
            empty: empty_tx,
        },
    )
}

impl StatsSender {
    /// The statistics being recorded into.
    #[inline]
    pub fn current(&mut self) -> &mut TickStats {
        &mut self.current
    }

    /// Hands the recorded statistics to housekeeping if an empty box is available; otherwise
    /// keeps recording into the current one (nothing is lost, it is only reported later).
    pub fn flush(&mut self) {
        let spare = match self.parked.take() {
            Some(b) => b,
            None => match self.empty.try_recv() {
                Ok(b) => b,
                Err(_) => return,
            },
        };
        let full = std::mem::replace(&mut self.current, spare);
        if let Err(TrySendError::Full(back) | TrySendError::Disconnected(back)) =
            self.full.try_send(full)
        {
            // Housekeeping is gone (shutdown): keep the data, park the spare, allocate nothing.
            let spare = std::mem::replace(&mut self.current, back);
            self.parked = Some(spare);
        }
    }
}

impl StatsReceiver {
    /// Folds every box that arrived into `totals` and returns the boxes to the pool.
    pub fn drain_into(&self, totals: &mut TickStats) {
        while let Ok(mut b) = self.full.try_recv() {
            totals.absorb(&b);
            b.clear();
            let _ = self.empty.try_send(b);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn flushed_stats_arrive_and_boxes_come_back() {
        let (mut tx, rx) = stats_channel();
        let mut totals = TickStats::new();
        for round in 0..10 {
            tx.current().record(1_000 + round, 2_000);
            tx.flush();
            rx.drain_into(&mut totals);
        }
        assert_eq!(totals.ticks, 10);
        assert_eq!(totals.wake.max(), totals.wake.highest_equivalent(1_009));
    }

    #[test]
    fn nothing_is_lost_while_housekeeping_lags() {
        let (mut tx, rx) = stats_channel();
        for _ in 0..100 {
            tx.current().record(10, 10);
            tx.flush(); // the pool runs dry after a few flushes; recording goes on
        }
        let mut totals = TickStats::new();
        rx.drain_into(&mut totals);
        tx.flush();
        rx.drain_into(&mut totals);
        assert_eq!(totals.ticks, 100);
    }

    #[test]
    fn values_beyond_the_range_are_clamped_not_dropped() {
        let mut s = TickStats::new();
        s.record(u64::MAX, 0);
        assert_eq!(s.ticks, 1);
        assert_eq!(s.wake.len(), 1);
    }
}
