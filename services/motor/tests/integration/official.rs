//! ROBOTIS's own Type A motion file (`hw/robot/bio_prm_humanoidtypea_en.mtn`, 255 pages) read
//! and played as RoboPlus plays it, and every one of its poses within the robot's joint limits.

use std::sync::Arc;

use bica_hw::bioloid::Bioloid;
use bica_motor::motion::{Frame, Player};
use bica_motor::mtn::{MotionFile, SLOTS};

const PATH: &str = concat!(
    env!("CARGO_MANIFEST_DIR"),
    "/../../hw/robot/bio_prm_humanoidtypea_en.mtn"
);

fn text() -> String {
    std::fs::read_to_string(PATH).unwrap()
}

fn official() -> Arc<MotionFile> {
    Arc::new(MotionFile::read(std::path::Path::new(PATH)).unwrap())
}

/// The playing step of the player, ms.
const DT: f64 = 0.001;

/// Plays until done or `limit_s`; the time it took and the last frame.
fn play_until_done(p: &mut Player, limit_s: f64, mut each: impl FnMut(&Frame)) -> (f64, Frame) {
    let mut t = 0.0;
    let mut f = p.advance(0.0);
    while !f.done && t < limit_s {
        f = p.advance(DT);
        t += DT;
        each(&f);
    }
    (t, f)
}

#[test]
fn the_official_file_parses_into_its_255_pages() {
    let f = official();
    assert_eq!(f.pages.len(), 255);
    assert!(f.enabled[1..=18].iter().all(|&e| e) && !f.enabled[0] && !f.enabled[19]);
    let bow = f.page(1).unwrap();
    assert_eq!(bow.name, "Bow");
    assert_eq!((bow.next, bow.exit, bow.repeat), (0, 0, 1));
    assert_eq!((bow.speed_rate, bow.inertial_force), (1.0, 32));
    // line 7 of the file, `play_param=0 0 1 1.0 32`, is what was refused before
    assert!(
        text()
            .lines()
            .nth(6)
            .unwrap()
            .starts_with("play_param=0 0 1 1.0 32")
    );
    let walk = f.select("F_M_L").unwrap();
    assert_eq!((walk.number, walk.next, walk.exit), (36, 37, 37));
    assert_eq!((walk.speed_rate, walk.inertial_force), (2.7, 5));
    assert_eq!(f.select("r blocking").unwrap().inertial_force, 4);
    // the trailing blanks of "B getup  " are not part of its name
    assert_eq!(f.select("B getup").unwrap().number, 28);
    assert_eq!(f.select("28").unwrap().name, "B getup");
    // the rates the file uses: 0.5 to 2.7
    let rates: Vec<f64> = f.pages.iter().map(|p| p.speed_rate).collect();
    let (lo, hi) = rates
        .iter()
        .fold((f64::MAX, 0.0f64), |(a, b), &r| (a.min(r), b.max(r)));
    assert_eq!((lo, hi), (0.5, 2.7));
    assert_eq!(f.pages.iter().map(|p| p.steps.len()).sum::<usize>(), 1466);
}

#[test]
fn named_pages_play_for_the_time_their_steps_give() {
    let f = official();
    // worked out by hand from the file's steps (pause + time, over the speed rate):
    // Bow, rate 1.0: 0.296 + 0.496 + (0.496 + 1.0) + 1.0 + 0.296 + 0.4
    // Bravo, rate 1.5, pages 2 -> 3 -> 4: (2.0 + 4 * 0.496) + (1.0 + 4 * 0.496)
    //   + (1.0 + 4 * 0.496 + 1.496 + 2.0), over 1.5
    // Clapping, rate 2.0: 0.072 + (0.096 + 0.2) + 1.0, over 2
    let cases = [
        ("Bow", 3.984),
        ("Bravo", 13.448 / 1.5),
        ("Clapping", 1.368 / 2.0),
    ];
    for (name, want) in cases {
        let page = f.select(name).unwrap();
        let d = f.duration_s(page.number).unwrap();
        assert!((d - want).abs() < 1e-9, "{name}: {d} s, by hand {want} s");
        let mut p = Player::new(&f, page.number, [512.0; SLOTS]).unwrap();
        let (t, end) = play_until_done(&mut p, 60.0, |_| {});
        assert!(end.done, "{name} ends");
        assert!(
            (t - want).abs() < 3.0 * DT,
            "{name}: played {t} s, by hand {want} s"
        );
    }
    // Bow's deepest point, at its third step's end (0.296 + 0.496 + 1.0 s): the hips at 97 / 926
    let mut p = Player::new(&f, 1, [512.0; SLOTS]).unwrap();
    let fr = p.advance(1.792 + 0.2);
    assert_eq!(
        (fr.positions[11].round(), fr.positions[12].round()),
        (97.0, 926.0)
    );
}

/// The file's standing pose (page "Walk Ready"), as a player's start.
fn stance(f: &MotionFile) -> [f64; SLOTS] {
    f.select("Walk Ready").unwrap().steps[0]
        .positions
        .map(f64::from)
}

/// The page a stop ends in, by following the exit pages from `n` (at most `limit` hops).
fn last_exit_page(f: &MotionFile, mut n: usize) -> usize {
    for _ in 0..f.pages.len() {
        match f.page(n).map(|p| p.exit) {
            Some(e) if f.page(e).is_some_and(|q| !q.steps.is_empty()) => n = e,
            _ => return n,
        }
    }
    panic!("the exit chain from page {n} does not end");
}

#[test]
fn every_named_page_plays_with_no_pose_clipped_and_loops_stop_through_their_exit_pages() {
    let f = official();
    let robot = Bioloid::embedded();
    let named: Vec<usize> = f.named_pages().map(|p| p.number).collect();
    assert!(named.len() > 100, "{} named pages", named.len());
    let (mut loops, mut ends) = (0, 0);
    for n in named {
        let name = f.page(n).unwrap().name.clone();
        let mut clipped = 0;
        let mut check = |fr: &Frame| {
            for id in 1..=18u8 {
                let goal = fr.positions[usize::from(id)].round() as u16;
                clipped += usize::from(robot.clamp(id, goal).1);
            }
        };
        // from the official stance (512 is outside the hip yaw's range)
        let mut p = Player::new(&f, n, stance(&f)).unwrap();
        match f.duration_s(n) {
            Some(d) => {
                let (t, end) = play_until_done(&mut p, d + 1.0, &mut check);
                assert!(end.done && (t - d).abs() < 3.0 * DT, "{name}: {t} s of {d}");
                ends += 1;
            }
            None => {
                // it loops: 20 s later it is still playing
                let (_, fr) = play_until_done(&mut p, 20.0, &mut check);
                assert!(!fr.done, "{name} loops until stopped");
                let at = fr.page;
                p.stop();
                let (_, end) = play_until_done(&mut p, 60.0, &mut check);
                assert!(end.done, "{name} stops");
                let last = last_exit_page(&f, at);
                assert_eq!(end.page, last, "{name}: stopped in page {at}");
                let pose = &f.page(last).unwrap().steps.last().unwrap().positions;
                for (id, (&at, &want)) in
                    end.positions.iter().zip(pose).enumerate().skip(1).take(18)
                {
                    assert_eq!(at, f64::from(want), "{name}: servo {id}");
                }
                loops += 1;
            }
        }
        assert_eq!(clipped, 0, "{name}: goals clipped by the joint limits");
    }
    // the blocks, the defence, the balance and the walks loop
    assert!(loops >= 4 && ends >= 20, "{loops} loops, {ends} ends");
}

#[test]
fn a_self_looping_page_loops_until_stopped_then_plays_its_exit_page() {
    let f = official();
    // R blocking: page 14, next page itself, exit page 15
    let block = f.select("R blocking").unwrap();
    assert_eq!((block.number, block.next, block.exit), (14, 14, 15));
    let mut p = Player::new(&f, 14, [512.0; SLOTS]).unwrap();
    for _ in 0..20_000 {
        let fr = p.advance(DT);
        assert!(!fr.done && fr.page == 14);
    }
    p.stop();
    let mut seen_15 = false;
    let (_, end) = play_until_done(&mut p, 10.0, |fr| seen_15 |= fr.page == 15);
    assert!(seen_15 && end.done && end.page == 15);
    let pose = &f.page(15).unwrap().steps.last().unwrap().positions;
    assert_eq!(end.positions[3], f64::from(pose[3]));

    // a walk is a ring of pages (36 -> 37 -> 38 -> 39 -> 36) and stops through the chain of
    // exit pages: stopped in F_M_L (36), it plays 37, then F_E_R (42) and 43
    let mut p = Player::new(&f, 36, [512.0; SLOTS]).unwrap();
    let mut ring = [false; 40];
    for _ in 0..10_000 {
        ring[p.advance(DT).page.min(39)] = true;
    }
    assert!(
        ring[36] && ring[37] && ring[38] && ring[39],
        "the walk goes round"
    );
    while p.advance(DT).page != 36 {}
    p.stop();
    let mut order = vec![36];
    let (_, end) = play_until_done(&mut p, 10.0, |fr| {
        if order.last() != Some(&fr.page) {
            order.push(fr.page);
        }
    });
    assert!(end.done);
    assert_eq!(order, [36, 37, 42, 43]);
}

#[test]
fn every_exit_chain_of_the_file_ends() {
    let f = official();
    for p in &f.pages {
        last_exit_page(&f, p.number);
    }
}

#[test]
fn no_step_value_of_the_official_file_for_ids_1_to_18_is_clipped_by_the_joint_limits() {
    let f = official();
    let robot = Bioloid::embedded();
    let (mut values, mut clipped) = (0, Vec::new());
    for p in &f.pages {
        for (k, s) in p.steps.iter().enumerate() {
            for id in 1..=18u8 {
                values += 1;
                let v = s.positions[usize::from(id)];
                if robot.clamp(id, v).1 {
                    clipped.push(format!("page {} step {} servo {id}: {v}", p.number, k + 1));
                }
            }
        }
    }
    assert_eq!(values, 26_388);
    assert!(
        clipped.is_empty(),
        "{} clipped: {:?}",
        clipped.len(),
        clipped
    );
    // and the left/right mirror convention the limits use holds for the file's stance
    let stance = &f.select("Walk Ready").unwrap().steps[0].positions;
    for r in [1, 3, 5, 9, 11, 13, 15, 17] {
        assert_eq!(stance[r] + stance[r + 1], 1023, "servos {r}/{}", r + 1);
    }
}

#[test]
fn malformed_variants_of_the_official_file_are_refused_with_their_line_number() {
    let good = text();
    let lines: Vec<&str> = good.lines().collect();
    let with_line = |n: usize, new: &str| {
        let mut l = lines.clone();
        l[n - 1] = new;
        l.join("\n")
    };
    let step19 = lines[18].replacen("800", "1800", 1);
    let step20 = lines[19].replace(" 0.000 0.496", " 0.000");
    let cases = [
        (
            with_line(7, "play_param=0 0 1 1,0 32"),
            7,
            "speed rate `1,0`",
        ),
        (
            with_line(7, "play_param=0 0 1 -1.0 32"),
            7,
            "speed rate `-1.0`",
        ),
        (with_line(7, "play_param=0 0 1 1.0"), 7, "4 values"),
        (with_line(19, &step19), 19, "`1800` is not a position"),
        (with_line(20, &step20), 20, "values"),
        (with_line(3, "enable=0 1 1"), 3, "3 values, expected 26"),
    ];
    for (text, line, what) in cases {
        let e = MotionFile::parse("official.mtn", &text)
            .unwrap_err()
            .to_string();
        assert!(
            e.contains(&format!("official.mtn:{line}:")) && e.contains(what),
            "{e}"
        );
    }
    // cut short inside a page
    let cut = lines[..lines.len() - 3].join("\n");
    let e = MotionFile::parse("official.mtn", &cut)
        .unwrap_err()
        .to_string();
    assert!(e.contains("no page_end"), "{e}");
}
