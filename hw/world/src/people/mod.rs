//! The people in the scene: a child (and a teacher) with the Kinect SDK's 20 joints, moving
//! kinematically (no physics) through the games' gestures under a behaviour model, and what a
//! Kinect skeleton tracker reports of them.
//!
//! - [`body`]: proportions, postures, forward kinematics and the solids drawn.
//! - [`gestures`]: each gesture as a posture with its timing.
//! - [`profiles`]: success rates and response times per game (thesis Tables 4.2, 4.3) and
//!   attention drift.
//! - [`behaviour`]: answering requests, drifting, walking off and back.
//! - [`tracker`]: the skeleton frames a tracker would report.

pub mod behaviour;
pub mod body;
pub mod gestures;
pub mod profiles;
pub mod tracker;

#[cfg(test)]
mod tests;

use bica_shm_types::kinect::JOINT_COUNT;
use bica_shm_types::percept::NONE;
use bica_shm_types::task::{Asker, Gesture, Word};
use bica_shm_types::world::{MAX_TRUTH_OBJECTS, PersonTruth};
use glam::{Affine3A, Vec3};
use rand_xoshiro::Xoshiro256PlusPlus;

use crate::geometry::{BodyPart, Label, Primitive};
use crate::scene::{Profile, Role};
use body::{Looks, Placement, Pose, Posed, Proportions};
use gestures::GestureCtx;

pub use behaviour::{Answer, Said};
pub use tracker::{Tracker, face_visible};

/// A request being answered: what the person will do, and when.
#[derive(Debug, Clone, Copy, PartialEq)]
struct Pending {
    request: u32,
    /// When the answer begins (s).
    due_s: f64,
    /// The gesture they will perform; `None`: they will be distracted instead.
    gesture: Option<Gesture>,
    object: Option<usize>,
    correct: bool,
    word: Option<Word>,
    /// When the request stops standing (s).
    timeout_s: f64,
}

/// A walk off the camera's view and back, along the person's own left-right line.
#[derive(Debug, Clone, Copy, PartialEq)]
struct Walk {
    /// Begins standing up.
    start_s: f64,
    /// Starts walking out.
    out_s: f64,
    /// Starts walking back.
    back_s: f64,
    /// +1 to their left, -1 to their right.
    dir: f32,
    /// How far (m).
    dist: f32,
    /// Walking speed (m/s).
    speed: f32,
}

impl Walk {
    fn walk_time(&self) -> f64 {
        f64::from(self.dist / self.speed)
    }

    /// Back at the place.
    fn end_s(&self) -> f64 {
        self.back_s + self.walk_time()
    }

    /// Offset along the person's y (m), whether walking, and the turn toward the walk.
    fn at(&self, t: f64) -> (f32, bool, f32) {
        let wt = self.walk_time();
        let (frac, moving) = if t < self.out_s {
            (0.0, false)
        } else if t < self.out_s + wt {
            (((t - self.out_s) / wt) as f32, true)
        } else if t < self.back_s {
            (1.0, false)
        } else if t < self.back_s + wt {
            (1.0 - ((t - self.back_s) / wt) as f32, true)
        } else {
            (0.0, false)
        };
        // turned sideways while walking out and while away; facing the table again as they
        // arrive back
        let half_pi = std::f32::consts::FRAC_PI_2;
        let turn_in = gestures::smoothstep(((t - (self.out_s - 0.5)) / 0.5) as f32);
        let turn_out = 1.0 - gestures::smoothstep(((t - (self.end_s() - 0.5)) / 0.5) as f32);
        let toward = if t >= self.back_s {
            -self.dir
        } else {
            self.dir
        };
        (
            self.dir * self.dist * frac,
            moving,
            toward * half_pi * turn_in.min(turn_out),
        )
    }
}

/// A face turned further than this from the camera counts as turned away, whatever of it
/// still shows. Peek-a-boo's "absent" (thesis 4.3.2) is a child who hides or turns away; a
/// face seen edge-on from 70-90 degrees is neither clearly one nor the other, and a truth
/// that split such frames by a sliver of cheek would grade perception on noise.
pub const FACE_TURNED_AWAY_DEG: f32 = 60.0;

/// A person: their body, their behaviour's state, and their posture now.
#[derive(Debug, Clone)]
pub struct Person {
    role: Role,
    profile: Profile,
    condition: Asker,
    props: Proportions,
    place: Placement,
    looks: Looks,
    voice: u8,
    rng: Xoshiro256PlusPlus,
    /// Their resting posture: seated or standing.
    seated: bool,
    objects: [Vec3; MAX_TRUTH_OBJECTS],
    object_count: usize,
    /// How far a walk off goes (m).
    walk_off_m: f32,
    // the gesture under way
    gesture: Gesture,
    gesture_start_s: f64,
    from: Pose,
    blend_s: f32,
    ctx: GestureCtx,
    hold_until_s: Option<f64>,
    attending: Option<usize>,
    // behaviour
    walk: Option<Walk>,
    drift_until_s: Option<f64>,
    next_drift_s: f64,
    pending: Option<Pending>,
    last_request: u32,
    answering: u32,
    /// The scene's script of outcomes, and how many requests they have taken.
    script: Vec<crate::scene::Outcome>,
    taken: usize,
    answer: Option<Answer>,
    said: Option<(Word, f64)>,
    // now
    t: f64,
    pose: Pose,
    posed: Posed,
}

impl Person {
    /// Their role.
    pub fn role(&self) -> Role {
        self.role
    }

    /// Their profile.
    pub fn profile(&self) -> Profile {
        self.profile
    }

    /// Their proportions.
    pub fn proportions(&self) -> &Proportions {
        &self.props
    }

    /// The posture now.
    pub fn pose(&self) -> &Pose {
        &self.pose
    }

    /// The joints and frames now.
    pub fn posed(&self) -> &Posed {
        &self.posed
    }

    /// Their colours.
    pub fn looks(&self) -> &Looks {
        &self.looks
    }

    /// The 20 joints in the world frame, Kinect SDK order.
    pub fn joints_world(&self) -> &[Vec3; JOINT_COUNT] {
        &self.posed.joints
    }

    /// The body's solids (18), labelled `Person(index, part)`, appended to `out`.
    pub fn primitives(&self, index: u8, out: &mut Vec<Primitive>) {
        body::primitives(&self.props, &self.posed, &self.looks, index, out);
    }

    /// The gesture being performed.
    pub fn gesture(&self) -> Gesture {
        self.gesture
    }

    /// When it began (simulated s).
    pub fn gesture_started_s(&self) -> f64 {
        self.gesture_start_s
    }

    /// The latest request's number (0: none yet).
    pub fn answering(&self) -> u32 {
        self.answering
    }

    /// The answer to the latest request, once its gesture has begun.
    pub fn answer(&self) -> Option<Answer> {
        self.answer
    }

    /// The object attended to (pointed or looked at).
    pub fn attending(&self) -> Option<usize> {
        self.attending
    }

    /// Whether they are at their place, attending to nothing else (not walked off, not
    /// distracted): a teacher would ask now.
    pub fn at_place(&self) -> bool {
        self.walk.is_none() && self.gesture != Gesture::Distracted && self.pending.is_none()
    }

    /// Whether they are walking off, away, or walking back.
    pub fn walking_off(&self) -> bool {
        self.walk.is_some()
    }

    /// The word being said now.
    pub fn saying(&self) -> Option<Said> {
        let (word, started_s) = self.said?;
        let duration_s = behaviour::word_duration_s(word);
        (self.t >= started_s && self.t < started_s + duration_s).then(|| Said {
            word,
            voice: self.voice,
            started_s,
            duration_s,
            mouth: self.mouth(),
        })
    }

    /// Their voice's index in the word bank.
    pub fn voice(&self) -> u8 {
        self.voice
    }

    /// The mouth (world).
    pub fn mouth(&self) -> Vec3 {
        let r = self.props.head_radii;
        self.posed
            .head
            .transform_point3(Vec3::new(r.x * 0.95, 0.0, -0.45 * r.z))
    }

    /// World from the head's frame: its centre, x out of the face, y to their left, z up.
    pub fn head_pose(&self) -> Affine3A {
        self.posed.head
    }

    /// How many pixels of the colour image the face would fill were nothing in front of it:
    /// the face's disc seen at its distance and angle. It is 0 when the face is behind the
    /// camera, outside the image, or turned away: more than [`FACE_TURNED_AWAY_DEG`] from
    /// the camera. `camera` is world from skeleton space.
    pub fn expected_face_pixels(
        &self,
        camera: &Affine3A,
        intrinsics: &bica_hw::camera::Intrinsics,
    ) -> u32 {
        let head = self.posed.head;
        let centre = head.transform_point3(body::face_front(&self.props));
        let normal = head.transform_vector3(Vec3::X);
        let inv = camera.inverse();
        let p = inv.transform_point3(centre);
        let n = inv.transform_vector3(normal);
        let Some(px) = intrinsics.project(p) else {
            return 0;
        };
        if !intrinsics.contains(px) {
            return 0;
        }
        let cos = n.dot(-p.normalize());
        if cos < FACE_TURNED_AWAY_DEG.to_radians().cos() {
            return 0;
        }
        let r = body::FACE_RADII * self.props.head_radii.y;
        let area =
            std::f32::consts::PI * r.y * r.z * intrinsics.fx * intrinsics.fy / (p.z * p.z) * cos;
        area as u32
    }

    /// Whether every joint lies inside the image and the depth range (`camera`: world from
    /// skeleton space).
    pub fn in_view(&self, camera: &Affine3A, intrinsics: &bica_hw::camera::Intrinsics) -> bool {
        let inv = camera.inverse();
        self.posed.joints.iter().all(|w| {
            let p = inv.transform_point3(*w);
            (bica_hw::camera::MIN_DEPTH_M..=bica_hw::camera::MAX_DEPTH_M).contains(&p.z)
                && intrinsics
                    .project(p)
                    .is_some_and(|px| intrinsics.contains(px))
        })
    }

    /// Their part of the truth frame; times are simulated seconds since the world started, in
    /// ns. `face_visible` comes from the label image ([`face_visible`]).
    pub fn truth(
        &self,
        camera: &Affine3A,
        intrinsics: &bica_hw::camera::Intrinsics,
        face_visible: bool,
    ) -> PersonTruth {
        let ns = |s: f64| (s.max(0.0) * 1e9).round() as u64;
        let inv = camera.inverse();
        let mut t = PersonTruth {
            role: match self.role {
                Role::Child => 0,
                Role::Teacher => 1,
            },
            gesture: self.gesture.id(),
            gesture_started_ns: ns(self.gesture_start_s),
            answering: self.answering,
            answer_correct: 0,
            answered_ns: 0,
            joints_world: [[0.0; 3]; JOINT_COUNT],
            joints_camera: [[0.0; 3]; JOINT_COUNT],
            in_view: u32::from(self.in_view(camera, intrinsics)),
            face_visible: u32::from(face_visible),
            attending: self.attending.map_or(NONE, |i| i as u32),
            saying: self.saying().map_or(NONE, |s| s.word.id()),
        };
        if let Some(a) = self.answer.filter(|a| a.request == self.answering) {
            t.answer_correct = u32::from(a.correct);
            t.answered_ns = ns(a.onset_s).max(1);
        }
        for (k, w) in self.posed.joints.iter().enumerate() {
            t.joints_world[k] = w.to_array();
            t.joints_camera[k] = inv.transform_point3(*w).to_array();
        }
        t
    }

    /// The label of one of their parts, for a person at `index`.
    pub fn label(index: u8, part: BodyPart) -> Label {
        Label::Person(index, part as u16)
    }
}
