//! What a gesture is recognised from: the skeleton's joints in the person's own frame, scaled by
//! their shoulders' width, and two movements over the last seconds (thesis 4.2.1: "likelihoods
//! of postural gestures using projected skeletal coordinates").
//!
//! The **body frame**: its origin the shoulder centre; *up* from the Kinect's accelerometer;
//! *left* the person's shoulder line (right shoulder to left), levelled; *forward* from their
//! chest toward the camera. Lengths are over the shoulders' width, so a small child and a tall
//! one make the same numbers.
//!
//! Joints the tracker only infers are used (their positions are its guess, noisier); joints it
//! does not report at all leave the frame without features.

use bica_shm_types::kinect::{JointId, Skeleton, tracking};
use bica_shm_types::percept::posture;
use glam::Vec3;

use crate::thalamus::depth::DepthImage;
use crate::thalamus::skeleton::angle_deg;

/// Features of one frame.
pub const FEATURES: usize = 19;
/// Their names, in order (the models file lists them).
pub const FEATURE_NAMES: [&str; FEATURES] = [
    "left_hand_left",
    "left_hand_up",
    "left_hand_forward",
    "right_hand_left",
    "right_hand_up",
    "right_hand_forward",
    "left_hand_to_head",
    "right_hand_to_head",
    "hands_apart",
    "left_hip_deg",
    "right_hip_deg",
    "lean_forward",
    "shoulder_twist",
    "head_state",
    "head_rise",
    "hands_apart_sway",
    "left_hand_stand_in",
    "right_hand_stand_in",
    "head_rise_fast",
];

/// Frames of history kept: 2.5 s at 30 Hz.
pub const HISTORY: usize = 75;
/// The head's rise is measured over this many frames (2.5 s).
const RISE_FRAMES: usize = 75;
/// The hands' sway (clapping) over this many (1 s: two claps).
const SWAY_FRAMES: usize = 30;
/// The head's quick rise over this many (0.5 s): rising from a seat shows in it from the
/// start, before the slow rise has grown past a lean's.
const FAST_RISE_FRAMES: usize = 15;

/// A person's axes in camera space.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BodyFrame {
    /// The shoulder centre (skeleton space, m).
    pub origin: Vec3,
    /// Up (unit).
    pub up: Vec3,
    /// The person's left, level (unit).
    pub left: Vec3,
    /// From their chest toward the camera, level (unit).
    pub forward: Vec3,
    /// Their shoulders' width (m).
    pub scale: f32,
}

impl BodyFrame {
    /// A point in this frame, over the scale: `[left, up, forward]`.
    pub fn local(&self, p: Vec3) -> [f32; 3] {
        let d = p - self.origin;
        [d.dot(self.left), d.dot(self.up), d.dot(self.forward)].map(|v| v / self.scale)
    }
}

/// A joint's position when the tracker reports it at all.
fn at(s: &Skeleton, id: JointId) -> Option<Vec3> {
    let j = s.joint(id);
    let p = Vec3::from_array(j.position);
    (j.state != tracking::NOT_TRACKED && p.is_finite()).then_some(p)
}

/// The body frame of a skeleton under `up` (camera space, unit), or `None` without shoulders
/// or with them along the vertical.
pub fn body_frame(s: &Skeleton, up: Vec3) -> Option<BodyFrame> {
    use JointId::*;
    let (sl, sr, sc) = (
        at(s, ShoulderLeft)?,
        at(s, ShoulderRight)?,
        at(s, ShoulderCenter)?,
    );
    let across = sl - sr;
    let scale = across.length();
    let left = (across - up * across.dot(up)).try_normalize()?;
    let mut forward = left.cross(up);
    // the camera is at the origin: the chest faces it when forward points back toward it
    if forward.dot(-sc) < 0.0 {
        forward = -forward;
    }
    (scale > 0.05).then_some(BodyFrame {
        origin: sc,
        up,
        left,
        forward,
        scale,
    })
}

/// What one frame gives before the history's features.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FrameFeatures {
    /// The body frame.
    pub frame: BodyFrame,
    /// The features of [`FEATURE_NAMES`] but the history's (14, 15 and 18, filled by
    /// [`History`]).
    pub values: [f32; FEATURES],
    /// The head's height (m, along up), for the history.
    pub head_up_m: f32,
    /// The hands' distance (over the scale), for the history.
    pub hands_apart: f32,
    /// The head joint, or its stand-in (skeleton space, m).
    pub head: Vec3,
    /// The head in the body frame, over the scale.
    pub head_local: [f32; 3],
    /// The posture from the hips and knees the tracker reports ([`posture`]'s values).
    pub posture: u32,
}

/// Where a head out of the image stands in: this far above the shoulder centre, over the
/// shoulders' width (a child's head's centre is about half their shoulders' width above them).
const HEAD_STAND_IN: f32 = 0.5;

/// The features of one skeleton, or `None` without its shoulders. A standing child's head and
/// raised hands leave the top of the image, so what is missing stands in:
/// - a hand by its wrist, or its elbow, or (the whole arm out) its shoulder, and its stand-in
///   feature says which (0 the hand, 0.5 the wrist, 1 the elbow, 1.5 the shoulder): hands
///   raised out of the image leave their elbows by the head, where hands showing the face
///   would be;
/// - the head by a point above the shoulders ([`HEAD_STAND_IN`]), its state 0 (1 tracked, 0.5
///   inferred);
/// - hips or knees read as seated (90 degrees).
pub fn frame_features(s: &Skeleton, up: Vec3) -> Option<FrameFeatures> {
    use JointId::*;
    let f = body_frame(s, up)?;
    let (head, head_state) = match at(s, Head) {
        Some(p) if s.joint(Head).state == tracking::TRACKED => (p, 1.0),
        Some(p) => (p, 0.5),
        None => (f.origin + up * (HEAD_STAND_IN * f.scale), 0.0),
    };
    let hand = |ids: [JointId; 4]| {
        ids.iter()
            .enumerate()
            .find_map(|(k, &id)| at(s, id).map(|p| (p, 0.5 * k as f32)))
    };
    let (hl, stand_in_l) = hand([HandLeft, WristLeft, ElbowLeft, ShoulderLeft])?;
    let (hr, stand_in_r) = hand([HandRight, WristRight, ElbowRight, ShoulderRight])?;
    let (l, r) = (f.local(hl), f.local(hr));
    let down = at(s, HipCenter).or(at(s, Spine)).map(|p| p - f.origin);
    let seen_hip_deg = |h: JointId, k: JointId| -> Option<f32> {
        let thigh = at(s, k).zip(at(s, h)).map(|(k, h)| k - h);
        down.zip(thigh).and_then(|(d, t)| angle_deg(d, t))
    };
    let hip_deg = |h: JointId, k: JointId| seen_hip_deg(h, k).unwrap_or(90.0);
    let posture = posture_of(
        seen_hip_deg(HipLeft, KneeLeft),
        seen_hip_deg(HipRight, KneeRight),
    );
    let hands_apart = hl.distance(hr) / f.scale;
    let mut v = [0.0; FEATURES];
    v[..3].copy_from_slice(&l);
    v[3..6].copy_from_slice(&r);
    v[6] = hl.distance(head) / f.scale;
    v[7] = hr.distance(head) / f.scale;
    v[8] = hands_apart;
    v[9] = hip_deg(HipLeft, KneeLeft) / 90.0;
    v[10] = hip_deg(HipRight, KneeRight) / 90.0;
    v[11] = f.local(head)[2];
    // a torso turned from the camera: the sine of the level angle from the chest's forward to
    // the camera (positive turned to the person's left)
    let to_camera = -f.origin;
    v[12] = (to_camera - up * to_camera.dot(up))
        .try_normalize()
        .map_or(0.0, |c| c.cross(f.forward).dot(up));
    v[13] = head_state;
    v[16] = stand_in_l;
    v[17] = stand_in_r;
    Some(FrameFeatures {
        frame: f,
        values: v,
        head_up_m: head.dot(up),
        hands_apart,
        head,
        head_local: f.local(head),
        posture,
    })
}

/// A hip angle (torso against thigh) below this reads as standing (degrees) ...
pub const STANDING_BELOW_DEG: f32 = 35.0;
/// ... above this as seated; between, as neither (rising or sitting down, or leaning).
pub const SEATED_ABOVE_DEG: f32 = 60.0;

/// The posture ([`posture`]'s values) from the hip angles seen: their mean, of the sides seen.
fn posture_of(left_deg: Option<f32>, right_deg: Option<f32>) -> u32 {
    let mean = match (left_deg, right_deg) {
        (Some(l), Some(r)) => (l + r) / 2.0,
        (Some(a), None) | (None, Some(a)) => a,
        (None, None) => return posture::UNKNOWN,
    };
    if mean < STANDING_BELOW_DEG {
        posture::STANDING
    } else if mean > SEATED_ABOVE_DEG {
        posture::SEATED
    } else {
        posture::UNKNOWN
    }
}

/// How far in front of the head's joint (its centre) a face's surface lies, at most (m): a
/// child's head is about 16 cm deep, the face a little proud of it.
pub const FACE_DEPTH_M: f32 = 0.11;
/// The disc about the head's projection whose depths are read (m at the head's distance).
const COVER_RADIUS_M: f32 = 0.05;
/// Most depth samples read there.
const COVER_SAMPLES: usize = 256;

/// What covers the head, from the depth image about the head joint's projection (thesis 4.3.2:
/// "what covers it"): the share of readings nearer the camera than a face would be (hands held
/// over it), and the median of how far in front of the head's centre the readings lie (a face
/// turned away shows the side of the head, less proud). `[0, 0]` without a reading there.
pub fn head_cover(depth: &DepthImage, head: Vec3) -> [f32; 2] {
    let c = depth.intrinsics();
    let Some(px) = c.project(head) else {
        return [0.0; 2];
    };
    let r = (COVER_RADIUS_M * c.fx / head.z).clamp(1.0, 40.0);
    // a grid over the disc, its step so that at most COVER_SAMPLES cells fall inside
    let step = (r * 2.0 / (COVER_SAMPLES as f32).sqrt()).max(1.0);
    let mut ahead = [0.0f32; COVER_SAMPLES];
    let (mut n, mut near) = (0, 0);
    let cells = (2.0 * r / step) as i32;
    for j in 0..=cells {
        for i in 0..=cells {
            let (dx, dy) = (i as f32 * step - r, j as f32 * step - r);
            if dx * dx + dy * dy > r * r || n == COVER_SAMPLES {
                continue;
            }
            let (u, v) = (px.x + dx, px.y + dy);
            if u < 0.0 || v < 0.0 {
                continue;
            }
            let Some(z) = depth.metres(u as usize, v as usize) else {
                continue;
            };
            let d = head.z - z;
            ahead[n] = d;
            n += 1;
            near += usize::from(d > FACE_DEPTH_M);
        }
    }
    if n == 0 {
        return [0.0; 2];
    }
    let (_, median, _) = ahead[..n].select_nth_unstable_by(n / 2, f32::total_cmp);
    [near as f32 / n as f32, *median]
}

/// A hand whose own joint was seen this many frames ago at most is remembered there while its
/// elbow or shoulder stands in (2.5 s).
const REMEMBER_FRAMES: u32 = HISTORY as u32;

/// The last frames' head heights and hands' distances, for the movements: standing up or
/// sitting down (the head's rise), clapping (the hands' sway); and where each hand was last
/// seen. A frame without a person breaks the history.
#[derive(Debug, Clone)]
pub struct History {
    head_up: [f32; HISTORY],
    apart: [f32; HISTORY],
    /// Each hand's last position of its own (body frame, over the scale) ...
    seen_hand: [[f32; 3]; 2],
    /// ... and the frames since (past [`REMEMBER_FRAMES`]: forgotten).
    seen_age: [u32; 2],
    /// Frames held (up to HISTORY), the newest at `next - 1`.
    len: usize,
    next: usize,
}

impl Default for History {
    fn default() -> Self {
        Self::new()
    }
}

impl History {
    /// An empty history.
    pub fn new() -> Self {
        Self {
            head_up: [0.0; HISTORY],
            apart: [0.0; HISTORY],
            seen_hand: [[0.0; 3]; 2],
            seen_age: [u32::MAX; 2],
            len: 0,
            next: 0,
        }
    }

    /// Forgets every frame (the person was lost).
    pub fn clear(&mut self) {
        self.len = 0;
        self.seen_age = [u32::MAX; 2];
    }

    /// A hand its elbow or shoulder stands for, raised out of the image, is put where it was
    /// last seen, so long as that was lately: whether it left the image over the head (arms
    /// up) or from beside it (showing the head) tells the two apart once the elbows are gone
    /// too. The hands' distances are taken again.
    fn remember_hands(&mut self, f: &mut FrameFeatures) {
        for side in 0..2 {
            let at = 3 * side;
            let stand_in = f.values[16 + side];
            self.seen_age[side] = self.seen_age[side].saturating_add(1);
            if stand_in == 0.0 {
                self.seen_hand[side].copy_from_slice(&f.values[at..at + 3]);
                self.seen_age[side] = 0;
            } else if stand_in >= 1.0 && self.seen_age[side] <= REMEMBER_FRAMES {
                f.values[at..at + 3].copy_from_slice(&self.seen_hand[side]);
            }
        }
        let d = |a: &[f32], b: &[f32]| {
            a.iter()
                .zip(b)
                .map(|(x, y)| (x - y).powi(2))
                .sum::<f32>()
                .sqrt()
        };
        f.values[6] = d(&f.values[0..3], &f.head_local);
        f.values[7] = d(&f.values[3..6], &f.head_local);
        f.values[8] = d(&f.values[0..3], &f.values[3..6]);
        f.hands_apart = f.values[8];
    }

    /// Adds a frame's features and fills in the movement features: the head's rise over the
    /// last 2.5 s and over the last 0.5 s (over the scale; over as much history as there is)
    /// and the hands' distance's standard deviation over the last second. A hand out of the
    /// image is first put where it was last seen ([`History`]'s memory of it).
    pub fn push(&mut self, f: &mut FrameFeatures) {
        self.remember_hands(f);
        self.head_up[self.next] = f.head_up_m;
        self.apart[self.next] = f.hands_apart;
        self.next = (self.next + 1) % HISTORY;
        self.len = (self.len + 1).min(HISTORY);
        let back = |k: usize| (self.next + HISTORY - 1 - k) % HISTORY;
        let oldest = back(self.len.min(RISE_FRAMES) - 1);
        f.values[14] = (f.head_up_m - self.head_up[oldest]) / f.frame.scale;
        let recent = back(self.len.min(FAST_RISE_FRAMES) - 1);
        f.values[18] = (f.head_up_m - self.head_up[recent]) / f.frame.scale;
        let n = self.len.min(SWAY_FRAMES);
        let mean = (0..n).map(|k| self.apart[back(k)]).sum::<f32>() / n as f32;
        let var = (0..n)
            .map(|k| (self.apart[back(k)] - mean).powi(2))
            .sum::<f32>()
            / n as f32;
        f.values[15] = var.sqrt();
    }
}

/// The features mirrored: the person's left and right swapped (a gesture made with the other
/// hand or leg), for training on both sides.
pub fn mirrored(v: &[f32; FEATURES]) -> [f32; FEATURES] {
    let mut m = *v;
    m[0] = -v[3];
    m[1] = v[4];
    m[2] = v[5];
    m[3] = -v[0];
    m[4] = v[1];
    m[5] = v[2];
    m[6] = v[7];
    m[7] = v[6];
    m[9] = v[10];
    m[10] = v[9];
    m[12] = -v[12];
    m[16] = v[17];
    m[17] = v[16];
    m
}

#[cfg(test)]
mod tests {
    use super::*;
    use bica_shm_types::kinect::{JOINT_COUNT, Joint};

    /// A person 1.5 m in front of the camera facing it, upright, shoulders 0.3 m apart, arms
    /// hanging, seated (thighs forward).
    fn person() -> Skeleton {
        use JointId::*;
        let mut s = Skeleton {
            tracking_id: 1,
            state: tracking::TRACKED,
            joints: [Joint::default(); JOINT_COUNT],
        };
        // skeleton space: x to the camera's left (the person's right), y up, z away
        let mut put = |id: JointId, x: f32, y: f32, z: f32| {
            s.joints[id as usize] = Joint {
                position: [x, y, z],
                state: tracking::TRACKED,
            };
        };
        put(ShoulderCenter, 0.0, 0.4, 1.5);
        put(ShoulderLeft, -0.15, 0.4, 1.5);
        put(ShoulderRight, 0.15, 0.4, 1.5);
        put(Head, 0.0, 0.6, 1.5);
        put(HandLeft, -0.18, 0.0, 1.5);
        put(HandRight, 0.18, 0.0, 1.5);
        put(HipCenter, 0.0, -0.1, 1.5);
        put(HipLeft, -0.08, -0.1, 1.5);
        put(HipRight, 0.08, -0.1, 1.5);
        put(KneeLeft, -0.08, -0.1, 1.2);
        put(KneeRight, 0.08, -0.1, 1.2);
        s
    }

    #[test]
    fn a_person_facing_the_camera_has_its_axes() {
        let f = body_frame(&person(), Vec3::Y).unwrap();
        // their left is the camera's right (-x); they face the camera (-z)
        assert!((f.left - Vec3::NEG_X).length() < 1e-6, "{:?}", f.left);
        assert!((f.forward - Vec3::NEG_Z).length() < 1e-6, "{:?}", f.forward);
        assert!((f.scale - 0.3).abs() < 1e-6);
        // the left hand: 0.03 m further left than the shoulder centre's 0.15 ... over 0.3
        let l = f.local(Vec3::new(-0.18, 0.0, 1.5));
        assert!((l[0] - 0.6).abs() < 1e-5 && (l[1] + 0.4 / 0.3).abs() < 1e-5 && l[2].abs() < 1e-6);
    }

    #[test]
    fn the_frames_features_by_hand() {
        let v = frame_features(&person(), Vec3::Y).unwrap().values;
        // hands: 0.18 out (the right one to the person's right: negative), 0.4 below the shoulders, over 0.3 m
        assert!(
            (v[0] - 0.6).abs() < 1e-5 && (v[3] + 0.6).abs() < 1e-5,
            "{v:?}"
        );
        assert!((v[1] + 1.333_333).abs() < 1e-4 && (v[4] + 1.333_333).abs() < 1e-4);
        // hand to head: sqrt(0.18^2 + 0.6^2) = 0.626418 over 0.3
        assert!((v[6] - 2.088_06).abs() < 1e-4, "{}", v[6]);
        assert!((v[8] - 1.2).abs() < 1e-5);
        // seated: thighs straight forward from a vertical torso, 90 degrees, over 90
        assert!((v[9] - 1.0).abs() < 1e-5 && (v[10] - 1.0).abs() < 1e-5);
        assert_eq!(
            frame_features(&person(), Vec3::Y).unwrap().posture,
            posture::SEATED
        );
        assert_eq!((v[11], v[12], v[13]), (0.0, 0.0, 1.0));
        // every hand its own
        assert_eq!((v[16], v[17]), (0.0, 0.0));
        // the mirror swaps the hands' and hips' values
        let m = mirrored(&v);
        assert_eq!((m[0], m[6], m[9]), (-v[3], v[7], v[10]));
    }

    #[test]
    fn a_missing_shoulder_gives_no_features_and_what_is_out_of_the_image_stands_in() {
        let mut s = person();
        s.joints[JointId::ShoulderLeft as usize].state = tracking::NOT_TRACKED;
        assert!(frame_features(&s, Vec3::Y).is_none());
        let mut s = person();
        s.joints[JointId::HandLeft as usize].state = tracking::NOT_TRACKED;
        s.joints[JointId::WristLeft as usize] = Joint {
            position: [-0.17, 0.05, 1.5],
            state: tracking::INFERRED,
        };
        s.joints[JointId::KneeRight as usize].state = tracking::NOT_TRACKED;
        let v = frame_features(&s, Vec3::Y).unwrap().values;
        assert!(
            (v[1] + 0.35 / 0.3).abs() < 1e-5,
            "the wrist's height: {}",
            v[1]
        );
        assert_eq!(v[10], 1.0, "no right knee: seated");
        assert_eq!(
            (v[16], v[17]),
            (0.5, 0.0),
            "the left hand's stand-in is its wrist"
        );
        // no hand or wrist: the elbow, and the mirror moves its stand-in to the right
        s.joints[JointId::WristLeft as usize].state = tracking::NOT_TRACKED;
        s.joints[JointId::ElbowLeft as usize] = Joint {
            position: [-0.2, 0.45, 1.5],
            state: tracking::TRACKED,
        };
        let v = frame_features(&s, Vec3::Y).unwrap().values;
        assert_eq!(v[16], 1.0);
        assert!(
            (v[1] - 0.05 / 0.3).abs() < 1e-5,
            "the elbow's height: {}",
            v[1]
        );
        assert_eq!((mirrored(&v)[16], mirrored(&v)[17]), (0.0, 1.0));
        // the whole arm and the head out of the image (above it): the shoulder, and a head
        // half the shoulders' width (0.15 m) above their centre
        s.joints[JointId::ElbowLeft as usize].state = tracking::NOT_TRACKED;
        s.joints[JointId::Head as usize].state = tracking::NOT_TRACKED;
        let f = frame_features(&s, Vec3::Y).unwrap();
        assert_eq!((f.values[16], f.values[13]), (1.5, 0.0));
        assert!(
            (f.head - Vec3::new(0.0, 0.55, 1.5)).length() < 1e-6,
            "{}",
            f.head
        );
        // the shoulder at 0.15 m left, level with the centre: 0.5 and 0 over the scale
        assert!((f.values[0] - 0.5).abs() < 1e-5 && f.values[1].abs() < 1e-6);
        // from the shoulder to the stand-in head: sqrt(0.15^2 + 0.15^2) over 0.3
        assert!(
            (f.values[6] - 0.5f32.sqrt()).abs() < 1e-5,
            "{}",
            f.values[6]
        );
    }

    #[test]
    fn the_hips_say_standing_or_seated_and_between_or_unseen_say_neither() {
        use JointId::*;
        let mut s = person();
        let knee = |s: &mut Skeleton, id: JointId, x: f32, y: f32, z: f32| {
            s.joints[id as usize] = Joint {
                position: [x, y, z],
                state: tracking::TRACKED,
            };
        };
        // thighs straight down (0 degrees): standing
        knee(&mut s, KneeLeft, -0.08, -0.5, 1.5);
        knee(&mut s, KneeRight, 0.08, -0.5, 1.5);
        assert_eq!(
            frame_features(&s, Vec3::Y).unwrap().posture,
            posture::STANDING
        );
        // 45 degrees forward: between, neither
        knee(&mut s, KneeLeft, -0.08, -0.4, 1.2);
        knee(&mut s, KneeRight, 0.08, -0.4, 1.2);
        assert_eq!(
            frame_features(&s, Vec3::Y).unwrap().posture,
            posture::UNKNOWN
        );
        // one knee unseen: the other side says it (straight down again)
        knee(&mut s, KneeLeft, -0.08, -0.5, 1.5);
        s.joints[KneeRight as usize].state = tracking::NOT_TRACKED;
        assert_eq!(
            frame_features(&s, Vec3::Y).unwrap().posture,
            posture::STANDING
        );
        // no knee at all: unknown, though the features read such hips as seated
        s.joints[KneeLeft as usize].state = tracking::NOT_TRACKED;
        let f = frame_features(&s, Vec3::Y).unwrap();
        assert_eq!((f.posture, f.values[9]), (posture::UNKNOWN, 1.0));
    }

    #[test]
    fn a_torso_turned_from_the_camera_shows_its_turn() {
        // the shoulders turned 30 degrees to the person's left about their centre: the left
        // one 0.15 sin 30 further from the camera, both 0.15 cos 30 out
        let mut s = person();
        let (c, n) = (
            0.15 * 30f32.to_radians().cos(),
            0.15 * 30f32.to_radians().sin(),
        );
        s.joints[JointId::ShoulderLeft as usize].position = [-c, 0.4, 1.5 + n];
        s.joints[JointId::ShoulderRight as usize].position = [c, 0.4, 1.5 - n];
        let v = frame_features(&s, Vec3::Y).unwrap().values;
        // sin 30
        assert!((v[12] - 0.5).abs() < 1e-5, "{}", v[12]);
        assert!((mirrored(&v)[12] + 0.5).abs() < 1e-5);
    }

    #[test]
    fn a_hand_raised_out_of_the_image_is_remembered_where_last_seen() {
        let mut h = History::new();
        // the left hand seen above the left shoulder: 0.15 m out, 0.3 m up
        let mut s = person();
        s.joints[JointId::HandLeft as usize].position = [-0.15, 0.7, 1.5];
        let mut f = frame_features(&s, Vec3::Y).unwrap();
        h.push(&mut f);
        // then gone with its wrist: its elbow (at the shoulder's height, 0.2 m out) stands in
        s.joints[JointId::HandLeft as usize].state = tracking::NOT_TRACKED;
        s.joints[JointId::ElbowLeft as usize] = Joint {
            position: [-0.2, 0.4, 1.5],
            state: tracking::TRACKED,
        };
        let mut f = frame_features(&s, Vec3::Y).unwrap();
        assert!(
            (f.values[1]).abs() < 1e-6,
            "the elbow's height before the memory"
        );
        h.push(&mut f);
        // 0.15 and 0.3 over 0.3; to the head (0, 0.6): sqrt(0.15^2 + 0.1^2) over 0.3
        assert!((f.values[0] - 0.5).abs() < 1e-5 && (f.values[1] - 1.0).abs() < 1e-5);
        assert!(
            (f.values[6] - 0.0325f32.sqrt() / 0.3).abs() < 1e-4,
            "{}",
            f.values[6]
        );
        // to the right hand (0.18 right, 0.4 down): sqrt(0.33^2 + 0.7^2) over 0.3
        assert!(
            (f.values[8] - 0.5989f32.sqrt() / 0.3).abs() < 1e-4,
            "{}",
            f.values[8]
        );
        assert_eq!(f.values[16], 1.0, "still said to stand in");
        // 2.5 s on it is forgotten: the elbow again
        for _ in 0..HISTORY {
            f = frame_features(&s, Vec3::Y).unwrap();
            h.push(&mut f);
        }
        assert!(f.values[1].abs() < 1e-6, "{}", f.values[1]);
        // a lost person forgets it at once
        let mut s2 = person();
        s2.joints[JointId::HandLeft as usize].position = [-0.15, 0.7, 1.5];
        h.push(&mut frame_features(&s2, Vec3::Y).unwrap());
        h.clear();
        let mut f = frame_features(&s, Vec3::Y).unwrap();
        h.push(&mut f);
        assert!(f.values[1].abs() < 1e-6, "{}", f.values[1]);
    }

    #[test]
    fn hands_over_the_face_are_nearer_than_a_face() {
        use bica_hw::camera::{self, RGB};
        let head = Vec3::new(0.0, 0.1, 1.6);
        let mut raw = vec![camera::NO_READING; RGB.width * RGB.height];
        let mut d = DepthImage::new(RGB);
        // the raw value whose depth is nearest z
        let raw_at = |z: f32| {
            (0..camera::NO_READING)
                .min_by(|a, b| {
                    let e = |r: u16| (camera::raw_to_metres(r).unwrap_or(99.0) - z).abs();
                    e(*a).total_cmp(&e(*b))
                })
                .unwrap()
        };
        d.convert(&raw).unwrap();
        assert_eq!(head_cover(&d, head), [0.0, 0.0], "no readings");
        // a face 9 cm in front of the head's centre fills the disc
        raw.fill(raw_at(1.6 - 0.09));
        d.convert(&raw).unwrap();
        let [share, median] = head_cover(&d, head);
        assert_eq!(share, 0.0);
        assert!((median - 0.09).abs() < 0.01, "{median}");
        // hands 14 cm in front over its left half
        let px = RGB.project(head).unwrap();
        let hands = raw_at(1.6 - 0.14);
        for v in 0..RGB.height {
            for u in 0..(px.x as usize) {
                raw[v * RGB.width + u] = hands;
            }
        }
        d.convert(&raw).unwrap();
        let [share, _] = head_cover(&d, head);
        assert!((0.4..0.6).contains(&share), "{share}");
    }

    #[test]
    fn rising_and_clapping_show_in_the_history() {
        let mut h = History::new();
        let mut last = [0.0; FEATURES];
        // 2.5 s: the person rises 0.3 m at an even pace, hands meeting and parting every 15
        // frames
        for k in 0..HISTORY {
            let mut s = person();
            for j in s.joints.iter_mut() {
                j.position[1] += 0.3 * k as f32 / (HISTORY - 1) as f32;
            }
            let open = if (k / 8) % 2 == 0 { 0.18 } else { 0.02 };
            s.joints[JointId::HandLeft as usize].position[0] = -open;
            s.joints[JointId::HandRight as usize].position[0] = open;
            let mut f = frame_features(&s, Vec3::Y).unwrap();
            h.push(&mut f);
            last = f.values;
        }
        // the head rose 0.3 m over the window: over 0.3, 1
        assert!((last[14] - 1.0).abs() < 1e-4, "{}", last[14]);
        // and 14 of its 74 steps in the last 15 frames: 0.3 * 14 / 74 over 0.3
        assert!((last[18] - 14.0 / 74.0).abs() < 1e-4, "{}", last[18]);
        // apart 1.2 or 0.133 over the scale, about half the time each: sd near 0.53
        assert!(last[15] > 0.45 && last[15] < 0.56, "{}", last[15]);
        // and still hands show no sway
        let mut still = History::new();
        let mut f = frame_features(&person(), Vec3::Y).unwrap();
        for _ in 0..40 {
            still.push(&mut f);
        }
        assert!(f.values[15].abs() < 1e-6 && f.values[14].abs() < 1e-6);
        assert!(f.values[18].abs() < 1e-6);
    }
}
