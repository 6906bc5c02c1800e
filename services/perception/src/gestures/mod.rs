//! The person: which gesture they make and whether their face shows (thesis 4.2.1, cognitive
//! perception; 4.3.2, peek-a-boo), and their answers to the games' requests.
//!
//! - [`features`]: the skeleton in the person's own frame, and its movements over seconds.
//! - [`model`]: the gesture and face networks (the temporal lobe's MLP, eq 3.1) in their
//!   versioned file.
//! - [`answers`]: a request's answer: the gesture's onset, its error, the TF bit, or the
//!   time-out.
//!
//! Training the networks and scoring them on the world's child are offline work, in
//! `bica-perception-lab`.
//!
//! The gesture's "likelihood" (4.2.1) is the network's probability of each gesture given the
//! frame; the most likely is the recognised one. A face is present when the face network says
//! so of a reported skeleton; without a skeleton there is no face.

pub mod answers;
pub mod features;
pub mod model;
pub mod onset;

use bica_shm_types::kinect::Skeleton;
use bica_shm_types::task::Gesture;
use glam::Vec3;

use crate::temporal::mlp::MAX_CLASSES;
use crate::thalamus::depth::DepthImage;
use features::{FEATURES, History, frame_features};
use model::PeopleModels;

/// What one frame showed of the person.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PersonSeen {
    /// The most likely gesture ...
    pub gesture: Gesture,
    /// ... its probability ...
    pub probability: f32,
    /// ... and every class's ([`PeopleModels::gesture_of`] names them).
    pub posterior: [f32; MAX_CLASSES],
    /// Whether the face shows.
    pub face_present: bool,
    /// The face network's probability of it.
    pub face_probability: f32,
    /// The frame's features.
    pub features: [f32; FEATURES],
    /// What covers the head ([`features::head_cover`]).
    pub cover: [f32; 2],
    /// Standing or seated, from the hips ([`bica_shm_types::percept::posture`]'s values).
    pub posture: u32,
}

/// Frames whose gesture probabilities are averaged: a sixth of a second, so one frame's odd
/// joint does not flip the gesture.
pub const SMOOTHING: usize = 5;

/// The person's recognition, frame after frame (it keeps their recent movement).
pub struct PersonSense {
    models: PeopleModels,
    history: History,
    recent: [[f32; MAX_CLASSES]; SMOOTHING],
    recent_len: usize,
    recent_next: usize,
}

impl PersonSense {
    /// Recognition with these networks.
    pub fn new(models: PeopleModels) -> Self {
        Self {
            models,
            history: History::new(),
            recent: [[0.0; MAX_CLASSES]; SMOOTHING],
            recent_len: 0,
            recent_next: 0,
        }
    }

    /// The networks.
    pub fn models(&self) -> &PeopleModels {
        &self.models
    }

    /// One frame: the person's skeleton (`None` when none is reported), up (camera space,
    /// unit) and the frame's depth. `None` when there is no person to see. Allocates nothing.
    pub fn see(
        &mut self,
        skeleton: Option<&Skeleton>,
        up: Vec3,
        depth: &DepthImage,
    ) -> Option<PersonSeen> {
        let Some(mut f) = skeleton.and_then(|s| frame_features(s, up)) else {
            self.history.clear();
            self.recent_len = 0;
            self.recent_next = 0;
            return None;
        };
        self.history.push(&mut f);
        self.recent[self.recent_next] = self.models.gesture.mlp.posterior(&f.values);
        self.recent_next = (self.recent_next + 1) % SMOOTHING;
        self.recent_len = (self.recent_len + 1).min(SMOOTHING);
        let mut posterior = [0.0; MAX_CLASSES];
        for p in &self.recent[..self.recent_len] {
            for (a, b) in posterior.iter_mut().zip(p) {
                *a += b / self.recent_len as f32;
            }
        }
        let (class, probability) = best(&posterior[..self.models.gesture_count()]);
        let cover = features::head_cover(depth, f.head);
        let face = self
            .models
            .face
            .mlp
            .posterior(&model::face_inputs(&f.values, cover));
        Some(PersonSeen {
            gesture: self.models.gesture_of(class),
            probability,
            posterior,
            face_present: face[1] > face[0],
            face_probability: face[1],
            features: f.values,
            cover,
            posture: f.posture,
        })
    }
}

/// The index and value of the largest entry (the first of ties; 0 of an empty slice).
fn best(p: &[f32]) -> (usize, f32) {
    let mut out = (0, p.first().copied().unwrap_or(0.0));
    for (i, &v) in p.iter().enumerate() {
        if v > out.1 {
            out = (i, v);
        }
    }
    out
}
