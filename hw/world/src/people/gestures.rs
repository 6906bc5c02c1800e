//! Each gesture as a posture the body moves into (blended from where it was over
//! [`reach_time`] with a smooth step) and holds, some with a movement of their own (clapping's
//! hands, fidgeting's sways). Arm targets are in the torso frame (see [`super::body`]).

use std::f32::consts::TAU;

use bica_shm_types::task::Gesture;
use glam::{Quat, Vec3};

use super::body::{Placement, Pose, Proportions, face_front, pelvis_in_body, torso_rotation};

/// What a gesture's posture depends on besides the body.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct GestureCtx {
    /// Seated (1) or standing (0) while performing it (what StandUp and SitDown change).
    pub sit: f32,
    /// The object pointed or looked at (its centre in the body frame), if any.
    pub target: Option<Vec3>,
    /// The arm (0 left, 1 right) or leg a one-sided gesture uses, when no target decides.
    pub side: usize,
    /// A seeded phase (rad) so two people's fidgeting differ.
    pub phase: f32,
    /// Where a distracted person looks: head yaw (rad, relative to the torso).
    pub away_yaw: f32,
}

/// Seconds to move into a gesture's posture.
pub fn reach_time(g: Gesture) -> f32 {
    match g {
        Gesture::StandUp | Gesture::SitDown => 1.6,
        Gesture::ShowLeg => 1.3,
        Gesture::Idle => 1.0,
        Gesture::Distracted => 0.9,
        Gesture::Looking => 0.6,
        Gesture::Clapping => 0.6,
        _ => 1.0,
    }
}

/// Seconds a child holds a gesture's posture once reached (min, max; drawn uniformly), before
/// returning to rest; `None` for gestures that last until the next one (idle, distracted).
/// Standing up and sitting down change the resting posture itself.
pub fn hold_range(g: Gesture) -> Option<(f32, f32)> {
    match g {
        Gesture::Idle | Gesture::Distracted => None,
        Gesture::StandUp | Gesture::SitDown => Some((0.8, 1.5)),
        Gesture::Clapping => Some((2.5, 4.0)),
        Gesture::HideFace => Some((1.5, 2.5)),
        Gesture::ShowFace => Some((1.0, 1.5)),
        Gesture::Looking => Some((2.0, 3.5)),
        _ => Some((1.5, 3.0)),
    }
}

/// The smooth step the blends follow.
pub fn smoothstep(x: f32) -> f32 {
    let x = x.clamp(0.0, 1.0);
    x * x * (3.0 - 2.0 * x)
}

/// The torso frame of a pose in the body frame: ShoulderCenter and the rotation.
pub fn torso_frame(p: &Proportions, place: &Placement, pose: &Pose) -> (Vec3, Quat) {
    let pelvis = pelvis_in_body(p, place, pose);
    let rot = torso_rotation(pose);
    (pelvis + rot * Vec3::new(0.0, 0.0, p.shoulder_centre), rot)
}

/// The head's centre and rotation in the torso frame.
pub fn head_in_torso(p: &Proportions, pose: &Pose) -> (Vec3, Quat) {
    let pivot = 0.04 * p.height / 1.1;
    let rot = Quat::from_rotation_z(pose.head_yaw) * Quat::from_rotation_y(pose.head_pitch);
    (
        Vec3::new(0.0, 0.0, pivot) + rot * Vec3::new(0.0, 0.0, p.neck_head - pivot),
        rot,
    )
}

fn shoulder(p: &Proportions, side: usize) -> Vec3 {
    let s = if side == 0 { 1.0 } else { -1.0 };
    Vec3::new(0.0, s * p.shoulder_half_width, -p.shoulder_drop)
}

/// Sets one arm so its hand joint lands at `hand` (torso frame) with the hand along `dir`.
fn place_hand(pose: &mut Pose, p: &Proportions, side: usize, hand: Vec3, dir: Vec3, hint: Vec3) {
    let dir = dir.normalize();
    pose.wrist[side] = hand - dir * p.hand;
    pose.hand_dir[side] = dir;
    pose.elbow_hint[side] = hint;
}

/// Stretches one arm straight from its shoulder toward `at` (torso frame).
fn point_arm(pose: &mut Pose, p: &Proportions, side: usize, at: Vec3) {
    let s = shoulder(p, side);
    let dir = (at - s).normalize_or(Vec3::X);
    // beyond reach: the arm lies exactly on the shoulder-target line
    pose.wrist[side] = s + dir * (2.0 * p.reach());
    pose.hand_dir[side] = Vec3::ZERO;
    pose.elbow_hint[side] = Vec3::new(0.0, 0.0, -1.0);
}

/// Turns the head toward `at` (torso frame).
fn look_at(pose: &mut Pose, p: &Proportions, at: Vec3) {
    let (head, _) = head_in_torso(
        p,
        &Pose {
            head_yaw: 0.0,
            head_pitch: 0.0,
            ..*pose
        },
    );
    let d = at - head;
    pose.head_yaw = d.y.atan2(d.x).clamp(-1.4, 1.4);
    pose.head_pitch = (-d.z)
        .atan2(Vec3::new(d.x, d.y, 0.0).length())
        .clamp(-0.6, 0.8);
}

/// A point of the body frame in a pose's torso frame.
fn to_torso(p: &Proportions, place: &Placement, pose: &Pose, v: Vec3) -> Vec3 {
    let (sc, rot) = torso_frame(p, place, pose);
    rot.inverse() * (v - sc)
}

/// The posture of gesture `g`, `t` seconds after it began.
pub fn target_pose(
    g: Gesture,
    p: &Proportions,
    place: &Placement,
    ctx: &GestureCtx,
    t: f32,
) -> Pose {
    let k = p.height / 1.1;
    let sit = match (g, place.seat_height) {
        (Gesture::StandUp, _) | (_, None) => 0.0,
        (Gesture::SitDown, Some(_)) => 1.0,
        _ => ctx.sit,
    };
    let mut pose = Pose::rest(p, sit);
    let ph = ctx.phase;
    match g {
        Gesture::Idle | Gesture::StandUp | Gesture::SitDown => {
            if g == Gesture::Idle {
                // fidgeting: slow sways of the torso and the head, out of step with each other
                pose.roll = 0.04 * (TAU * 0.23 * t + ph).sin();
                pose.twist = 0.06 * (TAU * 0.11 * t + 2.0 * ph).sin();
                pose.head_yaw = 0.15 * (TAU * 0.07 * t + 3.0 * ph).sin();
                pose.head_pitch = 0.12 + 0.06 * (TAU * 0.17 * t + ph).sin();
            }
            // sitting, the hands rest on the lap
            for side in 0..2 {
                let s = if side == 0 { 1.0 } else { -1.0 };
                let lap = Vec3::new(0.17 * k, s * 0.085 * k, -0.25 * k);
                pose.wrist[side] = pose.wrist[side].lerp(lap, sit);
                pose.elbow_hint[side] = pose.elbow_hint[side].lerp(Vec3::new(-0.5, s, -0.5), sit);
            }
            pose.lean = 0.06 * sit;
        }
        Gesture::ArmsUp => {
            for side in 0..2 {
                let s = if side == 0 { 1.0 } else { -1.0 };
                pose.wrist[side] = Vec3::new(
                    0.03 * k,
                    s * (p.shoulder_half_width + 0.03 * k),
                    -p.shoulder_drop + p.reach() * 0.99,
                );
                pose.elbow_hint[side] = Vec3::new(0.0, s, 0.0);
                pose.hand_dir[side] = Vec3::ZERO;
            }
            pose.head_pitch = -0.1;
        }
        Gesture::ShowChest => {
            for side in 0..2 {
                let s = if side == 0 { 1.0 } else { -1.0 };
                let hand = Vec3::new(0.09 * k, s * 0.045 * k, -0.10 * k);
                place_hand(
                    &mut pose,
                    p,
                    side,
                    hand,
                    Vec3::new(0.0, -s, 0.25),
                    Vec3::new(-0.3, s, -1.0),
                );
            }
            pose.head_pitch = 0.25;
        }
        Gesture::ShowHead => {
            let (hc, hr) = head_in_torso(p, &pose);
            for side in 0..2 {
                let s = if side == 0 { 1.0 } else { -1.0 };
                let hand =
                    hc + hr * Vec3::new(0.0, s * 0.045 * k, p.head_radii.z + 0.55 * p.hand_radius);
                place_hand(
                    &mut pose,
                    p,
                    side,
                    hand,
                    hr * Vec3::new(0.0, -s, 0.15),
                    Vec3::new(0.1, s, 0.3),
                );
            }
        }
        Gesture::HideFace => {
            pose.head_pitch = 0.15;
            let (hc, hr) = head_in_torso(p, &pose);
            let front = hc + hr * face_front(p);
            for side in 0..2 {
                let s = if side == 0 { 1.0 } else { -1.0 };
                let hand = front + hr * Vec3::new(0.55 * p.hand_radius + 0.008, s * 0.025 * k, 0.0);
                place_hand(
                    &mut pose,
                    p,
                    side,
                    hand,
                    hr * Vec3::new(0.0, -s * 0.35, 1.0),
                    Vec3::new(0.2, s, -1.0),
                );
            }
        }
        Gesture::ShowFace => {
            let (hc, hr) = head_in_torso(p, &pose);
            for side in 0..2 {
                let s = if side == 0 { 1.0 } else { -1.0 };
                let hand = hc + hr * Vec3::new(0.06 * k, s * 0.16 * k, 0.0);
                place_hand(
                    &mut pose,
                    p,
                    side,
                    hand,
                    hr * Vec3::new(0.0, s * 0.3, 1.0),
                    Vec3::new(0.0, s, -1.0),
                );
            }
        }
        Gesture::Clapping => {
            // about 2 claps a second: the hands meet (palms touching) and part by ~15 cm
            let open = 0.5 + 0.5 * (TAU * 2.0 * t).cos();
            for side in 0..2 {
                let s = if side == 0 { 1.0 } else { -1.0 };
                let y = s * (0.55 * p.hand_radius + 0.075 * k * open);
                place_hand(
                    &mut pose,
                    p,
                    side,
                    Vec3::new(0.22 * k, y, -0.07 * k),
                    Vec3::new(0.45, -s, 0.15),
                    Vec3::new(-0.2, s, -1.0),
                );
            }
            pose.lean = 0.05;
        }
        Gesture::Salute => {
            let (hc, hr) = head_in_torso(p, &pose);
            let hand = hc + hr * Vec3::new(0.095 * k, -0.04 * k, 0.045 * k);
            place_hand(
                &mut pose,
                p,
                1,
                hand,
                hr * Vec3::new(0.1, 1.0, 0.25),
                Vec3::new(0.0, -1.0, 0.1),
            );
        }
        Gesture::Pointing | Gesture::Looking => {
            if g == Gesture::Pointing {
                pose.lean = 0.05;
            }
            // the object in this pose's torso frame (somewhere ahead and down without one)
            let at = ctx
                .target
                .map(|v| to_torso(p, place, &pose, v))
                .unwrap_or(Vec3::new(0.8, 0.0, -0.3));
            look_at(&mut pose, p, at);
            if g == Gesture::Pointing {
                let side = match ctx.target {
                    Some(_) if at.y >= 0.0 => 0,
                    Some(_) => 1,
                    None => ctx.side,
                };
                point_arm(&mut pose, p, side, at);
            } else if sit > 0.5 {
                for side in 0..2 {
                    let s = if side == 0 { 1.0 } else { -1.0 };
                    pose.wrist[side] = Vec3::new(0.17 * k, s * 0.085 * k, -0.25 * k);
                    pose.elbow_hint[side] = Vec3::new(-0.5, s, -0.5);
                }
            }
        }
        Gesture::ShowLeg => {
            let leg = ctx.side;
            pose.lift[leg] = 1.0;
            pose.lean = 0.25;
            pose.head_pitch = 0.45;
            // where the lifted knee is, in this pose's torso frame
            let origin = Placement {
                position: glam::Vec2::ZERO,
                facing: 0.0,
                seat_height: place.seat_height,
            };
            let posed = super::body::pose_body(p, &origin, &pose);
            let knee = if leg == 0 {
                posed.joint(bica_shm_types::kinect::JointId::KneeLeft)
            } else {
                posed.joint(bica_shm_types::kinect::JointId::KneeRight)
            };
            let knee_t = to_torso(p, place, &pose, knee);
            point_arm(&mut pose, p, leg, knee_t);
        }
        Gesture::Distracted => {
            pose.head_yaw = ctx.away_yaw;
            pose.head_pitch = -0.05 + 0.1 * (TAU * 0.1 * t + ph).sin();
            pose.twist = 0.35 * ctx.away_yaw.signum();
            pose.roll = 0.05 * (TAU * 0.3 * t + ph).sin();
            if sit > 0.5 {
                for side in 0..2 {
                    let s = if side == 0 { 1.0 } else { -1.0 };
                    pose.wrist[side] = Vec3::new(0.17 * k, s * 0.085 * k, -0.25 * k);
                    pose.elbow_hint[side] = Vec3::new(-0.5, s, -0.5);
                }
            }
        }
    }
    pose
}
