//! The session's record, written off the loop: the daemon's tick hands each finished trial (a
//! fixed-size [`Record`], no allocation) to a writer thread (SCHED_OTHER, off the loop's CPUs)
//! that turns it into the history's rows and commits it, one transaction a trial.
//!
//! Nothing is lost to a slow or failing disk: a record the writer could not commit is kept and
//! tried again a second later (each failure counted and logged), and a record the queue has no
//! room for stays with the loop, which asks nothing new until it has gone (see
//! [`Recorder::push`]). At shutdown the writer finishes the queue before it returns (it gives
//! up, saying how many records it could not write, only after ten more failed commits).

use std::sync::Arc;
use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};
use std::thread::{JoinHandle, Thread};
use std::time::Duration;

use bica_history::{History, LimbicSnapshot, Outcome, Trial};
use bica_shm_types::task::Gesture;
use crossbeam_queue::ArrayQueue;

use crate::trial::Scored;

/// The name of the writer thread (as `/proc/<pid>/task/*/comm` shows it).
pub const WRITER_THREAD: &str = "scenario-history";
/// Records the queue holds (a trial takes seconds; this is minutes of a stalled disk).
pub const QUEUE: usize = 64;
/// How long the writer waits before trying a failed commit again.
const RETRY: Duration = Duration::from_secs(1);

/// The limbic system's state after a trial's event, as numbers (the frame's).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LimbicRecord {
    /// Arousal A.
    pub arousal: f32,
    /// Valence V.
    pub valence: f32,
    /// The emotion's number (`bica_limbic::emotion::Emotion`).
    pub emotion: u32,
    /// rew_am.
    pub rew_am: f32,
    /// p.
    pub performance: f32,
    /// epi_resp.
    pub epi_resp: f32,
    /// The cost J.
    pub cost_j: f32,
    /// The basal ganglia's state.
    pub bg_state: u32,
    /// Their action set.
    pub action_set: u32,
    /// Their gesture's number (`bica_limbic::equations::Gesture`).
    pub gesture: u32,
    /// rew_bg.
    pub rew_bg: f32,
}

/// One finished trial.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TrialRecord {
    /// The game's row in the history.
    pub game: i64,
    /// The game's place in the plan.
    pub game_index: u32,
    /// The trial's place in its game.
    pub ordinal: u32,
    /// The request's number.
    pub request: u32,
    /// The gesture asked.
    pub asked: Gesture,
    /// When it was asked (monotonic ns).
    pub requested_ns: u64,
    /// Whether the robot showed the gesture first (`None`: not a demonstrated trial).
    pub shown: Option<bool>,
    /// How it ended.
    pub scored: Scored,
    /// The limbic system's state it left, if the limbic daemon reacted in time.
    pub limbic: Option<LimbicRecord>,
}

/// What the loop hands to the writer.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Record {
    /// A request was made (so a restarted daemon numbers its requests above it).
    Asked {
        /// The session's row.
        session: i64,
        /// The request's number.
        request: u32,
    },
    /// A trial.
    Trial(TrialRecord),
    /// The session is over: played to its end, or stopped early (abandoned).
    End {
        /// The session's row.
        session: i64,
        /// Stopped before its end.
        abandoned: bool,
        /// When (monotonic ns).
        ended_ns: u64,
    },
}

/// The history's rows of a trial.
pub fn rows(t: &TrialRecord) -> (Trial, Option<LimbicSnapshot>) {
    let (outcome, answered) = match t.scored {
        Scored::Correct(a) => (Outcome::Correct, Some(a)),
        Scored::Incorrect(a) => (Outcome::Incorrect, Some(a)),
        Scored::Timeout => (Outcome::Timeout, None),
    };
    let trial = Trial {
        ordinal: t.ordinal,
        request: t.request,
        asked: t.asked.name().to_owned(),
        requested_ns: t.requested_ns,
        shown: t.shown,
        response_s: answered.map(|a| f64::from(a.response_s)),
        recognised: answered.map(|a| a.gesture.name().to_owned()),
        gesture_error: answered.map(|a| f64::from(a.error)),
        tf: outcome == Outcome::Correct,
        outcome,
    };
    let limbic = t.limbic.map(|l| LimbicSnapshot {
        arousal: f64::from(l.arousal),
        valence: f64::from(l.valence),
        emotion: bica_limbic::emotion::Emotion::from_number(l.emotion).map_or_else(
            || format!("unknown ({})", l.emotion),
            |e| e.name().to_owned(),
        ),
        rew_am: f64::from(l.rew_am),
        performance: f64::from(l.performance),
        epi_resp: f64::from(l.epi_resp),
        cost_j: f64::from(l.cost_j),
        bg_state: l.bg_state,
        action_set: l.action_set,
        gesture: bica_limbic::equations::Gesture::ALL
            .get(l.gesture as usize)
            .map_or_else(
                || format!("unknown ({})", l.gesture),
                |g| g.name().to_owned(),
            ),
        rew_bg: f64::from(l.rew_bg),
    });
    (trial, limbic)
}

/// Writes one record in its own transaction; the error says why it could not be committed.
pub fn write(history: &mut History, r: &Record) -> Result<(), bica_history::HistoryError> {
    match r {
        Record::Asked { session, request } => history.asked(*session, *request)?,
        Record::Trial(t) => {
            let (trial, limbic) = rows(t);
            history.record_trial(t.game, &trial, limbic.as_ref())?;
        }
        Record::End {
            session,
            abandoned,
            ended_ns,
        } => history.end_session(*session, *abandoned, *ended_ns)?,
    }
    Ok(())
}

/// Counts the writer shares with the loop.
#[derive(Debug, Default)]
struct Counts {
    /// Trial records committed.
    trials: AtomicU64,
    /// Failed commits (each retried).
    failures: AtomicU64,
}

/// The loop's end of the writer.
pub struct Recorder {
    queue: Arc<ArrayQueue<Record>>,
    counts: Arc<Counts>,
    stop: Arc<AtomicBool>,
    wake: Thread,
    writer: Option<JoinHandle<()>>,
    /// Trial records handed over.
    pushed: u64,
}

impl Recorder {
    /// Starts the writer on `history`.
    pub fn start(mut history: History) -> std::io::Result<Self> {
        let queue = Arc::new(ArrayQueue::new(QUEUE));
        let counts = Arc::new(Counts::default());
        let stop = Arc::new(AtomicBool::new(false));
        let writer = {
            let (queue, counts, stop) = (queue.clone(), counts.clone(), stop.clone());
            bica_runtime::daemon::spawn_off_loop(WRITER_THREAD, move || {
                let mut held: Option<Record> = None;
                // failures since the stop: the writer gives up only on a disk that keeps
                // failing after it was asked to finish
                let mut at_stop = 0u32;
                loop {
                    let Some(r) = held.take().or_else(|| queue.pop()) else {
                        if stop.load(Ordering::Acquire) {
                            return;
                        }
                        // woken by each hand-over; the timeout bounds a lost wake-up
                        std::thread::park_timeout(Duration::from_millis(200));
                        continue;
                    };
                    match write(&mut history, &r) {
                        Ok(()) => {
                            if matches!(r, Record::Trial(_)) {
                                counts.trials.fetch_add(1, Ordering::Release);
                            }
                        }
                        Err(e) => {
                            let n = counts.failures.fetch_add(1, Ordering::Relaxed) + 1;
                            if n <= 5 || n.is_multiple_of(100) {
                                tracing::warn!(
                                    failures = n,
                                    "writing the history: {e}; trying again"
                                );
                            }
                            held = Some(r);
                            if stop.load(Ordering::Acquire) {
                                at_stop += 1;
                                if at_stop > 10 {
                                    tracing::error!(
                                        "giving up on the history at shutdown: {e}; {} record(s) \
                                         not written",
                                        1 + queue.len()
                                    );
                                    return;
                                }
                            }
                            std::thread::sleep(RETRY);
                        }
                    }
                }
            })?
        };
        Ok(Self {
            queue,
            counts,
            stop,
            wake: writer.thread().clone(),
            writer: Some(writer),
            pushed: 0,
        })
    }

    /// From the loop: hands `r` over, or gives it back when the queue is full (the loop keeps
    /// it and tries again next tick). Never blocks, never allocates.
    pub fn push(&mut self, r: Record) -> Result<(), Record> {
        let trial = matches!(r, Record::Trial(_));
        self.queue.push(r)?;
        self.pushed += u64::from(trial);
        self.wake.unpark();
        Ok(())
    }

    /// Trial records committed.
    pub fn recorded(&self) -> u64 {
        self.counts.trials.load(Ordering::Acquire)
    }

    /// Trial records handed over and not committed yet.
    pub fn backlog(&self) -> u64 {
        self.pushed.saturating_sub(self.recorded())
    }

    /// Failed commits so far.
    pub fn failures(&self) -> u64 {
        self.counts.failures.load(Ordering::Relaxed)
    }

    /// Writes what is queued and stops the writer (at shutdown, off the loop).
    pub fn finish(&mut self) {
        self.stop.store(true, Ordering::Release);
        self.wake.unpark();
        if let Some(w) = self.writer.take() {
            let _ = w.join();
        }
    }
}

impl Drop for Recorder {
    fn drop(&mut self) {
        self.finish();
    }
}
