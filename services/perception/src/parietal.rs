//! The parietal lobe (thesis 3.3.2.2): where things are, and where the human points.
//!
//! **Hand pointing.** The pointing arm is the one raised from hanging (shoulder angle over 30
//! degrees) with its elbow nearly straight (over 140 degrees); of two such arms, the one raised
//! more. Its ray runs from the shoulder through the hand. The pointed object is the one whose
//! centre passes nearest the ray, ahead of the shoulder, within `max_miss_m`. Not the one
//! nearest where the ray meets the table top: a small child's shoulder is barely above a
//! pre-school table (about 9 cm in the default scene), so its ray meets the top far beyond
//! the block it points at. The thesis's "hand pointing angle with respect to the horizontal
//! plane" is the ray's angle below the horizontal.

use bica_shm_types::kinect::{JointId, Skeleton, tracking};
use glam::{Vec2, Vec3};

use crate::thalamus::skeleton::posture;
use crate::visual_cortex::Object;
use crate::visual_cortex::table::Table;

/// Least shoulder angle of a pointing arm, degrees.
const MIN_RAISE_DEG: f32 = 30.0;
/// Least elbow angle of a pointing arm, degrees (180 straight).
const MIN_ELBOW_DEG: f32 = 140.0;

/// A pointing arm and where it points.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Pointing {
    /// 0 the person's left arm, 1 the right.
    pub side: usize,
    /// The shoulder, skeleton space.
    pub origin: Vec3,
    /// Shoulder to hand, unit.
    pub direction: Vec3,
    /// The ray's angle below the horizontal, degrees (negative above it).
    pub angle_deg: f32,
    /// Where the ray meets the table top, skeleton space; `None` when it does not (it points
    /// level or up, or the table lies behind the shoulder).
    pub on_table: Option<Vec3>,
}

/// The person's pointing arm, if one points.
pub fn pointing(s: &Skeleton, table: &Table) -> Option<Pointing> {
    let p = posture(s);
    let mut best: Option<(usize, f32)> = None;
    for side in 0..2 {
        let (Some(raise), Some(elbow)) = (p.shoulder[side], p.elbow[side]) else {
            continue;
        };
        if raise >= MIN_RAISE_DEG && elbow >= MIN_ELBOW_DEG && best.is_none_or(|b| raise > b.1) {
            best = Some((side, raise));
        }
    }
    let (side, _) = best?;
    let (shoulder, hand) = if side == 0 {
        (JointId::ShoulderLeft, JointId::HandLeft)
    } else {
        (JointId::ShoulderRight, JointId::HandRight)
    };
    let at = |id: JointId| {
        let j = s.joint(id);
        let v = Vec3::from_array(j.position);
        (j.state != tracking::NOT_TRACKED && v.is_finite()).then_some(v)
    };
    let (origin, hand) = (at(shoulder)?, at(hand)?);
    let direction = (hand - origin).try_normalize()?;
    let down = -direction.dot(table.up);
    let angle_deg = down.clamp(-1.0, 1.0).asin().to_degrees();
    // the ray's parameter where its height equals the top's
    let on_table = (down > 1e-3)
        .then(|| (table.above(origin)) / down)
        .filter(|&t| t > 0.0)
        .map(|t| origin + direction * t);
    Some(Pointing {
        side,
        origin,
        direction,
        angle_deg,
        on_table,
    })
}

/// A point's place on the table: along the camera's forward direction and across, metres.
pub fn on_table(table: &Table, p: Vec3) -> Vec2 {
    Vec2::new(p.dot(table.forward), p.dot(table.left))
}

/// The object whose centre passes nearest the pointing ray, ahead of the shoulder and within
/// `max_miss_m` of the ray (its index in `objects`).
pub fn pointed_object(pointing: &Pointing, objects: &[Object], max_miss_m: f32) -> Option<usize> {
    objects
        .iter()
        .enumerate()
        .filter_map(|(i, o)| {
            let v = o.position - pointing.origin;
            let along = v.dot(pointing.direction);
            (along > 0.0).then(|| (i, (v - pointing.direction * along).length()))
        })
        .filter(|&(_, d)| d <= max_miss_m)
        .min_by(|a, b| a.1.total_cmp(&b.1))
        .map(|(i, _)| i)
}

#[cfg(test)]
mod tests {
    use super::*;
    use bica_shm_types::kinect::{JOINT_COUNT, Joint};

    /// A level camera: up is +y, forward +z, left +x; the top 0.3 m below the camera.
    fn level_table() -> Table {
        Table {
            up: Vec3::Y,
            forward: Vec3::Z,
            left: Vec3::X,
            height: -0.3,
            forward_m: (0.8, 1.3),
            left_m: (-0.3, 0.3),
            points: 1000,
        }
    }

    /// A person 2 m away facing the camera, arms hanging, its right arm (skeleton -x... the
    /// camera's right is -x; the person's right is the camera's left, +x) set to `hand`.
    fn person(right_hand: Option<Vec3>) -> Skeleton {
        let mut s = Skeleton {
            tracking_id: 1,
            state: tracking::TRACKED,
            joints: [Joint::default(); JOINT_COUNT],
        };
        let mut put = |id: JointId, p: [f32; 3]| {
            s.joints[id as usize] = Joint {
                position: p,
                state: tracking::TRACKED,
            };
        };
        use JointId::*;
        put(HipCenter, [0.0, -0.2, 2.0]);
        put(ShoulderCenter, [0.0, 0.15, 2.0]);
        for (sh, el, wr, ha, x) in [
            (ShoulderLeft, ElbowLeft, WristLeft, HandLeft, -0.15),
            (ShoulderRight, ElbowRight, WristRight, HandRight, 0.15),
        ] {
            put(sh, [x, 0.12, 2.0]);
            put(el, [x, -0.1, 2.0]);
            put(wr, [x, -0.3, 2.0]);
            put(ha, [x, -0.35, 2.0]);
        }
        if let Some(h) = right_hand {
            let sh = Vec3::new(0.15, 0.12, 2.0);
            put(ElbowRight, (sh + (h - sh) * 0.45).to_array());
            put(WristRight, (sh + (h - sh) * 0.9).to_array());
            put(HandRight, h.to_array());
        }
        s
    }

    #[test]
    fn hanging_arms_point_nowhere() {
        assert_eq!(pointing(&person(None), &level_table()), None);
    }

    #[test]
    fn a_straight_arm_toward_the_table_meets_it_on_its_line() {
        let t = level_table();
        // the shoulder at (0.15, 0.12, 2.0); the hand 0.4 m along (0, -0.6, -0.8) from it
        let dir = Vec3::new(0.0, -0.6, -0.8);
        let hand = Vec3::new(0.15, 0.12, 2.0) + dir * 0.4;
        let p = pointing(&person(Some(hand)), &t).unwrap();
        assert_eq!(p.side, 1);
        assert!((p.direction - dir).length() < 1e-5);
        // below the horizontal by asin(0.6) = 36.87 degrees
        assert!((p.angle_deg - 36.87).abs() < 0.01, "{}", p.angle_deg);
        // from the shoulder 0.42 m above the top: t = 0.42 / 0.6 = 0.7; z = 2.0 - 0.56
        let at = p.on_table.unwrap();
        assert!((at - Vec3::new(0.15, -0.3, 1.44)).length() < 1e-5, "{at}");
    }

    #[test]
    fn an_arm_pointing_up_meets_no_table() {
        let hand = Vec3::new(0.15, 0.12, 2.0) + Vec3::new(0.0, 0.6, -0.8) * 0.4;
        let p = pointing(&person(Some(hand)), &level_table()).unwrap();
        assert!(p.angle_deg < 0.0 && p.on_table.is_none());
    }

    #[test]
    fn the_object_nearest_the_ray_ahead_is_pointed_at() {
        // from the origin along +z, level
        let p = Pointing {
            side: 1,
            origin: Vec3::ZERO,
            direction: Vec3::Z,
            angle_deg: 0.0,
            on_table: None,
        };
        let object = |at: Vec3| Object {
            label: 1,
            pixels: 100,
            colour: [1.0; 3],
            mean_rgb: [1.0; 3],
            shape: [0.05, 0.05, 1.0],
            fill: 0.9,
            height_m: 0.05,
            flat_top: 0.5,
            bbox: [0; 4],
            centroid: Vec2::ZERO,
            position: at,
            on_table: Vec2::ZERO,
        };
        // 5 cm and 3 cm off the ray ahead; one behind the shoulder on the ray itself
        let objects = [
            object(Vec3::new(0.05, 0.0, 1.0)),
            object(Vec3::new(0.0, -0.03, 0.6)),
            object(Vec3::new(0.0, 0.0, -0.5)),
        ];
        assert_eq!(pointed_object(&p, &objects, 0.1), Some(1));
        assert_eq!(pointed_object(&p, &objects[..1], 0.04), None, "5 cm off");
        assert_eq!(pointed_object(&p, &objects[2..], 0.1), None, "behind");
        assert_eq!(pointed_object(&p, &[], 0.1), None);
    }
}
