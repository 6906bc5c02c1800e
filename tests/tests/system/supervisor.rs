//! `bica run` with real daemons: restarts after SIGKILL and hangs, ordered shutdown, recovery
//! after a crashed run, restart budget, configuration errors, no real-time privileges.

use std::process::Command;
use std::time::{Duration, Instant};

use bica_shm_types::KinectFrame;
use bica_tests::{SOON, System, alive, daemon_in, signal, wait_until};

/// Status lines five times a second, so tests notice states quickly.
/// Fast status lines, and the Kinect daemon's test pattern instead of the world: these tests are
/// about supervision, and the test pattern is the lightest daemon there is.
/// Kinect's test pattern instead of the world, and no session played.
const FAST: &str = "[supervisor]\nstatus_interval_ms = 200\n\
                    [daemons.kinect]\nenabled = true\n[daemons.world]\nenabled = false\n\
                    [daemons.scenario]\nenabled = false\n";
/// The motor daemon on servos of its own (there is no world to give it a port).
const VIRTUAL_MOTOR: &str = "[daemons.motor]\nargs = [\"--port\", \"virtual\"]\n";
/// Perception left out where a test supervises other daemons (it would only see the pattern).
const NO_PERCEPTION: &str = "[daemons.perception]\nenabled = false\n";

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
    let sys = System::new("sigkill", &format!("{FAST}{VIRTUAL_MOTOR}{NO_PERCEPTION}"));
    let mut sup = sys.supervisor();
    let first = sup.wait_json("kinect started", SOON, |v| is(v, "started", "kinect"));
    sup.wait_json("kinect running", SOON, |v| running(v, &["kinect"]));
    let ipc = sys.ipc("test");
    let mut frames = sys.subscriber::<KinectFrame>(&ipc, "kinect");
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
    let sys = System::new("hang", &format!("{FAST}{VIRTUAL_MOTOR}{NO_PERCEPTION}"));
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
            "{FAST}{VIRTUAL_MOTOR}[daemons.perception]\nbinary = \"@FIXTURE@\"\nperiod_us = 10000\nafter = [\"kinect\"]\n\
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
        &format!(
            "{FAST}[daemons.limbic]\nenabled = false\n[daemons.motor]\nenabled = false\n{NO_PERCEPTION}"
        ),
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
    let mut frames = sys.subscriber::<KinectFrame>(&ipc, "kinect");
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
            "{FAST}{VIRTUAL_MOTOR}{NO_PERCEPTION}[supervisor.restart]\nmax_restarts = 2\nbackoff_initial_ms = 50\n\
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
    let sys = System::new("noprivs", &format!("{FAST}{VIRTUAL_MOTOR}{NO_PERCEPTION}"));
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

/// Only kinect: fewer processes where a test looks at one system's files.
const KINECT_ONLY: &str = "[daemons.limbic]\nenabled = false\n[daemons.motor]\nenabled = false\n[daemons.perception]\nenabled = false\n";

/// Run directories (`run-*`) in a system's `ipc.root`.
fn run_dirs(sys: &System) -> Vec<std::path::PathBuf> {
    std::fs::read_dir(sys.root())
        .map(|rd| {
            rd.filter_map(Result::ok)
                .map(|e| e.path())
                .filter(|p| {
                    p.file_name()
                        .is_some_and(|n| n.to_string_lossy().starts_with("run-"))
                })
                .collect()
        })
        .unwrap_or_default()
}

#[test]
fn a_symlink_planted_where_the_run_directory_used_to_go_is_never_followed() {
    // The old supervisor wrote $TMPDIR/bica-run-<pid>/config.toml with create_dir_all + write:
    // another user who made that directory first, with config.toml a symlink, had root
    // overwrite the link's target. Plant exactly that, as nobody, for the pid `bica` will have.
    let sys = System::new("plant", &format!("{FAST}{KINECT_ONLY}"));
    let tmp = sys.dir.join("tmp");
    std::fs::create_dir(&tmp).unwrap();
    std::fs::set_permissions(&tmp, std::os::unix::fs::PermissionsExt::from_mode(0o1777)).unwrap();
    let victim = sys.dir.join("victim");
    std::fs::write(&victim, "root's precious file\n").unwrap();
    let plant = format!(
        "setpriv {} sh -c 'mkdir \"$0/bica-run-$1\" && ln -s \"$2\" \"$0/bica-run-$1/config.toml\"' \"$TMPDIR\" $$ \"$VICTIM\" || exit 99; exec \"$@\"",
        bica_tests::AS_NOBODY.join(" ")
    );
    let mut cmd = Command::new("sh");
    cmd.args(["-c", &plant, "sh"])
        .arg(bica_tests::bin("bica"))
        .arg("--config")
        .arg(&sys.config_file)
        .args(["run", "--json", "--duration", "2"])
        .env("TMPDIR", &tmp)
        .env("VICTIM", &victim);
    let mut sup = bica_tests::Proc::spawn(cmd);
    let status = sup.wait_exit(SOON);
    assert_ne!(
        status.code(),
        Some(99),
        "planting failed: {}",
        sup.transcript()
    );
    assert!(status.success(), "{}", sup.transcript());
    assert_eq!(
        std::fs::read_to_string(&victim).unwrap(),
        "root's precious file\n",
        "the supervisor wrote through the planted symlink"
    );
    assert!(
        sup.json_lines().iter().any(|v| is(v, "started", "kinect")),
        "{}",
        sup.transcript()
    );
}

#[test]
fn sighup_stops_the_system_in_order_and_removes_the_private_run_directory() {
    let sys = System::private("sighup", &format!("{FAST}{KINECT_ONLY}"));
    let mut sup = sys.supervisor();
    let kinect = sup.wait_json("kinect started", SOON, |v| is(v, "started", "kinect"));
    sup.wait_json("kinect running", SOON, |v| running(v, &["kinect"]));
    let config = bica_tests::config_arg_of(pid_of(&kinect)).expect("kinect's --config");
    let run_dir = config.parent().unwrap().to_owned();
    use std::os::unix::fs::PermissionsExt;
    let dir_mode = std::fs::symlink_metadata(&run_dir).map(|m| m.permissions().mode() & 0o777);
    let file_mode = std::fs::symlink_metadata(&config).map(|m| m.permissions().mode() & 0o777);

    sup.signal(libc::SIGHUP);
    let status = sup.wait_exit(SOON);
    assert!(status.success(), "{status:?}\n{}", sup.transcript());
    assert!(
        sup.json_lines().iter().any(|v| is(v, "stopped", "kinect")),
        "{}",
        sup.transcript()
    );
    wait_until("kinect gone", SOON, || !alive(pid_of(&kinect)));
    assert!(!run_dir.exists(), "{} left behind", run_dir.display());
    // It was private: in the system's ipc.root, 0700, its file 0600, a name that is not just
    // the pid.
    assert_eq!(run_dir.parent(), Some(sys.root().as_path()));
    assert_eq!(dir_mode.unwrap(), 0o700, "{}", run_dir.display());
    assert_eq!(file_mode.unwrap(), 0o600, "{}", config.display());
    assert_ne!(
        run_dir.file_name().unwrap().to_string_lossy(),
        format!("bica-run-{}", sup.pid())
    );
}

#[test]
fn a_missing_daemon_binary_leaves_no_run_directory_behind() {
    let sys = System::private(
        "nobinary",
        &format!(
            "{FAST}{KINECT_ONLY}[daemons.ghost]\nbinary = \"bica-no-such-daemon\"\nperiod_us = 10000\n"
        ),
    );
    let tmp = sys.dir.join("tmp");
    std::fs::create_dir(&tmp).unwrap();
    let mut cmd = sys.bica(&["run", "--json"]);
    cmd.env("TMPDIR", &tmp);
    let mut sup = bica_tests::Proc::spawn(cmd);
    let pid = sup.pid();
    let status = sup.wait_exit(SOON);
    assert!(!status.success(), "{}", sup.transcript());
    assert!(
        sup.transcript().contains("bica-no-such-daemon"),
        "{}",
        sup.transcript()
    );
    assert!(
        !tmp.join(format!("bica-run-{pid}")).exists(),
        "the old run directory is left"
    );
    assert!(run_dirs(&sys).is_empty(), "{:?}", run_dirs(&sys));
}

#[test]
fn other_users_can_neither_open_bica_files_nor_stop_node_creation() {
    // The whole default system: the limbic and motor daemons' listeners add event sockets.
    let sys = System::private(
        "otheruser",
        &format!("{FAST}{VIRTUAL_MOTOR}{NO_PERCEPTION}"),
    );
    let mut sup = sys.supervisor();
    let kinect = sup.wait_json("kinect started", SOON, |v| is(v, "started", "kinect"));
    sup.wait_json("all running", SOON, |v| {
        running(v, &["kinect", "limbic", "motor"])
    });
    let run_dir = bica_tests::config_arg_of(pid_of(&kinect))
        .and_then(|c| c.parent().map(|p| p.to_owned()))
        .expect("the run directory");

    // Everything of this system: its shared memory in /dev/shm and all under ipc.root (the run
    // directory is in it).
    let mut paths: Vec<std::path::PathBuf> = std::fs::read_dir("/dev/shm")
        .unwrap()
        .filter_map(Result::ok)
        .map(|e| e.path())
        .filter(|p| {
            p.file_name()
                .is_some_and(|n| n.to_string_lossy().starts_with(&sys.config.ipc.prefix))
        })
        .collect();
    let shm = paths.len();
    let mut stack = vec![sys.root()];
    while let Some(p) = stack.pop() {
        if p.is_dir() {
            stack.extend(
                std::fs::read_dir(&p)
                    .unwrap()
                    .filter_map(|e| e.ok().map(|e| e.path())),
            );
        }
        paths.push(p);
    }
    assert!(
        shm > 0,
        "no shared memory found for prefix {}",
        sys.config.ipc.prefix
    );
    if !paths.contains(&run_dir) {
        paths.push(run_dir.clone());
    }
    let mgmt: Vec<_> = paths
        .iter()
        .filter(|p| p.to_string_lossy().ends_with("global_mgmt"))
        .cloned()
        .collect();
    assert_eq!(mgmt.len(), 1, "the global management segment: {paths:?}");
    let sockets = paths
        .iter()
        .filter(|p| {
            std::fs::symlink_metadata(p)
                .is_ok_and(|m| std::os::unix::fs::FileTypeExt::is_socket(&m.file_type()))
        })
        .count();
    assert!(sockets > 0, "no event socket found: {paths:?}");
    // A control the probe must report: it shows the probe itself can see an open file.
    let control = sys.dir.join("control");
    std::fs::write(&control, "").unwrap();
    std::fs::set_permissions(
        &control,
        std::os::unix::fs::PermissionsExt::from_mode(0o666),
    )
    .unwrap();

    let mut args: Vec<String> = vec![control.display().to_string()];
    args.extend(paths.iter().map(|p| p.display().to_string()));
    let args: Vec<&str> = args.iter().map(String::as_str).collect();
    let probe = bica_tests::as_nobody(
        "for p in \"$@\"; do if [ -r \"$p\" ] || [ -w \"$p\" ]; then echo \"open: $p\"; fi; done; \
         for p in \"$@\"; do case \"$p\" in *global_mgmt) printf 0123456789abcdef 1<>\"$p\" 2>/dev/null && echo \"wrote: $p\";; esac; done; true",
        &args,
    );
    let out = String::from_utf8_lossy(&probe.stdout).into_owned();
    let reached: Vec<&str> = out
        .lines()
        .filter(|l| !l.contains(&*control.to_string_lossy()))
        .collect();
    assert!(
        out.contains(&format!("open: {}", control.display())),
        "the probe must see the control file: {out}\n{}",
        String::from_utf8_lossy(&probe.stderr)
    );
    assert!(
        reached.is_empty(),
        "nobody reached bica's files:\n{}",
        reached.join("\n")
    );

    // Node creation still works (the attack that wrote 16 bytes into the segment stopped it),
    // and so does the system.
    let late = sys.ipc("late");
    let mut frames = sys.subscriber::<KinectFrame>(&late, "kinect");
    wait_until("frames after the probe", SOON, || {
        frames.receive().unwrap().is_some()
    });
    sup.signal(libc::SIGTERM);
    assert!(sup.wait_exit(SOON).success(), "{}", sup.transcript());
}

#[test]
fn an_ipc_root_owned_by_another_user_is_refused() {
    let sys = System::new("foreignroot", "");
    let foreign = sys.dir.join("foreign");
    std::fs::create_dir(&foreign).unwrap();
    std::os::unix::fs::chown(&foreign, Some(bica_tests::NOBODY), Some(bica_tests::NOBODY)).unwrap();
    std::fs::set_permissions(
        &foreign,
        std::os::unix::fs::PermissionsExt::from_mode(0o700),
    )
    .unwrap();
    let cfg = sys.dir.join("foreign.toml");
    std::fs::write(
        &cfg,
        format!(
            "[ipc]\nprefix = \"{}\"\nroot = \"{}/\"\n{KINECT_ONLY}",
            sys.config.ipc.prefix,
            foreign.display()
        ),
    )
    .unwrap();
    let run = Command::new(bica_tests::bin("bica"))
        .arg("--config")
        .arg(&cfg)
        .args(["run", "--json", "--duration", "2"])
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&run.stderr);
    assert!(
        !run.status.success(),
        "a foreign root must be refused:\n{err}"
    );
    assert!(
        err.contains("ipc.root") && err.contains("owned by uid 65534"),
        "the error must say why: {err}"
    );
    assert!(
        !String::from_utf8_lossy(&run.stdout).contains("\"started\""),
        "nothing may start"
    );
    // nothing of bica's went into the other user's directory
    assert_eq!(std::fs::read_dir(&foreign).unwrap().count(), 0);
}

#[test]
fn rare_crashes_never_use_up_the_restart_budget() {
    // One restart allowed per 300 ms window; the daemon crashes every 400 ms or more, forever.
    let sys = System::new(
        "window",
        &format!(
            "{FAST}{KINECT_ONLY}[supervisor.restart]\nmax_restarts = 1\nwindow_ms = 300\nbackoff_initial_ms = 50\n\
             [daemons.flaky]\nbinary = \"@FIXTURE@\"\nperiod_us = 10000\nargs = [\"--exit-after-ms\", \"400\"]\n"
        ),
    );
    let mut sup = bica_tests::Proc::spawn(sys.bica(&["run", "--json", "--duration", "4"]));
    // a fourth start is the third restart: more than max_restarts in all
    sup.wait_json("the third restart", SOON, |v| {
        is(v, "started", "flaky") && v["restarts"].as_u64() >= Some(3)
    });
    let status = sup.wait_exit(SOON);
    assert!(status.success(), "{}", sup.transcript());
    let summary = sup
        .json_lines()
        .into_iter()
        .find(|v| v["event"] == "summary")
        .expect("a summary");
    assert_eq!(summary["ok"], true, "{summary}");
}

#[test]
fn a_child_that_will_not_die_does_not_stop_supervision_of_the_others() {
    let sys = System::private(
        "undead",
        &format!("{FAST}{KINECT_ONLY}[daemons.other]\nbinary = \"@FIXTURE@\"\nperiod_us = 10000\n"),
    );
    let mut sup = sys.supervisor();
    let kinect = sup.wait_json("kinect started", SOON, |v| is(v, "started", "kinect"));
    let other = sup.wait_json("other started", SOON, |v| is(v, "started", "other"));
    sup.wait_json("both running", SOON, |v| running(v, &["kinect", "other"]));

    // This thread traces kinect: stopped, it hangs; killed, it stays unreapable for the
    // supervisor (its real parent) until this thread has collected it.
    let kpid = pid_of(&kinect);
    bica_tests::seize(kpid);
    signal(kpid, libc::SIGSTOP);
    let failed = sup.wait_json("kinect's hang", SOON, |v| is(v, "failed", "kinect"));
    assert!(
        failed["reason"].as_str().unwrap().contains("hung"),
        "{failed}"
    );
    wait_until("kinect killed", SOON, || !alive(kpid));

    // While kinect cannot be reaped, the other daemon crashes: it must be restarted.
    signal(pid_of(&other), libc::SIGKILL);
    let ok = std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| {
        sup.wait_json("other's failure", SOON, |v| is(v, "failed", "other"));
        sup.wait_json("other restarted", SOON, |v| is(v, "started", "other"))
    }));
    bica_tests::reap_traced(kpid);
    let again = ok.unwrap_or_else(|e| std::panic::resume_unwind(e));
    assert_eq!(again["restarts"], 1);
    assert!(
        !sup.json_lines()
            .iter()
            .any(|v| is(v, "started", "kinect") && v["restarts"] == 1),
        "kinect must not restart before its old process is gone"
    );
    // Once collected, kinect is restarted too.
    let k2 = sup.wait_json("kinect restarted", SOON, |v| is(v, "started", "kinect"));
    assert_eq!(k2["restarts"], 1);
    sup.signal(libc::SIGTERM);
    assert!(sup.wait_exit(SOON).success(), "{}", sup.transcript());
}

#[test]
fn without_root_the_default_ipc_root_is_per_user_or_the_error_says_what_to_do() {
    let sys = System::new("nonroot", &format!("{FAST}{KINECT_ONLY}"));
    // bica and the daemon it starts, where nobody can run them (bica looks for bica-kinect
    // beside itself)
    let bica = bica_tests::bins_for_nobody(&sys.dir, &["bica", "bica-kinect"]).join("bica");
    // no XDG_RUNTIME_DIR: no per-user default; the error names the key and the remedy
    let show = Command::new("setpriv")
        .args(bica_tests::AS_NOBODY)
        .arg(&bica)
        .args(["config", "show"])
        .env_remove("XDG_RUNTIME_DIR")
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&show.stderr);
    assert!(!show.status.success(), "{err}");
    assert!(
        err.contains("ipc.root") && err.contains("XDG_RUNTIME_DIR"),
        "{err}"
    );

    // with a session's runtime directory, the system runs there
    let xdg = sys.dir.join("xdg");
    std::fs::create_dir(&xdg).unwrap();
    std::os::unix::fs::chown(&xdg, Some(bica_tests::NOBODY), Some(bica_tests::NOBODY)).unwrap();
    std::fs::set_permissions(&xdg, std::os::unix::fs::PermissionsExt::from_mode(0o700)).unwrap();
    let mut cmd = Command::new("setpriv");
    cmd.args(bica_tests::AS_NOBODY)
        .arg(&bica)
        .arg("--config")
        .arg(&sys.config_file)
        .args(["run", "--json", "--duration", "3"])
        .env("XDG_RUNTIME_DIR", &xdg)
        .env("XDG_STATE_HOME", xdg.join("state"));
    let mut sup = bica_tests::Proc::spawn(cmd);
    let status = sup.wait_exit(SOON);
    assert!(status.success(), "{}", sup.transcript());
    let summary = sup
        .json_lines()
        .into_iter()
        .find(|v| v["event"] == "summary")
        .expect("a summary");
    let k = daemon_in(&summary, "kinect").expect("kinect").clone();
    assert!(k["ticks"].as_u64().unwrap() > 0, "{k}");
    use std::os::unix::fs::MetadataExt;
    let root = std::fs::metadata(xdg.join("bica/iceoryx2")).expect("the per-user root");
    assert_eq!(root.uid(), bica_tests::NOBODY);
}
