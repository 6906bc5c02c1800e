//! The thesis's gestures as a built-in motion library: the four action sets' gestures
//! (a1 clapping, salute; a2 arm shake, head shake; a3 opening two arms; a4 hide face, look to
//! ground) and the game's (show chest, show head, show leg, arms up, stand up, sit down), one
//! page each of a motion file, played like any RoboPlus page.
//!
//! Each gesture is written as joint angles from a neutral stance (every joint at the middle of
//! its range), for the right side, mirrored onto the left: the Bioloid's left servos are mounted
//! mirror-wise, so the same movement is the opposite angle. These are a first cut, authored
//! without a robot at hand: the joint limits clamp whatever they ask for, and a robot's owner
//! replaces them with tuned pages of their own (`.mtn`). The Type A humanoid has no neck servo:
//! "head shake" turns the upper body on the hip-yaw joints, "show head" and "look to ground"
//! bend at the hips.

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
}

/// Angles (radians) of the right side's joints, mirrored to the left: shoulder pitch, shoulder
/// roll, elbow, hip yaw, hip roll, hip pitch, knee, ankle pitch, ankle roll.
#[derive(Debug, Clone, Copy, Default)]
struct Pose {
    right: [f64; 9],
    /// Added to the left side only (for one-armed gestures).
    left: [f64; 9],
    /// The left side does not mirror the right (one-armed gestures).
    one_sided: bool,
}

const SHOULDER_PITCH: usize = 0;
const SHOULDER_ROLL: usize = 1;
const ELBOW: usize = 2;
const HIP_YAW: usize = 3;
const HIP_PITCH: usize = 5;
const KNEE: usize = 6;
const ANKLE_PITCH: usize = 7;

fn pose(set: &[(usize, f64)]) -> Pose {
    let mut p = Pose::default();
    for &(j, a) in set {
        p.right[j] = a;
    }
    p
}

/// Only the right side moves; the left holds `left`.
fn right_only(set: &[(usize, f64)]) -> Pose {
    Pose {
        one_sided: true,
        ..pose(set)
    }
}

/// Hip yaw turns both sides the same way (a body twist), not mirrored.
fn twist(angle: f64) -> Pose {
    let mut p = pose(&[(HIP_YAW, angle)]);
    p.left[HIP_YAW] = angle;
    p.one_sided = true;
    p
}

/// The positions of a pose, by ID.
fn positions(p: &Pose) -> [u16; SLOTS] {
    let mut out = [512u16; SLOTS];
    for j in 0..9 {
        let (right_id, left_id) = (2 * j + 1, 2 * j + 2);
        let r = p.right[j];
        let l = if p.one_sided { p.left[j] } else { -p.right[j] };
        let raw =
            |a: f64| bica_hw::dynamixel::ax12::rad_to_position(a.clamp(-2.6, 2.6)).unwrap_or(512);
        out[right_id] = raw(r);
        out[left_id] = raw(l);
    }
    out
}

fn step(p: Pose, time_s: f64, pause_s: f64) -> Step {
    Step {
        positions: positions(&p),
        pause_s,
        time_s,
    }
}

/// The keyframes of a gesture; each ends back at the neutral stance.
fn steps(g: Gesture) -> Vec<Step> {
    let neutral = Pose::default();
    let back = step(neutral, 0.6, 0.2);
    let mut s = match g {
        Gesture::Clapping => {
            let open = pose(&[(SHOULDER_PITCH, 1.2), (SHOULDER_ROLL, 0.5), (ELBOW, 0.3)]);
            let shut = pose(&[(SHOULDER_PITCH, 1.2), (SHOULDER_ROLL, 0.1), (ELBOW, 0.3)]);
            let mut v = vec![step(open, 0.5, 0.0)];
            for _ in 0..3 {
                v.push(step(shut, 0.2, 0.05));
                v.push(step(open, 0.2, 0.0));
            }
            v
        }
        Gesture::Salute => vec![step(
            right_only(&[(SHOULDER_PITCH, 2.2), (SHOULDER_ROLL, 0.4), (ELBOW, 1.4)]),
            0.7,
            0.8,
        )],
        Gesture::ArmShake => {
            let up = pose(&[(SHOULDER_PITCH, 0.9), (ELBOW, 0.2)]);
            let down = pose(&[(SHOULDER_PITCH, 0.5), (ELBOW, 0.2)]);
            let mut v = vec![step(up, 0.4, 0.0)];
            for _ in 0..3 {
                v.push(step(down, 0.15, 0.0));
                v.push(step(up, 0.15, 0.0));
            }
            v
        }
        Gesture::HeadShake => vec![
            step(twist(0.35), 0.35, 0.0),
            step(twist(-0.35), 0.5, 0.0),
            step(twist(0.35), 0.5, 0.0),
            step(twist(-0.35), 0.5, 0.0),
        ],
        Gesture::OpeningTwoArms => vec![
            step(
                pose(&[(SHOULDER_PITCH, 1.0), (SHOULDER_ROLL, 0.2)]),
                0.5,
                0.0,
            ),
            step(
                pose(&[(SHOULDER_PITCH, 1.0), (SHOULDER_ROLL, 1.3)]),
                0.8,
                0.8,
            ),
        ],
        Gesture::HideFace => vec![step(
            pose(&[(SHOULDER_PITCH, 2.0), (SHOULDER_ROLL, 0.2), (ELBOW, 1.5)]),
            0.8,
            1.2,
        )],
        Gesture::LookToGround => vec![step(
            pose(&[(HIP_PITCH, 0.5), (KNEE, 0.3), (ANKLE_PITCH, 0.15)]),
            0.8,
            1.2,
        )],
        Gesture::ShowChest => vec![step(pose(&[(SHOULDER_PITCH, 0.6), (ELBOW, 1.4)]), 0.6, 1.0)],
        Gesture::ShowHead => vec![step(
            right_only(&[(SHOULDER_PITCH, 2.4), (ELBOW, 1.2)]),
            0.8,
            1.0,
        )],
        Gesture::ShowLeg => vec![step(
            right_only(&[(HIP_PITCH, 0.4), (KNEE, 0.5), (ANKLE_PITCH, 0.2)]),
            0.8,
            1.0,
        )],
        Gesture::ArmsUp => vec![step(pose(&[(SHOULDER_PITCH, 2.4)]), 0.8, 1.0)],
        Gesture::StandUp => vec![
            step(
                pose(&[(HIP_PITCH, 0.6), (KNEE, 1.1), (ANKLE_PITCH, 0.5)]),
                0.4,
                0.2,
            ),
            step(neutral, 1.2, 0.3),
        ],
        Gesture::SitDown => vec![step(
            pose(&[(HIP_PITCH, 1.0), (KNEE, 2.0), (ANKLE_PITCH, 0.9)]),
            1.5,
            0.5,
        )],
    };
    // sitting down stays down; every other gesture returns to the stance
    if g != Gesture::SitDown {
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
            speed_rate: 32,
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

    #[test]
    fn every_gesture_is_a_page_that_plays_to_its_end_within_the_joint_limits() {
        let lib = std::sync::Arc::new(library());
        let robot = Bioloid::embedded();
        for g in Gesture::ALL {
            let page = lib.page_named(g.name()).expect("a page per gesture");
            assert_eq!(Gesture::by_name(g.name()), Some(g));
            let mut p = Player::new(&lib, page.number, [512.0; SLOTS]).unwrap();
            let (mut t, mut moved) = (0.0, false);
            loop {
                let f = p.advance(0.01);
                t += 0.01;
                for id in 1..=18u8 {
                    let goal = f.positions[usize::from(id)].round() as u16;
                    moved |= goal != 512;
                    // authored inside the limits: nothing to clamp
                    assert!(
                        !robot.clamp(id, goal).1,
                        "{}: servo {id} at {goal}",
                        g.name()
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
            let home = end[1..=18].iter().all(|&x| (x - 512.0).abs() < 1.0);
            assert_eq!(
                home,
                g != Gesture::SitDown,
                "{} ends at home: {home}",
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
        // the left side mirrors the right
        let p = positions(&pose(&[(SHOULDER_PITCH, 1.0)]));
        assert!(
            p[1] > 512 && (i32::from(p[1]) + i32::from(p[2]) - 1023).abs() <= 1,
            "{p:?}"
        );
    }
}
