//! The thesis's gestures as a built-in motion library: the four action sets' gestures
//! (a1 clapping, salute; a2 arm shake, head shake; a3 opening two arms; a4 hide face, look to
//! ground) and the game's (show chest, show head, show leg, arms up, stand up, sit down), one
//! page each of a motion file, played like any RoboPlus page.
//!
//! Every gesture starts from and ends at the official stance of ROBOTIS's Type A motion file
//! (`hw/robot/bio_prm_humanoidtypea_en.mtn`: the pose its "Walk Ready" page holds and its Bow,
//! Stand up and Clap end pages end in; "sit down" stays seated). A pose is written as the right
//! side's servo angles in degrees (0 = raw 511.5, 300/1023 degrees per step, as the file uses),
//! and the left side mirrors it: the Bioloid's left servos are mounted mirror-wise, so in the
//! file a left servo's position is 1023 minus its right partner's. Joints a pose does not name
//! keep the stance. The angles follow the file's own poses where it has the gesture (clapping
//! is its Clap ready / Clapping, sit down and stand up are its pages) and stay within the range
//! its poses span elsewhere (salute near its Scratch head, arms up near its Bravo); they are not
//! tuned on a robot, and an owner replaces them with pages of their own (`.mtn`). The Type A has
//! no neck servo: "head shake" turns the upper body on the hip-yaw joints, "look to ground"
//! bends at the hips.

use bica_hw::units;
use bica_shm_types::task;

use crate::mtn::{MotionFile, Page, SLOTS, Step};
/// A gesture of the library.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Gesture {
    /// a1.
    Clapping,
    /// a1.
    Salute,
    /// a2.
    ArmShake,
    /// a2 (turning the body: the Type A has no neck servo).
    HeadShake,
    /// a3.
    OpeningTwoArms,
    /// a4.
    HideFace,
    /// a4.
    LookToGround,
    /// Game.
    ShowChest,
    /// Game.
    ShowHead,
    /// Game.
    ShowLeg,
    /// Game.
    ArmsUp,
    /// Game.
    StandUp,
    /// Game.
    SitDown,
}

impl Gesture {
    /// All of them, action-set gestures first in the limbic system's order.
    pub const ALL: [Gesture; 13] = [
        Gesture::Clapping,
        Gesture::Salute,
        Gesture::ArmShake,
        Gesture::HeadShake,
        Gesture::OpeningTwoArms,
        Gesture::HideFace,
        Gesture::LookToGround,
        Gesture::ShowChest,
        Gesture::ShowHead,
        Gesture::ShowLeg,
        Gesture::ArmsUp,
        Gesture::StandUp,
        Gesture::SitDown,
    ];

    /// The name of its page.
    pub fn name(self) -> &'static str {
        match self {
            Gesture::Clapping => "clapping",
            Gesture::Salute => "salute",
            Gesture::ArmShake => "arm_shake",
            Gesture::HeadShake => "head_shake",
            Gesture::OpeningTwoArms => "opening_two_arms",
            Gesture::HideFace => "hide_face",
            Gesture::LookToGround => "look_to_ground",
            Gesture::ShowChest => "show_chest",
            Gesture::ShowHead => "show_head",
            Gesture::ShowLeg => "show_leg",
            Gesture::ArmsUp => "arms_up",
            Gesture::StandUp => "stand_up",
            Gesture::SitDown => "sit_down",
        }
    }

    /// The gesture named `name`.
    pub fn by_name(name: &str) -> Option<Gesture> {
        Self::ALL.into_iter().find(|g| g.name() == name)
    }

    /// The gesture of the limbic system's number (its `Gesture as u32`, 0-6).
    pub fn from_limbic(n: u32) -> Option<Gesture> {
        Self::ALL.get(n as usize).copied().filter(|_| n < 7)
    }

    /// The page that shows a person's gesture (a game's demonstration), if the robot has one.
    /// "Show face" is the hide-face page too: it ends with the hands away from the face, the
    /// reveal of peek-a-boo. Pointing is a `PointRequest` (it needs a target); looking, idling
    /// and being distracted are nothing the robot demonstrates.
    pub fn demonstrating(g: task::Gesture) -> Option<Gesture> {
        use task::Gesture as G;
        Some(match g {
            G::ArmsUp => Gesture::ArmsUp,
            G::ShowChest => Gesture::ShowChest,
            G::ShowHead => Gesture::ShowHead,
            G::ShowLeg => Gesture::ShowLeg,
            G::StandUp => Gesture::StandUp,
            G::SitDown => Gesture::SitDown,
            G::HideFace | G::ShowFace => Gesture::HideFace,
            G::Clapping => Gesture::Clapping,
            G::Salute => Gesture::Salute,
            G::Pointing | G::Looking | G::Idle | G::Distracted => return None,
        })
    }
}

/// Positions of IDs 1-18 (index = ID - 1).
type Pose = [u16; 18];

/// The official stance: ROBOTIS's Type A file, page 31 "Walk Ready" (IDs 1-18).
pub const STANCE: Pose = [
    235, 788, 279, 744, 462, 561, 358, 666, 507, 516, 341, 682, 240, 783, 647, 376, 507, 516,
];

/// The official file's page 25 "Sit down".
const SEATED: Pose = [
    182, 841, 294, 729, 490, 533, 353, 670, 508, 515, 268, 755, 71, 952, 753, 270, 508, 515,
];

/// The official file's page 26 "Stand up", its first step (halfway up).
const RISING: Pose = [
    182, 841, 294, 729, 490, 533, 354, 673, 507, 512, 275, 748, 124, 899, 710, 313, 507, 512,
];

// joints, by the right side's ID: joint j is IDs 2j + 1 (right) and 2j + 2 (left)
const SHOULDER_PITCH: usize = 0;
const SHOULDER_ROLL: usize = 1;
const ELBOW: usize = 2;
const HIP_YAW: usize = 3;
const HIP_PITCH: usize = 5;
const ANKLE_PITCH: usize = 7;

/// The raw position of a servo angle in degrees (the file's convention: 0 = 511.5).
fn raw(deg: f64) -> u16 {
    units::rad_to_position(deg.clamp(-150.0, 150.0).to_radians()).unwrap_or(512)
}

/// The stance with the right side's `set` joints at their angles, mirrored onto the left.
fn pose(set: &[(usize, f64)]) -> Pose {
    let mut p = STANCE;
    for &(j, deg) in set {
        let r = raw(deg);
        p[2 * j] = r;
        p[2 * j + 1] = units::mirrored(r);
    }
    p
}

/// The stance with only the right side's `set` joints moved (one-armed gestures).
fn right_only(set: &[(usize, f64)]) -> Pose {
    let mut p = STANCE;
    for &(j, deg) in set {
        p[2 * j] = raw(deg);
    }
    p
}

/// The stance with the body turned by `deg` on both hip-yaw joints: the same turn on both
/// sides is the same change of position (mirror-mounted servos, a turn about the vertical).
fn twist(deg: f64) -> Pose {
    let mut p = STANCE;
    let d = (deg.to_radians() / units::RAD_PER_UNIT).round() as i32;
    for i in [2 * HIP_YAW, 2 * HIP_YAW + 1] {
        p[i] = (i32::from(p[i]) + d).clamp(0, 1023) as u16;
    }
    p
}

fn step(p: Pose, time_s: f64, pause_s: f64) -> Step {
    let mut positions = [512u16; SLOTS];
    positions[1..=18].copy_from_slice(&p);
    Step {
        positions,
        pause_s,
        time_s,
    }
}

/// The keyframes of a gesture; each ends at the stance but "sit down".
fn steps(g: Gesture) -> Vec<Step> {
    let back = step(STANCE, 0.8, 0.2);
    let mut s = match g {
        Gesture::Clapping => {
            // the file's Clap ready (arms raised in front) and Clapping (hands together)
            let open = pose(&[
                (SHOULDER_PITCH, 66.0),
                (SHOULDER_ROLL, -61.7),
                (ELBOW, -25.1),
            ]);
            let shut = pose(&[
                (SHOULDER_PITCH, 66.0),
                (SHOULDER_ROLL, -89.0),
                (ELBOW, -42.4),
            ]);
            let mut v = vec![step(open, 0.8, 0.1)];
            for _ in 0..3 {
                v.push(step(shut, 0.15, 0.05));
                v.push(step(open, 0.25, 0.0));
            }
            v
        }
        // the right hand to the brow, near the file's Scratch head
        Gesture::Salute => vec![step(
            right_only(&[
                (SHOULDER_PITCH, 85.0),
                (SHOULDER_ROLL, -55.0),
                (ELBOW, -100.0),
            ]),
            0.7,
            0.8,
        )],
        Gesture::ArmShake => {
            let up = pose(&[(SHOULDER_PITCH, -30.0)]);
            let down = pose(&[(SHOULDER_PITCH, -55.0)]);
            let mut v = vec![step(up, 0.4, 0.0)];
            for _ in 0..3 {
                v.push(step(down, 0.15, 0.0));
                v.push(step(up, 0.15, 0.0));
            }
            v
        }
        Gesture::HeadShake => vec![
            step(twist(14.0), 0.35, 0.0),
            step(twist(-14.0), 0.5, 0.0),
            step(twist(14.0), 0.5, 0.0),
            step(twist(-14.0), 0.5, 0.0),
        ],
        // arms a little forward, then out sideways to horizontal
        Gesture::OpeningTwoArms => vec![
            step(pose(&[(SHOULDER_PITCH, -45.0)]), 0.5, 0.0),
            step(
                pose(&[(SHOULDER_PITCH, -45.0), (SHOULDER_ROLL, 0.0)]),
                0.8,
                0.8,
            ),
        ],
        // both hands up before the face, elbows bent
        Gesture::HideFace => vec![step(
            pose(&[
                (SHOULDER_PITCH, 70.0),
                (SHOULDER_ROLL, -80.0),
                (ELBOW, -100.0),
            ]),
            0.8,
            1.2,
        )],
        // a small bow: the hips bend 20 degrees, the ankles lean back a little to keep balance
        Gesture::LookToGround => vec![step(
            pose(&[(HIP_PITCH, -70.0), (ANKLE_PITCH, 33.0)]),
            0.8,
            1.2,
        )],
        // arms back, elbows bent: the chest forward
        Gesture::ShowChest => vec![step(
            pose(&[(SHOULDER_PITCH, -95.0), (ELBOW, -60.0)]),
            0.6,
            1.0,
        )],
        // the right hand points at the head
        Gesture::ShowHead => vec![step(
            right_only(&[
                (SHOULDER_PITCH, 90.0),
                (SHOULDER_ROLL, -60.0),
                (ELBOW, -90.0),
            ]),
            0.8,
            1.0,
        )],
        // the right foot a little forward, toes up: the weight stays on both feet
        Gesture::ShowLeg => vec![step(
            right_only(&[(HIP_PITCH, -62.0), (ANKLE_PITCH, 30.0)]),
            0.8,
            1.0,
        )],
        // near the file's Bravo
        Gesture::ArmsUp => vec![step(pose(&[(SHOULDER_PITCH, 85.0)]), 0.8, 1.0)],
        // the file's Stand up (at its speed rate 0.8) from its Sit down
        Gesture::StandUp => vec![
            step(SEATED, 0.6, 0.0),
            step(RISING, 0.62, 0.0),
            step(STANCE, 0.62, 0.3),
        ],
        // the file's Sit down
        Gesture::SitDown => vec![step(SEATED, 0.6, 0.5)],
    };
    // sitting down stays down; every other gesture returns to the stance
    if !matches!(g, Gesture::SitDown | Gesture::StandUp) {
        s.push(back);
    }
    s
}

/// The library as a motion file: page n + 1 is `Gesture::ALL[n]`, all 18 IDs enabled.
pub fn library() -> MotionFile {
    let mut enabled = [false; SLOTS];
    enabled[1..=18].iter_mut().for_each(|e| *e = true);
    let pages = Gesture::ALL
        .iter()
        .enumerate()
        .map(|(i, &g)| Page {
            number: i + 1,
            name: g.name().to_owned(),
            compliance: [5; SLOTS],
            next: 0,
            exit: 0,
            repeat: 1,
            speed_rate: 1.0,
            inertial_force: 32,
            steps: steps(g),
        })
        .collect();
    MotionFile { enabled, pages }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::motion::Player;
    use bica_hw::bioloid::Bioloid;

    /// The official file, for the poses gestures are checked against.
    fn official() -> MotionFile {
        let text = include_str!("../../../hw/robot/bio_prm_humanoidtypea_en.mtn");
        MotionFile::parse("bio_prm_humanoidtypea_en.mtn", text).unwrap()
    }

    fn stance_slots() -> [f64; SLOTS] {
        let mut from = [512.0; SLOTS];
        for (i, &p) in STANCE.iter().enumerate() {
            from[i + 1] = f64::from(p);
        }
        from
    }

    #[test]
    fn the_stance_and_the_file_poses_are_the_official_files() {
        let f = official();
        let pose = |name: &str, step: usize| {
            let p = f.page_named(name).unwrap();
            let s = &p.steps[step].positions;
            let mut out = [0u16; 18];
            out.copy_from_slice(&s[1..=18]);
            out
        };
        assert_eq!(STANCE, pose("Walk Ready", 0));
        assert_eq!(STANCE, pose("Clap end", 0));
        assert_eq!(SEATED, pose("Sit down", 0));
        assert_eq!(RISING, pose("Stand up", 0));
        assert_eq!(STANCE, pose("Stand up", 1));
    }

    #[test]
    fn every_gesture_plays_from_the_stance_within_the_official_range_and_comes_back() {
        let lib = std::sync::Arc::new(library());
        let robot = Bioloid::embedded();
        // the range of positions the official file's poses span, per ID
        let f = official();
        let (mut lo, mut hi) = ([1023u16; 19], [0u16; 19]);
        for s in f.pages.iter().flat_map(|p| &p.steps) {
            for id in 1..=18 {
                lo[id] = lo[id].min(s.positions[id]);
                hi[id] = hi[id].max(s.positions[id]);
            }
        }
        for g in Gesture::ALL {
            let page = lib.page_named(g.name()).expect("a page per gesture");
            assert_eq!(Gesture::by_name(g.name()), Some(g));
            let start = if g == Gesture::StandUp {
                let mut from = [512.0; SLOTS];
                SEATED
                    .iter()
                    .enumerate()
                    .for_each(|(i, &p)| from[i + 1] = f64::from(p));
                from
            } else {
                stance_slots()
            };
            let mut p = Player::new(&lib, page.number, start).unwrap();
            let (mut t, mut moved) = (0.0, false);
            loop {
                let f = p.advance(0.01);
                t += 0.01;
                for id in 1..=18u8 {
                    let goal = f.positions[usize::from(id)].round() as u16;
                    moved |= f64::from(goal) != start[usize::from(id)];
                    // authored inside the limits: nothing to clamp
                    assert!(
                        !robot.clamp(id, goal).1,
                        "{}: servo {id} at {goal}",
                        g.name()
                    );
                    let i = usize::from(id);
                    assert!(
                        (lo[i]..=hi[i]).contains(&goal),
                        "{}: servo {id} at {goal}, outside the official poses' {}..{}",
                        g.name(),
                        lo[i],
                        hi[i]
                    );
                }
                if f.done {
                    break;
                }
                assert!(t < 10.0, "{} never ends", g.name());
            }
            assert!(moved, "{} moves something", g.name());
            assert!(t > 0.5, "{} takes {t} s", g.name());
            let end = p.advance(0.0).positions;
            let home = (1..=18).all(|id| (end[id] - f64::from(STANCE[id - 1])).abs() < 0.5);
            assert_eq!(
                home,
                g != Gesture::SitDown,
                "{} ends at the stance: {home}",
                g.name()
            );
        }
    }

    #[test]
    fn the_limbic_gesture_numbers_map_to_the_action_set_gestures() {
        // bica-limbic's Gesture: clapping, salute, arm shake, head shake, opening two arms,
        // hide face, look to ground (0-6)
        assert_eq!(Gesture::from_limbic(0), Some(Gesture::Clapping));
        assert_eq!(Gesture::from_limbic(4), Some(Gesture::OpeningTwoArms));
        assert_eq!(Gesture::from_limbic(6), Some(Gesture::LookToGround));
        assert_eq!(
            Gesture::from_limbic(7),
            None,
            "game gestures are not the limbic system's"
        );
        // the left side mirrors the right about 511.5; one-armed poses leave the left alone
        let p = pose(&[(SHOULDER_PITCH, 60.0)]);
        assert_eq!((p[0], p[1]), (raw(60.0), 1023 - raw(60.0)));
        assert_eq!(raw(60.0), 716, "511.5 + 60 / (300 / 1023)");
        let r = right_only(&[(ELBOW, -30.0)]);
        assert_eq!((r[4], r[5]), (raw(-30.0), STANCE[5]));
        // a twist turns both hips the same way
        let t = twist(14.0);
        assert_eq!((t[6] - STANCE[6], t[7] - STANCE[7]), (48, 48));
    }
}
