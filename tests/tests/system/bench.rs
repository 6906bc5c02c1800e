//! The tick-latency harness end to end: two processes, both loops, both transports.
//! Only structure is asserted; the figures belong to the benchmark report.

use std::time::Duration;

use bica_tests::{Proc, SOON, System};

/// Runs a bench command to a successful end within `limit`; returns its JSON report.
fn report_of(cmd: std::process::Command, limit: Duration) -> serde_json::Value {
    let mut p = Proc::spawn(cmd);
    assert!(p.wait_exit(limit).success(), "{}", p.transcript());
    p.json_lines()
        .into_iter()
        .next()
        .expect("a JSON report on stdout")
}

#[test]
fn the_latency_harness_measures_both_loops_and_both_frame_sizes() {
    let sys = System::new("bench", "");
    let out = sys.dir.join("bench");
    let mut cmd = sys.bica(&["bench", "ticks", "--seconds", "2", "--json", "--out"]);
    cmd.arg(&out);
    let report = report_of(cmd, SOON * 2);

    for side in ["runtime", "baseline"] {
        let count = report[side]["wake"]["count"].as_u64().unwrap();
        // 2 s at 1 kHz; generous for a loaded VM
        assert!(count > 1000, "{side} loop ticked only {count} times");
    }
    for t in ["transport_small", "transport_large"] {
        let count = report[t]["count"].as_u64().unwrap();
        assert!(count >= 20, "{t}: {count} frames");
    }
    assert_eq!(report["large_bytes"], 1_546_984);
    assert_eq!(report["small_bytes"], 64);
    assert_eq!(report["out_of_order"], 0);
    assert_eq!(report["load_exit"], "exited cleanly");
    for key in ["p50", "p90", "p99", "p999", "max"] {
        assert!(
            report["ratio"][key].as_f64().is_some_and(f64::is_finite),
            "ratio {key}: {report}"
        );
    }
    for f in [
        "runtime.hgrm",
        "baseline.hgrm",
        "transport-64B.hgrm",
        "transport-1.5MB.hgrm",
        "ticks.png",
        "report.json",
    ] {
        assert!(out.join(f).is_file(), "{f} missing");
    }
    let hgrm = std::fs::read_to_string(out.join("runtime.hgrm")).unwrap();
    assert!(hgrm.contains("Total count"), "{hgrm}");
    ci_fails_on_a_gross_regression_only(&sys.dir, &report);
}

/// `.ci/check_ticks.py` on this run's real report, with its ratios set: within the limits (2
/// for the wake-up p99 ratio, 3 for the transport p50 ratio) it passes, beyond either it fails
/// naming it. The loops' counts are set to a full run's, so that the structural checks (which a
/// 2 s run on a busy machine may miss) do not decide the outcome.
fn ci_fails_on_a_gross_regression_only(dir: &std::path::Path, real: &serde_json::Value) {
    let script = concat!(env!("CARGO_MANIFEST_DIR"), "/../.ci/check_ticks.py");
    let check = |wake_p99: f64, transport_p50: f64| {
        let mut r = real.clone();
        let expected = r["seconds"].as_f64().unwrap() * 1e6 / r["period_us"].as_f64().unwrap();
        for side in ["runtime", "baseline"] {
            r[side]["wake"]["count"] = serde_json::json!(expected as u64);
        }
        for t in ["transport_small", "transport_large"] {
            r[t]["count"] = serde_json::json!(r["seconds"].as_f64().unwrap() as u64 * 30);
        }
        r["ratio"]["p99"] = serde_json::json!(wake_p99);
        r["transport_p50_ratio"] = serde_json::json!(transport_p50);
        let path = dir.join(format!("report-{wake_p99}-{transport_p50}.json"));
        std::fs::write(&path, r.to_string()).unwrap();
        let out = std::process::Command::new("python3")
            .arg(script)
            .arg(&path)
            .output()
            .expect("python3 runs");
        (
            out.status.success(),
            String::from_utf8_lossy(&out.stdout).into_owned(),
        )
    };
    let (ok, said) = check(1.9, 2.9);
    assert!(ok, "noise below the limits passes: {said}");
    let (ok, said) = check(2.1, 1.0);
    assert!(!ok && said.contains("wake-up p99"), "{said}");
    let (ok, said) = check(1.0, 3.1);
    assert!(!ok && said.contains("transport p50"), "{said}");
}

#[test]
fn the_limbic_harness_measures_the_tick_on_either_model() {
    let sys = System::new("bench-limbic", "");
    let mass = sys.dir.join("mass.toml");
    std::fs::write(&mass, "[model]\nkind = \"mass\"\n").unwrap();
    for (model, extra) in [
        ("field", vec![]),
        ("mass", vec!["--no-wake-latency", "--params"]),
    ] {
        let out = sys.dir.join(format!("limbic-{model}"));
        let mut args = vec![
            "bench",
            "limbic",
            "--seconds",
            "2",
            "--answer-every-ms",
            "100",
        ];
        args.extend(&extra);
        let mut cmd = sys.bica(&args);
        if model == "mass" {
            cmd.arg(&mass);
        }
        cmd.arg("--json").arg("--out").arg(&out);
        let report = report_of(cmd, SOON * 2);
        assert_eq!(report["model"], model, "{report}");
        let ticks = report["exec"]["count"].as_u64().unwrap();
        assert!(ticks > 1000, "{model}: only {ticks} ticks");
        assert!(report["answers"].as_u64().unwrap() >= 10, "{report}");
        assert_eq!(report["load_exit"], "exited cleanly");
        // the field run takes the daemon's default, which lets idle CPUs sleep: no request
        // (it was 0, polling every idle CPU); the mass run asks for none
        assert_eq!(
            report["wake_latency_us"],
            serde_json::Value::Null,
            "{report}"
        );
        assert_eq!(
            report["wake_latency_scope"],
            serde_json::Value::Null,
            "{report}"
        );
        assert_idle_residency_is_the_kernels(&report);
        for f in ["exec.hgrm", "wake.hgrm", "limbic.png", "report.json"] {
            assert!(out.join(f).is_file(), "{model}: {f} missing");
        }
    }
}

/// The report's idle states are this machine's, and the loop's CPU is one of the CPUs.
fn assert_idle_residency_is_the_kernels(report: &serde_json::Value) {
    let idle = report["idle"].as_array().expect("an idle list");
    let dir = "/sys/devices/system/cpu/cpu0/cpuidle";
    let Ok(states) = std::fs::read_dir(dir) else {
        assert!(idle.is_empty(), "no cpuidle here, yet {idle:?}");
        return;
    };
    let mut names: Vec<String> = states
        .flatten()
        .filter_map(|s| std::fs::read_to_string(s.path().join("name")).ok())
        .map(|n| n.trim().to_owned())
        .collect();
    let mut reported: Vec<String> = idle
        .iter()
        .map(|i| i["state"].as_str().unwrap().to_owned())
        .collect();
    names.sort();
    reported.sort();
    assert_eq!(reported, names, "{report}");
    for i in idle {
        let (all, mine) = (
            i["all_cpus_s"].as_f64().unwrap(),
            i["loop_cpu_s"].as_f64().unwrap(),
        );
        // one CPU's share of a run of `seconds` (plus the loop's start and stop)
        let limit = report["seconds"].as_f64().unwrap() + 1.0;
        assert!((0.0..=all).contains(&mine) && mine <= limit, "{i}");
    }
}

#[test]
fn the_limbic_harness_can_hold_the_wake_up_latency_for_the_loops_cpu_only() {
    if !is_root() {
        return; // both PM QoS files are root's; without root the harness reports a shortfall
    }
    let sys = System::new("bench-limbic-cpu", "");
    let cpu = 0;
    let file = format!("/sys/devices/system/cpu/cpu{cpu}/power/pm_qos_resume_latency_us");
    let Ok(before) = std::fs::read_to_string(&file) else {
        return; // no per-CPU PM QoS on this kernel
    };
    let out = sys.dir.join("limbic-cpu");
    let mut cmd = sys.bica(&[
        "bench",
        "limbic",
        "--seconds",
        "1",
        "--cpu",
        "0",
        "--wake-latency-us",
        "0",
        "--loop-cpu-only",
        "--json",
        "--out",
    ]);
    cmd.arg(&out);
    let report = report_of(cmd, SOON * 2);
    assert_eq!(report["wake_latency_scope"], "loop_cpu", "{report}");
    assert_eq!(report["wake_latency_us"], 0, "{report}");
    assert_eq!(report["cpu"], cpu);
    // the setting outlives no run: what was there before is back
    assert_eq!(std::fs::read_to_string(&file).unwrap(), before);

    // and system-wide, as the daemon asks when its configuration sets a value
    let mut cmd = sys.bica(&[
        "bench",
        "limbic",
        "--seconds",
        "1",
        "--wake-latency-us",
        "0",
        "--json",
        "--out",
    ]);
    cmd.arg(&out);
    let report = report_of(cmd, SOON * 2);
    assert_eq!(report["wake_latency_scope"], "system", "{report}");
    assert_eq!(report["wake_latency_us"], 0, "{report}");
}

fn is_root() -> bool {
    bica_os::process::effective_uid() == 0
}

#[test]
fn the_servo_bench_measures_sync_writes_and_state_reads_against_the_wire() {
    let sys = System::new("bench-servos", "");
    let report = report_of(
        sys.bica(&["bench", "servos", "--seconds", "0.5", "--json"]),
        SOON,
    );
    assert_eq!(report["servos"], 18);
    // FF FF FE LEN 83 addr 4, 18 x (ID + 4 bytes), checksum
    assert_eq!(report["sync_write_bytes"], 98);
    let rates = report["rates"].as_array().unwrap();
    assert_eq!(rates.len(), 4);
    // the wire's limits: 98 bytes at 10 us (timed where they land); those and a read (22
    // bytes and 500 us); 18 reads of 22 bytes plus 500 us or 0 us delays
    let limits = [
        1e6 / 980.0,
        1e6 / 1700.0,
        1e6 / (18.0 * 720.0),
        1e6 / (18.0 * 220.0),
    ];
    for (r, limit) in rates.iter().zip(limits) {
        assert!(r["count"].as_u64().unwrap() > 0, "{r}");
        let got = r["wire_limit_per_s"].as_f64().unwrap();
        assert!((got - limit).abs() < 0.01, "{r}: limit {limit}");
        // nothing beats the wire
        assert!(r["per_s"].as_f64().unwrap() <= got, "{r}");
    }
}

#[test]
fn the_perception_harness_measures_the_limbic_tick_without_and_with_it() {
    use std::os::unix::fs::PermissionsExt;
    let sys = System::new("bench-perception", "");
    let out = sys.dir.join("perception");
    let mut cmd = sys.bica(&[
        "bench",
        "perception",
        "--seconds",
        "4",
        "--segments",
        "2",
        "--frames",
        "4",
        "--json",
        "--out",
    ]);
    cmd.arg(&out);
    // rendering the frames comes first: a debug build on a busy machine is slow
    let report = report_of(cmd, SOON * 8);
    for k in ["exec_without", "exec_with"] {
        let ticks = report[k]["count"].as_u64().unwrap();
        assert!(ticks > 500, "{k}: only {ticks} limbic ticks: {report}");
    }
    // about 30 ticks a second with perception on, minus the settling time
    let ticks = report["perception_exec"]["count"].as_u64().unwrap();
    assert!(ticks > 20, "only {ticks} perception ticks: {report}");
    assert!(report["perception_exec"]["p50_us"].as_f64().unwrap() > 100.0);
    assert!(report["exec_p99_ratio"].as_f64().unwrap() > 0.0);
    for f in [
        "limbic-without.hgrm",
        "limbic-with.hgrm",
        "perception.hgrm",
        "perception.png",
        "report.json",
    ] {
        let meta = std::fs::metadata(out.join(f)).unwrap_or_else(|e| panic!("{f}: {e}"));
        assert_eq!(meta.permissions().mode() & 0o077, 0, "{f} is not private");
    }
    let bad = sys
        .bica(&["bench", "perception", "--segments", "3"])
        .output()
        .unwrap();
    assert!(!bad.status.success());
    assert!(String::from_utf8_lossy(&bad.stderr).contains("--segments"));
}
