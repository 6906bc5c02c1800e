//! `bica study` end to end on a tiny study (one child, one trial a game, both conditions): the
//! history, the report and the agreement are written, private to their owner; a second run
//! into the same directory is refused rather than mixed with the first; bad settings are
//! refused by name before anything is written.

use std::os::unix::fs::PermissionsExt;
use std::process::Command;

use bica_history::History;

const BICA: &str = env!("CARGO_BIN_EXE_bica");

fn study(out: &std::path::Path, extra: &[&str]) -> std::process::Output {
    Command::new(BICA)
        .args(["study", "--normal", "1", "--adhd", "0", "--trials", "1"])
        .arg("--out")
        .arg(out)
        .args(extra)
        .output()
        .unwrap()
}

#[test]
fn a_tiny_study_writes_its_history_report_and_agreement() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("study");
    let o = study(&out, &["--seed", "9"]);
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(o.status.success(), "{err}");
    // a line as each session ends, and the summary
    assert_eq!(
        err.matches("study 1/2").count() + err.matches("study 2/2").count(),
        2,
        "{err}"
    );
    assert!(err.contains("trials scored as they were"), "{err}");
    let mode = |p: &std::path::Path| std::fs::metadata(p).unwrap().permissions().mode() & 0o777;
    assert_eq!(mode(&out), 0o700);
    for f in ["study.db", "report.md", "agreement.md"] {
        let p = out.join(f);
        assert!(p.exists(), "{f} missing");
        assert_eq!(mode(&p) & 0o077, 0, "{f} readable by others");
    }
    let history = History::open(&out.join("study.db")).unwrap();
    let sessions = history.all_sessions().unwrap();
    assert_eq!(sessions.len(), 2);
    let rows = history.rows(None).unwrap();
    assert_eq!(rows.len(), 8);
    let askers: Vec<&str> = sessions
        .iter()
        .map(|s| {
            rows.iter()
                .find(|r| r.session == s.id)
                .map_or("", |r| r.asker.as_str())
        })
        .collect();
    assert_eq!(askers, ["teacher", "robot"]);
    let report = std::fs::read_to_string(out.join("report.md")).unwrap();
    assert!(report.contains("2 sessions"), "{report}");
    // the limbic system's pictures, linked from the report, private, decodable PNGs
    for f in [
        "emotion-plane.png",
        "reward-amygdala.png",
        "performance-memory.png",
        "basal-ganglia.png",
    ] {
        assert!(report.contains(&format!("]({f})")), "{f} not in the report");
        let p = out.join(f);
        assert_eq!(mode(&p) & 0o077, 0, "{f} readable by others");
        let bytes = std::fs::read(&p).unwrap();
        assert_eq!(&bytes[1..4], b"PNG", "{f}");
        assert!(
            bytes.len() > 10_000,
            "{f}: {} bytes, a blank picture?",
            bytes.len()
        );
    }
    let agreement = std::fs::read_to_string(out.join("agreement.md")).unwrap();
    assert!(agreement.contains("A simulation"), "{agreement}");
    assert!(
        agreement.contains("| normal | peek-a-boo | 1 |"),
        "{agreement}"
    );

    // again into the same directory: refused, the first study untouched
    let o = study(&out, &[]);
    assert!(!o.status.success());
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(err.contains("study.db exists"), "{err}");
    assert_eq!(
        History::open(&out.join("study.db"))
            .unwrap()
            .rows(None)
            .unwrap()
            .len(),
        8
    );
}

#[test]
fn bad_settings_are_refused_by_name_before_anything_is_written() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("none");
    let o = Command::new(BICA)
        .args(["study", "--normal", "0", "--adhd", "0", "--out"])
        .arg(&out)
        .output()
        .unwrap();
    assert!(!o.status.success());
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(err.contains("a study of 1 to 200 children, not 0"), "{err}");
    assert!(
        !out.exists(),
        "an output directory made for a refused study"
    );
    let o = Command::new(BICA)
        .args(["study", "--trials", "0", "--out"])
        .arg(&out)
        .output()
        .unwrap();
    assert!(!o.status.success());
    assert!(String::from_utf8_lossy(&o.stderr).contains("--trials"));
}
