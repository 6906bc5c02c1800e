//! What the child really did, read off the world's truth frames: for each request, the
//! gesture they began in answer before its time-out (and whether it was the one asked), and
//! when. Perception never sees these frames; the study compares its measurements with them.

use bica_shm_types::WorldTruth;
use bica_shm_types::task::{Gesture, TaskRequest};

/// One request's truth.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TrueAnswer {
    /// The request.
    pub request: u32,
    /// The gesture the child began in answer, `None` if none before the time-out.
    pub made: Option<Gesture>,
    /// Whether it was the one asked.
    pub correct: bool,
    /// From the request to the gesture's start (s).
    pub response_s: Option<f64>,
}

/// Watches the truth frames for the child's answers.
#[derive(Debug, Clone, Default)]
pub struct TruthWatch {
    answers: Vec<TrueAnswer>,
}

impl TruthWatch {
    /// An empty watch.
    pub fn new() -> Self {
        Self::default()
    }

    /// One frame's truth with the request standing then (`request.requested_ns` on the
    /// truth's clock).
    pub fn observe(&mut self, truth: &WorldTruth, request: &TaskRequest) {
        let Some(child) = truth.people[..(truth.person_count as usize).min(truth.people.len())]
            .iter()
            .find(|p| p.role == 0)
        else {
            return;
        };
        if request.request == 0 || child.answering != request.request || child.answered_ns == 0 {
            return;
        }
        if self
            .answers
            .last()
            .is_some_and(|a| a.request == request.request)
        {
            return;
        }
        let after_ns = child.answered_ns.saturating_sub(request.requested_ns);
        let in_time =
            request.timeout_ms == 0 || after_ns < u64::from(request.timeout_ms) * 1_000_000;
        let made = Gesture::from_id(child.gesture).filter(|_| in_time);
        self.answers.push(TrueAnswer {
            request: request.request,
            made,
            correct: made.is_some() && child.answer_correct == 1,
            response_s: made.map(|_| after_ns as f64 / 1e9),
        });
    }

    /// The truth of `request`: what the child began, or nothing.
    pub fn of(&self, request: u32) -> TrueAnswer {
        self.answers
            .iter()
            .rev()
            .find(|a| a.request == request)
            .copied()
            .unwrap_or(TrueAnswer {
                request,
                made: None,
                correct: false,
                response_s: None,
            })
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use bytemuck::Zeroable;

    fn request(n: u32, at_ns: u64) -> TaskRequest {
        TaskRequest {
            request: n,
            requested_ns: at_ns,
            timeout_ms: 8_000,
            gesture: Gesture::ArmsUp.id(),
            ..TaskRequest::none()
        }
    }

    #[test]
    fn the_first_frame_of_an_answer_gives_its_gesture_and_time() {
        let mut w = TruthWatch::new();
        let mut t = WorldTruth::zeroed();
        t.person_count = 1;
        let r = request(3, 1_000_000_000);
        // asked, not answered yet
        t.people[0].answering = 3;
        w.observe(&t, &r);
        assert_eq!(w.of(3).made, None);
        t.people[0].gesture = Gesture::ArmsUp.id();
        t.people[0].answered_ns = 3_500_000_000;
        t.people[0].answer_correct = 1;
        w.observe(&t, &r);
        // later frames do not move it
        t.people[0].answered_ns = 4_000_000_000;
        w.observe(&t, &r);
        let a = w.of(3);
        assert_eq!((a.made, a.correct), (Some(Gesture::ArmsUp), true));
        assert!((a.response_s.unwrap() - 2.5).abs() < 1e-9);
        // an answer begun past the time-out is no answer
        let r = request(4, 10_000_000_000);
        t.people[0].answering = 4;
        t.people[0].answered_ns = 18_000_000_000;
        w.observe(&t, &r);
        assert_eq!(w.of(4).made, None);
        // a request nobody answered
        assert!(!w.of(9).correct);
    }
}
