//! `bica motor` with ROBOTIS's own Type A motion file (`hw/robot/bio_prm_humanoidtypea_en.mtn`):
//! its pages listed, played by name or number with the file's timing and no pose clipped, a
//! looping page stopped through its exit page; and a robot description with a joint too narrow
//! to hold a position refused by name.

use bica_tests::{Proc, SOON, System};

const OFFICIAL: &str = concat!(
    env!("CARGO_MANIFEST_DIR"),
    "/../hw/robot/bio_prm_humanoidtypea_en.mtn"
);

/// Runs `bica motor <args>`: whether it succeeded, its stdout lines and its whole transcript.
fn motor(sys: &System, args: &[&str]) -> (bool, Vec<String>, String) {
    let mut all = vec!["motor"];
    all.extend_from_slice(args);
    let mut p = Proc::spawn(sys.bica(&all));
    let ok = p.wait_exit(SOON).success();
    let out = p.transcript();
    let lines = out
        .lines()
        .filter_map(|l| l.strip_prefix("out| "))
        .map(str::to_owned)
        .collect();
    (ok, lines, out)
}

/// The CSV rows `(t_s, id, angle_deg)`.
fn rows(lines: &[String]) -> Vec<(f64, u8, f64)> {
    lines
        .iter()
        .skip(1)
        .map(|l| {
            let v: Vec<&str> = l.split(',').collect();
            (
                v[0].parse().unwrap(),
                v[1].parse().unwrap(),
                v[2].parse().unwrap(),
            )
        })
        .collect()
}

/// The angle of a raw position, as the file's convention gives it.
fn deg(raw: f64) -> f64 {
    (raw - 511.5) * 300.0 / 1023.0
}

#[test]
fn the_official_files_pages_are_listed_and_play_by_number_and_name_unclipped() {
    let sys = System::new("motor-official", "");
    let (ok, lines, out) = motor(&sys, &["pages", OFFICIAL]);
    assert!(ok, "{out}");
    let line = |n: &str| {
        lines
            .iter()
            .find(|l| l.trim_start().starts_with(n))
            .unwrap()
    };
    // Bow by hand: 0.296 + 0.496 + 1.496 + 1.0 + 0.296 + 0.4 s at rate 1.0
    assert!(line("1 Bow").ends_with("3.98 s"), "{out}");
    assert!(
        line("14 R blocking").contains("loops until stopped (exit page 15)"),
        "{out}"
    );
    assert!(
        !lines.iter().any(|l| l.contains("250")),
        "unnamed pages are not listed"
    );

    // Bow, by its number: it takes its 3.98 s and bows as deep as the file (the hips at 97 /
    // 926, -121.6 degrees, where the old limits stopped them at -91.7)
    let (ok, lines, out) = motor(&sys, &["play", "1", "--motions", OFFICIAL]);
    assert!(ok, "{out}");
    assert!(!out.contains("clamped"), "{out}");
    let r = rows(&lines);
    let end = r.last().unwrap().0;
    assert!((3.98..=4.0).contains(&end), "ends at {end}");
    let hip = r
        .iter()
        .filter(|x| x.1 == 11)
        .map(|x| x.2)
        .fold(f64::MAX, f64::min);
    assert!((hip - deg(97.0)).abs() < 0.01, "the hip bends to {hip}");
    let left_hip = r
        .iter()
        .filter(|x| x.1 == 12)
        .map(|x| x.2)
        .fold(f64::MIN, f64::max);
    assert!((left_hip - deg(926.0)).abs() < 0.01, "{left_hip}");

    // and by name, whatever the case: the same motion
    let (ok, by_name, out) = motor(&sys, &["play", "bow", "--motions", OFFICIAL]);
    assert!(ok, "{out}");
    assert_eq!(by_name, lines);

    // a number past the file, or a name it lacks, is refused with what there is
    let (ok, _, out) = motor(&sys, &["play", "256", "--motions", OFFICIAL]);
    assert!(
        !ok && out.contains("no page `256`") && out.contains("1 to 255"),
        "{out}"
    );
    let (ok, _, out) = motor(&sys, &["play", "moonwalk", "--motions", OFFICIAL]);
    assert!(!ok && out.contains("14 R blocking"), "{out}");
    // an empty page cannot start
    let (ok, _, out) = motor(&sys, &["play", "250", "--motions", OFFICIAL]);
    assert!(
        !ok && out.contains("page 250") && out.contains("no steps"),
        "{out}"
    );
}

#[test]
fn a_looping_page_plays_until_stopped_then_through_its_exit_page() {
    let sys = System::new("motor-loop", "");
    // R blocking (page 14) repeats itself; stopped after 1.5 s, it finishes its round and plays
    // page 15, which ends in the stance
    let (ok, lines, out) = motor(
        &sys,
        &[
            "play",
            "R blocking",
            "--motions",
            OFFICIAL,
            "--stop-after",
            "1.5",
        ],
    );
    assert!(ok, "{out}");
    assert!(out.contains("stopped"), "{out}");
    let r = rows(&lines);
    let end = r.last().unwrap().0;
    assert!(end > 1.5 && end < 10.0, "ends at {end}");
    // page 15's last step: the file's stance (servo 1 at 235, servo 3 at 279)
    let last: Vec<&(f64, u8, f64)> = r.iter().filter(|x| x.0 == end).collect();
    let at = |id: u8| last.iter().find(|x| x.1 == id).unwrap().2;
    assert!((at(1) - deg(235.0)).abs() < 0.01, "{}", at(1));
    assert!((at(3) - deg(279.0)).abs() < 0.01, "{}", at(3));
    // left longer, it blocks longer: it loops, it does not end on its own
    let (ok, lines, out) = motor(
        &sys,
        &["play", "14", "--motions", OFFICIAL, "--stop-after", "6"],
    );
    assert!(ok, "{out}");
    let later = rows(&lines).last().unwrap().0;
    assert!(later > 6.0 && later > end + 3.0, "{later} vs {end}");
    let (ok, _, out) = motor(
        &sys,
        &["play", "14", "--motions", OFFICIAL, "--stop-after", "-1"],
    );
    assert!(!ok && out.contains("--stop-after"), "{out}");
}

#[test]
fn a_joint_narrower_than_one_raw_step_is_refused_by_name() {
    let sys = System::new("motor-narrow", "");
    // the right elbow limited to 0.001..0.002 rad: no raw position lies inside (one step is
    // 0.0051 rad); rounding inwards used to leave lower 512 > upper 511 and every clamp panicked
    let urdf = bica_hw::bioloid::EMBEDDED_URDF;
    let at = urdf.find("<joint name=\"r_elbow\"").unwrap();
    let l = at + urdf[at..].find("<limit ").unwrap();
    let e = l + urdf[l..].find(" effort=").unwrap();
    let text = format!(
        "{}<limit lower=\"0.001\" upper=\"0.002\"{}",
        &urdf[..l],
        &urdf[e..]
    );
    let file = sys.dir.join("narrow.urdf");
    std::fs::write(&file, text).unwrap();
    let (ok, _, out) = motor(&sys, &["play", "salute", "--urdf", file.to_str().unwrap()]);
    assert!(!ok, "{out}");
    assert!(
        out.contains("narrow.urdf") && out.contains("r_elbow") && out.contains("no raw position"),
        "{out}"
    );
    assert!(!out.contains("panicked"), "{out}");
}
