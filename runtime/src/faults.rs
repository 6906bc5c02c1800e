//! Bad input that a daemon drops, counts and carries on from, and the failures it counts instead
//! of publishing a broken frame.
//!
//! The counters are per process (a daemon is one process, and its health frame reports them):
//! the loop thread bumps them with relaxed atomics, never allocating, locking or logging, and
//! keeps the first fault of each kind for the housekeeping thread, which logs each kind once and
//! reports the counts in the health frame.

use std::sync::OnceLock;
use std::sync::atomic::{AtomicU64, Ordering};

use bica_shm_types::HeaderError;

/// The kinds of fault, in the order of [`FaultCounts`].
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum FaultKind {
    /// An input frame dropped unread: its header carried another schema.
    DroppedFrame,
    /// An input the daemon's logic refused (not a valid value).
    RefusedInput,
    /// A frame not published because producing it failed.
    FailedCapture,
}

impl FaultKind {
    /// Every kind.
    pub const ALL: [FaultKind; 3] = [
        FaultKind::DroppedFrame,
        FaultKind::RefusedInput,
        FaultKind::FailedCapture,
    ];

    /// The health-frame field that counts it.
    pub fn field(self) -> &'static str {
        match self {
            FaultKind::DroppedFrame => "dropped_frames",
            FaultKind::RefusedInput => "refused_inputs",
            FaultKind::FailedCapture => "failed_captures",
        }
    }
}

/// How many faults of each kind a process has seen.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct FaultCounts {
    /// See [`FaultKind::DroppedFrame`].
    pub dropped_frames: u64,
    /// See [`FaultKind::RefusedInput`].
    pub refused_inputs: u64,
    /// See [`FaultKind::FailedCapture`].
    pub failed_captures: u64,
}

impl FaultCounts {
    /// The count of one kind.
    pub fn of(&self, kind: FaultKind) -> u64 {
        match kind {
            FaultKind::DroppedFrame => self.dropped_frames,
            FaultKind::RefusedInput => self.refused_inputs,
            FaultKind::FailedCapture => self.failed_captures,
        }
    }
}

/// The fault counters of one process; see [`faults`].
#[derive(Debug, Default)]
pub struct Faults {
    counts: [AtomicU64; 3],
    first_drop: OnceLock<HeaderError>,
    first_refusal: OnceLock<&'static str>,
    first_failure: OnceLock<&'static str>,
}

/// This process's fault counters.
pub fn faults() -> &'static Faults {
    static FAULTS: OnceLock<Faults> = OnceLock::new();
    FAULTS.get_or_init(Faults::default)
}

impl Faults {
    fn bump(&self, kind: FaultKind) -> bool {
        self.counts[kind as usize].fetch_add(1, Ordering::Relaxed) == 0
    }

    /// Counts an input frame dropped for its schema. Never allocates, locks or logs.
    pub fn dropped_frame(&self, why: &HeaderError) {
        if self.bump(FaultKind::DroppedFrame) {
            let _ = self.first_drop.set(why.clone());
        }
    }

    /// Counts an input the daemon refused; `what` says what was wrong with it.
    pub fn refused_input(&self, what: &'static str) {
        if self.bump(FaultKind::RefusedInput) {
            let _ = self.first_refusal.set(what);
        }
    }

    /// Counts a frame that was not published because producing it failed; `what` says what
    /// failed.
    pub fn failed_capture(&self, what: &'static str) {
        if self.bump(FaultKind::FailedCapture) {
            let _ = self.first_failure.set(what);
        }
    }

    /// The counts so far.
    pub fn counts(&self) -> FaultCounts {
        let n = |k: FaultKind| self.counts[k as usize].load(Ordering::Relaxed);
        FaultCounts {
            dropped_frames: n(FaultKind::DroppedFrame),
            refused_inputs: n(FaultKind::RefusedInput),
            failed_captures: n(FaultKind::FailedCapture),
        }
    }

    /// A sentence about the first fault of `kind`, for a person; `None` before there is one
    /// (or while the loop thread is still recording it).
    pub fn describe_first(&self, kind: FaultKind) -> Option<String> {
        let field = kind.field();
        match kind {
            FaultKind::DroppedFrame => self.first_drop.get().map(|e| {
                format!(
                    "dropped an input frame: {e}; later ones are dropped and counted \
                     ({field} in the health frame), not logged"
                )
            }),
            FaultKind::RefusedInput => self.first_refusal.get().map(|what| {
                format!("refused an input: {what}; later ones are counted ({field}), not logged")
            }),
            FaultKind::FailedCapture => self.first_failure.get().map(|what| {
                format!(
                    "a frame was not published: {what}; later ones are counted ({field}), \
                     not logged"
                )
            }),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn each_kind_is_counted_and_its_first_fault_described() {
        let f = Faults::default();
        assert_eq!(f.counts(), FaultCounts::default());
        assert!(
            FaultKind::ALL
                .iter()
                .all(|&k| f.describe_first(k).is_none())
        );
        let e = HeaderError::SchemaMismatch {
            frame: "bica.PerceptFrame",
            expected: 2,
            found: 1,
        };
        f.dropped_frame(&e);
        f.dropped_frame(&HeaderError::SchemaMismatch {
            frame: "bica.PerceptFrame",
            expected: 2,
            found: 77,
        });
        f.refused_input("a NaN");
        f.failed_capture("the device");
        f.failed_capture("the device again");
        assert_eq!(
            f.counts(),
            FaultCounts {
                dropped_frames: 2,
                refused_inputs: 1,
                failed_captures: 2
            }
        );
        let drop = f.describe_first(FaultKind::DroppedFrame).unwrap();
        assert!(
            drop.contains("schema 1") && drop.contains("bica.PerceptFrame"),
            "{drop}"
        );
        assert!(!drop.contains("77"), "the first drop is kept: {drop}");
        let fail = f.describe_first(FaultKind::FailedCapture).unwrap();
        assert!(fail.contains("the device;"), "{fail}");
    }
}
