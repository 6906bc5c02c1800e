//! Frames of the world's child at play ([`crate::play`]), each labelled by the world's truth:
//! the gesture being held (frames still moving into it are left unlabelled: neither posture;
//! but standing up and sitting down are their movement, learnt from half way through it, see
//! [`training_label`]) and whether the face shows. The gesture network learns each frame and its mirror image (the
//! same gesture with the other hand or leg); the face network every frame with a skeleton.

use bica_shm_types::WorldTruth;
use bica_shm_types::task::Gesture;
use bica_world::people::gestures::reach_time;

use crate::play::{ChildProfile, Play, PlaySettings, scene};
use bica_perception::gestures::features::{
    FEATURES, History, frame_features, head_cover, mirrored,
};
use bica_perception::gestures::model::{FACE_CLASSES, GESTURES, PeopleModels, face_inputs};
use bica_perception::temporal::mlp::{Mlp, MlpError, Training};
use bica_perception::thalamus::depth::DepthImage;
use bica_perception::thalamus::{tracked_person, up_of};

/// One labelled frame.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PersonSample {
    /// The play's seed.
    pub scene: u64,
    /// The child's profile.
    pub profile: ChildProfile,
    /// The frame's time (s).
    pub t_s: f64,
    /// Its features.
    pub features: [f32; FEATURES],
    /// The gesture learnt: held, or the rise or fall under way ([`training_label`]).
    pub gesture: Option<Gesture>,
    /// Whether the face shows (the truth's).
    pub face: bool,
    /// What covers the head.
    pub cover: [f32; 2],
}

/// Why collecting failed.
#[derive(Debug, thiserror::Error)]
pub enum CollectError {
    /// The scene would not build.
    #[error("play seed {seed}: {why}")]
    Scene {
        /// The seed.
        seed: u64,
        /// What failed.
        why: String,
    },
}

/// The gesture the truth's first person holds at `t_s`: theirs once they have had its time to
/// move into it, `None` before.
pub fn held_gesture(truth: &WorldTruth, t_s: f64) -> Option<Gesture> {
    if truth.person_count == 0 {
        return None;
    }
    let p = &truth.people[0];
    let g = Gesture::from_id(p.gesture)?;
    let since = t_s - p.gesture_started_ns as f64 / 1e9;
    (since >= f64::from(reach_time(g)) && PeopleModels::class_of(g).is_some()).then_some(g)
}

/// The share of its reach time after which standing up or sitting down is learnt as itself:
/// by then the head's quick rise (or fall) shows it, and a body half way up, leaning forward,
/// would otherwise be learnt as nothing and read as showing a leg.
pub const MOVEMENT_FROM: f64 = 0.5;

/// The gesture a frame is learnt as: the one held ([`held_gesture`]), or standing up or sitting
/// down from [`MOVEMENT_FROM`] of its reach time on.
pub fn training_label(truth: &WorldTruth, t_s: f64) -> Option<Gesture> {
    if truth.person_count == 0 {
        return None;
    }
    let p = &truth.people[0];
    match Gesture::from_id(p.gesture)? {
        g @ (Gesture::StandUp | Gesture::SitDown) => {
            let since = t_s - p.gesture_started_ns as f64 / 1e9;
            (since >= MOVEMENT_FROM * f64::from(reach_time(g))).then_some(g)
        }
        _ => held_gesture(truth, t_s),
    }
}

/// The labelled frames of `seconds` of play under `seed` with a child of `profile`.
pub fn collect(
    seed: u64,
    profile: ChildProfile,
    seconds: f64,
    settings: PlaySettings,
) -> Result<Vec<PersonSample>, CollectError> {
    let bad = |why: String| CollectError::Scene { seed, why };
    let scene = scene(seed, profile).map_err(|e| bad(e.to_string()))?;
    let mut play = Play::new(scene, seed, settings).map_err(|e| bad(e.to_string()))?;
    let mut history = History::new();
    let mut depth = DepthImage::new(bica_hw::camera::RGB);
    let mut out = Vec::new();
    let frames = (seconds * 30.0).round() as u64;
    for _ in 0..frames {
        let f = play.step();
        let Some(mut feat) =
            tracked_person(f.kinect).and_then(|s| frame_features(s, up_of(f.kinect)))
        else {
            history.clear();
            continue;
        };
        history.push(&mut feat);
        // a frame's depth is the camera's size by type
        let _ = depth.convert(&f.kinect.depth);
        out.push(PersonSample {
            scene: seed,
            profile,
            t_s: f.t_s,
            features: feat.values,
            gesture: training_label(f.truth, f.t_s),
            face: f.truth.person_count > 0 && f.truth.people[0].face_visible != 0,
            cover: head_cover(&depth, feat.head),
        });
    }
    Ok(out)
}

/// How the two networks did on their own training frames.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TrainingReport {
    /// Gesture frames learnt (with their mirrors).
    pub gesture_samples: usize,
    /// Their share recognised after training.
    pub gesture_accuracy: f64,
    /// Face frames learnt.
    pub face_samples: usize,
    /// Their share right.
    pub face_accuracy: f64,
}

/// Both networks trained on `samples`.
pub fn train(
    samples: &[PersonSample],
    t: &Training,
    trained: String,
) -> Result<(PeopleModels, TrainingReport), MlpError> {
    let mut gx = Vec::new();
    let mut gy = Vec::new();
    for s in samples {
        let Some(c) = s.gesture.and_then(PeopleModels::class_of) else {
            continue;
        };
        gx.push(s.features.to_vec());
        gy.push(c);
        gx.push(mirrored(&s.features).to_vec());
        gy.push(c);
    }
    let (gesture, _) = Mlp::train(&gx, &gy, GESTURES.len(), t)?;
    let fx: Vec<Vec<f32>> = samples
        .iter()
        .map(|s| face_inputs(&s.features, s.cover).to_vec())
        .collect();
    let fy: Vec<usize> = samples.iter().map(|s| usize::from(s.face)).collect();
    let (face, _) = Mlp::train(&fx, &fy, FACE_CLASSES.len(), t)?;
    let share = |m: &Mlp, xs: &[Vec<f32>], ys: &[usize]| {
        let right = xs.iter().zip(ys).filter(|(x, y)| m.classify(x).0 == **y);
        right.count() as f64 / xs.len().max(1) as f64
    };
    let report = TrainingReport {
        gesture_samples: gx.len(),
        gesture_accuracy: share(&gesture, &gx, &gy),
        face_samples: fx.len(),
        face_accuracy: share(&face, &fx, &fy),
    };
    Ok((PeopleModels::new(gesture, face, trained), report))
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The truth of a child who began `g` at 1 s.
    fn truth(g: Gesture) -> Box<WorldTruth> {
        let mut t: Box<WorldTruth> = bytemuck::zeroed_box();
        t.person_count = 1;
        t.people[0].gesture = g.id();
        t.people[0].gesture_started_ns = 1_000_000_000;
        t
    }

    #[test]
    fn standing_up_is_learnt_from_half_way_and_other_gestures_once_held() {
        // standing up takes 1.6 s to reach: learnt from 0.8 s on, held from 1.6 s
        let up = truth(Gesture::StandUp);
        assert_eq!(training_label(&up, 1.75), None);
        assert_eq!(training_label(&up, 1.85), Some(Gesture::StandUp));
        assert_eq!(held_gesture(&up, 1.85), None);
        assert_eq!(held_gesture(&up, 2.65), Some(Gesture::StandUp));
        // arms up takes 1.0 s, and is learnt only once held
        let arms = truth(Gesture::ArmsUp);
        assert_eq!(training_label(&arms, 1.85), None);
        assert_eq!(training_label(&arms, 2.05), Some(Gesture::ArmsUp));
        // looking is not a class of the network; nobody is no label
        assert_eq!(training_label(&truth(Gesture::Looking), 9.0), None);
        let mut nobody = truth(Gesture::StandUp);
        nobody.person_count = 0;
        assert_eq!(training_label(&nobody, 9.0), None);
    }
}
