//! `bica-limbic` under the supervisor with real processes: a scripted percept publisher (the
//! fixture standing in for perception) feeds it, action selections come out, `bica limbic watch`
//! shows its state, the loop survives the publisher's death, and a killed limbic daemon comes
//! back with its memories.

use bica_shm_types::{ActionSelection, LimbicState};
use bica_tests::{SOON, System, daemon_in, signal, wait_until};

const CONFIG: &str = "[supervisor]\nstatus_interval_ms = 200\n\
[daemons.kinect]\nenabled = false\n\
[daemons.perception]\nbinary = \"@FIXTURE@\"\nperiod_us = 33333\n\
args = [\"--percepts\", \"--answer-every-ms\", \"400\"]\n\
[daemons.limbic]\nafter = [\"perception\"]\nargs = [\"--save-every-s\", \"1\"]\n";

fn pid_in(status: &serde_json::Value, name: &str) -> Option<i32> {
    daemon_in(status, name)
        .filter(|d| d["state"] == "running")
        .and_then(|d| d["pid"].as_i64())
        .map(|p| p as i32)
}

fn restarts_in(status: &serde_json::Value, name: &str) -> u64 {
    daemon_in(status, name).map_or(0, |d| d["restarts"].as_u64().unwrap_or(0))
}

#[test]
fn the_limbic_daemon_chooses_actions_survives_its_input_and_keeps_its_memories() {
    let sys = System::new("limbic", CONFIG);
    let memory = sys.dir.join("state/bica/limbic.mem");
    let ipc = sys.ipc("test");
    let mut states = ipc
        .subscriber::<LimbicState>(sys.config.stream("limbic_state").unwrap())
        .unwrap();
    let mut actions = ipc
        .subscriber::<ActionSelection>(sys.config.stream("action_selection").unwrap())
        .unwrap();
    let mut sup = sys.supervisor();
    let status = sup.wait_json("both running", SOON, |v| {
        v["event"] == "status" && pid_in(v, "limbic").is_some() && pid_in(v, "perception").is_some()
    });
    let (limbic, perception) = (
        pid_in(&status, "limbic").unwrap(),
        pid_in(&status, "perception").unwrap(),
    );

    // answers come in, choices come out; fast accurate answers earn a1 in state 1 by and by
    let mut chosen = Vec::new();
    wait_until("five action selections", SOON, || {
        while let Some(a) = actions.receive().unwrap() {
            chosen.push(*a.payload());
        }
        chosen.len() >= 5
    });
    assert!(chosen.iter().all(|a| (1..=4).contains(&a.action_set)));
    assert!(chosen.windows(2).all(|w| w[1].tick > w[0].tick));
    let mut last = None;
    wait_until("a limbic state with events", SOON, || {
        if let Some(s) = states.latest().unwrap() {
            last = Some(*s.payload());
        }
        last.is_some_and(|s| s.events >= 5 && s.percept_age_ms >= 0.0)
    });
    let before = last.unwrap();
    assert!(before.performance > 0.0, "{before:?}");
    assert!(before.reward_amygdala > 1.0, "{before:?}");

    // `bica limbic watch` shows it: a line of state and the amygdala's peak drawn
    let out = sys
        .bica(&[
            "limbic",
            "watch",
            "--count",
            "1",
            "--interval-ms",
            "100",
            "--map",
        ])
        .output()
        .unwrap();
    let text = String::from_utf8_lossy(&out.stdout);
    assert!(
        out.status.success(),
        "{text}{}",
        String::from_utf8_lossy(&out.stderr)
    );
    assert!(text.contains("events") && text.contains("rew_am"), "{text}");
    assert!(
        text.contains('@') || text.contains('%'),
        "no peak drawn:\n{text}"
    );

    // the percept publisher stalls (stopped, so that nobody restarts it yet): the loop goes
    // on ticking and the state reports the input ageing; then it dies, and still the loop goes on
    signal(perception, libc::SIGSTOP);
    let mut stale = None;
    wait_until("ticks going on with a stale input", SOON, || {
        if let Some(s) = states.latest().unwrap() {
            let s = *s.payload();
            if s.tick > before.tick + 200 && s.percept_age_ms > 300.0 {
                stale = Some(s);
            }
        }
        stale.is_some()
    });
    signal(perception, libc::SIGKILL);
    let after_kill = stale.unwrap().tick;
    wait_until("ticks going on after the publisher's death", SOON, || {
        states
            .latest()
            .unwrap()
            .is_some_and(|s| s.payload().tick > after_kill + 1000)
    });
    let status = sup.wait_json("a status after the kill", SOON, |v| v["event"] == "status");
    assert_eq!(restarts_in(&status, "limbic"), 0, "{status}");
    assert_eq!(pid_in(&status, "limbic"), Some(limbic), "{status}");

    // the memories reach the file; killed, the daemon is restarted and loads them
    wait_until("the memories saved", SOON, || memory.exists());
    signal(limbic, libc::SIGKILL);
    sup.wait_json("limbic restarted", SOON, |v| {
        v["event"] == "status" && pid_in(v, "limbic").is_some_and(|p| p != limbic)
    });
    wait_until("the restarted daemon says it loaded them", SOON, || {
        sup.wait_json("a status", SOON, |v| v["event"] == "status");
        sup.transcript().contains("memories loaded")
    });
    sup.signal(libc::SIGTERM);
    assert!(sup.wait_exit(SOON).success(), "{}", sup.transcript());
    // and at shutdown they were saved once more, in one piece
    let saved = bica_limbic::memory::load(&memory).unwrap().unwrap();
    assert!(saved.procedural.iter().flatten().any(|&v| v != 0.0));
}

#[test]
fn bica_limbic_compare_plays_one_session_on_both_models_side_by_side() {
    let sys = System::new("limbic-compare", "");
    let png = sys.dir.join("compare.png");
    let mut cmd = sys.bica(&["limbic", "compare", "--per-phase", "3", "--plot"]);
    cmd.arg(&png);
    let mut p = bica_tests::Proc::spawn(cmd);
    assert!(p.wait_exit(SOON * 4).success(), "{}", p.transcript());
    let out = p.transcript();
    let header = out
        .lines()
        .find(|l| l.contains("field") && l.contains("mass"))
        .unwrap_or_else(|| panic!("no model columns:\n{out}"));
    assert!(header.find("field") < header.find("mass"), "{header}");
    // one decision per answer on each model: 3 phases x 3 answers
    let decisions: Vec<&str> = out
        .lines()
        .find(|l| l.contains("decisions"))
        .unwrap_or_else(|| panic!("no decisions row:\n{out}"))
        .split_whitespace()
        .skip(2)
        .collect();
    assert_eq!(decisions, ["9", "9"], "{out}");
    let image = std::fs::read(&png).expect("the plot");
    assert!(image.starts_with(b"\x89PNG"), "not a PNG");

    let mut bad = bica_tests::Proc::spawn(sys.bica(&["limbic", "compare", "--per-phase", "0"]));
    assert!(!bad.wait_exit(SOON).success());
    assert!(
        bad.transcript().contains("--per-phase"),
        "{}",
        bad.transcript()
    );
}
