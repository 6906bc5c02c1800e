//! `bica report` on a small fixed history: the tables carry the figures worked out by hand,
//! the report is private to its owner, and bad requests are refused by name. The statistics
//! themselves are checked against hand-computed values in `bica-report`'s unit tests.

use std::os::unix::fs::PermissionsExt;
use std::path::Path;
use std::process::Command;

use bica_history::{GameStart, History, Outcome, SessionStart, Trial};

const BICA: &str = env!("CARGO_BIN_EXE_bica");

fn trial(ordinal: u32, rt: Option<f64>, outcome: Outcome) -> Trial {
    Trial {
        ordinal,
        request: 100 + ordinal,
        asked: "hide-face".into(),
        requested_ns: 1,
        shown: Some(true),
        response_s: rt,
        recognised: rt.map(|_| "hide-face".into()),
        gesture_error: rt.map(|_| 3.0),
        tf: outcome == Outcome::Correct,
        outcome,
    }
}

/// A session of `participant` asked by `asker`: peek-a-boo with the given trials.
fn session(h: &mut History, participant: &str, group: &str, asker: &str, trials: &[Trial]) {
    let (_, games) = h
        .begin_session(&SessionStart {
            participant: participant.into(),
            group: group.into(),
            asker: asker.into(),
            plan: String::new(),
            started_ns: 1,
            games: vec![GameStart {
                game: "peek-a-boo".into(),
                role: "demonstrator".into(),
                trials: trials.len() as u32,
                timeout_ms: 8000,
            }],
        })
        .unwrap();
    for t in trials {
        h.record_trial(games[0], t, None).unwrap();
    }
}

fn report(args: &[&str]) -> (bool, String) {
    let out = Command::new(BICA)
        .arg("report")
        .args(args)
        .output()
        .unwrap();
    let text = format!(
        "{}{}",
        String::from_utf8_lossy(&out.stdout),
        String::from_utf8_lossy(&out.stderr)
    );
    (out.status.success(), text)
}

#[test]
fn bica_report_writes_the_tables_of_a_fixed_history_privately() {
    let dir = tempfile::Builder::new()
        .prefix("bica-cli-report-")
        .tempdir()
        .unwrap();
    let db = dir.path().join("history.db");
    let mut h = History::open(&db).unwrap();
    // a normal child: right in 2 s and 4 s, a time-out, a wrong gesture (its 1 s is not a
    // response to the request); a child with ADHD: one right in 5 s of two
    session(
        &mut h,
        "kid-1",
        "normal",
        "robot",
        &[
            trial(0, Some(2.0), Outcome::Correct),
            trial(1, Some(4.0), Outcome::Correct),
            trial(2, None, Outcome::Timeout),
            trial(3, Some(1.0), Outcome::Incorrect),
        ],
    );
    session(
        &mut h,
        "kid-2",
        "adhd",
        "robot",
        &[
            trial(0, Some(5.0), Outcome::Correct),
            trial(1, None, Outcome::Timeout),
        ],
    );
    drop(h);
    let out = dir.path().join("out");
    let (ok, text) = report(&[
        "--history",
        db.to_str().unwrap(),
        "--all",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert!(ok, "{text}");
    let file = out.join("report.md");
    let md = std::fs::read_to_string(&file).unwrap();
    // normal: 2 of 4, (2 + 4) / 2 = 3 s, rate 2 / 6; ADHD: 1 of 2, 5 s, rate 1 / 5
    assert!(
        md.contains("| peek-a-boo | 0.50 (2/4) · 3.00 s | 0.50 (1/2) · 5.00 s |"),
        "{md}"
    );
    assert!(
        md.contains("| robot | peek-a-boo | 0.333 | 0.200 |"),
        "{md}"
    );
    // the thesis's per-group rate: normal 2 achieved by one child over 3 s, ADHD 1 over 5 s
    assert!(md.contains("| robot | 0.67 | 0.20 |"), "{md}");
    assert!(md.contains("6 trials of 2 session(s)"), "{md}");
    // one game: no ANOVA across games, and no teacher condition to pair with; said so
    assert!(md.contains("ANOVA") && md.contains("not computed"), "{md}");
    let mode = |p: &Path| std::fs::metadata(p).unwrap().permissions().mode() & 0o777;
    assert_eq!((mode(&file), mode(&out)), (0o600, 0o700));

    // the latest session by default; an unknown one and a missing history are refused
    let (ok, text) = report(&[
        "--history",
        db.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
    ]);
    assert!(ok, "{text}");
    let md = std::fs::read_to_string(&file).unwrap();
    assert!(
        md.contains("session 2") && md.contains("2 trials of 1 session(s)"),
        "{md}"
    );
    let (ok, text) = report(&["--history", db.to_str().unwrap(), "--session", "9"]);
    assert!(
        !ok && text.contains("no session 9") && text.contains("sessions 1 to 2"),
        "{text}"
    );
    let missing = dir.path().join("none.db");
    let (ok, text) = report(&["--history", missing.to_str().unwrap()]);
    assert!(!ok && text.contains("no interaction history"), "{text}");
    assert!(!missing.exists(), "a report never creates a history");
}

#[test]
fn bica_run_refuses_a_bad_session_plan_before_starting_anything() {
    let dir = tempfile::Builder::new()
        .prefix("bica-cli-plan-")
        .tempdir()
        .unwrap();
    let plan = dir.path().join("plan.toml");
    std::fs::write(&plan, "[[games]]\ngame = \"hopscotch\"\n").unwrap();
    let out = Command::new(BICA)
        .args(["run", "--session", plan.to_str().unwrap()])
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(1), "{err}");
    assert!(
        err.contains("games[0].game") && err.contains("hopscotch"),
        "{err}"
    );
}
