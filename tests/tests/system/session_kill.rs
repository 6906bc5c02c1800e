//! `kill -9` of the scenario daemon mid-session, through real processes under `bica run`: the
//! trials recorded before it stay as they were, the supervisor restarts the daemon, and the
//! new daemon continues the same session at the trial that was in progress (asked anew, above
//! every request number used), plays it to its end and closes it: one session, every trial
//! once, the database whole.

use std::time::Duration;

use bica_history::History;
use bica_shm_types::ScenarioState;
use bica_shm_types::scenario::Phase;
use bica_tests::session::{Follow, config, describe, short_plan};
use bica_tests::{System, daemon_in, running, signal};

const START: Duration = Duration::from_secs(120);
const SESSION: Duration = Duration::from_secs(360);

#[test]
fn a_scenario_daemon_killed_mid_session_loses_only_its_trial_in_progress_and_continues() {
    let dir = tempfile::Builder::new()
        .prefix("bica-test-session-kill-plan-")
        .tempdir()
        .unwrap();
    let plan = short_plan(dir.path(), &["stand-up-sit-down", "learn-our-body"], 2);
    let sys = System::new("session-kill", &config(&plan, ""));
    let ipc = sys.ipc("test");
    let mut follow = Follow {
        states: sys.subscriber::<ScenarioState>(&ipc, "scenario_state"),
        last: None,
    };
    let mut sup = sys.supervisor();
    let status = sup.wait_json("every daemon running", START, |v| {
        v["event"] == "status"
            && ["world", "perception", "limbic", "motor", "scenario"]
                .iter()
                .all(|d| running(v, d))
    });
    let pid = daemon_in(&status, "scenario").unwrap()["pid"]
        .as_i64()
        .unwrap() as i32;

    // the third trial asked, the first two recorded
    let at_kill = follow.until("two trials recorded, the third asked", SESSION, |s| {
        s.recorded == 2 && s.phase == Phase::Waiting as u32
    });
    let path = sys.dir.join("state/bica/history.db");
    let before = {
        let h = History::open(&path).unwrap();
        let s = h.open_sessions().unwrap();
        assert_eq!(s.len(), 1, "{s:?}");
        assert_eq!(s[0].id as u64, at_kill.session);
        h.trials(s[0].games[0]).unwrap()
    };
    assert_eq!(before.len(), 2, "{before:?}");
    signal(pid, libc::SIGKILL);

    let restarted = sup.wait_json("the scenario daemon restarted", START, |v| {
        v["event"] == "status"
            && running(v, "scenario")
            && daemon_in(v, "scenario").unwrap()["restarts"].as_u64() >= Some(1)
    });
    let new_pid = daemon_in(&restarted, "scenario").unwrap()["pid"].as_i64();
    assert_ne!(new_pid, Some(i64::from(pid)));

    // the same session, continued at the trial in progress, to its end
    let resumed = follow.until("the new daemon's state", START, |s| {
        s.request > at_kill.request
    });
    assert_eq!(resumed.session, at_kill.session, "{}", describe(resumed));
    let done = follow.until("the session played to its end", SESSION, |s| {
        s.phase == Phase::Done as u32 && s.backlog == 0
    });
    eprintln!(
        "at the kill: {}\nat the end: {}",
        describe(at_kill),
        describe(done)
    );
    assert_eq!(done.session, at_kill.session);
    // the score counts the recorded trials of the first daemon too
    assert_eq!(
        done.correct + done.incorrect + done.timeouts,
        4,
        "{}",
        describe(done)
    );

    sup.signal(libc::SIGTERM);
    assert!(
        sup.wait_exit(Duration::from_secs(30)).success(),
        "{}",
        sup.transcript()
    );
    let h = History::open(&path).unwrap();
    assert_eq!(h.integrity().unwrap(), "ok");
    let sessions = h.all_sessions().unwrap();
    assert_eq!(sessions.len(), 1, "{sessions:?}");
    assert_eq!(sessions[0].state, "closed");
    let first = h.trials(sessions[0].games[0]).unwrap();
    let second = h.trials(sessions[0].games[1]).unwrap();
    // what was recorded before the kill is there unchanged
    assert_eq!(first, before);
    // the trial in progress was asked anew, above every number used before
    assert_eq!(second.len(), 2, "{second:?}");
    assert_eq!(
        second.iter().map(|(t, _)| t.ordinal).collect::<Vec<_>>(),
        [0, 1]
    );
    assert!(second[0].0.request > at_kill.request, "{second:?}");
    assert!(second.iter().all(|(_, l)| l.is_some()), "{second:?}");
}
