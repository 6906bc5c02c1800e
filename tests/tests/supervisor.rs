//! `bica run` with real daemons: restarts after SIGKILL and hangs, ordered shutdown, recovery
//! after a crashed run, restart budget, configuration errors, no real-time privileges.

use std::process::Command;
use std::time::{Duration, Instant};

use bica_shm_types::KinectFrame;
use bica_tests::{SOON, System, alive, daemon_in, signal, wait_until};

/// Status lines five times a second, so tests notice states quickly.
const FAST: &str = "[supervisor]\nstatus_interval_ms = 200\n";

fn is(v: &serde_json::Value, event: &str, daemon: &str) -> bool {
    v["event"] == event && v["daemon"] == daemon
}

fn running(v: &serde_json::Value, names: &[&str]) -> bool {
    v["event"] == "status"
        && names
            .iter()
            .all(|n| daemon_in(v, n).is_some_and(|d| d["state"] == "running"))
}

fn pid_of(v: &serde_json::Value) -> i32 {
    v["pid"].as_i64().expect("pid") as i32
}

#[test]
fn a_killed_daemon_is_restarted_within_a_second_and_its_shared_memory_cleaned() {
    let sys = System::new("sigkill", FAST);
    let mut sup = sys.supervisor();
    let first = sup.wait_json("kinect started", SOON, |v| is(v, "started", "kinect"));
    sup.wait_json("kinect running", SOON, |v| running(v, &["kinect"]));
    let ipc = sys.ipc("test");
    let mut frames = ipc
        .subscriber::<KinectFrame>(sys.config.stream("kinect").unwrap())
        .unwrap();
    wait_until("frames before the kill", SOON, || {
        frames.receive().unwrap().is_some()
    });
    while frames.receive().unwrap().is_some() {}

    signal(pid_of(&first), libc::SIGKILL);
    let killed_at = Instant::now();
    let failed = sup.wait_json("the failure", SOON, |v| is(v, "failed", "kinect"));
    let again = sup.wait_json("the restart", SOON, |v| is(v, "started", "kinect"));
    let took = killed_at.elapsed();

    assert!(
        failed["reason"].as_str().unwrap().contains("SIGKILL"),
        "{failed}"
    );
    assert!(
        failed["cleaned_nodes"].as_u64().unwrap() >= 1,
        "the dead node must be cleaned: {failed}"
    );
    assert_eq!(again["restarts"], 1);
    assert_ne!(pid_of(&again), pid_of(&first));
    assert!(took < Duration::from_secs(1), "restart took {took:?}");
    assert!(
        sys.dead_nodes().is_empty(),
        "stale nodes left: {:?}",
        sys.dead_nodes()
    );
    // The new process could take over the stream (max_publishers = 1): its frames arrive.
    wait_until("frames from the restarted daemon", SOON, || {
        frames.receive().unwrap().is_some()
    });

    sup.signal(libc::SIGTERM);
    assert!(sup.wait_exit(SOON).success(), "{}", sup.transcript());
}

#[test]
fn a_hung_daemon_is_detected_and_restarted() {
    let sys = System::new("hang", FAST);
    let mut sup = sys.supervisor();
    let first = sup.wait_json("kinect started", SOON, |v| is(v, "started", "kinect"));
    sup.wait_json("kinect running", SOON, |v| running(v, &["kinect"]));

    // A stopped process is alive but silent: exactly a hang.
    signal(pid_of(&first), libc::SIGSTOP);
    let failed = sup.wait_json("the hang", SOON, |v| is(v, "failed", "kinect"));
    assert!(
        failed["reason"].as_str().unwrap().contains("hung"),
        "{failed}"
    );
    let again = sup.wait_json("the restart", SOON, |v| is(v, "started", "kinect"));
    assert_eq!(again["restarts"], 1);
    wait_until("the hung process gone", SOON, || !alive(pid_of(&first)));
    sup.wait_json("kinect running again", SOON, |v| running(v, &["kinect"]));

    sup.signal(libc::SIGTERM);
    assert!(sup.wait_exit(SOON).success(), "{}", sup.transcript());
}

#[test]
fn sigterm_stops_every_daemon_in_reverse_start_order() {
    let sys = System::new(
        "order",
        &format!(
            "{FAST}[daemons.perception]\nbinary = \"@FIXTURE@\"\nperiod_us = 10000\nafter = [\"kinect\"]\n\
             [daemons.limbic]\nbinary = \"@FIXTURE@\"\nperiod_us = 1000\nafter = [\"perception\"]\n"
        ),
    );
    let mut sup = sys.supervisor();
    sup.wait_json("all running", SOON, |v| {
        running(v, &["kinect", "perception", "limbic", "motor"])
    });
    sup.signal(libc::SIGTERM);
    assert!(sup.wait_exit(SOON).success(), "{}", sup.transcript());

    let events = sup.json_lines();
    let names = |kind: &str| -> Vec<String> {
        events
            .iter()
            .filter(|v| v["event"] == kind)
            .map(|v| v["daemon"].as_str().unwrap().to_owned())
            .collect()
    };
    // the motor daemon (the real one, on its in-process virtual bus) comes after the limbic one
    assert_eq!(
        names("started"),
        ["kinect", "perception", "limbic", "motor"]
    );
    assert_eq!(
        names("stopped"),
        ["motor", "limbic", "perception", "kinect"]
    );
    for v in events.iter().filter(|v| v["event"] == "stopped") {
        assert_eq!(v["clean"], true, "{v}");
        assert_eq!(v["code"], 0, "{v}");
        assert!(!alive(pid_of(v)));
    }
    assert!(sys.dead_nodes().is_empty(), "{:?}", sys.dead_nodes());
}

#[test]
fn a_second_run_after_a_crashed_one_starts_cleanly() {
    // The Kinect daemon alone: another live daemon on the shared health service would clean
    // up the dead node itself, before the second run can show that it does.
    let sys = System::new(
        "crash",
        &format!("{FAST}[daemons.limbic]\nenabled = false\n[daemons.motor]\nenabled = false\n"),
    );
    let mut crashed = sys.supervisor();
    let kinect = crashed.wait_json("kinect started", SOON, |v| is(v, "started", "kinect"));
    crashed.wait_json("kinect running", SOON, |v| running(v, &["kinect"]));
    // Everything dies at once, nothing cleans up after itself.
    signal(pid_of(&kinect), libc::SIGKILL);
    crashed.signal(libc::SIGKILL);
    crashed.wait_exit(SOON);
    wait_until("the daemon gone", SOON, || !alive(pid_of(&kinect)));
    assert!(
        !sys.dead_nodes().is_empty(),
        "the crash should have left stale nodes"
    );

    let mut second = sys.supervisor();
    let cleanup = second.wait_json("stale cleanup", SOON, |v| v["event"] == "stale_cleanup");
    assert!(cleanup["cleaned"].as_u64().unwrap() >= 2, "{cleanup}");
    second.wait_json("kinect running", SOON, |v| running(v, &["kinect"]));
    let ipc = sys.ipc("test");
    let mut frames = ipc
        .subscriber::<KinectFrame>(sys.config.stream("kinect").unwrap())
        .unwrap();
    wait_until("frames in the second run", SOON, || {
        frames.receive().unwrap().is_some()
    });
    second.signal(libc::SIGTERM);
    assert!(second.wait_exit(SOON).success(), "{}", second.transcript());
}

#[test]
fn an_exhausted_restart_budget_stops_the_system_with_an_error() {
    let sys = System::new(
        "budget",
        &format!(
            "{FAST}[supervisor.restart]\nmax_restarts = 2\nbackoff_initial_ms = 50\n\
             [daemons.flaky]\nbinary = \"@FIXTURE@\"\nperiod_us = 10000\nargs = [\"--exit-after-ms\", \"100\"]\n"
        ),
    );
    let mut sup = sys.supervisor();
    let status = sup.wait_exit(SOON);
    assert!(!status.success(), "{}", sup.transcript());
    let events = sup.json_lines();
    let starts = events.iter().filter(|v| is(v, "started", "flaky")).count();
    assert_eq!(
        starts,
        3,
        "the first start and two restarts:\n{}",
        sup.transcript()
    );
    let summary = events
        .iter()
        .find(|v| v["event"] == "summary")
        .expect("a summary");
    assert_eq!(summary["ok"], false);
    assert!(
        summary["error"]
            .as_str()
            .unwrap()
            .contains("flaky exhausted its restart budget"),
        "{summary}"
    );
    // the healthy daemon was stopped too
    assert!(events.iter().any(|v| is(v, "stopped", "kinect")));
}

#[test]
fn a_misspelt_config_key_is_named_and_nothing_starts() {
    let sys = System::new("badkey", "");
    let bad = sys.dir.join("bad.toml");
    std::fs::write(
        &bad,
        format!(
            "[ipc]\nprefix = \"{}\"\n[daemons.kinect]\nperod_us = 1000\n",
            sys.config.ipc.prefix
        ),
    )
    .unwrap();

    let check = Command::new(bica_tests::bin("bica"))
        .args(["config", "check"])
        .arg(&bad)
        .output()
        .unwrap();
    assert_eq!(check.status.code(), Some(1));
    let err = String::from_utf8_lossy(&check.stderr);
    assert!(
        err.contains("daemons.kinect.perod_us") && err.contains("bad.toml"),
        "{err}"
    );
    assert!(
        err.contains("period_us"),
        "the allowed keys should be listed: {err}"
    );

    let run = Command::new(bica_tests::bin("bica"))
        .arg("--config")
        .arg(&bad)
        .args(["run", "--json"])
        .output()
        .unwrap();
    assert!(!run.status.success());
    assert!(String::from_utf8_lossy(&run.stderr).contains("daemons.kinect.perod_us"));
    assert!(
        bica_runtime::ipc::list_nodes(&sys.config.ipc)
            .unwrap()
            .is_empty(),
        "nothing may start on a bad config"
    );
}

#[test]
fn without_real_time_privileges_the_system_runs_and_says_so_once() {
    let sys = System::new("noprivs", FAST);
    // Drop CAP_SYS_NICE and CAP_IPC_LOCK and set RLIMIT_RTPRIO to 0: what an ordinary user has.
    let mut cmd = Command::new("prlimit");
    cmd.args([
        "--rtprio=0:0",
        "--memlock=65536:65536",
        "--",
        "setpriv",
        "--inh-caps=-sys_nice,-ipc_lock",
        "--bounding-set=-sys_nice,-ipc_lock",
        "--",
    ])
    .arg(bica_tests::bin("bica"))
    .arg("--config")
    .arg(&sys.config_file)
    .args(["run", "--json", "--duration", "3"]);
    let mut sup = bica_tests::Proc::spawn(cmd);
    let status = sup.wait_exit(SOON);
    let text = sup.transcript();
    assert!(status.success(), "{text}");
    let warnings = text
        .lines()
        .filter(|l| l.contains("without real-time privileges"))
        .count();
    assert_eq!(warnings, 1, "the warning must appear exactly once:\n{text}");
    let events = sup.json_lines();
    let summary = events
        .iter()
        .find(|v| v["event"] == "summary")
        .expect("a summary");
    let kinect = daemon_in(summary, "kinect").expect("kinect in the summary");
    assert!(kinect["ticks"].as_u64().unwrap() > 30, "{kinect}");
    assert_eq!(kinect["rt"], "best-effort", "{kinect}");
}
