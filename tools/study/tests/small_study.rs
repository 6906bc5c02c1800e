//! A small study through the whole chain (the world's children, perception's person stages, the
//! limbic system, the scenario's course), written into a real SQLite history: every session and
//! trial is there with its limbic snapshot, and what perception and the scenario measured agrees
//! with what the children did (the truth frames), trial by trial and pooled over the games.

use std::sync::atomic::AtomicBool;

use bica_history::History;
use bica_shm_types::task::Asker;
use bica_study::agreement::{WITHIN, agreement};
use bica_study::cohort::StudySettings;
use bica_study::study::{Runner, write};

#[test]
fn a_small_study_measures_what_the_children_did() {
    let models = bica_perception::temporal::models::Models::embedded().unwrap();
    let people = bica_perception::gestures::model::PeopleModels::embedded().unwrap();
    let params = bica_limbic::system::LimbicParams::default();
    let stop = AtomicBool::new(false);
    let settings = StudySettings {
        normal: 1,
        adhd: 1,
        trials: 3,
        seed: 40,
    };
    let runner = Runner {
        settings,
        threads: 2,
        models: &models,
        people: &people,
        params: &params,
        stop: &stop,
    };
    let lines = std::sync::Mutex::new(Vec::new());
    let played = runner
        .play(&|l| lines.lock().unwrap().push(l.to_owned()))
        .unwrap();
    assert_eq!(played.len(), 4);
    assert_eq!(lines.lock().unwrap().len(), 4, "a progress line a session");

    // the history: four sessions closed, every trial with its outcome and limbic snapshot
    let dir = tempfile::tempdir().unwrap();
    let mut history = History::open(&dir.path().join("study.db")).unwrap();
    let ids = write(&mut history, &played).unwrap();
    assert_eq!(ids.len(), 4);
    let sessions = history.all_sessions().unwrap();
    assert!(sessions.iter().all(|s| s.state == "closed"), "{sessions:?}");
    let rows = history.rows(Some(&ids)).unwrap();
    assert_eq!(rows.len(), 4 * 4 * 3);
    assert!(
        rows.iter().all(|r| r.limbic.is_some()),
        "a trial without its reaction"
    );
    let teacher = rows.iter().filter(|r| r.asker == "teacher").count();
    assert_eq!(teacher, 24);
    // the robot demonstrated its games, except stand-up sit-down; the teacher's trials never
    for r in &rows {
        let shown = r.asker == "robot" && r.game != "stand-up-sit-down";
        assert_eq!(r.trial.shown.is_some(), shown, "{r:?}");
        if shown {
            assert_eq!(
                r.trial.shown,
                Some(true),
                "a demonstration not played: {r:?}"
            );
        }
    }
    assert!(
        played
            .iter()
            .all(|p| p.refused == 0 && p.robot_dropped == 0)
    );

    // measured against true
    let a = agreement(&played);
    assert_eq!(a.trials, 48);
    assert!(
        a.outcomes_right >= 44,
        "{} of 48 trials scored as they were",
        a.outcomes_right
    );
    let (bias, mean_abs, _) = a.rt_error().unwrap();
    assert!(
        a.rt_errors.len() >= 12,
        "{} achieved trials",
        a.rt_errors.len()
    );
    assert!(
        bias.abs() < 0.2 && mean_abs < 0.3,
        "RT error {bias} (abs {mean_abs})"
    );
    // pooled over the games (too few trials a cell to judge each): within sampling error
    for asker in [None, Some(Asker::Teacher), Some(Asker::Robot)] {
        let p = a.pooled(asker);
        assert!(
            p.ability_agrees(),
            "{asker:?}: ability beyond {WITHIN} SE: {p:?}"
        );
        assert_eq!(
            p.response_agrees(),
            Some(true),
            "{asker:?}: response time: {p:?}"
        );
    }
    // the report's cells are all there
    assert_eq!(a.cells.len(), 16);
    let md = bica_study::agreement::markdown(&a);
    assert!(md.contains("| **all** |"), "{md}");
    // every trial scored otherwise is listed, with what the child did
    assert_eq!(a.mismatches.len() as u32, a.trials - a.outcomes_right);
    for m in &a.mismatches {
        let row = format!(
            "| {} | {} | {} | {} | {} |",
            m.participant,
            m.asker.name(),
            m.game.name(),
            m.trial,
            m.asked.name()
        );
        assert!(md.contains(&row), "{row} not in\n{md}");
    }
}
