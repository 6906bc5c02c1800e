//! The parietal lobe's regression from an object's location to the robot's pointing posture
//! (thesis 3.3.2.2, Fig 3.11-3.12): its dataset from the robot's own kinematics and the MLP
//! 1x10 trained on it, written as the models file the motor daemon points with
//! ([`bica_hw::pointing`], where the ray, the frame and the arms are described).
//!
//! **The dataset.** Postures of the right arm drawn uniformly over its shoulder's pitch and
//! roll (the elbow straight), each posture's pointing ray (shoulder to hand) met with a
//! horizontal plane at a height drawn uniformly over the region's: the meeting point is the
//! sample's input, the posture its target. Points outside the region are drawn again.
//!
//! **Right**, for Table 3.2's percentages: a predicted posture points at a target when its ray,
//! through the forward kinematics, passes within [`HIT_M`] of it (half a block's width: a
//! person reading the robot's arm then names that block, as [`crate::parietal`] names the
//! block nearest a person's ray).

use bica_hw::pointing::{
    Arm, HIDDEN, INPUTS, Net, OUTPUTS, PointingModels, Region, VERSION as FILE_VERSION,
};
use glam::Vec3;
use rand::{RngExt, SeedableRng};
use rand_xoshiro::Xoshiro256PlusPlus;

use crate::temporal::mlp::{Mlp, MlpError, Training};

/// How near a target a pointing ray must pass to point at it: half the default 5 cm block.
pub const HIT_M: f32 = 0.025;

/// The targets the default models learn (the right arm's; torso frame, metres). The default
/// scene's blocks stand 0.9-1.15 m ahead of the torso, within 0.2 m either side, and at about
/// the height of its origin (0.02-0.06 m above it): the robot standing leans forward about 10
/// degrees in the world, so the table, 0.2 m below the camera, is nearly level with the
/// torso's own x axis 1 m out. The region holds them with room around, down to the robot's
/// feet's level ahead and up to a table higher than the torso.
pub const DEFAULT_REGION: Region = Region {
    x_m: [0.5, 1.5],
    y_m: [-0.45, 0.0],
    z_m: [-0.3, 0.15],
};

/// The shoulder pitch's range drawn (servo angle, degrees): level to 50 degrees down, and up
/// far enough for the region's top near corner (0.15 m up at 0.5 m: 17 degrees).
const PITCH_DEG: (f32, f32) = (-50.0, 22.0);
/// The shoulder roll's (degrees): -90 points ahead; from 55 degrees to the right to 20 across.
const ROLL_DEG: (f32, f32) = (-110.0, -35.0);

/// One sample: a target and the posture pointing at it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PointingSample {
    /// The target, torso frame.
    pub target: Vec3,
    /// The right shoulder's pitch and roll, servo angles (radians).
    pub angles: [f32; 2],
}

/// `n` samples of `region`, drawn from `seed`.
pub fn samples(arm: &Arm, region: &Region, n: usize, seed: u64) -> Vec<PointingSample> {
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(seed ^ 0x5017_7000_0000_0003);
    let mut out = Vec::with_capacity(n);
    // a region no posture reaches would loop forever: give up after many misses
    let mut tries = 0usize;
    while out.len() < n && tries < 1000 * n.max(1) {
        tries += 1;
        let pitch = rng.random_range(PITCH_DEG.0..PITCH_DEG.1).to_radians();
        let roll = rng.random_range(ROLL_DEG.0..ROLL_DEG.1).to_radians();
        let z = rng.random_range(region.z_m[0]..region.z_m[1]);
        let ray = arm.ray([pitch, roll, bica_hw::pointing::ELBOW_STRAIGHT_RAD]);
        if let Some(t) = ray.at_height(z)
            && region.contains(t, 0.0)
        {
            out.push(PointingSample {
                target: t,
                angles: [pitch, roll],
            });
        }
    }
    out
}

/// The samples' inputs.
pub fn inputs(s: &[PointingSample]) -> Vec<Vec<f32>> {
    s.iter().map(|p| p.target.to_array().to_vec()).collect()
}

/// The mean and standard deviation of each output.
fn output_scale(s: &[PointingSample]) -> ([f32; 2], [f32; 2]) {
    let n = s.len().max(1) as f32;
    let mut mean = [0.0f32; 2];
    let mut std = [0.0f32; 2];
    for o in 0..2 {
        mean[o] = s.iter().map(|p| p.angles[o]).sum::<f32>() / n;
        let v = s
            .iter()
            .map(|p| (p.angles[o] - mean[o]).powi(2))
            .sum::<f32>()
            / n;
        std[o] = v.sqrt().max(1e-6);
    }
    (mean, std)
}

/// How the pointing network is trained by default: more passes and a smaller step than the
/// classifiers', for a fit within a degree.
pub fn default_training() -> Training {
    Training {
        epochs: 400,
        learning_rate: 0.005,
        momentum: 0.9,
        seed: 1,
    }
}

/// The MLP 1x10 trained on `train` (outputs standardised), as the hw crate's network.
pub fn train_net(train: &[PointingSample], t: &Training) -> Result<(Net, Vec<f32>), MlpError> {
    let (out_mean, out_std) = output_scale(train);
    let ys: Vec<Vec<f32>> = train
        .iter()
        .map(|p| {
            (0..2)
                .map(|o| (p.angles[o] - out_mean[o]) / out_std[o])
                .collect()
        })
        .collect();
    let (m, losses) = Mlp::train_regression(&inputs(train), &ys, t)?;
    Ok((net_of(&m, out_mean, out_std)?, losses))
}

/// The network of a trained regression [`Mlp`] (3 inputs, 2 outputs).
fn net_of(m: &Mlp, out_mean: [f32; 2], out_std: [f32; 2]) -> Result<Net, MlpError> {
    m.validate()?;
    if m.inputs() != 3 || m.classes() != 2 {
        return Err(MlpError::Shape(format!(
            "{} inputs and {} outputs, the pointing network has 3 and 2",
            m.inputs(),
            m.classes()
        )));
    }
    let three = |v: &[f32]| [v[0], v[1], v[2]];
    let mut w1 = [[0.0f32; 3]; HIDDEN];
    for (row, w) in w1.iter_mut().zip(&m.w1) {
        *row = three(w);
    }
    let mut w2 = [[0.0f32; HIDDEN]; 2];
    for (row, w) in w2.iter_mut().zip(&m.w2) {
        row.copy_from_slice(w);
    }
    let mut b1 = [0.0f32; HIDDEN];
    b1.copy_from_slice(&m.b1);
    Ok(Net {
        in_mean: three(&m.mean),
        in_std: three(&m.std),
        w1,
        b1,
        w2,
        b2: [m.b2[0], m.b2[1]],
        out_mean,
        out_std,
    })
}

/// The models file of a trained network.
pub fn models(arm: &Arm, region: Region, net: Net, trained: String) -> PointingModels {
    PointingModels {
        format: bica_hw::pointing::FORMAT.into(),
        version: FILE_VERSION,
        trained,
        inputs: INPUTS.iter().map(|s| s.to_string()).collect(),
        outputs: OUTPUTS.iter().map(|s| s.to_string()).collect(),
        geometry: arm.geometry(),
        region,
        net,
    }
}

/// How far each target's predicted posture points from it: the ray's miss (m).
pub fn misses(arm: &Arm, test: &[PointingSample], predicted: &[[f32; 2]]) -> Vec<f32> {
    test.iter()
        .zip(predicted)
        .map(|(s, a)| {
            let ray = arm.ray([a[0], a[1], bica_hw::pointing::ELBOW_STRAIGHT_RAD]);
            if a.iter().all(|v| v.is_finite()) {
                ray.miss(s.target)
            } else {
                f32::INFINITY
            }
        })
        .collect()
}

/// The share of `misses` within [`HIT_M`].
pub fn right_share(misses: &[f32]) -> f64 {
    let hit = misses.iter().filter(|&&m| m <= HIT_M).count();
    hit as f64 / misses.len().max(1) as f64
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_sample_lies_in_the_region_on_its_postures_ray() {
        let arm = Arm::embedded();
        let s = samples(&arm, &DEFAULT_REGION, 300, 7);
        assert_eq!(s.len(), 300);
        for p in &s {
            assert!(DEFAULT_REGION.contains(p.target, 1e-6), "{p:?}");
            let ray = arm.ray([p.angles[0], p.angles[1], 0.0]);
            assert!(ray.miss(p.target) < 1e-4, "{p:?}");
        }
        // the region is covered out to its edges, not only near the middle: near and wide, far
        // and ahead (postures drawn evenly put fewer targets far out, where a degree of pitch
        // sweeps further), above the torso (where the default scene's blocks are) and low
        let count = |f: &dyn Fn(Vec3) -> bool| s.iter().filter(|p| f(p.target)).count();
        let near = count(&|t| t.x < 0.6 && t.y < -0.3);
        let far = count(&|t| t.x > 1.3 && t.y > -0.1);
        let (high, low) = (count(&|t| t.z > 0.1), count(&|t| t.z < -0.25));
        assert!(
            near > 0 && far > 0 && high > 0 && low > 0,
            "{near} {far} {high} {low}"
        );
    }

    #[test]
    fn a_perfect_prediction_is_right_and_a_degree_off_at_a_metre_is_not() {
        let arm = Arm::embedded();
        let s = samples(&arm, &DEFAULT_REGION, 50, 3);
        let exact: Vec<[f32; 2]> = s.iter().map(|p| p.angles).collect();
        assert_eq!(right_share(&misses(&arm, &s, &exact)), 1.0);
        // roll turned 3 degrees: about 5 cm off a target 1 m away
        let off: Vec<[f32; 2]> = s
            .iter()
            .map(|p| [p.angles[0], p.angles[1] + 3f32.to_radians()])
            .collect();
        let m = misses(&arm, &s, &off);
        let far: Vec<f32> = s
            .iter()
            .zip(&m)
            .filter(|(p, _)| p.target.x > 0.9)
            .map(|(_, m)| *m)
            .collect();
        assert!(!far.is_empty() && far.iter().all(|&m| m > HIT_M), "{far:?}");
    }

    #[test]
    fn the_trained_network_points_within_a_block_of_unseen_targets() {
        let arm = Arm::embedded();
        let train = samples(&arm, &DEFAULT_REGION, 1500, 1);
        let test = samples(&arm, &DEFAULT_REGION, 300, 2);
        let t = Training {
            epochs: 150,
            ..default_training()
        };
        let (net, losses) = train_net(&train, &t).unwrap();
        assert!(losses[losses.len() - 1] < losses[0] / 20.0, "{losses:?}");
        let predicted: Vec<[f32; 2]> = test
            .iter()
            .map(|p| net.predict(p.target.to_array()))
            .collect();
        let share = right_share(&misses(&arm, &test, &predicted));
        assert!(share > 0.9, "{share}");
    }

    #[test]
    fn the_arms_rays_agree_with_the_worlds_body_on_both_sides() {
        // the world's description reads every joint of the URDF, the left arm's own included:
        // the mirror image the left arm is pointed by must be that arm
        use bica_world::body::description::RobotDescription;
        let d = RobotDescription::embedded().unwrap();
        let arm = Arm::embedded();
        let mut poses = vec![glam::Affine3A::IDENTITY; d.links.len()];
        let mut raw = [512.0f64; 18];
        let mut raw16 = [512u16; 18];
        for (k, (r, l)) in [(1usize, 2usize), (3, 4), (5, 6)].iter().enumerate() {
            let p = [300u16, 280, 500][k];
            (raw[r - 1], raw[l - 1]) = (f64::from(p), f64::from(1023 - p));
            (raw16[r - 1], raw16[l - 1]) = (p, 1023 - p);
        }
        d.link_poses(&raw, &mut poses);
        for (right, upper, fore, hand) in [
            (
                true,
                "r_upper_arm",
                "r_forearm",
                glam::Vec3::new(-0.0077, -0.0701, 0.0),
            ),
            (
                false,
                "l_upper_arm",
                "l_forearm",
                glam::Vec3::new(-0.0077, 0.0701, 0.0),
            ),
        ] {
            let shoulder: glam::Vec3 = poses[d.link(upper).unwrap()].translation.into();
            let h = poses[d.link(fore).unwrap()].transform_point3(hand);
            let ray = arm.ray_of_raw(&raw16, right);
            assert!(
                (ray.origin - shoulder).length() < 1e-5,
                "{right}: {ray:?} {shoulder}"
            );
            let dir = (h - shoulder).normalize();
            assert!(
                (ray.direction - dir).length() < 1e-4,
                "{right}: {ray:?} {dir}"
            );
        }
    }
}
