//! The Bioloid humanoid (Type A) as its robot description gives it: 18 joints, each a servo ID
//! by the ROBOTIS ID map, each with the limits every goal is clamped to before it is written.
//!
//! The embedded description is `hw/robot/bioloid-type-a.urdf`; a robot built differently
//! brings its own URDF ([`Bioloid::from_file`]). Joint angles are the servo's own (0 = the
//! middle of its range, positive counter-clockwise).
//!
//! This is bica's one URDF reader: the motor daemon's limits, the robot's pointing arm and
//! Kinect mount (`crate::pointing`) and the simulated world's body all take the [`Bioloid`]
//! read here, and the description it was read from ([`Bioloid::urdf`]).

use std::sync::Arc;

use glam::{Affine3A, EulerRot, Quat, Vec3};

use crate::units;

/// The joints by servo ID (index = ID - 1), as the URDF names them.
pub const JOINT_NAMES: [&str; 18] = [
    "r_shoulder_pitch",
    "l_shoulder_pitch",
    "r_shoulder_roll",
    "l_shoulder_roll",
    "r_elbow",
    "l_elbow",
    "r_hip_yaw",
    "l_hip_yaw",
    "r_hip_roll",
    "l_hip_roll",
    "r_hip_pitch",
    "l_hip_pitch",
    "r_knee",
    "l_knee",
    "r_ankle_pitch",
    "l_ankle_pitch",
    "r_ankle_roll",
    "l_ankle_roll",
];

/// The embedded robot description.
pub const EMBEDDED_URDF: &str = include_str!("../robot/bioloid-type-a.urdf");

/// Why a robot description was refused.
#[derive(Debug, thiserror::Error)]
pub enum DescriptionError {
    /// It could not be read.
    #[error("robot description {path}: {error}")]
    Read {
        /// The file.
        path: String,
        /// What the system said.
        error: std::io::Error,
    },
    /// It is not a URDF.
    #[error("robot description {path}: not a URDF: {why}")]
    Urdf {
        /// The file.
        path: String,
        /// What the parser said.
        why: String,
    },
    /// A joint is missing or unusable.
    #[error("robot description {path}: joint {joint} (servo {id}): {why}")]
    Joint {
        /// The file.
        path: String,
        /// The joint's name.
        joint: &'static str,
        /// Its servo.
        id: u8,
        /// What is wrong.
        why: String,
    },
}

/// One joint's limits.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Joint {
    /// Its servo's ID.
    pub id: u8,
    /// Its name.
    pub name: &'static str,
    /// Lowest and highest angle, radians.
    pub lower_rad: f64,
    /// See `lower_rad`.
    pub upper_rad: f64,
    /// The same as raw positions, rounded inwards.
    pub lower: u16,
    /// See `lower`.
    pub upper: u16,
}

/// The robot's joints, by servo ID, and the description they were read from.
#[derive(Debug, Clone)]
pub struct Bioloid {
    /// Index = ID - 1.
    pub joints: [Joint; 18],
    /// What the description was read from, for errors.
    origin: String,
    /// The whole description, parsed once.
    urdf: Arc<urdf_rs::Robot>,
}

/// Two robots are the same when their servo joints are: the rest of a description is the
/// world's and the pointing's, which read it themselves.
impl PartialEq for Bioloid {
    fn eq(&self, other: &Self) -> bool {
        self.joints == other.joints
    }
}

/// A URDF origin (xyz, then roll-pitch-yaw about fixed x, y, z) as a transform.
pub fn pose_of(p: &urdf_rs::Pose) -> Affine3A {
    let [r, pch, y] = p.rpy.0;
    let q = Quat::from_euler(EulerRot::ZYX, y as f32, pch as f32, r as f32);
    let [x, yy, z] = p.xyz.0;
    Affine3A::from_rotation_translation(q, Vec3::new(x as f32, yy as f32, z as f32))
}

impl Bioloid {
    /// The embedded description.
    pub fn embedded() -> Self {
        Self::from_urdf("embedded bioloid-type-a.urdf", EMBEDDED_URDF)
            .expect("the embedded description is tested to parse")
    }

    /// A description from a URDF file.
    pub fn from_file(path: &std::path::Path) -> Result<Self, DescriptionError> {
        let text = bica_os::fs::read_input_text(
            path,
            bica_os::fs::Input {
                what: "a robot description",
                max_bytes: 4 * 1024 * 1024,
            },
        )
        .map_err(|source| DescriptionError::Read {
            path: path.display().to_string(),
            error: source,
        })?;
        Self::from_urdf(&path.display().to_string(), &text)
    }

    /// A description from URDF text; `path` names it in errors.
    pub fn from_urdf(path: &str, text: &str) -> Result<Self, DescriptionError> {
        let robot = urdf_rs::read_from_string(text).map_err(|e| DescriptionError::Urdf {
            path: path.to_owned(),
            why: e.to_string(),
        })?;
        let mut joints = Vec::with_capacity(18);
        for (i, &name) in JOINT_NAMES.iter().enumerate() {
            let id = i as u8 + 1;
            let bad = |why: String| DescriptionError::Joint {
                path: path.to_owned(),
                joint: name,
                id,
                why,
            };
            let j = robot
                .joints
                .iter()
                .find(|j| j.name == name)
                .ok_or_else(|| bad("missing".into()))?;
            if !matches!(j.joint_type, urdf_rs::JointType::Revolute) {
                return Err(bad(format!(
                    "is {:?}, a servo joint is revolute",
                    j.joint_type
                )));
            }
            let (lo, hi) = (j.limit.lower, j.limit.upper);
            let range = units::RANGE_DEG.to_radians() / 2.0;
            if !(lo.is_finite() && hi.is_finite() && lo < hi) {
                return Err(bad(format!("limits {lo}..{hi} are not a range")));
            }
            // a limit written to 6 decimals may lie that far past the servo's end
            if lo < -range - 1e-6 || hi > range + 1e-6 {
                return Err(bad(format!(
                    "limits {lo:.3}..{hi:.3} rad go beyond the servo's +-{range:.3}"
                )));
            }
            let raw = |rad: f64| {
                units::rad_to_position(rad.clamp(-range, range))
                    .expect("clamped to the servo's range")
            };
            // rounded inwards: a clamped goal never lies outside the limit
            let (mut lower, mut upper) = (raw(lo), raw(hi));
            if units::position_to_rad(lower) < lo - 1e-9 {
                lower += 1;
            }
            if units::position_to_rad(upper) > hi + 1e-9 {
                upper = upper.saturating_sub(1);
            }
            // a range narrower than one raw step (0.29 degrees) holds no position
            if lower > upper {
                return Err(bad(format!(
                    "limits {lo:.6}..{hi:.6} rad hold no raw position (one step is {:.6} rad)",
                    units::RANGE_DEG.to_radians() / f64::from(units::MAX_POSITION)
                )));
            }
            joints.push(Joint {
                id,
                name,
                lower_rad: lo,
                upper_rad: hi,
                lower,
                upper,
            });
        }
        let joints: [Joint; 18] = joints.try_into().expect("one per name");
        Ok(Self {
            joints,
            origin: path.to_owned(),
            urdf: Arc::new(robot),
        })
    }

    /// The description, as parsed.
    pub fn urdf(&self) -> &urdf_rs::Robot {
        &self.urdf
    }

    /// What the description was read from (a path, or "embedded ..."), for errors.
    pub fn origin(&self) -> &str {
        &self.origin
    }

    /// The joint of servo `id`.
    pub fn joint(&self, id: u8) -> Option<&Joint> {
        id.checked_sub(1)
            .and_then(|i| self.joints.get(usize::from(i)))
    }

    /// `goal` for servo `id` within its joint's limits, and whether it had to be clamped.
    /// An ID that is no joint is held at the middle of the range, clamped. It cannot panic,
    /// even for a hand-built joint whose `lower` exceeds its `upper` (then `upper` wins: a
    /// description is refused at load for that, see [`Bioloid::from_urdf`]).
    pub fn clamp(&self, id: u8, goal: u16) -> (u16, bool) {
        match self.joint(id) {
            Some(j) => {
                // not `u16::clamp`, which panics when lower > upper
                let c = goal.max(j.lower).min(j.upper);
                (c, c != goal)
            }
            None => (512, goal != 512),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The embedded description with joint `name`'s limit replaced.
    fn with_limits(name: &str, lower: &str, upper: &str) -> String {
        let at = EMBEDDED_URDF
            .find(&format!("<joint name=\"{name}\""))
            .unwrap();
        let l = at + EMBEDDED_URDF[at..].find("<limit ").unwrap();
        let end = l + EMBEDDED_URDF[l..].find(" effort=").unwrap();
        format!(
            "{}<limit lower=\"{lower}\" upper=\"{upper}\"{}",
            &EMBEDDED_URDF[..l],
            &EMBEDDED_URDF[end..]
        )
    }

    #[test]
    fn the_embedded_description_has_18_joints_within_the_servo_range() {
        let b = Bioloid::embedded();
        for (i, j) in b.joints.iter().enumerate() {
            assert_eq!(usize::from(j.id), i + 1);
            assert!(j.lower < j.upper && j.upper <= 1023, "{j:?}");
            assert!(
                units::position_to_rad(j.lower) >= j.lower_rad - 1e-9,
                "{j:?}"
            );
            assert!(
                units::position_to_rad(j.upper) <= j.upper_rad + 1e-9,
                "{j:?}"
            );
        }
        // a mirror pair's limits mirror about 511.5: they sum to 1023
        for pair in b.joints.chunks(2) {
            let (r, l) = (&pair[0], &pair[1]);
            assert_eq!(
                (r.lower + l.upper, r.upper + l.lower),
                (1023, 1023),
                "{r:?} {l:?}"
            );
        }
        // the standard stance's hip yaw (358) is inside; the servo's middle is not
        let yaw = b.joint(7).unwrap();
        assert!(
            yaw.lower <= 358 && 358 <= yaw.upper && yaw.upper < 512,
            "{yaw:?}"
        );
        let knee = b.joint(13).unwrap();
        assert_eq!(knee.name, "r_knee");
        assert_eq!(knee.lower, 0, "the knee folds to the servo's end");
        assert_eq!(b.clamp(13, 1023), (knee.upper, true));
        assert_eq!(b.clamp(13, 0), (0, false));
        assert_eq!(b.clamp(13, 300), (300, false));
        assert_eq!(b.clamp(19, 700), (512, true));
        assert!(b.joint(0).is_none());
    }

    #[test]
    fn a_broken_description_is_refused_by_joint() {
        let cases = [
            (
                EMBEDDED_URDF.replace("\"r_knee\"", "\"r_kneecap\""),
                "r_knee",
                "missing",
            ),
            (with_limits("r_knee", "-3.0", "0.1"), "r_knee", "beyond"),
            (
                with_limits("r_hip_yaw", "0.9", "-0.8"),
                "r_hip_yaw",
                "not a range",
            ),
            (
                with_limits("l_ankle_roll", "NaN", "0.5"),
                "l_ankle_roll",
                "not a range",
            ),
            (
                EMBEDDED_URDF.replacen(
                    "name=\"l_elbow\" type=\"revolute\"",
                    "name=\"l_elbow\" type=\"fixed\"",
                    1,
                ),
                "l_elbow",
                "revolute",
            ),
            ("<robot".to_owned(), "", "not a URDF"),
            // narrower than one raw step (0.0051 rad): rounding inwards leaves lower 512 above
            // upper 511, which used to panic in every clamp; refused at load, by name
            (
                with_limits("r_elbow", "0.001", "0.002"),
                "r_elbow",
                "hold no raw position",
            ),
        ];
        for (text, joint, why) in cases {
            let e = Bioloid::from_urdf("mine.urdf", &text)
                .unwrap_err()
                .to_string();
            assert!(
                e.contains("mine.urdf") && e.contains(joint) && e.contains(why),
                "{e}"
            );
        }
        // one raw step wide is narrow but holds a position
        let b = Bioloid::from_urdf("mine.urdf", &with_limits("r_elbow", "0.0", "0.0052")).unwrap();
        let elbow = b.joint(5).unwrap();
        assert_eq!((elbow.lower, elbow.upper), (512, 512));
        assert_eq!(b.clamp(5, 900), (512, true));
    }

    #[test]
    fn the_clamp_cannot_panic_even_for_a_hand_built_inverted_joint() {
        let mut b = Bioloid::embedded();
        b.joints[4].lower = 600;
        b.joints[4].upper = 500;
        for goal in [0, 499, 500, 550, 600, 601, 1023, u16::MAX] {
            let (c, _) = b.clamp(5, goal);
            assert_eq!(c, 500, "{goal}");
        }
        for id in 0..=u8::MAX {
            for goal in [0, 512, 1023, u16::MAX] {
                let (c, _) = b.clamp(id, goal);
                assert!(c <= 1023);
            }
        }
    }
}
