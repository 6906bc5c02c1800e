//! `bica sim servos` and `bica dxl` as a person uses them: the virtual bus in one process, the
//! tool in others, over the pseudo-terminal the first one prints.

use bica_tests::{Proc, SOON, System};

/// Runs `bica dxl ARGS` to its end; returns (success, stdout and stderr). Each reply may take
/// a second: a loaded test machine can stall the virtual servos' replies (CI saw one stall past
/// 20 ms and one past 250), so the scans below ask few absent IDs.
fn dxl(sys: &System, args: &[&str]) -> (bool, String) {
    let mut all = vec!["dxl"];
    all.extend_from_slice(args);
    all.extend_from_slice(&["--wait-ms", "1000"]);
    let mut p = Proc::spawn(sys.bica(&all));
    let ok = p.wait_exit(SOON).success();
    (ok, p.transcript())
}

#[test]
fn the_tool_scans_reads_writes_and_renumbers_servos_on_the_virtual_bus() {
    let sys = System::new("dxl", "");
    let eeprom = sys.dir.join("servos.eeprom");
    let mut sim = Proc::spawn(sys.bica(&[
        "sim",
        "servos",
        "--ids",
        "1-18",
        "--status-every-s",
        "0",
        "--eeprom",
        eeprom.to_str().unwrap(),
    ]));
    let port = sim.wait_line("the port", SOON, |l| l.starts_with("/dev/"));
    let p = port.trim();

    let (ok, out) = dxl(&sys, &["scan", "-p", p, "--ids", "0-19"]);
    assert!(ok, "{out}");
    assert!(out.contains("1000000 baud: 1-18"), "{out}");

    let (ok, out) = dxl(&sys, &["write", "-p", p, "7", "goal_position", "700"]);
    assert!(ok && out.contains("goal_position: 700"), "{out}");
    let (ok, out) = dxl(&sys, &["read", "-p", p, "7", "goal_position"]);
    assert!(ok && out.contains("700 (+55.3 deg)"), "{out}");
    let (ok, out) = dxl(&sys, &["monitor", "-p", p, "--ids", "7", "--count", "1"]);
    assert!(ok && out.contains("servo   7  pos"), "{out}");

    // a taken ID is refused; a free one is given, and kept in the EEPROM file
    let (ok, out) = dxl(&sys, &["set-id", "-p", p, "7", "8"]);
    assert!(!ok && out.contains("taken"), "{out}");
    let (ok, out) = dxl(&sys, &["set-id", "-p", p, "7", "40"]);
    assert!(ok && out.contains("servo 7 is now 40"), "{out}");
    let (ok, out) = dxl(&sys, &["set-baud", "-p", p, "40", "500000"]);
    assert!(ok && out.contains("500000 baud"), "{out}");
    let (ok, out) = dxl(&sys, &["scan", "-p", p, "--ids", "40", "--all-bauds"]);
    assert!(ok, "{out}");
    assert!(out.contains("500000 baud: 40"), "{out}");
    assert!(!out.contains("1000000 baud:"), "{out}");

    // nobody there: an error, after the allowed wait for each of the 2 IDs
    let asked = std::time::Instant::now();
    let (ok, out) = dxl(&sys, &["scan", "-p", p, "--ids", "100-101"]);
    assert!(!ok && out.contains("no servo answered"), "{out}");
    assert!(asked.elapsed() >= std::time::Duration::from_millis(2 * 1000));

    // bad input gets a clear error, not a panic
    let (ok, out) = dxl(&sys, &["read", "-p", p, "1", "colour"]);
    assert!(!ok && out.contains("no AX-12A register `colour`"), "{out}");
    let (ok, out) = dxl(&sys, &["write", "-p", p, "1", "goal_position", "5000"]);
    assert!(!ok && out.contains("goal_position takes 0..=1023"), "{out}");
    let (ok, out) = dxl(&sys, &["ping", "-p", "/dev/nonexistent-port", "1"]);
    assert!(!ok && out.contains("/dev/nonexistent-port"), "{out}");

    sim.signal(libc::SIGINT);
    assert!(sim.wait_exit(SOON).success(), "{}", sim.transcript());
    let kept = std::fs::read_to_string(&eeprom).unwrap();
    // servo index 6 (ID 7 at first) now holds ID 40 (0x28) at byte 3 and baud code 3 at byte 4
    let line = kept
        .lines()
        .find(|l| l.starts_with("6 "))
        .expect("servo 6's line");
    assert_eq!(&line[2 + 6..2 + 10], "2803", "{line}");
}

#[test]
fn the_virtual_servos_start_in_the_pose_given_standing_by_default() {
    let sys = System::new("dxl-pose", "");
    let sim = |pose: Option<&str>| {
        let eeprom = sys.dir.join(format!("{}.eeprom", pose.unwrap_or("none")));
        let mut args = vec![
            "sim",
            "servos",
            "--status-every-s",
            "0",
            "--eeprom",
            eeprom.to_str().unwrap(),
        ];
        if let Some(p) = pose {
            args.extend_from_slice(&["--pose", p]);
        }
        Proc::spawn(sys.bica(&args))
    };
    // the knee (13) of a sitting Bioloid is at 71, of a standing one at 240 (the official file)
    for (pose, knee) in [
        (Some("sitting"), "present_position: 71 "),
        (None, "present_position: 240 "),
    ] {
        let mut s = sim(pose);
        let port = s.wait_line("the port", SOON, |l| l.starts_with("/dev/"));
        let (ok, out) = dxl(&sys, &["read", "-p", port.trim(), "13", "present_position"]);
        assert!(ok && out.contains(knee), "{pose:?}: {out}");
        s.signal(libc::SIGINT);
        assert!(s.wait_exit(SOON).success(), "{}", s.transcript());
    }
    // a pose that is not one is refused by name
    let mut bad = sim(Some("1,2,3"));
    assert!(!bad.wait_exit(SOON).success());
    assert!(
        bad.transcript().contains("--pose: 3 positions for 18"),
        "{}",
        bad.transcript()
    );
}

#[test]
fn the_bus_link_replaces_an_old_link_but_never_a_users_file() {
    let sys = System::new("dxl-link", "");
    let link = sys.dir.join("servos");
    let spawn = || {
        Proc::spawn(sys.bica(&[
            "sim",
            "servos",
            "--status-every-s",
            "0",
            "--eeprom",
            sys.dir.join("servos.eeprom").to_str().unwrap(),
            "--link",
            link.to_str().unwrap(),
        ]))
    };
    // a link left by an earlier bus (to a pty that is gone) is replaced
    std::os::unix::fs::symlink("/dev/pts/no-such-pty", &link).unwrap();
    let mut sim = spawn();
    let port = sim.wait_line("the port", SOON, |l| l.starts_with("/dev/"));
    assert_eq!(
        std::fs::read_link(&link).unwrap(),
        std::path::PathBuf::from(port.trim())
    );
    sim.signal(libc::SIGINT);
    sim.wait_exit(SOON);
    // a file of the user's at that path is refused and left as it was
    let _ = std::fs::remove_file(&link);
    std::fs::write(&link, "my notes").unwrap();
    let mut sim = spawn();
    let status = sim.wait_exit(SOON);
    assert!(!status.success(), "{}", sim.transcript());
    assert!(
        sim.transcript().contains("not a symbolic link"),
        "{}",
        sim.transcript()
    );
    assert_eq!(std::fs::read_to_string(&link).unwrap(), "my notes");
}
