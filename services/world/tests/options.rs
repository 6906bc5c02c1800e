//! The daemon refuses bad options of its own with an error that names them, before it serves
//! anything. (Being an integration test, this also has cargo build the `bica-world` binary for
//! the workspace's system tests.)

use std::process::Command;

fn world(args: &[&str]) -> (bool, String) {
    let dir = tempfile::tempdir().unwrap();
    let config = dir.path().join("config.toml");
    // a system of its own: its own names and its own private root
    std::fs::write(
        &config,
        format!(
            "[ipc]\nprefix = \"wopt{}_\"\nroot = \"{}/ipc/\"\n",
            std::process::id(),
            dir.path().display()
        ),
    )
    .unwrap();
    let out = Command::new(env!("CARGO_BIN_EXE_bica-world"))
        .arg("--config")
        .arg(&config)
        .arg("--")
        .args(args)
        .output()
        .unwrap();
    (
        out.status.success(),
        String::from_utf8_lossy(&out.stderr).into_owned(),
    )
}

#[test]
fn a_missing_scene_file_or_a_bad_pose_is_refused_by_name() {
    let (ok, err) = world(&["--scene", "/nonexistent/scene.toml"]);
    assert!(!ok);
    assert!(err.contains("/nonexistent/scene.toml"), "{err}");
    let (ok, err) = world(&["--pose", "1,2,3"]);
    assert!(!ok);
    assert!(
        err.contains("--pose") && err.contains("3 positions for 18 servos"),
        "{err}"
    );
    let (ok, err) = world(&["--render-threads", "0"]);
    assert!(!ok);
    assert!(err.contains("--render-threads"), "{err}");
}
