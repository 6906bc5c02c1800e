//! The whole study: every session played (on a pool of threads, each session on one), then
//! written into the interaction history in the cohort's order, as the scenario daemon's
//! writer would have written them.

use std::sync::Mutex;
use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};
use std::time::Instant;

use bica_history::{History, HistoryError};
use bica_limbic::system::LimbicParams;
use bica_perception::gestures::model::PeopleModels;
use bica_perception::temporal::models::Models;
use bica_scenario::record::{self, Record};
use bica_scenario::resume::session_start;
use bica_scenario::trial::Scored;

use crate::cohort::{CohortError, SessionSpec, StudySettings, sessions};
use crate::simulate::{Played, SimulateError, simulate};

/// Why the study stopped.
#[derive(Debug, thiserror::Error)]
pub enum StudyError {
    /// The settings.
    #[error(transparent)]
    Cohort(#[from] CohortError),
    /// A session.
    #[error(transparent)]
    Simulate(#[from] SimulateError),
    /// The history.
    #[error("writing the study into the history: {0}")]
    History(#[from] HistoryError),
    /// The threads.
    #[error("the study's threads: {0}")]
    Threads(String),
    /// Its user stopped it.
    #[error("stopped after {done} of {of} sessions")]
    Stopped {
        /// Sessions played.
        done: usize,
        /// Sessions planned.
        of: usize,
    },
}

/// How the study runs.
pub struct Runner<'a> {
    /// What is played.
    pub settings: StudySettings,
    /// Sessions played at once.
    pub threads: usize,
    /// The object networks.
    pub models: &'a Models,
    /// The gesture and face networks.
    pub people: &'a PeopleModels,
    /// The limbic model's parameters.
    pub params: &'a LimbicParams,
    /// Set to stop the study at the next simulated second.
    pub stop: &'a AtomicBool,
}

/// A progress line for a session played: `done` of `of`.
fn line(p: &Played, done: usize, of: usize, wall_s: f64) -> String {
    let (mut correct, mut true_correct) = (0, 0);
    for (t, truth) in p.trials() {
        correct += u32::from(matches!(t.scored, Scored::Correct(_)));
        true_correct += u32::from(truth.correct);
    }
    format!(
        "study {done}/{of}: {} commanded by the {}: {} trials, {correct} achieved as measured, \
         {true_correct} truly; {:.0} s simulated, {} frames in {wall_s:.0} s",
        p.spec.child.participant,
        p.spec.asker.name(),
        p.truth.len(),
        p.sim_ns as f64 / 1e9,
        p.frames,
    )
}

impl Runner<'_> {
    /// Plays every session; `progress` hears a line as each ends.
    pub fn play(&self, progress: &(dyn Fn(&str) + Sync)) -> Result<Vec<Played>, StudyError> {
        let specs = sessions(&self.settings)?;
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(self.threads.clamp(1, specs.len()))
            .thread_name(|i| format!("study-{i}"))
            .build()
            .map_err(|e| StudyError::Threads(e.to_string()))?;
        let next = AtomicUsize::new(0);
        let done = AtomicUsize::new(0);
        let results: Mutex<Vec<(usize, Result<Played, SimulateError>)>> =
            Mutex::new(Vec::with_capacity(specs.len()));
        let stop = || self.stop.load(Ordering::Relaxed);
        // each pool thread takes the next session; the renderer's own joins run on the pool
        pool.broadcast(|_| {
            while let Some((i, spec)) = {
                let i = next.fetch_add(1, Ordering::Relaxed);
                specs.get(i).map(|s| (i, s))
            } {
                if stop() {
                    return;
                }
                let started = Instant::now();
                let r = simulate(spec, self.models, self.people, self.params, &stop);
                if let Ok(p) = &r
                    && !stop()
                {
                    let n = done.fetch_add(1, Ordering::Relaxed) + 1;
                    progress(&line(p, n, specs.len(), started.elapsed().as_secs_f64()));
                }
                if let Ok(mut v) = results.lock() {
                    v.push((i, r));
                }
            }
        });
        if stop() {
            return Err(StudyError::Stopped {
                done: done.load(Ordering::Relaxed),
                of: specs.len(),
            });
        }
        let mut results = results
            .into_inner()
            .map_err(|_| StudyError::Threads("a session's thread panicked".into()))?;
        if results.len() != specs.len() {
            return Err(StudyError::Threads(format!(
                "{} of {} sessions came back",
                results.len(),
                specs.len()
            )));
        }
        results.sort_by_key(|(i, _)| *i);
        results.into_iter().map(|(_, r)| Ok(r?)).collect()
    }
}

/// Writes the sessions played into `history`, each in the transactions the scenario daemon's
/// writer uses; returns their sessions' ids.
pub fn write(history: &mut History, played: &[Played]) -> Result<Vec<i64>, StudyError> {
    let mut ids = Vec::with_capacity(played.len());
    for p in played {
        let (session, games) = history.begin_session(&session_start(&p.spec.plan, 0))?;
        for r in &p.records {
            let r = match *r {
                Record::Asked { request, .. } => Record::Asked { session, request },
                Record::Trial(t) => Record::Trial(bica_scenario::record::TrialRecord {
                    game: games.get(t.game_index as usize).copied().unwrap_or(0),
                    ..t
                }),
                Record::End {
                    abandoned,
                    ended_ns,
                    ..
                } => Record::End {
                    session,
                    abandoned,
                    ended_ns,
                },
            };
            record::write(history, &r)?;
        }
        ids.push(session);
    }
    Ok(ids)
}

/// The plan of a session, for a caller that lists them.
pub fn specs(settings: &StudySettings) -> Result<Vec<SessionSpec>, StudyError> {
    Ok(sessions(settings)?)
}
