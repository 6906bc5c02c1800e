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
use glam::Vec3;

use crate::thalamus::depth::DepthImage;
use crate::thalamus::skeleton::angle_deg;

/// Features of one frame.
pub const FEATURES: usize = 16;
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
    "head_tracked",
    "head_rise",
    "hands_apart_sway",
];

/// Frames of history kept: 2.5 s at 30 Hz.
pub const HISTORY: usize = 75;
/// The head's rise is measured over this many frames (2.5 s).
const RISE_FRAMES: usize = 75;
/// The hands' sway (clapping) over this many (1 s: two claps).
const SWAY_FRAMES: usize = 30;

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
    /// Features 0..13 of [`FEATURE_NAMES`] (the history's are filled by [`History`]).
    pub values: [f32; FEATURES],
    /// The head's height (m, along up), for the history.
    pub head_up_m: f32,
    /// The hands' distance (over the scale), for the history.
    pub hands_apart: f32,
    /// The head joint (skeleton space, m).
    pub head: Vec3,
}

/// The features of one skeleton, or `None` without its shoulders and head. A hand out of the
/// image stands in by its wrist, or its elbow; hips or knees out of it read as seated (90
/// degrees).
pub fn frame_features(s: &Skeleton, up: Vec3) -> Option<FrameFeatures> {
    use JointId::*;
    let f = body_frame(s, up)?;
    let head = at(s, Head)?;
    let hand = |ids: [JointId; 3]| ids.iter().find_map(|&id| at(s, id));
    let hl = hand([HandLeft, WristLeft, ElbowLeft])?;
    let hr = hand([HandRight, WristRight, ElbowRight])?;
    let (l, r) = (f.local(hl), f.local(hr));
    let down = at(s, HipCenter).or(at(s, Spine)).map(|p| p - f.origin);
    let hip_deg = |h: JointId, k: JointId| -> f32 {
        let thigh = at(s, k).zip(at(s, h)).map(|(k, h)| k - h);
        down.zip(thigh)
            .and_then(|(d, t)| angle_deg(d, t))
            .unwrap_or(90.0)
    };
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
    // how far the left shoulder is nearer the camera than the right: a turned torso
    let (sl, sr) = (at(s, ShoulderLeft)?, at(s, ShoulderRight)?);
    v[12] = (sl - sr).dot(f.forward) / f.scale;
    v[13] = f32::from(s.joint(Head).state == tracking::TRACKED);
    Some(FrameFeatures {
        frame: f,
        values: v,
        head_up_m: head.dot(up),
        hands_apart,
        head,
    })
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

/// The last frames' head heights and hands' distances, for the movements: standing up or
/// sitting down (the head's rise), clapping (the hands' sway). A frame without a person breaks
/// the history.
#[derive(Debug, Clone)]
pub struct History {
    head_up: [f32; HISTORY],
    apart: [f32; HISTORY],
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
            len: 0,
            next: 0,
        }
    }

    /// Forgets every frame (the person was lost).
    pub fn clear(&mut self) {
        self.len = 0;
    }

    /// Adds a frame's features and fills in the movement features: the head's rise over the
    /// last 2.5 s (over the scale; over as much history as there is) and the hands' distance's
    /// standard deviation over the last second.
    pub fn push(&mut self, f: &mut FrameFeatures) {
        self.head_up[self.next] = f.head_up_m;
        self.apart[self.next] = f.hands_apart;
        self.next = (self.next + 1) % HISTORY;
        self.len = (self.len + 1).min(HISTORY);
        let back = |k: usize| (self.next + HISTORY - 1 - k) % HISTORY;
        let oldest = back(self.len.min(RISE_FRAMES) - 1);
        f.values[14] = (f.head_up_m - self.head_up[oldest]) / f.frame.scale;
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
        assert_eq!((v[11], v[12], v[13]), (0.0, 0.0, 1.0));
        // the mirror swaps the hands' and hips' values
        let m = mirrored(&v);
        assert_eq!((m[0], m[6], m[9]), (-v[3], v[7], v[10]));
    }

    #[test]
    fn a_missing_shoulder_gives_no_features_and_a_missing_hand_its_wrist() {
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
        // apart 1.2 or 0.133 over the scale, about half the time each: sd near 0.53
        assert!(last[15] > 0.45 && last[15] < 0.56, "{}", last[15]);
        // and still hands show no sway
        let mut still = History::new();
        let mut f = frame_features(&person(), Vec3::Y).unwrap();
        for _ in 0..40 {
            still.push(&mut f);
        }
        assert!(f.values[15].abs() < 1e-6 && f.values[14].abs() < 1e-6);
    }
}
