//! The tick-latency harness end to end: two processes, both loops, both transports.
//! Only structure is asserted; the figures belong to the benchmark report.

use bica_tests::{SOON, System};

#[test]
fn the_latency_harness_measures_both_loops_and_both_frame_sizes() {
    let sys = System::new("bench", "");
    let out = sys.dir.join("bench");
    let mut cmd = sys.bica(&["bench", "ticks", "--seconds", "2", "--json", "--out"]);
    cmd.arg(&out);
    let mut p = bica_tests::Proc::spawn(cmd);
    assert!(p.wait_exit(SOON * 2).success(), "{}", p.transcript());
    let report = p
        .json_lines()
        .into_iter()
        .next()
        .expect("a JSON report on stdout");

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
}
