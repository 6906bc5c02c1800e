//! `bica-kinect` as a program. (These tests also make `cargo test --workspace` build the binary
//! that the system tests in `tests/` start.)

use std::process::Command;

const EXE: &str = env!("CARGO_BIN_EXE_bica-kinect");

#[test]
fn an_unknown_daemon_name_is_refused_with_the_section_it_looked_for() {
    let out = Command::new(EXE)
        .args(["--name", "no-such-daemon"])
        .output()
        .unwrap();
    assert!(!out.status.success());
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains("[daemons.no-such-daemon]"), "{err}");
}

#[test]
fn help_names_the_options_the_supervisor_passes() {
    let out = Command::new(EXE).arg("--help").output().unwrap();
    assert!(out.status.success());
    let text = String::from_utf8_lossy(&out.stdout);
    assert!(
        text.contains("--config") && text.contains("--name"),
        "{text}"
    );
}
