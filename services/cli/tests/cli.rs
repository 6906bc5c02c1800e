//! `bica` as a program: configuration commands and argument checks. (These tests also make
//! `cargo test --workspace` build the binary that the system tests in `tests/` start.)

use std::process::Command;

const BICA: &str = env!("CARGO_BIN_EXE_bica");

fn bica(args: &[&str]) -> std::process::Output {
    Command::new(BICA).args(args).output().unwrap()
}

#[test]
fn config_show_prints_a_config_that_loads_back_to_the_same() {
    let out = bica(&["config", "show"]);
    assert!(out.status.success());
    let shown = String::from_utf8(out.stdout).unwrap();
    let reloaded =
        bica_rt_config::load_str("shown.toml", &shown).expect("the shown config is valid");
    assert_eq!(reloaded, bica_rt_config::load_default().unwrap());
}

#[test]
fn config_show_includes_the_overrides_of_a_file() {
    let dir = std::env::temp_dir().join(format!("bica-cli-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let file = dir.join("over.toml");
    std::fs::write(&file, "[daemons.kinect]\npriority = 47\n").unwrap();
    let out = Command::new(BICA)
        .arg("--config")
        .arg(&file)
        .args(["config", "show"])
        .output()
        .unwrap();
    let shown = String::from_utf8(out.stdout).unwrap();
    let c = bica_rt_config::load_str("shown.toml", &shown).unwrap();
    assert_eq!(c.daemons["kinect"].priority, 47);
    let check = Command::new(BICA)
        .args(["config", "check"])
        .arg(&file)
        .output()
        .unwrap();
    assert!(check.status.success());
    assert!(String::from_utf8_lossy(&check.stdout).ends_with(": ok\n"));
    let _ = std::fs::remove_dir_all(dir);
}

#[test]
fn a_missing_config_file_is_named() {
    let out = bica(&["--config", "/nonexistent/bica.toml", "config", "show"]);
    assert!(!out.status.success());
    assert!(String::from_utf8_lossy(&out.stderr).contains("/nonexistent/bica.toml"));
}

#[test]
fn nonsense_durations_and_bench_options_are_refused() {
    let out = bica(&["run", "--duration", "0"]);
    assert!(!out.status.success());
    assert!(String::from_utf8_lossy(&out.stderr).contains("--duration"));
    let out = bica(&["bench", "ticks", "--cpu", "4096"]);
    assert!(!out.status.success());
    assert!(String::from_utf8_lossy(&out.stderr).contains("--cpu 4096"));
}

#[test]
fn neural_izhikevich_prints_a_trace_with_spikes_and_draws_it() {
    let png = std::env::temp_dir().join(format!("bica-izh-{}.png", std::process::id()));
    let out = Command::new(BICA)
        .args([
            "neural",
            "izhikevich",
            "--type",
            "ch",
            "--ms",
            "300",
            "--plot",
        ])
        .arg(&png)
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let csv = String::from_utf8(out.stdout).unwrap();
    let mut lines = csv.lines();
    assert_eq!(lines.next(), Some("t_ms,v_mv,spike"));
    let rows: Vec<&str> = lines.collect();
    assert_eq!(rows.len(), 300);
    let spikes = rows.iter().filter(|r| r.ends_with(",1")).count();
    assert!(spikes > 5, "a chattering cell bursts: {spikes} spikes");
    assert!(
        std::fs::metadata(&png).unwrap().len() > 1000,
        "the plot is drawn"
    );
    let _ = std::fs::remove_file(png);
}

#[test]
fn neural_field_memory_keeps_its_peak_in_the_printed_snapshots() {
    let out = bica(&[
        "neural",
        "field",
        "--preset",
        "memory",
        "--steps",
        "400",
        "--stimulus-steps",
        "200",
        "--every",
        "399",
    ]);
    assert!(out.status.success());
    let csv = String::from_utf8(out.stdout).unwrap();
    let last: Vec<(usize, f32)> = csv
        .lines()
        .skip(1)
        .filter(|l| l.starts_with("399,"))
        .map(|l| {
            let f: Vec<&str> = l.split(',').collect();
            (f[1].parse().unwrap(), f[2].parse().unwrap())
        })
        .collect();
    assert_eq!(last.len(), 100);
    assert!(
        last[50].1 > 0.0 && last[10].1 < 0.0,
        "peak at 50 held after the stimulus: {:?}",
        &last[45..55]
    );
}

#[test]
fn neural_commands_refuse_unknown_names() {
    let out = bica(&["neural", "izhikevich", "--type", "nope"]);
    assert!(!out.status.success());
    assert!(String::from_utf8_lossy(&out.stderr).contains("chattering"));
    let out = bica(&["neural", "field", "--preset", "nope"]);
    assert!(!out.status.success());
    assert!(String::from_utf8_lossy(&out.stderr).contains("detection"));
}
