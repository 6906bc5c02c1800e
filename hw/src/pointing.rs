//! The robot's pointing (thesis 3.3.2.2): the arm's kinematics from the robot description, and
//! the regression from a target's location to the arm's pointing posture that the motor daemon
//! points with.
//!
//! **The ray.** The robot points as perception reads a person's pointing: along the ray from
//! the shoulder through the hand. The shoulder is the upper arm's frame (on the shoulder roll
//! joint), the hand is the centre of the forearm's `fingers` collision box, both from the URDF.
//! The elbow is held straight (servo angle 0, inside both elbows' limits) while pointing, so
//! shoulder, elbow and hand lie on one line and the posture is the shoulder's two servos: pitch
//! (about the shoulder's lateral axis) and roll (about the upper arm's). Two servos for a
//! target's two directions: the regression has one answer.
//!
//! **The target** is a point in the torso's frame (metres; x forward, y left, z up, the origin
//! between the shoulder pitch joints; the URDF's root link). A target on the right (y < 0) is
//! pointed at with the right arm; one on the left with the left arm, by the mirror image: the
//! left servos are mounted mirror-wise (a pose and its mirror put a left/right pair at raw
//! positions summing to 1023), so the left arm's posture for (x, y, z) is the right's for
//! (x, -y, z), mirrored.
//!
//! **The models file** (TOML, versioned) holds the trained network (`bica perception
//! train-pointing`), the region of targets it was trained on, and the arm geometry it was
//! trained for; a file whose geometry is not the loaded description's is refused, as is one
//! of another format or version or one whose network does not fit together. A trained default
//! is embedded (`hw/robot/pointing.toml`). Computing a posture allocates nothing.

use glam::{Affine3A, Quat, Vec3};
use serde::{Deserialize, Serialize};

use crate::bioloid::{Bioloid, DescriptionError};
use crate::units;

/// The servo IDs of the right arm's shoulder pitch, shoulder roll and elbow.
pub const RIGHT_ARM: [u8; 3] = [1, 3, 5];
/// The left arm's.
pub const LEFT_ARM: [u8; 3] = [2, 4, 6];
/// The right arm's joints and links, shoulder outwards, as the URDF names them.
const CHAIN: [(&str, &str); 3] = [
    ("r_shoulder_pitch", "r_shoulder"),
    ("r_shoulder_roll", "r_upper_arm"),
    ("r_elbow", "r_forearm"),
];
/// The collision box of the forearm whose centre is the hand.
const HAND_BOX: &str = "fingers";
/// The elbow's servo angle while pointing: straight.
pub const ELBOW_STRAIGHT_RAD: f32 = 0.0;

/// Neurons in the network's hidden layer (the thesis's 10).
pub const HIDDEN: usize = 10;
/// The network's inputs: the target's x, y, z in the torso frame.
pub const INPUTS: [&str; 3] = ["x_m", "y_m", "z_m"];
/// Its outputs: the right arm's shoulder servo angles.
pub const OUTPUTS: [&str; 2] = ["r_shoulder_pitch_rad", "r_shoulder_roll_rad"];
/// The file's format name.
pub const FORMAT: &str = "bica-pointing-models";
/// The file's version.
pub const VERSION: u32 = 1;
/// The embedded default.
pub const EMBEDDED: &str = include_str!("../robot/pointing.toml");

/// Why an arm description or a models file was refused, or a target cannot be pointed at.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum PointingError {
    /// The robot description is not one bica can read (the reader's own message, which names
    /// the file).
    #[error("{0}")]
    Unreadable(String),
    /// The robot description lacks what the arm needs.
    #[error("robot description {path}: {why}")]
    Description {
        /// The file.
        path: String,
        /// What is wrong.
        why: String,
    },
    /// Not TOML, or not this layout.
    #[error("{origin}: not a pointing models file: {why}")]
    Syntax {
        /// The file.
        origin: String,
        /// What the parser said.
        why: String,
    },
    /// Another format or version.
    #[error(
        "{origin}: format {format:?} version {version}, but this build reads {FORMAT:?} version {VERSION}"
    )]
    Version {
        /// The file.
        origin: String,
        /// Its format.
        format: String,
        /// Its version.
        version: u32,
    },
    /// Trained for other inputs or outputs, or another arm.
    #[error("{origin}: {why}")]
    Mismatch {
        /// The file.
        origin: String,
        /// What differs.
        why: String,
    },
    /// The network does not fit together or holds a number that is not finite.
    #[error("{origin}: the network: {why}")]
    Network {
        /// The file.
        origin: String,
        /// What is wrong.
        why: String,
    },
    /// The target is not a finite point, or lies outside the region the network learnt.
    #[error(
        "target ({:.3}, {:.3}, {:.3}) m: outside the region pointed at (x {:.2}..{:.2}, |y| up to {:.2}, z {:.2}..{:.2} m in the torso frame)",
        target[0], target[1], target[2], region.x_m[0], region.x_m[1], region.y_m[1].max(-region.y_m[0]), region.z_m[0], region.z_m[1]
    )]
    Unreachable {
        /// The target.
        target: [f32; 3],
        /// The region.
        region: Region,
    },
}

/// One joint of the arm.
#[derive(Debug, Clone, Copy, PartialEq)]
struct ArmJoint {
    /// The parent link's frame from the joint's, at angle 0.
    origin: Affine3A,
    /// Its axis, unit.
    axis: Vec3,
}

/// The right arm's kinematics (the left's is its mirror image).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Arm {
    joints: [ArmJoint; 3],
    /// The hand, in the forearm's frame.
    hand: Vec3,
}

/// A ray, torso frame.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Ray {
    /// Where it starts: the shoulder.
    pub origin: Vec3,
    /// Shoulder to hand, unit.
    pub direction: Vec3,
}

impl Ray {
    /// How far `p` lies from the ray (from its origin, for a point behind it).
    pub fn miss(&self, p: Vec3) -> f32 {
        let v = p - self.origin;
        let along = v.dot(self.direction).max(0.0);
        (v - self.direction * along).length()
    }

    /// Where the ray meets the horizontal plane at height `z`, if it does ahead.
    pub fn at_height(&self, z: f32) -> Option<Vec3> {
        let dz = self.direction.z;
        if dz.abs() < 1e-6 {
            return None;
        }
        let t = (z - self.origin.z) / dz;
        (t > 0.0).then(|| self.origin + self.direction * t)
    }
}

/// Where the Kinect sits on the robot: the torso's frame from the camera's skeleton space, to
/// turn a perceived object's location into a pointing target. The camera is the front face of
/// the collision box named `kinect` on the torso (the robot description's root link), looking
/// forward, skeleton x the robot's left, y up, z ahead; its tilt motor turns it about
/// skeleton x. The simulated world mounts its camera by the same rule.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct KinectMount {
    /// The camera's origin in the torso frame.
    front: Vec3,
}

/// The collision box on the torso that is the Kinect.
const KINECT_BOX: &str = "kinect";

impl From<DescriptionError> for PointingError {
    fn from(e: DescriptionError) -> Self {
        PointingError::Unreadable(e.to_string())
    }
}

/// The robot's description, and how to say what it lacks.
fn described(model: &Bioloid) -> (&urdf_rs::Robot, impl Fn(String) -> PointingError + '_) {
    let bad = |why: String| PointingError::Description {
        path: model.origin().to_owned(),
        why,
    };
    (model.urdf(), bad)
}

impl KinectMount {
    /// The embedded description's mount.
    pub fn embedded() -> Self {
        Self::of(&Bioloid::embedded())
            .expect("the embedded description is tested to hold the Kinect")
    }

    /// The mount of the robot's `kinect` box on its `torso`.
    pub fn of(model: &Bioloid) -> Result<Self, PointingError> {
        let (robot, bad) = described(model);
        let torso = robot
            .links
            .iter()
            .find(|l| l.name == "torso")
            .ok_or_else(|| bad("no link torso".into()))?;
        let kinect = torso
            .collision
            .iter()
            .find(|c| c.name.as_deref() == Some(KINECT_BOX))
            .ok_or_else(|| bad(format!("link torso has no collision {KINECT_BOX:?}")))?;
        let urdf_rs::Geometry::Box { size } = &kinect.geometry else {
            return Err(bad(format!(
                "the torso's {KINECT_BOX:?} collision is not a box"
            )));
        };
        let [x, y, z] = kinect.origin.xyz.0;
        let front = Vec3::new(x as f32, y as f32, z as f32) + Vec3::X * (size.0[0] as f32 / 2.0);
        if !front.is_finite() {
            return Err(bad(format!("the {KINECT_BOX:?} box is not finite")));
        }
        Ok(Self { front })
    }

    /// The torso's frame from skeleton space with the tilt motor at `tilt_deg` (clamped to its
    /// range, 0 when not finite; positive turns the view up).
    pub fn torso_from_skeleton(&self, tilt_deg: f32) -> Affine3A {
        let t = crate::camera::clamp_tilt_deg(tilt_deg);
        // skeleton x, y, z are the torso's y (left), z (up), x (ahead)
        let axes = glam::Mat3::from_cols(Vec3::Y, Vec3::Z, Vec3::X);
        Affine3A::from_mat3_translation(axes, self.front)
            * Affine3A::from_rotation_x(-t.to_radians())
    }

    /// A skeleton-space point (metres) in the torso's frame, the camera tilted by `tilt_deg`.
    pub fn to_torso(&self, skeleton: Vec3, tilt_deg: f32) -> Vec3 {
        self.torso_from_skeleton(tilt_deg)
            .transform_point3(skeleton)
    }
}

impl Arm {
    /// The embedded description's arm.
    pub fn embedded() -> Self {
        Self::of(&Bioloid::embedded()).expect("the embedded description is tested to hold the arm")
    }

    /// The robot's right arm.
    pub fn of(model: &Bioloid) -> Result<Self, PointingError> {
        let (robot, bad) = described(model);
        let mut joints = [ArmJoint {
            origin: Affine3A::IDENTITY,
            axis: Vec3::X,
        }; 3];
        let mut parent = "torso".to_string();
        for (k, (joint, link)) in CHAIN.iter().enumerate() {
            let j = robot
                .joints
                .iter()
                .find(|j| j.name == *joint)
                .ok_or_else(|| bad(format!("no joint {joint}")))?;
            if j.parent.link != parent || j.child.link != *link {
                return Err(bad(format!(
                    "joint {joint} joins {} to {}, the arm needs {parent} to {link}",
                    j.parent.link, j.child.link
                )));
            }
            let [x, y, z] = j.axis.xyz.0;
            let axis = Vec3::new(x as f32, y as f32, z as f32)
                .try_normalize()
                .ok_or_else(|| bad(format!("joint {joint} has no axis")))?;
            joints[k] = ArmJoint {
                origin: crate::bioloid::pose_of(&j.origin),
                axis,
            };
            parent = (*link).to_string();
        }
        let forearm = robot
            .links
            .iter()
            .find(|l| l.name == CHAIN[2].1)
            .ok_or_else(|| bad(format!("no link {}", CHAIN[2].1)))?;
        let hand = forearm
            .collision
            .iter()
            .find(|c| c.name.as_deref() == Some(HAND_BOX))
            .ok_or_else(|| bad(format!("link {} has no collision {HAND_BOX:?}", CHAIN[2].1)))?;
        let [x, y, z] = hand.origin.xyz.0;
        let hand = Vec3::new(x as f32, y as f32, z as f32);
        if !hand.is_finite() || joints.iter().any(|j| !j.origin.is_finite()) {
            return Err(bad("the arm's geometry is not finite".into()));
        }
        Ok(Self { joints, hand })
    }

    /// The right arm's pointing ray with its pitch, roll and elbow at these servo angles
    /// (radians).
    pub fn ray(&self, angles: [f32; 3]) -> Ray {
        let mut frame = Affine3A::IDENTITY;
        let mut shoulder = Vec3::ZERO;
        for (k, (j, q)) in self.joints.iter().zip(angles).enumerate() {
            frame = frame * j.origin * Affine3A::from_quat(Quat::from_axis_angle(j.axis, q));
            if k == 1 {
                shoulder = frame.translation.into();
            }
        }
        let hand = frame.transform_point3(self.hand);
        Ray {
            origin: shoulder,
            direction: (hand - shoulder).normalize_or(Vec3::NEG_Y),
        }
    }

    /// The pointing ray of either arm at raw servo positions (`raw` by servo ID - 1: IDs 1-6
    /// are read): the right arm's when `right`, else the left's, as its mirror image.
    pub fn ray_of_raw(&self, raw: &[u16], right: bool) -> Ray {
        let ids = if right { RIGHT_ARM } else { LEFT_ARM };
        let angle = |id: u8| {
            let p = f64::from(raw.get(usize::from(id) - 1).copied().unwrap_or(512));
            let p = if right { p } else { units::mirrored_units(p) };
            units::units_to_rad(p) as f32
        };
        let r = self.ray(ids.map(angle));
        if right {
            r
        } else {
            let m = Vec3::new(1.0, -1.0, 1.0);
            Ray {
                origin: r.origin * m,
                direction: r.direction * m,
            }
        }
    }

    /// The numbers the arm's geometry is: joint origins and axes, the hand (what a models
    /// file records, so that one trained for another arm is refused).
    pub fn geometry(&self) -> Vec<f32> {
        let mut g = Vec::with_capacity(3 * 15 + 3);
        for j in &self.joints {
            g.extend(j.origin.to_cols_array());
            g.extend(j.axis.to_array());
        }
        g.extend(self.hand.to_array());
        g
    }
}

/// The region of targets a network learnt, torso frame (metres): `y_m` for the right arm
/// (the left's is its mirror).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Region {
    /// Ahead, from .. to.
    pub x_m: [f32; 2],
    /// Across (negative: the right).
    pub y_m: [f32; 2],
    /// Height.
    pub z_m: [f32; 2],
}

impl Region {
    /// Whether the right arm's target `p` lies inside, with `margin` metres to spare.
    pub fn contains(&self, p: Vec3, margin: f32) -> bool {
        let inside = |v: f32, r: [f32; 2]| v >= r[0] - margin && v <= r[1] + margin;
        inside(p.x, self.x_m) && inside(p.y, self.y_m) && inside(p.z, self.z_m)
    }
}

/// The regression network: one hidden layer of [`HIDDEN`] tanh neurons and a linear output
/// (thesis eq 3.1 with an identity output), on standardised inputs and outputs.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Net {
    /// Per input, the training set's mean ...
    pub in_mean: [f32; 3],
    /// ... and standard deviation.
    pub in_std: [f32; 3],
    /// Hidden layer weights, a row per neuron.
    pub w1: [[f32; 3]; HIDDEN],
    /// Hidden biases.
    pub b1: [f32; HIDDEN],
    /// Output weights, a row per output.
    pub w2: [[f32; HIDDEN]; 2],
    /// Output biases.
    pub b2: [f32; 2],
    /// Per output, the training set's mean ...
    pub out_mean: [f32; 2],
    /// ... and standard deviation.
    pub out_std: [f32; 2],
}

impl Net {
    /// The outputs for input `x`.
    pub fn predict(&self, x: [f32; 3]) -> [f32; 2] {
        let mut z = [0.0f32; 3];
        for i in 0..3 {
            z[i] = (x[i] - self.in_mean[i]) / self.in_std[i];
        }
        let mut h = [0.0f32; HIDDEN];
        for (j, hj) in h.iter_mut().enumerate() {
            let s: f32 = self.w1[j].iter().zip(&z).map(|(w, v)| w * v).sum();
            *hj = (s + self.b1[j]).tanh();
        }
        let mut y = [0.0f32; 2];
        for (o, yo) in y.iter_mut().enumerate() {
            let s: f32 = self.w2[o].iter().zip(&h).map(|(w, v)| w * v).sum();
            *yo = (s + self.b2[o]) * self.out_std[o] + self.out_mean[o];
        }
        y
    }

    fn check(&self) -> Result<(), String> {
        let all = self
            .in_mean
            .iter()
            .chain(&self.in_std)
            .chain(self.w1.iter().flatten())
            .chain(&self.b1)
            .chain(self.w2.iter().flatten())
            .chain(&self.b2)
            .chain(&self.out_mean)
            .chain(&self.out_std);
        let mut all = all;
        if all.any(|v| !v.is_finite()) {
            return Err("a weight is not a finite number".into());
        }
        if self.in_std.iter().chain(&self.out_std).any(|&s| s <= 0.0) {
            return Err("a standard deviation is not positive".into());
        }
        Ok(())
    }
}

/// A posture to point with: the arm and its three servos' goals.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Posture {
    /// The right arm (else the left).
    pub right: bool,
    /// The servo IDs: shoulder pitch, shoulder roll, elbow.
    pub ids: [u8; 3],
    /// Their goals, raw, within the joints' limits.
    pub goals: [u16; 3],
}

/// The models file.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PointingModels {
    /// [`FORMAT`].
    pub format: String,
    /// [`VERSION`].
    pub version: u32,
    /// How it was trained (free text, for people).
    pub trained: String,
    /// The inputs' names ([`INPUTS`]).
    pub inputs: Vec<String>,
    /// The outputs' names ([`OUTPUTS`]).
    pub outputs: Vec<String>,
    /// The arm it was trained for ([`Arm::geometry`]).
    pub geometry: Vec<f32>,
    /// The targets it learnt (the right arm's).
    pub region: Region,
    /// The network.
    pub net: Net,
}

/// Header fields read first, so that another version is named as such.
#[derive(Deserialize)]
struct Header {
    format: String,
    version: u32,
}

impl PointingModels {
    /// The embedded default, checked against the embedded arm.
    pub fn embedded() -> Self {
        Self::from_toml("embedded pointing.toml", EMBEDDED, &Arm::embedded())
            .expect("the embedded pointing models are tested to load")
    }

    /// A models file's text, checked against `arm`; `origin` names it in errors.
    pub fn from_toml(origin: &str, text: &str, arm: &Arm) -> Result<Self, PointingError> {
        let syntax = |e: toml::de::Error| PointingError::Syntax {
            origin: origin.into(),
            why: e.message().to_string(),
        };
        let h: Header = toml::from_str(text).map_err(syntax)?;
        if h.format != FORMAT || h.version != VERSION {
            return Err(PointingError::Version {
                origin: origin.into(),
                format: h.format,
                version: h.version,
            });
        }
        let m: PointingModels = toml::from_str(text).map_err(syntax)?;
        m.check(origin, arm)?;
        Ok(m)
    }

    /// Checks the names, the arm and the network.
    pub fn check(&self, origin: &str, arm: &Arm) -> Result<(), PointingError> {
        let mismatch = |why: String| PointingError::Mismatch {
            origin: origin.into(),
            why,
        };
        if self.inputs != INPUTS || self.outputs != OUTPUTS {
            return Err(mismatch(format!(
                "trained from {:?} to {:?}, this build points from {INPUTS:?} to {OUTPUTS:?}",
                self.inputs, self.outputs
            )));
        }
        let mine = arm.geometry();
        let same = self.geometry.len() == mine.len()
            && self
                .geometry
                .iter()
                .zip(&mine)
                .all(|(a, b)| (a - b).abs() <= 1e-5);
        if !same {
            return Err(mismatch(
                "trained for another arm than the robot description's (its joints or hand differ): train it again with `bica perception train-pointing`".into(),
            ));
        }
        let r = &self.region;
        let ok = |v: [f32; 2]| v[0].is_finite() && v[1].is_finite() && v[0] < v[1];
        if !(ok(r.x_m) && ok(r.y_m) && ok(r.z_m)) {
            return Err(PointingError::Network {
                origin: origin.into(),
                why: "its region is not three ranges".into(),
            });
        }
        self.net.check().map_err(|why| PointingError::Network {
            origin: origin.into(),
            why,
        })
    }

    /// As TOML.
    pub fn to_toml(&self) -> String {
        toml::to_string(self).expect("plain numbers and strings serialise")
    }

    /// The right arm's shoulder pitch and roll (servo angles, radians) for a right-side target
    /// `p` (no check of the region).
    pub fn right_angles(&self, p: Vec3) -> [f32; 2] {
        self.net.predict(p.to_array())
    }

    /// The posture pointing at `target` (torso frame), within `robot`'s joint limits: the right
    /// arm for a target on the right, the left for one on the left. A target outside the
    /// region learnt (5 cm to spare) is refused.
    pub fn posture(&self, target: Vec3, robot: &Bioloid) -> Result<Posture, PointingError> {
        let right = target.y < 0.0;
        let p = if right {
            target
        } else {
            target * Vec3::new(1.0, -1.0, 1.0)
        };
        if !p.is_finite() || !self.region.contains(p, 0.05) {
            return Err(PointingError::Unreachable {
                target: target.to_array(),
                region: self.region,
            });
        }
        let [pitch, roll] = self.right_angles(p);
        let raw = |rad: f32| {
            let v = units::rad_to_units(f64::from(rad)).round();
            v.clamp(0.0, f64::from(units::MAX_POSITION)) as u16
        };
        let mut goals = [raw(pitch), raw(roll), raw(ELBOW_STRAIGHT_RAD)];
        let ids = if right { RIGHT_ARM } else { LEFT_ARM };
        for (g, &id) in goals.iter_mut().zip(&ids) {
            if !right {
                *g = units::mirrored(*g);
            }
            *g = robot.clamp(id, *g).0;
        }
        Ok(Posture { right, ids, goals })
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::bioloid::EMBEDDED_URDF;

    fn close(a: Vec3, b: Vec3, tol: f32) -> bool {
        (a - b).length() < tol
    }

    #[test]
    fn the_kinect_mount_by_hand() {
        let m = KinectMount::embedded();
        // the URDF's kinect box: centre (-0.0122, 0, 0.077), 0.065 m deep; its front face is
        // at x = -0.0122 + 0.0325 = 0.0203
        let front = Vec3::new(0.0203, 0.0, 0.077);
        // 1 m ahead, 0.2 m to the camera's left and 0.1 m above its axis
        let p = m.to_torso(Vec3::new(0.2, 0.1, 1.0), 0.0);
        assert!(close(p, front + Vec3::new(1.0, 0.2, 0.1), 1e-6), "{p}");
        // tilted up 10 degrees, the optical axis rises: ahead cos 10, up sin 10
        let (s10, c10) = 10f32.to_radians().sin_cos();
        let p = m.to_torso(Vec3::Z, 10.0);
        assert!(close(p, front + Vec3::new(c10, 0.0, s10), 1e-6), "{p}");
        // past the motor's range it is clamped; not finite, level
        assert_eq!(m.to_torso(Vec3::Z, 90.0), m.to_torso(Vec3::Z, 27.0));
        assert_eq!(m.to_torso(Vec3::Z, f32::NAN), m.to_torso(Vec3::Z, 0.0));
        // a description without the box is refused by name
        let text = EMBEDDED_URDF.replace("<collision name=\"kinect\">", "<collision name=\"cam\">");
        let err = KinectMount::of(&Bioloid::from_urdf("x.urdf", &text).unwrap())
            .unwrap_err()
            .to_string();
        assert!(err.contains("x.urdf") && err.contains("kinect"), "{err}");
    }

    #[test]
    fn the_arm_at_the_middle_of_its_servos_points_sideways() {
        let arm = Arm::embedded();
        let r = arm.ray([0.0; 3]);
        // the URDF: shoulder (upper arm frame) at (0, -0.032, 0) + (0.014, -0.044, 0); the hand
        // 0.0675 further along -y to the elbow, then (-0.0077, -0.0701, 0)
        assert!(
            close(r.origin, Vec3::new(0.014, -0.076, 0.0), 1e-6),
            "{r:?}"
        );
        let d = Vec3::new(-0.0077, -0.1376, 0.0).normalize();
        assert!(close(r.direction, d, 1e-5), "{r:?}");
    }

    #[test]
    fn roll_swings_the_arm_forward_and_pitch_tips_it_down() {
        let arm = Arm::embedded();
        // roll axis -z: servo angle -90 degrees turns -y to +x about +z
        let fwd = arm.ray([0.0, -std::f32::consts::FRAC_PI_2, 0.0]);
        assert!(
            fwd.direction.x > 0.99 && fwd.direction.z.abs() < 1e-5,
            "{fwd:?}"
        );
        // pitch axis -y: servo angle -30 degrees turns +x down by 30 degrees
        let down = arm.ray([-30f32.to_radians(), -std::f32::consts::FRAC_PI_2, 0.0]);
        let below = (-down.direction.z).asin().to_degrees();
        assert!((below - 30.0).abs() < 0.1, "{below}");
    }

    #[test]
    fn the_left_arm_at_mirrored_positions_points_the_mirror_ray() {
        let arm = Arm::embedded();
        let mut raw = [512u16; 18];
        (raw[0], raw[2], raw[4]) = (400, 300, 500);
        (raw[1], raw[3], raw[5]) = (1023 - 400, 1023 - 300, 1023 - 500);
        let r = arm.ray_of_raw(&raw, true);
        let l = arm.ray_of_raw(&raw, false);
        let m = Vec3::new(1.0, -1.0, 1.0);
        assert!(close(l.origin, r.origin * m, 1e-6) && close(l.direction, r.direction * m, 1e-6));
        assert!(r.origin.y < 0.0 && l.origin.y > 0.0);
    }

    #[test]
    fn a_ray_misses_points_by_their_distance_and_meets_planes_ahead() {
        let r = Ray {
            origin: Vec3::ZERO,
            direction: Vec3::new(0.6, 0.0, -0.8),
        };
        assert!((r.miss(Vec3::new(0.6, 0.05, -0.8)) - 0.05).abs() < 1e-6);
        // behind the origin: the distance to the origin
        assert!((r.miss(Vec3::new(-0.3, 0.0, 0.4)) - 0.5).abs() < 1e-6);
        let at = r.at_height(-0.4).unwrap();
        assert!(close(at, Vec3::new(0.3, 0.0, -0.4), 1e-6));
        assert_eq!(r.at_height(0.4), None);
    }

    #[test]
    fn the_embedded_models_point_the_arm_at_targets_on_either_side() {
        let m = PointingModels::embedded();
        let robot = Bioloid::embedded();
        let arm = Arm::embedded();
        for (x, y, z) in [(1.0, -0.1, -0.15), (0.95, 0.16, -0.15), (1.1, 0.05, -0.14)] {
            let t = Vec3::new(x, y, z);
            let p = m.posture(t, &robot).unwrap();
            assert_eq!(p.right, y < 0.0);
            let mut raw = [512u16; 18];
            for (id, g) in p.ids.iter().zip(p.goals) {
                raw[usize::from(*id) - 1] = g;
            }
            let miss = arm.ray_of_raw(&raw, p.right).miss(t);
            assert!(miss < 0.025, "{t}: {miss} m off");
        }
    }

    #[test]
    fn bad_files_and_targets_are_refused_by_what_is_wrong() {
        let arm = Arm::embedded();
        let m = PointingModels::embedded();
        let text = m.to_toml();
        assert!(matches!(
            PointingModels::from_toml("f", "not = [toml", &arm),
            Err(PointingError::Syntax { .. })
        ));
        let v2 = text.replace("version = 1", "version = 2");
        assert!(matches!(
            PointingModels::from_toml("f", &v2, &arm),
            Err(PointingError::Version { version: 2, .. })
        ));
        let mut other = m.clone();
        other.geometry[1] += 0.01;
        assert!(matches!(
            PointingModels::from_toml("f", &other.to_toml(), &arm),
            Err(PointingError::Mismatch { .. })
        ));
        let mut nan = m.clone();
        nan.net.out_std[0] = 0.0;
        assert!(matches!(
            PointingModels::from_toml("f", &nan.to_toml(), &arm),
            Err(PointingError::Network { .. })
        ));
        let cut = &text[..text.len() / 2];
        assert!(PointingModels::from_toml("f", cut, &arm).is_err());
        let robot = Bioloid::embedded();
        for t in [Vec3::new(f32::NAN, 0.0, 0.0), Vec3::new(-1.0, -0.1, -0.1)] {
            assert!(matches!(
                m.posture(t, &robot),
                Err(PointingError::Unreachable { .. })
            ));
        }
    }
}
