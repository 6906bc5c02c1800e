//! What the scenario daemon's loop does never allocates: the session's course through a whole
//! plan (demonstrations, requests, answers read from percepts, scores, time-outs) and handing
//! its trials to the history's writer (a counting global allocator; the writer thread's own
//! allocations are its own). Being an integration test, this also has `cargo test` build the
//! `bica-scenario` binary that the system tests start.

use bica_alloc_count::allocations;
use bica_history::History;
use bica_scenario::plan::Plan;
use bica_scenario::record::{Record, Recorder, TrialRecord};
use bica_scenario::session::{Runner, Seen, Step};
use bica_shm_types::PerceptFrame;
use bytemuck::Zeroable;

#[global_allocator]
static ALLOC: bica_alloc_count::Counting = bica_alloc_count::Counting;

const MS: u64 = 1_000_000;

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
    let mut recorder = Recorder::start(history).unwrap();
    let mut runner = Runner::new(plan.clone(), opened.first_request, 0);
    let mut percept = PerceptFrame::zeroed();
    let (mut trials, mut now, mut answers) = (0u32, 0u64, 0u32);
    let n = allocations(|| {
        // 10 ms ticks; every demonstration is over at once; every third request times out,
        // the others are answered (right, then wrong) 2 s after they are asked
        let mut asked_at = None;
        while trials < plan.trials() {
            now += 10 * MS;
            let seen = Seen {
                percept: Some(&percept),
                shown: runner.showing().then_some(true),
                robot_busy: false,
            };
            match runner.tick(now, seen) {
                Step::Ask(a) => asked_at = Some((a, now)),
                Step::Scored { ask, scored, .. } => {
                    trials += 1;
                    let record = TrialRecord {
                        game: opened.games[ask.game_index],
                        game_index: ask.game_index as u32,
                        ordinal: ask.trial,
                        request: ask.request,
                        asked: ask.gesture,
                        requested_ns: now,
                        shown: ask.shown,
                        scored,
                        limbic: None,
                    };
                    recorder
                        .push(Record::Trial(record))
                        .expect("room in the queue");
                }
                Step::Done => break,
                _ => {}
            }
            if let Some((a, at)) = asked_at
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
                asked_at = None;
            }
            // the writer commits as the session goes on
            std::hint::black_box(recorder.recorded());
        }
    });
    assert_eq!(n, 0, "allocations in a session's {trials} trials");
    assert_eq!(trials, plan.trials());
    assert!(runner.done() || matches!(runner.tick(now + 1, Seen::default()), Step::Done));
    recorder.finish();
    assert_eq!(recorder.recorded(), u64::from(trials));
}
