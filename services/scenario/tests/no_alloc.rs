//! What the scenario daemon's loop does never allocates: the session's course through a whole
//! plan (demonstrations, requests, answers read from percepts, scores, time-outs, the limbic
//! system's reactions, the robot's words) and handing its trials to the history's writer (a
//! counting global allocator; the writer thread's own allocations are its own). Being an
//! integration test, this also has `cargo test` build the `bica-scenario` binary that the
//! system tests start.

use bica_alloc_count::allocations;
use bica_history::History;
use bica_scenario::course::{Course, LimbicView, Outputs};
use bica_scenario::plan::Plan;
use bica_scenario::record::{LimbicRecord, Record, Recorder};
use bica_scenario::session::{Ask, Runner};
use bica_shm_types::scenario::Say;
use bica_shm_types::{PerceptFrame, ScenarioState};
use bytemuck::Zeroable;

#[global_allocator]
static ALLOC: bica_alloc_count::Counting = bica_alloc_count::Counting;

const MS: u64 = 1_000_000;

/// The outputs: words and demonstrations counted, the latest request kept, records to the
/// writer.
struct Counted {
    recorder: Recorder,
    words: u32,
    shown: Option<u32>,
    asked: Option<(Ask, u64)>,
}

impl Outputs for Counted {
    type Error = std::convert::Infallible;
    fn say(&mut self, _: Say, _: u32, _: &'static str, _: u64) -> Result<(), Self::Error> {
        self.words += 1;
        Ok(())
    }
    fn demonstrate(&mut self, ask: &Ask, _: u64) -> Result<(), Self::Error> {
        self.shown = Some(ask.request);
        Ok(())
    }
    fn request(&mut self, ask: &Ask, now: u64) -> Result<(), Self::Error> {
        self.asked = Some((*ask, now));
        Ok(())
    }
    fn record(&mut self, r: Record) -> Result<(), Record> {
        self.recorder.push(r)
    }
    fn refused(&mut self) {}
}

#[test]
fn a_whole_session_on_the_loop_does_not_allocate() {
    let dir = tempfile::tempdir().unwrap();
    let mut history = History::open(&dir.path().join("h.db")).unwrap();
    let plan = Plan::embedded();
    let opened = bica_scenario::resume::open(
        &mut history,
        &plan,
        bica_scenario::resume::OnOpen::Continue,
        0,
        0,
    )
    .unwrap();
    let mut out = Counted {
        recorder: Recorder::start(history).unwrap(),
        words: 0,
        shown: None,
        asked: None,
    };
    let runner = Runner::new(plan.clone(), opened.first_request, 0);
    let mut course = Course::new(runner, opened.session, opened.games.clone(), [0; 3]);
    let mut percept = PerceptFrame::zeroed();
    let mut state = ScenarioState::zeroed();
    let (mut now, mut answers, mut limbic_tick) = (0u64, 0u32, 0u64);
    let mut snapshot = LimbicRecord {
        arousal: 0.5,
        valence: 0.5,
        emotion: 1,
        rew_am: 0.0,
        performance: 0.0,
        epi_resp: 0.0,
        cost_j: 0.0,
        bg_state: 1,
        action_set: 1,
        gesture: 1,
        rew_bg: 0.0,
    };
    let n = allocations(|| {
        // 10 ms ticks; every demonstration is over at once; every third request times out,
        // the others are answered (right, then wrong) 2 s after they are asked; the limbic
        // system takes each answer as an event and chooses 100 ms later
        let mut chose_at = None;
        for _ in 0..1_000_000 {
            if course.ended() {
                break;
            }
            now += 10 * MS;
            limbic_tick += 10;
            if let Some(r) = out.shown.take() {
                course.see_motor(r, r, false);
            }
            if let Some((a, at)) = out.asked
                && now - at >= 2_000 * MS
                && a.request % 3 != 0
            {
                answers += 1;
                percept.answer = answers;
                percept.answer_request = a.request;
                percept.answer_asked = a.gesture.id();
                percept.answer_gesture = if answers % 2 == 0 {
                    a.gesture.id()
                } else {
                    bica_shm_types::task::Gesture::Idle.id()
                };
                percept.response_time_s = 2.0;
                percept.gesture_error = 10.0;
                out.asked = None;
                snapshot.performance = answers as f32 / 100.0;
                chose_at = Some(limbic_tick + 100);
            }
            if let Some(at) = chose_at
                && limbic_tick >= at
            {
                course.see_action(at);
                chose_at = None;
            }
            course.see_percept(&percept);
            course.see_limbic(LimbicView {
                tick: limbic_tick,
                events: u64::from(answers),
                snapshot,
            });
            let Ok(()) = course.tick(now, &mut out);
            course.fill_state(&mut state, out.recorder.recorded(), out.recorder.backlog());
        }
    });
    assert_eq!(
        n,
        0,
        "allocations in a session's {} trials",
        course.trials_done()
    );
    assert!(course.ended(), "the session did not end");
    assert_eq!(course.trials_done(), plan.trials());
    assert_eq!(state.trials_done, plan.trials());
    // a prompt a trial, a game's introduction, feedback a trial, the farewell
    assert_eq!(out.words, 2 * plan.trials() + plan.games.len() as u32 + 1);
    out.recorder.finish();
    assert_eq!(out.recorder.recorded(), u64::from(plan.trials()));
    // in the history: the session closed, every trial with its reaction
    let history = History::open(&dir.path().join("h.db")).unwrap();
    let sessions = history.all_sessions().unwrap();
    assert_eq!(sessions.len(), 1);
    assert_eq!(sessions[0].state, "closed");
    let rows = history.rows(None).unwrap();
    assert_eq!(rows.len(), plan.trials() as usize);
    // the answered ones with the reaction; those no answer came to waited for one in vain
    for r in &rows {
        let answered = r.trial.request % 3 != 0;
        assert_eq!(r.limbic.is_some(), answered, "{r:?}");
    }
    assert_eq!(state.without_limbic, plan.trials() - answers);
}
