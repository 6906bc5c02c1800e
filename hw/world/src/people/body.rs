//! A person's body: the Kinect SDK's 20 joints from a handful of posture parameters (a
//! [`Pose`]), and the solids it is drawn with.
//!
//! Frames: the **body frame** has its origin on the floor at the person's place (a chair's
//! centre), x forward (where they face), y to their left, z up. The **torso frame** has its
//! origin at the ShoulderCenter joint and turns with the torso; arm targets are given in it, so
//! "hands on the head" stays on the head when the child leans.
//!
//! Proportions of a 4-6 year old, for a stature of 1.10 m (the middle of 1.0-1.15 m) and scaled
//! with the stature: rounded values from the usual child anthropometry (e.g. Snyder et al. 1977,
//! "Anthropometry of infants, children and youths to age 18 for product safety design",
//! UM-HSRI-77-17: stature ~110 cm at 5 years, sitting height ~61 cm, biacromial breadth ~25 cm,
//! head height ~19-20 cm, i.e. about 1/5.5 of the stature, arm span close to the stature):
//! ankle height 5 cm, shin (knee-ankle) 26 cm, thigh (hip-knee) 27 cm, hip joints 3 cm below
//! HipCenter and 13 cm apart, HipCenter to ShoulderCenter 27 cm, shoulders 24 cm apart,
//! ShoulderCenter to the head's centre 12 cm, head 20 cm high, 17 cm front to back, 14.6 cm
//! wide, upper arm 18 cm, forearm 14.5 cm, wrist to the hand joint 6 cm, foot 16 cm. Not a
//! measured data set: a body a person would take for a small child's. An adult (the teacher)
//! uses Drillis and Contini's fractions of the stature (head 0.13 H, upper arm 0.186 H, forearm
//! 0.146 H, thigh 0.245 H, shin 0.246 H, shoulders 0.259 H apart).

use bica_shm_types::kinect::{JOINT_COUNT, JointId};
use glam::{Affine3A, Quat, Vec3};

use crate::geometry::{BodyPart, Label, Primitive, Shape};

/// Segment lengths and solid sizes (m).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Proportions {
    /// Standing height.
    pub height: f32,
    /// Ankle joint above the sole.
    pub ankle_height: f32,
    /// Knee to ankle.
    pub shin: f32,
    /// Hip to knee.
    pub thigh: f32,
    /// Hip joints below HipCenter.
    pub hip_drop: f32,
    /// Hip joints' half spacing.
    pub hip_half_width: f32,
    /// HipCenter to Spine.
    pub spine: f32,
    /// HipCenter to ShoulderCenter.
    pub shoulder_centre: f32,
    /// Shoulder joints' half spacing.
    pub shoulder_half_width: f32,
    /// Shoulder joints below ShoulderCenter.
    pub shoulder_drop: f32,
    /// ShoulderCenter to the head's centre (the Head joint).
    pub neck_head: f32,
    /// The head's semi-axes: front-back, side, up.
    pub head_radii: Vec3,
    /// Shoulder to elbow.
    pub upper_arm: f32,
    /// Elbow to wrist.
    pub forearm: f32,
    /// Wrist to the Hand joint (the palm's centre).
    pub hand: f32,
    /// The hand's solid's radius.
    pub hand_radius: f32,
    /// Ankle to the Foot joint.
    pub foot: f32,
    /// Limb radii: upper arm, forearm, thigh, shin.
    pub limb_radii: [f32; 4],
    /// The torso's semi-axes (front-back, side, up).
    pub torso_radii: Vec3,
}

impl Proportions {
    /// A 4-6 year old of this stature (see the module's documentation).
    pub fn child(height: f32) -> Self {
        let k = height / 1.10;
        Self {
            height,
            ankle_height: 0.05 * k,
            shin: 0.26 * k,
            thigh: 0.27 * k,
            hip_drop: 0.03 * k,
            hip_half_width: 0.065 * k,
            spine: 0.12 * k,
            shoulder_centre: 0.27 * k,
            shoulder_half_width: 0.12 * k,
            shoulder_drop: 0.02 * k,
            neck_head: 0.12 * k,
            head_radii: Vec3::new(0.085, 0.073, 0.10) * k,
            upper_arm: 0.18 * k,
            forearm: 0.145 * k,
            hand: 0.06 * k,
            hand_radius: 0.035 * k,
            foot: 0.10 * k,
            limb_radii: [0.032 * k, 0.027 * k, 0.048 * k, 0.036 * k],
            torso_radii: Vec3::new(0.075, 0.11, 0.17) * k,
        }
    }

    /// An adult of this stature (Drillis and Contini's fractions).
    pub fn adult(h: f32) -> Self {
        Self {
            height: h,
            ankle_height: 0.039 * h,
            shin: 0.246 * h,
            thigh: 0.245 * h,
            hip_drop: 0.02 * h,
            hip_half_width: 0.05 * h,
            spine: 0.11 * h,
            shoulder_centre: 0.268 * h,
            shoulder_half_width: 0.129 * h,
            shoulder_drop: 0.012 * h,
            neck_head: 0.117 * h,
            head_radii: Vec3::new(0.058, 0.047, 0.065) * h,
            upper_arm: 0.186 * h,
            forearm: 0.146 * h,
            hand: 0.05 * h,
            hand_radius: 0.027 * h,
            foot: 0.09 * h,
            limb_radii: [0.024 * h, 0.019 * h, 0.04 * h, 0.028 * h],
            torso_radii: Vec3::new(0.06, 0.10, 0.15) * h,
        }
    }

    /// Hip joint height standing with straight legs.
    pub fn leg_length(&self) -> f32 {
        self.ankle_height + self.shin + self.thigh
    }

    /// Shoulder to wrist, stretched.
    pub fn reach(&self) -> f32 {
        self.upper_arm + self.forearm
    }

    /// HipCenter's height standing (the knees a hair short of straight).
    pub fn standing_pelvis_z(&self) -> f32 {
        self.leg_length() * 0.995 + self.hip_drop
    }
}

/// A posture: what the gestures set and blend. Angles in radians.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Pose {
    /// 0 standing, 1 sitting on the chair.
    pub sit: f32,
    /// The torso's forward lean.
    pub lean: f32,
    /// The torso's sideways tilt (positive to the right).
    pub roll: f32,
    /// The torso's turn about the vertical (positive to the left).
    pub twist: f32,
    /// The head's turn, relative to the torso (positive to the left).
    pub head_yaw: f32,
    /// The head's nod (positive looks down).
    pub head_pitch: f32,
    /// Wrist targets (left, right) in the torso frame.
    pub wrist: [Vec3; 2],
    /// Where the elbows bend toward (torso frame).
    pub elbow_hint: [Vec3; 2],
    /// The hands' direction beyond the wrists (torso frame); zero: along the forearm.
    pub hand_dir: [Vec3; 2],
    /// Each leg lifted forward, 0..1 (left, right).
    pub lift: [f32; 2],
    /// The whole body's turn about the vertical relative to its facing (walking sideways).
    pub turn: f32,
    /// The body's offset from its place, in the body frame at its facing (m).
    pub offset: glam::Vec2,
    /// Walking: the legs' swing amplitude 0..1 and its phase (rad).
    pub step: f32,
    /// See `step`.
    pub step_phase: f32,
}

impl Pose {
    /// Standing or sitting at rest, arms hanging.
    pub fn rest(p: &Proportions, sit: f32) -> Pose {
        let hang = p.reach() * 0.97;
        let s = p.shoulder_half_width;
        Pose {
            sit,
            lean: 0.0,
            roll: 0.0,
            twist: 0.0,
            head_yaw: 0.0,
            head_pitch: 0.0,
            wrist: [
                Vec3::new(
                    0.03 * p.height,
                    s + 0.025 * p.height,
                    -p.shoulder_drop - hang,
                ),
                Vec3::new(
                    0.03 * p.height,
                    -s - 0.025 * p.height,
                    -p.shoulder_drop - hang,
                ),
            ],
            elbow_hint: [Vec3::new(-1.0, 0.3, 0.0), Vec3::new(-1.0, -0.3, 0.0)],
            hand_dir: [Vec3::ZERO; 2],
            lift: [0.0; 2],
            turn: 0.0,
            offset: glam::Vec2::ZERO,
            step: 0.0,
            step_phase: 0.0,
        }
    }

    /// Between `self` (w = 0) and `to` (w = 1).
    pub fn lerp(&self, to: &Pose, w: f32) -> Pose {
        let l = |a: f32, b: f32| a + (b - a) * w;
        let v = |a: Vec3, b: Vec3| a.lerp(b, w);
        Pose {
            sit: l(self.sit, to.sit),
            lean: l(self.lean, to.lean),
            roll: l(self.roll, to.roll),
            twist: l(self.twist, to.twist),
            head_yaw: l(self.head_yaw, to.head_yaw),
            head_pitch: l(self.head_pitch, to.head_pitch),
            wrist: [v(self.wrist[0], to.wrist[0]), v(self.wrist[1], to.wrist[1])],
            elbow_hint: [
                v(self.elbow_hint[0], to.elbow_hint[0]),
                v(self.elbow_hint[1], to.elbow_hint[1]),
            ],
            hand_dir: [
                v(self.hand_dir[0], to.hand_dir[0]),
                v(self.hand_dir[1], to.hand_dir[1]),
            ],
            lift: [l(self.lift[0], to.lift[0]), l(self.lift[1], to.lift[1])],
            turn: l(self.turn, to.turn),
            offset: self.offset.lerp(to.offset, w),
            step: l(self.step, to.step),
            step_phase: to.step_phase,
        }
    }
}

/// Where a person is: their place and facing (world), whether they have a chair, and the
/// seat's height.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Placement {
    /// The place's x, y (world).
    pub position: glam::Vec2,
    /// Heading about z.
    pub facing: f32,
    /// The chair's seat height, if there is a chair.
    pub seat_height: Option<f32>,
}

/// A posed body: the joints and the frames the solids hang on (world).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Posed {
    /// The 20 joints, Kinect SDK order.
    pub joints: [Vec3; JOINT_COUNT],
    /// World from the body frame (floor level, at the offset place).
    pub root: Affine3A,
    /// The torso's rotation (world).
    pub torso: Quat,
    /// The head: world from the head's frame (centre of the head, x out of the face).
    pub head: Affine3A,
    /// The pelvis' rotation (world).
    pub pelvis: Quat,
}

impl Posed {
    /// A joint.
    pub fn joint(&self, j: JointId) -> Vec3 {
        self.joints[j as usize]
    }
}

/// Two-link inverse kinematics: the middle joint and the end for a chain of lengths `a`, `b`
/// from `base` toward `target`, bending toward `hint`. A target beyond reach stretches the chain
/// straight toward it (exactly on the line).
pub fn two_link(base: Vec3, target: Vec3, a: f32, b: f32, hint: Vec3) -> (Vec3, Vec3) {
    let to = target - base;
    let len = to.length();
    let dir = if len > 1e-6 { to / len } else { Vec3::NEG_Z };
    let d = len.clamp((a - b).abs() + 1e-4, a + b);
    let mut perp = hint - dir * hint.dot(dir);
    if perp.length_squared() < 1e-8 {
        perp = dir.any_orthonormal_vector();
    }
    let perp = perp.normalize();
    let cos_a = ((a * a + d * d - b * b) / (2.0 * a * d)).clamp(-1.0, 1.0);
    let sin_a = (1.0 - cos_a * cos_a).max(0.0).sqrt();
    let mid = base + dir * (a * cos_a) + perp * (a * sin_a);
    (mid, base + dir * d)
}

/// Rotation of the torso frame relative to the body frame.
pub fn torso_rotation(pose: &Pose) -> Quat {
    // extra forward lean while rising or sitting down (greatest half way)
    let rising = 4.0 * pose.sit * (1.0 - pose.sit);
    Quat::from_rotation_z(pose.twist)
        * Quat::from_rotation_y(pose.lean + 0.45 * rising)
        * Quat::from_rotation_x(pose.roll)
}

/// HipCenter in the body frame.
pub fn pelvis_in_body(p: &Proportions, place: &Placement, pose: &Pose) -> Vec3 {
    let stand_forward = if place.seat_height.is_some() {
        0.14 * p.height / 1.1
    } else {
        0.0
    };
    let stand = Vec3::new(stand_forward, 0.0, p.standing_pelvis_z());
    let sit = match place.seat_height {
        Some(h) => Vec3::new(0.0, 0.0, h + 0.06 * p.height / 1.1 + p.hip_drop),
        None => stand,
    };
    let mut v = stand.lerp(sit, pose.sit.clamp(0.0, 1.0));
    // walking bobs a little
    v.z -= 0.01 * pose.step * (2.0 * pose.step_phase).cos().abs();
    v
}

/// The body posed: the joints and frames in the world.
pub fn pose_body(p: &Proportions, place: &Placement, pose: &Pose) -> Posed {
    let facing = Quat::from_rotation_z(place.facing);
    let origin = place.position.extend(0.0) + facing * pose.offset.extend(0.0);
    let body_rot = Quat::from_rotation_z(place.facing + pose.turn);
    let root = Affine3A::from_rotation_translation(body_rot, origin);
    let mut j = [Vec3::ZERO; JOINT_COUNT];
    let w = |v: Vec3| root.transform_point3(v);
    let pelvis_b = pelvis_in_body(p, place, pose);
    let torso_b = torso_rotation(pose);
    let sc_b = pelvis_b + torso_b * Vec3::new(0.0, 0.0, p.shoulder_centre);
    j[JointId::HipCenter as usize] = w(pelvis_b);
    j[JointId::Spine as usize] = w(pelvis_b + torso_b * Vec3::new(0.0, 0.0, p.spine));
    j[JointId::ShoulderCenter as usize] = w(sc_b);
    // head: pivots at the neck's base
    let neck_pivot = 0.04 * p.height / 1.1;
    let head_rot_b =
        torso_b * Quat::from_rotation_z(pose.head_yaw) * Quat::from_rotation_y(pose.head_pitch);
    let head_b = sc_b
        + torso_b * Vec3::new(0.0, 0.0, neck_pivot)
        + head_rot_b * Vec3::new(0.0, 0.0, p.neck_head - neck_pivot);
    j[JointId::Head as usize] = w(head_b);
    // arms, in the torso frame then out
    let to_body = |v: Vec3| sc_b + torso_b * v;
    let arm_joints = [
        [
            JointId::ShoulderLeft,
            JointId::ElbowLeft,
            JointId::WristLeft,
            JointId::HandLeft,
        ],
        [
            JointId::ShoulderRight,
            JointId::ElbowRight,
            JointId::WristRight,
            JointId::HandRight,
        ],
    ];
    for (side, ids) in arm_joints.iter().enumerate() {
        let sign = if side == 0 { 1.0 } else { -1.0 };
        let shoulder = Vec3::new(0.0, sign * p.shoulder_half_width, -p.shoulder_drop);
        let (elbow, wrist) = two_link(
            shoulder,
            pose.wrist[side],
            p.upper_arm,
            p.forearm,
            pose.elbow_hint[side],
        );
        let along = (wrist - elbow).normalize_or(Vec3::NEG_Z);
        let hd = pose.hand_dir[side];
        let hand_dir = if hd.length_squared() > 1e-4 {
            hd.normalize()
        } else {
            along
        };
        let hand = wrist + hand_dir * p.hand;
        j[ids[0] as usize] = w(to_body(shoulder));
        j[ids[1] as usize] = w(to_body(elbow));
        j[ids[2] as usize] = w(to_body(wrist));
        j[ids[3] as usize] = w(to_body(hand));
    }
    // legs, in the body frame (the pelvis turns with the body, not the torso)
    let leg_joints = [
        [
            JointId::HipLeft,
            JointId::KneeLeft,
            JointId::AnkleLeft,
            JointId::FootLeft,
        ],
        [
            JointId::HipRight,
            JointId::KneeRight,
            JointId::AnkleRight,
            JointId::FootRight,
        ],
    ];
    let sit = pose.sit.clamp(0.0, 1.0);
    for (side, ids) in leg_joints.iter().enumerate() {
        let sign = if side == 0 { 1.0 } else { -1.0 };
        let hip = pelvis_b + Vec3::new(0.0, sign * p.hip_half_width, -p.hip_drop);
        let y = sign * (p.hip_half_width + 0.01 * p.height);
        let stand_ankle = Vec3::new(hip.x, y, p.ankle_height);
        let sit_ankle = Vec3::new(hip.x + p.thigh + 0.03 * p.height, y, p.ankle_height);
        let rest = stand_ankle.lerp(sit_ankle, sit);
        // lifted forward: standing, hip flexed ~50 degrees with the knee a little bent;
        // sitting, the knee straightened out in front
        let lifted_stand = hip
            + Vec3::new(
                0.55 * p.thigh + 0.25 * p.shin,
                0.0,
                -0.8 * p.thigh - 0.8 * p.shin,
            );
        let lifted_sit = hip + Vec3::new(p.thigh + 0.85 * p.shin, 0.0, -0.45 * p.shin);
        let lifted = lifted_stand.lerp(lifted_sit, sit);
        let mut ankle = rest.lerp(lifted, pose.lift[side].clamp(0.0, 1.0));
        if pose.step > 0.0 {
            let ph = pose.step_phase + if side == 0 { 0.0 } else { std::f32::consts::PI };
            ankle.x += pose.step * 0.10 * p.height * ph.sin();
            ankle.z += pose.step * 0.05 * p.height * ph.cos().max(0.0);
        }
        let (knee, ankle) = two_link(hip, ankle, p.thigh, p.shin, Vec3::new(1.0, 0.0, 0.3));
        let foot = ankle + Vec3::new(p.foot, 0.0, -0.6 * p.ankle_height);
        j[ids[0] as usize] = w(hip);
        j[ids[1] as usize] = w(knee);
        j[ids[2] as usize] = w(ankle);
        j[ids[3] as usize] = w(foot);
    }
    let torso = body_rot * torso_b;
    Posed {
        joints: j,
        root,
        torso,
        head: Affine3A::from_rotation_translation(body_rot * head_rot_b, w(head_b)),
        pelvis: body_rot,
    }
}

/// A person's colours.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Looks {
    /// Skin.
    pub skin: Vec3,
    /// Hair.
    pub hair: Vec3,
    /// Shirt (torso, upper arms).
    pub shirt: Vec3,
    /// Trousers.
    pub trousers: Vec3,
    /// Shoes.
    pub shoes: Vec3,
    /// Long sleeves (forearms in the shirt's colour).
    pub long_sleeves: bool,
}

/// Skin tones to choose from (linear RGB).
pub const SKIN: [Vec3; 4] = [
    Vec3::new(0.80, 0.58, 0.46),
    Vec3::new(0.68, 0.46, 0.33),
    Vec3::new(0.50, 0.32, 0.21),
    Vec3::new(0.30, 0.18, 0.11),
];
/// Hair colours.
pub const HAIR: [Vec3; 4] = [
    Vec3::new(0.06, 0.04, 0.03),
    Vec3::new(0.25, 0.14, 0.07),
    Vec3::new(0.55, 0.40, 0.20),
    Vec3::new(0.12, 0.08, 0.05),
];
/// Clothes' colours: muted, so they are not mistaken for the blocks' saturated ones.
pub const CLOTHES: [Vec3; 6] = [
    Vec3::new(0.20, 0.25, 0.40),
    Vec3::new(0.45, 0.45, 0.45),
    Vec3::new(0.55, 0.35, 0.45),
    Vec3::new(0.25, 0.40, 0.35),
    Vec3::new(0.60, 0.55, 0.40),
    Vec3::new(0.12, 0.12, 0.14),
];

fn segment(a: Vec3, b: Vec3, radius: f32, colour: Vec3, label: Label) -> Primitive {
    let d = b - a;
    let len = d.length();
    let rot = if len > 1e-6 {
        Quat::from_rotation_arc(Vec3::Z, d / len)
    } else {
        Quat::IDENTITY
    };
    Primitive {
        shape: Shape::Capsule {
            radius,
            half_height: len / 2.0,
        },
        pose: Affine3A::from_rotation_translation(rot, (a + b) / 2.0),
        colour,
        label,
    }
}

/// The solids of a posed body (18 of them), appended to `out`, labelled Person(index, part).
pub fn primitives(
    p: &Proportions,
    posed: &Posed,
    looks: &Looks,
    index: u8,
    out: &mut Vec<Primitive>,
) {
    let l = |part: BodyPart| Label::Person(index, part as u16);
    let jt = |id: JointId| posed.joint(id);
    let frame = |rot: Quat, at: Vec3| Affine3A::from_rotation_translation(rot, at);
    let pelvis = jt(JointId::HipCenter);
    let sc = jt(JointId::ShoulderCenter);
    let torso_axis = posed.torso * Vec3::Z;
    // torso: an ellipsoid from a little above the pelvis to the shoulders
    let torso_centre = sc - torso_axis * (p.torso_radii.z * 0.9);
    out.push(Primitive {
        shape: Shape::Ellipsoid {
            radii: p.torso_radii,
        },
        pose: frame(posed.torso, torso_centre),
        colour: looks.shirt,
        label: l(BodyPart::Torso),
    });
    out.push(Primitive {
        shape: Shape::Ellipsoid {
            radii: Vec3::new(
                p.torso_radii.x * 0.95,
                p.hip_half_width + p.limb_radii[2] * 0.9,
                p.torso_radii.z * 0.45,
            ),
        },
        pose: frame(
            posed.pelvis,
            pelvis - posed.pelvis * Vec3::Z * (p.hip_drop * 0.5),
        ),
        colour: looks.trousers,
        label: l(BodyPart::Pelvis),
    });
    let head = posed.head;
    let head_rot = Quat::from_mat3a(&head.matrix3);
    let head_c = Vec3::from(head.translation);
    let chin = head.transform_point3(Vec3::new(0.0, 0.0, -p.head_radii.z * 0.8));
    out.push(segment(
        sc,
        chin,
        p.limb_radii[1] * 1.2,
        looks.skin,
        l(BodyPart::Neck),
    ));
    out.push(Primitive {
        shape: Shape::Ellipsoid {
            radii: p.head_radii,
        },
        pose: head,
        colour: looks.skin,
        label: l(BodyPart::Head),
    });
    // the face: a flat ellipsoid standing a little out of the head's front
    out.push(Primitive {
        shape: Shape::Ellipsoid {
            radii: FACE_RADII * p.head_radii.y,
        },
        pose: frame(head_rot, head.transform_point3(face_offset(p))),
        colour: looks.skin * 1.04,
        label: l(BodyPart::Face),
    });
    // hair: over the top and the back, short of the face
    out.push(Primitive {
        shape: Shape::Ellipsoid {
            radii: p.head_radii * Vec3::new(0.97, 1.06, 0.97),
        },
        pose: frame(
            head_rot,
            head.transform_point3(Vec3::new(-0.16, 0.0, 0.2) * p.head_radii),
        ),
        colour: looks.hair,
        label: l(BodyPart::Hair),
    });
    let _ = head_c;
    let forearm_colour = if looks.long_sleeves {
        looks.shirt
    } else {
        looks.skin
    };
    let [ua, fa, th, sh] = p.limb_radii;
    for (s, e, wr, h, parts) in [
        (
            JointId::ShoulderLeft,
            JointId::ElbowLeft,
            JointId::WristLeft,
            JointId::HandLeft,
            [
                BodyPart::UpperArmLeft,
                BodyPart::ForearmLeft,
                BodyPart::HandLeft,
            ],
        ),
        (
            JointId::ShoulderRight,
            JointId::ElbowRight,
            JointId::WristRight,
            JointId::HandRight,
            [
                BodyPart::UpperArmRight,
                BodyPart::ForearmRight,
                BodyPart::HandRight,
            ],
        ),
    ] {
        out.push(segment(jt(s), jt(e), ua, looks.shirt, l(parts[0])));
        out.push(segment(jt(e), jt(wr), fa, forearm_colour, l(parts[1])));
        let along = (jt(h) - jt(wr)).normalize_or(Vec3::NEG_Z);
        out.push(Primitive {
            shape: Shape::Ellipsoid {
                radii: Vec3::new(p.hand_radius * 0.55, p.hand_radius, p.hand_radius * 1.35),
            },
            pose: frame(Quat::from_rotation_arc(Vec3::Z, along), jt(h)),
            colour: looks.skin,
            label: l(parts[2]),
        });
    }
    for (hp, k, a, f, parts) in [
        (
            JointId::HipLeft,
            JointId::KneeLeft,
            JointId::AnkleLeft,
            JointId::FootLeft,
            [BodyPart::ThighLeft, BodyPart::ShinLeft, BodyPart::FootLeft],
        ),
        (
            JointId::HipRight,
            JointId::KneeRight,
            JointId::AnkleRight,
            JointId::FootRight,
            [
                BodyPart::ThighRight,
                BodyPart::ShinRight,
                BodyPart::FootRight,
            ],
        ),
    ] {
        out.push(segment(jt(hp), jt(k), th, looks.trousers, l(parts[0])));
        out.push(segment(jt(k), jt(a), sh, looks.trousers, l(parts[1])));
        let fwd = posed.pelvis * Vec3::X;
        let centre = (jt(a) + jt(f)) / 2.0;
        out.push(Primitive {
            shape: Shape::Cuboid {
                half: Vec3::new(p.foot * 0.8, 0.032 * p.height / 1.1, p.ankle_height * 0.5),
            },
            pose: frame(Quat::from_rotation_z(fwd.y.atan2(fwd.x)), centre),
            colour: looks.shoes,
            label: l(parts[2]),
        });
    }
}

/// Where the face solid's centre sits in the head's frame.
pub fn face_offset(p: &Proportions) -> Vec3 {
    Vec3::new(p.head_radii.x * 0.98, 0.0, -0.12 * p.head_radii.z)
}

/// The face's front surface centre in the head's frame (what covering the face means).
pub fn face_front(p: &Proportions) -> Vec3 {
    face_offset(p) + Vec3::new(FACE_RADII.x * p.head_radii.y, 0.0, 0.0)
}

/// The face solid's semi-axes as fractions of the head's half width (thickness, width, height).
pub const FACE_RADII: Vec3 = Vec3::new(0.2, 0.72, 0.68);
