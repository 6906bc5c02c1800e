//! `bica` as a program: configuration commands and argument checks. (These tests also make
//! `cargo test --workspace` build the binary that the system tests in `tests/` start.)

use std::process::Command;

const BICA: &str = env!("CARGO_BIN_EXE_bica");

fn bica(args: &[&str]) -> std::process::Output {
    Command::new(BICA).args(args).output().unwrap()
}

/// A new test directory: 0700, of an unpredictable name, never reached through a link another
/// user planted (kept afterwards, for a look).
fn scratch(prefix: &str) -> std::path::PathBuf {
    tempfile::Builder::new()
        .prefix(prefix)
        .tempdir()
        .unwrap()
        .keep()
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
    let dir = scratch("bica-cli-");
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
    // past Duration's range: an error, not a panic (exit 101)
    let out = bica(&["run", "--duration", "1e300"]);
    assert_eq!(out.status.code(), Some(1), "{out:?}");
    assert!(String::from_utf8_lossy(&out.stderr).contains("--duration"));
    // a share of a core, not silently clamped to 100
    for bench in ["ticks", "limbic"] {
        let out = bica(&["bench", bench, "--burn-percent", "200"]);
        assert_eq!(out.status.code(), Some(2), "{out:?}");
        let err = String::from_utf8_lossy(&out.stderr);
        assert!(
            err.contains("--burn-percent") && err.contains("0..=100"),
            "{err}"
        );
    }
}

#[test]
fn neural_izhikevich_prints_a_trace_with_spikes_and_draws_it() {
    let png = scratch("bica-izh-").join("plot.png");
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

/// Runs `bica args` to its end, killing it and failing if it takes longer than `limit` (a hang
/// is a failure, not a stuck test run).
fn bica_within(args: &[&str], limit: std::time::Duration) -> std::process::Output {
    use std::time::Instant;
    let mut child = Command::new(BICA)
        .args(args)
        .stdout(std::process::Stdio::piped())
        .stderr(std::process::Stdio::piped())
        .spawn()
        .unwrap();
    // drain both pipes off this thread, so a chatty child never blocks on a full pipe
    let (mut so, mut se) = (child.stdout.take().unwrap(), child.stderr.take().unwrap());
    let out = std::thread::spawn(move || {
        let mut v = Vec::new();
        std::io::Read::read_to_end(&mut so, &mut v).map(|_| v)
    });
    let err = std::thread::spawn(move || {
        let mut v = Vec::new();
        std::io::Read::read_to_end(&mut se, &mut v).map(|_| v)
    });
    let until = Instant::now() + limit;
    let status = loop {
        if let Some(s) = child.try_wait().unwrap() {
            break s;
        }
        if Instant::now() > until {
            let _ = child.kill();
            let _ = child.wait();
            panic!("bica {args:?} did not end within {limit:?}");
        }
        std::thread::sleep(std::time::Duration::from_millis(20));
    };
    std::process::Output {
        status,
        stdout: out.join().unwrap().unwrap(),
        stderr: err.join().unwrap().unwrap(),
    }
}

/// Generous for a debug build on a busy 2-core machine; only a hang comes near it.
const LIMIT: std::time::Duration = std::time::Duration::from_secs(120);

#[test]
fn neural_values_out_of_range_are_refused_naming_the_option_and_its_range() {
    let png = scratch("bica-range-").join("plot.png");
    let png = png.to_str().unwrap();
    for (args, option, range) in [
        // infinite outputs, whose plot never ended before the fix
        (
            &["jansen-rit", "--p", "1e308", "--plot", png][..],
            "--p",
            "0..=10000",
        ),
        // NaN membrane potentials
        (
            &["izhikevich", "--current", "1e308", "--plot", png],
            "--current",
            "-50..=50",
        ),
        (&["izhikevich", "--current", "51"], "--current", "-50..=50"),
        (&["izhikevich", "--current", "nan"], "--current", "-50..=50"),
        // an allocation of 64 GB
        (&["izhikevich", "--ms", "4294967295"], "--ms", "1..=1000000"),
        (&["izhikevich", "--ms", "0"], "--ms", "1..=1000000"),
        (
            &["izhikevich", "--euler-substeps", "0"],
            "--euler-substeps",
            "1..=1000",
        ),
        (
            &["izhikevich", "--euler-substeps", "4294967295"],
            "--euler-substeps",
            "1..=1000",
        ),
        (&["network", "--ms", "4294967295"], "--ms", "1..=1000000"),
        (&["field", "--stimulus", "1e38"], "--stimulus", "-100..=100"),
        (&["field", "--stimulus", "inf"], "--stimulus", "-100..=100"),
        (
            &["field", "--steps", "4294967295"],
            "--steps",
            "1..=10000000",
        ),
        (&["field", "--every", "0"], "--every", "1.."),
        (
            &["jansen-rit", "--p", "1e300", "--plot", png],
            "--p",
            "0..=10000",
        ),
        (&["jansen-rit", "--p=-1"], "--p", "0..=10000"),
        (&["jansen-rit", "--ms", "4294967295"], "--ms", "1..=1000000"),
    ] {
        let mut full = vec!["neural"];
        full.extend(args);
        let out = bica_within(&full, LIMIT);
        let err = String::from_utf8_lossy(&out.stderr);
        // clap's usage error: refused before anything runs, not a crash (no signal, no 101)
        assert_eq!(out.status.code(), Some(2), "{full:?}: {err}");
        assert!(
            err.contains(option) && err.contains(range),
            "{full:?} must name {option} and {range}: {err}"
        );
        assert!(out.stdout.is_empty(), "{full:?} printed before refusing");
    }
    assert!(!std::path::Path::new(png).exists(), "nothing was drawn");
}

#[test]
fn negative_values_are_taken_with_a_space() {
    let out = bica_within(
        &["neural", "izhikevich", "--current", "-5", "--ms", "200"],
        LIMIT,
    );
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let csv = String::from_utf8(out.stdout).unwrap();
    let v: Vec<f64> = csv
        .lines()
        .skip(1)
        .map(|l| l.split(',').nth(1).unwrap().parse().unwrap())
        .collect();
    assert_eq!(v.len(), 200);
    // an inhibitory current holds the cell below its rest of -70 mV, without a spike
    assert!(v.iter().all(|&v| v < -70.0), "{:?}", &v[..10]);
    let out = bica_within(
        &["neural", "field", "--stimulus", "-3", "--steps", "20"],
        LIMIT,
    );
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
}

/// Every number in the CSV's `column`, which must all parse and be finite.
fn finite_column(csv: &[u8], column: usize) -> Vec<f64> {
    let csv = std::str::from_utf8(csv).unwrap();
    csv.lines()
        .skip(1)
        .map(|l| {
            let v: f64 = l.split(',').nth(column).unwrap().parse().unwrap();
            assert!(v.is_finite(), "{l}");
            v
        })
        .collect()
}

#[test]
fn the_models_stay_finite_at_the_edges_of_their_ranges() {
    for cell in ["rs", "ib", "ch", "fs", "lts", "tc", "rz"] {
        for current in ["-50", "50"] {
            for scheme in [
                &[][..],
                &["--euler-substeps", "1"],
                &["--euler-substeps", "1000"],
            ] {
                let mut args = vec![
                    "neural",
                    "izhikevich",
                    "--type",
                    cell,
                    "--current",
                    current,
                    "--ms",
                    "500",
                ];
                args.extend(scheme);
                let out = bica_within(&args, LIMIT);
                assert!(out.status.success(), "{args:?}");
                assert_eq!(finite_column(&out.stdout, 1).len(), 500, "{args:?}");
            }
        }
    }
    for p in ["0", "10000"] {
        let out = bica_within(&["neural", "jansen-rit", "--p", p, "--ms", "3000"], LIMIT);
        assert!(out.status.success(), "--p {p}");
        assert_eq!(finite_column(&out.stdout, 1).len(), 3000);
    }
    for s in ["-100", "100"] {
        let out = bica_within(
            &[
                "neural",
                "field",
                "--preset",
                "memory",
                "--stimulus",
                s,
                "--steps",
                "400",
            ],
            LIMIT,
        );
        assert!(out.status.success(), "--stimulus {s}");
        assert_eq!(finite_column(&out.stdout, 2).len(), 40 * 100);
    }
}

#[test]
fn the_field_keeps_only_the_steps_it_draws() {
    // 10^6 steps of 100 cells were 400 MB kept for the heat map; with 256 MB of address space
    // the run aborted. Now at most 1000 steps are kept.
    let png = scratch("bica-field-").join("plot.png");
    let out = Command::new("prlimit")
        .arg("--as=256000000")
        .arg(BICA)
        .args([
            "neural", "field", "--steps", "1000000", "--every", "1000000", "--plot",
        ])
        .arg(&png)
        .output()
        .expect("prlimit (util-linux) runs");
    assert!(
        out.status.success(),
        "{:?}: {}",
        out.status,
        String::from_utf8_lossy(&out.stderr)
    );
    assert_eq!(String::from_utf8(out.stdout).unwrap().lines().count(), 101);
    assert!(std::fs::metadata(&png).unwrap().len() > 1000, "drawn");
    let _ = std::fs::remove_file(png);
}

/// Runs `bica args` with stdout a pipe whose reader has already gone, as `bica ... | head`
/// leaves it once head has read its lines.
fn into_closed_pipe(args: &[&str]) -> std::process::Output {
    let (reader, writer) = std::io::pipe().unwrap();
    drop(reader);
    let child = Command::new(BICA)
        .args(args)
        .stdout(writer)
        .stderr(std::process::Stdio::piped())
        .spawn()
        .unwrap();
    child.wait_with_output().unwrap()
}

fn assert_quiet(args: &[&str], out: &std::process::Output) {
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        out.status.success(),
        "bica {args:?} into a closed pipe: {:?}: {err}",
        out.status
    );
    for noise in ["error", "panicked", "Broken pipe"] {
        assert!(!err.contains(noise), "bica {args:?} said {noise:?}: {err}");
    }
}

#[test]
fn a_reader_that_went_away_ends_every_command_quietly() {
    let dir = scratch("bica-pipe-");
    let file = dir.join("c.toml");
    std::fs::write(&file, "[daemons.kinect]\npriority = 47\n").unwrap();
    let file = file.to_str().unwrap();
    let bench = dir.join("bench");
    let bench = bench.to_str().unwrap();
    for args in [
        &["config", "show"][..],
        &["config", "check", file],
        &["neural", "izhikevich"],
        &["neural", "network", "--ms", "50"],
        &["neural", "field"],
        &["neural", "jansen-rit"],
        &["motor", "gestures"],
        &["motor", "play", "salute"],
        &["limbic", "compare", "--per-phase", "1"],
        &["bench", "limbic", "--seconds", "0.5", "--out", bench],
        &[
            "bench",
            "limbic",
            "--seconds",
            "0.5",
            "--json",
            "--out",
            bench,
        ],
        &["bench", "ticks", "--seconds", "0.5", "--out", bench],
    ] {
        assert_quiet(args, &into_closed_pipe(args));
    }

    // the servo tool, against a virtual bus
    let eeprom = dir.join("servos.eeprom");
    let mut sim = Command::new(BICA)
        .args([
            "sim",
            "servos",
            "--ids",
            "1-3",
            "--status-every-s",
            "0",
            "--eeprom",
        ])
        .arg(&eeprom)
        .stdout(std::process::Stdio::piped())
        .stderr(std::process::Stdio::null())
        .spawn()
        .unwrap();
    let mut port = String::new();
    std::io::BufRead::read_line(
        &mut std::io::BufReader::new(sim.stdout.take().unwrap()),
        &mut port,
    )
    .unwrap();
    let port = port.trim();
    for args in [
        &[
            "dxl",
            "scan",
            "--port",
            port,
            "--ids",
            "1-3",
            "--wait-ms",
            "250",
        ][..],
        &["dxl", "ping", "--port", port, "2", "--wait-ms", "250"],
        &[
            "dxl",
            "read",
            "--port",
            port,
            "2",
            "present_position",
            "--wait-ms",
            "250",
        ],
        &[
            "dxl",
            "monitor",
            "--port",
            port,
            "--ids",
            "1-3",
            "--count",
            "2",
            "--wait-ms",
            "250",
        ],
    ] {
        assert_quiet(args, &into_closed_pipe(args));
    }
    let _ = sim.kill();
    let _ = sim.wait();

    // the virtual bus itself: it cannot say where it is, so it stops, leaving no link behind
    let link = dir.join("servos-link");
    let link_s = link.to_str().unwrap();
    let args = [
        "sim",
        "servos",
        "--ids",
        "1",
        "--status-every-s",
        "0",
        "--link",
        link_s,
        "--eeprom",
    ];
    let mut full = args.to_vec();
    full.push(eeprom.to_str().unwrap());
    assert_quiet(&full, &into_closed_pipe(&full));
    assert!(
        std::fs::symlink_metadata(&link).is_err(),
        "link left behind"
    );
    let _ = std::fs::remove_dir_all(dir);
}

#[test]
fn perception_evaluate_names_a_bad_file_and_refuses_a_linked_report() {
    let dir = scratch("bica-evaluate");
    let stderr = |args: &[&str]| {
        let out = bica(args);
        assert!(!out.status.success(), "{args:?} succeeded");
        String::from_utf8(out.stderr).unwrap()
    };
    let missing = dir.join("none.csv");
    let e = stderr(&[
        "perception",
        "evaluate",
        "--data",
        missing.to_str().unwrap(),
    ]);
    assert!(
        e.contains("reading the dataset") && e.contains("none.csv"),
        "{e}"
    );
    assert!(!e.contains("panicked"), "{e}");
    // a file of the first dataset version (no colour or height patches)
    let old = dir.join("old.csv");
    std::fs::write(
        &old,
        "scene,frame,colour,shape,r,g,b,dx_m,dy_m,ratio,fill,height_m,flat_top,pixels,patch\n",
    )
    .unwrap();
    let e = stderr(&[
        "perception",
        "evaluate",
        "--train",
        old.to_str().unwrap(),
        "--test",
        old.to_str().unwrap(),
    ]);
    assert!(
        e.contains("old.csv, line 1") && e.contains("older version"),
        "{e}"
    );
    // a dataset with no samples
    let empty = dir.join("empty.csv");
    std::fs::write(
        &empty,
        format!(
            "{}\n{}\n",
            bica_perception_lab::dataset::CSV_VERSION_LINE,
            bica_perception_lab::dataset::CSV_HEADER
        ),
    )
    .unwrap();
    let e = stderr(&["perception", "evaluate", "--data", empty.to_str().unwrap()]);
    assert!(e.contains("no samples"), "{e}");
    // --train without --test, or nothing at all
    let e = stderr(&["perception", "evaluate", "--train", old.to_str().unwrap()]);
    assert!(e.contains("--test"), "{e}");
    let e = stderr(&["perception", "evaluate"]);
    assert!(e.contains("--data"), "{e}");
    // the report's directory through a symbolic link is refused, before any training
    let link = dir.join("link");
    std::os::unix::fs::symlink(&dir, &link).unwrap();
    let e = stderr(&[
        "perception",
        "evaluate",
        "--data",
        empty.to_str().unwrap(),
        "--report",
        link.to_str().unwrap(),
    ]);
    assert!(e.contains("symbolic link"), "{e}");
}

/// Issue 25's probe: a FIFO at an input path hung these commands in `open`, a link to
/// /dev/zero was read for a gigabyte, and a 50 MB file was taken. Each loader now reads through
/// the one checked opener: a regular file within its kind's cap, or a clear refusal at once.
#[test]
fn every_loader_refuses_a_fifo_a_device_and_an_oversized_file_at_once() {
    let dir = scratch("bica-inputs-");
    let fifo = dir.join("fifo");
    assert!(
        Command::new("mkfifo")
            .arg(&fifo)
            .status()
            .unwrap()
            .success()
    );
    let zero = dir.join("zero");
    std::os::unix::fs::symlink("/dev/zero", &zero).unwrap();
    let big = dir.join("big");
    std::fs::write(&big, vec![b'#'; 50 * 1024 * 1024]).unwrap();
    let out = dir.join("out");
    let out = out.to_str().unwrap();
    let commands = |bad: &str| -> Vec<Vec<String>> {
        [
            vec!["config", "check", bad],
            vec!["--config", bad, "config", "show"],
            vec!["run", "--duration", "1", "--session", bad],
            vec!["world", "render", "--out", out, "--scene", bad],
            vec!["motor", "pages", bad],
            vec!["motor", "play", "1", "--motions", bad],
        ]
        .into_iter()
        .map(|c| c.into_iter().map(str::to_owned).collect())
        .collect()
    };
    for (bad, says) in [
        (&fifo, "a FIFO"),
        (&zero, "a character device"),
        (&big, "larger than"),
    ] {
        for args in commands(bad.to_str().unwrap()) {
            let args: Vec<&str> = args.iter().map(String::as_str).collect();
            let o = bica_within(&args, LIMIT);
            let err = String::from_utf8_lossy(&o.stderr);
            assert!(!o.status.success(), "bica {args:?} took {bad:?}");
            assert!(
                err.contains(says) && err.contains(bad.to_str().unwrap()),
                "bica {args:?}: {err}"
            );
        }
    }
    let _ = std::fs::remove_dir_all(dir);
}

/// Issue 25's probe: `config check` said ok to an `ipc.root` that `bica run` refuses.
#[test]
fn config_check_refuses_the_ipc_root_that_run_refuses() {
    let dir = scratch("bica-root-");
    let file = dir.join("shared-root.toml");
    std::fs::write(&file, "[ipc]\nroot = \"/tmp/\"\n").unwrap();
    let check = bica(&["config", "check", file.to_str().unwrap()]);
    let said = String::from_utf8_lossy(&check.stderr);
    assert!(!check.status.success(), "{said}");
    assert!(
        said.contains("ipc.root") && said.contains("/tmp/"),
        "{said}"
    );
    // and run refuses it for the same reason, before anything starts
    let run = bica_within(
        &["--config", file.to_str().unwrap(), "run", "--duration", "1"],
        LIMIT,
    );
    assert!(!run.status.success());
    assert!(String::from_utf8_lossy(&run.stderr).contains("/tmp/"));
    // a root that does not exist yet is fine: run makes it private
    let fresh = dir.join("fresh-root.toml");
    std::fs::write(
        &fresh,
        format!("[ipc]\nroot = \"{}/ipc/\"\n", dir.display()),
    )
    .unwrap();
    let check = bica(&["config", "check", fresh.to_str().unwrap()]);
    assert!(
        check.status.success(),
        "{}",
        String::from_utf8_lossy(&check.stderr)
    );
    assert!(!dir.join("ipc").exists(), "a check makes nothing");
    let _ = std::fs::remove_dir_all(dir);
}

/// Issue 25's probe: a motion file's error repeated its cause.
#[test]
fn a_missing_motion_file_is_named_with_its_cause_once() {
    let o = bica(&["motor", "pages", "/nonexistent/bica/poses.mtn"]);
    assert!(!o.status.success());
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(err.matches("No such file or directory").count(), 1, "{err}");
    assert_eq!(
        err.matches("/nonexistent/bica/poses.mtn").count(),
        1,
        "{err}"
    );
}
