//! How the person's recognition does against the world's truth over a play: each request's
//! answer beside what the child really did, and, frame by frame, the face's presence and the
//! settled gesture.

use bica_shm_types::task::Gesture;

use crate::evaluate::metrics::Confusion;
use crate::people_training::{CollectError, held_gesture};
use crate::play::{ChildProfile, Play, PlaySettings, scene};
use bica_perception::gestures::PersonSense;
use bica_perception::gestures::answers::{Answer, Answers};
use bica_perception::gestures::model::{GESTURES, PeopleModels};
use bica_perception::thalamus::depth::DepthImage;
use bica_perception::thalamus::{tracked_person, up_of};

pub use bica_perception::gestures::answers::HOLD_FRAMES;

/// One request's outcome.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Outcome {
    /// The answer perception gave.
    pub answer: Answer,
    /// What the child did, by the truth: the gesture they began in answer, or `None` if they
    /// let the request time out.
    pub performed: Option<Gesture>,
    /// The truth's response time (request to the gesture's start), s.
    pub performed_after_s: Option<f32>,
}

impl Outcome {
    /// Whether perception saw what the child did (a time-out as a time-out).
    pub fn recognised(&self) -> bool {
        self.answer.gesture == self.performed
    }
}

/// A play's scores.
#[derive(Debug, Clone, PartialEq)]
pub struct PlayScore {
    /// Each answered request.
    pub outcomes: Vec<Outcome>,
    /// Frames of the play.
    pub frames: usize,
    /// Frames whose face presence matched the truth's.
    pub face_right: usize,
    /// Frames with a skeleton and a settled gesture.
    pub held: usize,
    /// Of those, recognised as that gesture.
    pub held_right: usize,
    /// Those frames by the truth's gesture (row) and the one seen (column), in
    /// [`GESTURES`]' order.
    pub gestures: Confusion,
    /// Every frame by the truth's face (row: 0 absent, 1 present) and the one seen.
    pub face: Confusion,
}

impl Default for PlayScore {
    fn default() -> Self {
        Self {
            outcomes: Vec::new(),
            frames: 0,
            face_right: 0,
            held: 0,
            held_right: 0,
            gestures: Confusion::new(GESTURES.len()),
            face: Confusion::new(2),
        }
    }
}

impl PlayScore {
    /// Adds another play's.
    pub fn add(&mut self, o: &PlayScore) {
        self.outcomes.extend_from_slice(&o.outcomes);
        self.frames += o.frames;
        self.face_right += o.face_right;
        self.held += o.held;
        self.held_right += o.held_right;
        self.gestures.merge(&o.gestures);
        self.face.merge(&o.face);
    }

    /// The share of requests whose answer matched what the child did.
    pub fn answers_right(&self) -> f64 {
        let right = self.outcomes.iter().filter(|o| o.recognised()).count();
        right as f64 / self.outcomes.len().max(1) as f64
    }

    /// The share of frames whose face presence matched.
    pub fn face_share(&self) -> f64 {
        self.face_right as f64 / self.frames.max(1) as f64
    }

    /// The share of settled-gesture frames recognised.
    pub fn held_share(&self) -> f64 {
        self.held_right as f64 / self.held.max(1) as f64
    }
}

/// Plays `seconds` under `seed` with a child of `profile` and scores `models` on it.
pub fn score_play(
    seed: u64,
    profile: ChildProfile,
    seconds: f64,
    models: &PeopleModels,
) -> Result<PlayScore, CollectError> {
    let bad = |why: String| CollectError::Scene { seed, why };
    let scene = scene(seed, profile).map_err(|e| bad(e.to_string()))?;
    let mut play =
        Play::new(scene, seed, PlaySettings::default()).map_err(|e| bad(e.to_string()))?;
    let mut sense = PersonSense::new(models.clone());
    let mut answers = Answers::new(HOLD_FRAMES);
    let mut depth = DepthImage::new(bica_hw::camera::RGB);
    let mut score = PlayScore::default();
    // the truth's answer to the standing request: (request, its start, the gesture)
    let mut performed: Option<(u32, u64, Gesture)> = None;
    for _ in 0..(seconds * 30.0).round() as u64 {
        let f = play.step();
        // a frame's depth is the camera's size by type
        let _ = depth.convert(&f.kinect.depth);
        let seen = sense.see(tracked_person(f.kinect), up_of(f.kinect), &depth);
        let truth = &f.truth.people[0];
        score.frames += 1;
        let face = f.truth.person_count > 0 && truth.face_visible != 0;
        let seen_face = seen.is_some_and(|s| s.face_present);
        score.face_right += usize::from(seen_face == face);
        score.face.add(usize::from(face), usize::from(seen_face));
        if let (Some(g), Some(s)) = (held_gesture(f.truth, f.t_s), &seen) {
            score.held += 1;
            score.held_right += usize::from(s.gesture == g);
            if let (Some(t), Some(p)) =
                (PeopleModels::class_of(g), PeopleModels::class_of(s.gesture))
            {
                score.gestures.add(t, p);
            }
        }
        if f.truth.person_count > 0
            && truth.answering == f.request.request
            && truth.answered_ns > 0
            && truth.gesture_started_ns == truth.answered_ns
            && let Some(g) = Gesture::from_id(truth.gesture)
        {
            performed = Some((f.request.request, truth.answered_ns, g));
        }
        let requested_ns = f.request.requested_ns;
        let now = (f.t_s * 1e9).round() as u64;
        if let Some(answer) = answers.observe(now, f.request, seen.as_ref()) {
            let truth = performed.filter(|p| p.0 == answer.request);
            score.outcomes.push(Outcome {
                answer,
                performed: truth.map(|p| p.2),
                performed_after_s: truth.map(|p| (p.1.saturating_sub(requested_ns)) as f32 / 1e9),
            });
        }
    }
    Ok(score)
}
