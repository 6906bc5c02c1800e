//! The tracked person's skeleton: its joints projected onto the colour image, and the angles of
//! the joints the games' gestures are made of (thesis 3.3.1 and 4.2.1: "skeleton joints
//! projected to 2-D, joint angles").
//!
//! Angles are in degrees, from the joints' skeleton-space positions:
//! - **shoulder**: between the upper arm (shoulder to elbow) and the torso's downward direction
//!   (shoulder centre to hip centre, or to the spine when the hips are not tracked): 0
//!   hanging, 90 held out, 180 raised straight up;
//! - **elbow**: the inner angle between the upper arm and the forearm (elbow to wrist): 180
//!   straight, smaller as it bends;
//! - **hip**: between the thigh (hip to knee) and the torso's downward direction: 0 standing,
//!   about 90 sitting or with the leg lifted forward;
//! - **knee**: the inner angle between the thigh and the shank (knee to ankle): 180 straight.
//!
//! A joint the tracker does not track (or only infers, for the angle's own three joints) gives
//! no angle rather than a guess.

use bica_hw::camera::Intrinsics;
use bica_shm_types::kinect::{JOINT_COUNT, JointId, Skeleton, tracking};
use glam::{Vec2, Vec3};

/// Left and right (the person's own sides, as the SDK names its joints).
pub type Sides = [Option<f32>; 2];

/// The angles of one person's limbs, degrees; `[left, right]`.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Posture {
    /// Shoulders: 0 arm hanging, 90 held out, 180 raised.
    pub shoulder: Sides,
    /// Elbows: 180 straight.
    pub elbow: Sides,
    /// Hips: 0 standing, ~90 sitting.
    pub hip: Sides,
    /// Knees: 180 straight.
    pub knee: Sides,
}

/// A joint's position when the tracker reports it tracked or inferred.
fn seen(s: &Skeleton, id: JointId) -> Option<Vec3> {
    let j = s.joint(id);
    let ok = j.state == tracking::TRACKED || j.state == tracking::INFERRED;
    let p = Vec3::from_array(j.position);
    (ok && p.is_finite()).then_some(p)
}

/// A joint's position when the tracker reports it tracked.
fn tracked(s: &Skeleton, id: JointId) -> Option<Vec3> {
    let j = s.joint(id);
    let p = Vec3::from_array(j.position);
    (j.state == tracking::TRACKED && p.is_finite()).then_some(p)
}

/// The angle between two directions, degrees; `None` for a zero-length one. From the cross and
/// dot products' atan2, which keeps its precision near 0 and 180 degrees where acos loses it.
pub fn angle_deg(a: Vec3, b: Vec3) -> Option<f32> {
    let (a, b) = (a.try_normalize()?, b.try_normalize()?);
    Some(a.cross(b).length().atan2(a.dot(b)).to_degrees())
}

/// The inner angle at `at` between the segments to `a` and to `b`, degrees.
fn inner(a: Vec3, at: Vec3, b: Vec3) -> Option<f32> {
    angle_deg(a - at, b - at)
}

/// The posture of a skeleton, from its tracked joints.
pub fn posture(s: &Skeleton) -> Posture {
    use JointId::*;
    // the torso's downward direction: to the hip centre, or to the spine where a table hides
    // the hips and the tracker only infers them
    let down = match (
        tracked(s, ShoulderCenter),
        tracked(s, HipCenter),
        tracked(s, Spine),
    ) {
        (Some(top), Some(hip), _) => Some(hip - top),
        (Some(top), None, Some(spine)) => Some(spine - top),
        _ => None,
    };
    let limb = |root: JointId, mid: JointId, end: JointId| {
        let (r, m, e) = (tracked(s, root), tracked(s, mid), tracked(s, end));
        let from_torso = match (down, r, m) {
            (Some(d), Some(r), Some(m)) => angle_deg(m - r, d),
            _ => None,
        };
        let bend = match (r, m, e) {
            (Some(r), Some(m), Some(e)) => inner(r, m, e),
            _ => None,
        };
        (from_torso, bend)
    };
    let (sl, el) = limb(ShoulderLeft, ElbowLeft, WristLeft);
    let (sr, er) = limb(ShoulderRight, ElbowRight, WristRight);
    let (hl, kl) = limb(HipLeft, KneeLeft, AnkleLeft);
    let (hr, kr) = limb(HipRight, KneeRight, AnkleRight);
    Posture {
        shoulder: [sl, sr],
        elbow: [el, er],
        hip: [hl, hr],
        knee: [kl, kr],
    }
}

/// Where each joint the tracker sees (tracked or inferred) falls on the colour image, pixels
/// (possibly outside it); `None` for the others.
pub fn project(s: &Skeleton, camera: &Intrinsics) -> [Option<Vec2>; JOINT_COUNT] {
    let mut out = [None; JOINT_COUNT];
    for (o, id) in out.iter_mut().zip(JointId::ALL) {
        *o = seen(s, id).and_then(|p| camera.project(p));
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use bica_hw::camera::RGB;
    use bica_shm_types::kinect::Joint;

    /// A person 2 m in front of the camera, facing it, standing straight, arms hanging. The
    /// person's left is the camera's right: skeleton-space -x.
    fn standing() -> Skeleton {
        let mut s = Skeleton {
            tracking_id: 1,
            state: tracking::TRACKED,
            joints: [Joint::default(); JOINT_COUNT],
        };
        let mut put = |id: JointId, x: f32, y: f32| {
            s.joints[id as usize] = Joint {
                position: [x, y, 2.0],
                state: tracking::TRACKED,
            };
        };
        use JointId::*;
        put(HipCenter, 0.0, 0.0);
        put(Spine, 0.0, 0.1);
        put(ShoulderCenter, 0.0, 0.4);
        put(Head, 0.0, 0.55);
        // shoulder, elbow, wrist, hand, hip, knee, ankle, foot of each side, and its x
        let left = [
            ShoulderLeft,
            ElbowLeft,
            WristLeft,
            HandLeft,
            HipLeft,
            KneeLeft,
            AnkleLeft,
            FootLeft,
        ];
        let right = [
            ShoulderRight,
            ElbowRight,
            WristRight,
            HandRight,
            HipRight,
            KneeRight,
            AnkleRight,
            FootRight,
        ];
        for (ids, x) in [(left, -0.15), (right, 0.15)] {
            let ys = [0.38, 0.15, -0.05, -0.1, -0.02, -0.3, -0.6, -0.62];
            for (k, (id, y)) in ids.into_iter().zip(ys).enumerate() {
                // the legs' joints sit a little nearer the middle than the shoulders
                put(id, if k < 4 { x } else { x * 0.6 }, y);
            }
        }
        s
    }

    fn close(a: Option<f32>, b: f32) -> bool {
        a.is_some_and(|a| (a - b).abs() < 0.01)
    }

    #[test]
    fn standing_straight_with_arms_hanging() {
        let p = posture(&standing());
        for side in 0..2 {
            assert!(close(p.shoulder[side], 0.0), "{p:?}");
            assert!(close(p.elbow[side], 180.0), "{p:?}");
            assert!(close(p.hip[side], 0.0), "{p:?}");
            assert!(close(p.knee[side], 180.0), "{p:?}");
        }
    }

    #[test]
    fn an_arm_held_out_bent_up_and_a_leg_lifted_by_hand() {
        let mut s = standing();
        let set = |s: &mut Skeleton, id: JointId, p: [f32; 3]| s.joints[id as usize].position = p;
        // left arm out to the side, horizontal: elbow 0.23 m out from the shoulder; forearm
        // straight up from the elbow: a right angle there
        set(&mut s, JointId::ElbowLeft, [-0.38, 0.38, 2.0]);
        set(&mut s, JointId::WristLeft, [-0.38, 0.58, 2.0]);
        // right arm straight up
        set(&mut s, JointId::ElbowRight, [0.15, 0.61, 2.0]);
        set(&mut s, JointId::WristRight, [0.15, 0.81, 2.0]);
        // right thigh forward toward the camera (horizontal), shank hanging: 90 and 90
        set(&mut s, JointId::KneeRight, [0.09, -0.02, 1.72]);
        set(&mut s, JointId::AnkleRight, [0.09, -0.32, 1.72]);
        let p = posture(&s);
        assert!(
            close(p.shoulder[0], 90.0) && close(p.elbow[0], 90.0),
            "{p:?}"
        );
        assert!(
            close(p.shoulder[1], 180.0) && close(p.elbow[1], 180.0),
            "{p:?}"
        );
        assert!(close(p.hip[1], 90.0) && close(p.knee[1], 90.0), "{p:?}");
        // a 45-degree arm: elbow down and out by the same amount
        set(&mut s, JointId::ElbowLeft, [-0.25, 0.28, 2.0]);
        assert!(close(posture(&s).shoulder[0], 45.0));
    }

    #[test]
    fn untracked_joints_give_no_angle() {
        let mut s = standing();
        s.joints[JointId::ElbowLeft as usize].state = tracking::INFERRED;
        s.joints[JointId::HipCenter as usize].state = tracking::NOT_TRACKED;
        let p = posture(&s);
        assert_eq!(p.elbow[0], None, "the elbow is only inferred");
        assert_eq!(p.shoulder[0], None, "no upper arm without the elbow");
        assert!(
            close(p.shoulder[1], 0.0),
            "the spine gives the torso's direction"
        );
        assert!(close(p.elbow[1], 180.0));
        s.joints[JointId::Spine as usize].state = tracking::INFERRED;
        assert_eq!(
            posture(&s).shoulder,
            [None, None],
            "no torso without hips or spine"
        );
        // a NaN from a bad frame is no joint either
        s.joints[JointId::WristRight as usize].position = [f32::NAN, 0.0, 2.0];
        assert_eq!(posture(&s).elbow[1], None);
    }

    #[test]
    fn joints_project_where_the_pinhole_puts_them() {
        let mut s = standing();
        s.joints[JointId::FootLeft as usize].state = tracking::NOT_TRACKED;
        let px = project(&s, &RGB);
        // the head at (0, 0.55, 2): u = cx, v = cy - fy * 0.55 / 2 = 267.5 - 144.54
        let head = px[JointId::Head as usize].unwrap();
        assert!((head.x - 328.9).abs() < 1e-3 && (head.y - 122.96).abs() < 1e-2);
        // the person's left hand (skeleton -x) is on the image's right
        assert!(px[JointId::HandLeft as usize].unwrap().x > 328.9);
        assert_eq!(px[JointId::FootLeft as usize], None);
    }
}
