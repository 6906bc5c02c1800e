//! One trial's score, from perception's answer to it (Appendix A: "Correct" / "Incorrect"
//! after the gesture is performed or the trial times out).
//!
//! Perception writes the latest answer into every `PerceptFrame`, with the number of the
//! request it answers; a trial takes the first answer to its own request and ignores answers
//! to earlier ones, which a percept still carries until the next answer.

use bica_shm_types::PerceptFrame;
use bica_shm_types::percept::NONE;
use bica_shm_types::task::Gesture;

/// How a trial ended.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Scored {
    /// The asked gesture, made.
    Correct(Answered),
    /// Another gesture.
    Incorrect(Answered),
    /// No gesture before the request's time-out.
    Timeout,
}

/// What the partner did.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Answered {
    /// The gesture perception recognised.
    pub gesture: Gesture,
    /// From the request to the gesture's onset (s).
    pub response_s: f32,
    /// The gesture error (0..100, larger = worse).
    pub error: f32,
}

/// Why a percept's answer was not taken.
#[derive(Debug, Clone, Copy, PartialEq, thiserror::Error)]
pub enum BadAnswer {
    /// It names a gesture outside the vocabulary.
    #[error("an answer with gesture id {0}, not in the vocabulary")]
    Gesture(u32),
    /// Its request asked for another gesture than this trial did.
    #[error("an answer to request {request} asking {asked}, but the trial asked {trial}")]
    Asked {
        /// The request.
        request: u32,
        /// What the answer says was asked (an id).
        asked: u32,
        /// What the trial asked (an id).
        trial: u32,
    },
    /// Its numbers are not finite or out of range.
    #[error("an answer with response time {0} s or error {1}")]
    Figures(f32, f32),
}

/// The answer `p` carries to `request` (which asked `asked`), if it carries one: `Ok(None)` for
/// a percept whose latest answer is to another request.
pub fn score(p: &PerceptFrame, request: u32, asked: Gesture) -> Result<Option<Scored>, BadAnswer> {
    if request == 0 || p.answer == 0 || p.answer_request != request {
        return Ok(None);
    }
    if p.answer_asked != asked.id() {
        return Err(BadAnswer::Asked {
            request,
            asked: p.answer_asked,
            trial: asked.id(),
        });
    }
    if p.answer_gesture == NONE {
        return Ok(Some(Scored::Timeout));
    }
    let gesture = Gesture::from_id(p.answer_gesture).ok_or(BadAnswer::Gesture(p.answer_gesture))?;
    let (rt, err) = (p.response_time_s, p.gesture_error);
    if !(rt.is_finite() && rt > 0.0 && err.is_finite() && (0.0..=100.0).contains(&err)) {
        return Err(BadAnswer::Figures(rt, err));
    }
    let a = Answered {
        gesture,
        response_s: rt,
        error: err,
    };
    Ok(Some(if gesture == asked {
        Scored::Correct(a)
    } else {
        Scored::Incorrect(a)
    }))
}

#[cfg(test)]
mod tests {
    use super::*;
    use bytemuck::Zeroable;

    fn answered(number: u32, request: u32, asked: Gesture, made: u32) -> PerceptFrame {
        let mut p = PerceptFrame::zeroed();
        p.answer = number;
        p.answer_request = request;
        p.answer_asked = asked.id();
        p.answer_gesture = made;
        p.response_time_s = 2.5;
        p.gesture_error = 8.0;
        p
    }

    #[test]
    fn the_answer_to_this_request_is_scored_and_others_are_not_taken() {
        let ask = Gesture::HideFace;
        let right = answered(3, 7, ask, ask.id());
        let want = Answered {
            gesture: ask,
            response_s: 2.5,
            error: 8.0,
        };
        assert_eq!(score(&right, 7, ask), Ok(Some(Scored::Correct(want))));
        let wrong = answered(3, 7, ask, Gesture::Clapping.id());
        assert_eq!(
            score(&wrong, 7, ask),
            Ok(Some(Scored::Incorrect(Answered {
                gesture: Gesture::Clapping,
                ..want
            })))
        );
        assert_eq!(
            score(&answered(3, 7, ask, NONE), 7, ask),
            Ok(Some(Scored::Timeout))
        );
        // the previous request's answer, still carried; no answer yet; no request yet
        assert_eq!(score(&answered(3, 6, ask, ask.id()), 7, ask), Ok(None));
        assert_eq!(score(&answered(0, 0, ask, NONE), 7, ask), Ok(None));
        assert_eq!(score(&right, 0, ask), Ok(None));
    }

    #[test]
    fn a_bad_answer_is_refused_with_what_is_wrong() {
        let ask = Gesture::ShowHead;
        assert_eq!(
            score(&answered(1, 2, Gesture::ArmsUp, ask.id()), 2, ask),
            Err(BadAnswer::Asked {
                request: 2,
                asked: Gesture::ArmsUp.id(),
                trial: ask.id()
            })
        );
        assert_eq!(
            score(&answered(1, 2, ask, 999), 2, ask),
            Err(BadAnswer::Gesture(999))
        );
        let mut p = answered(1, 2, ask, ask.id());
        p.response_time_s = f32::NAN;
        assert!(matches!(score(&p, 2, ask), Err(BadAnswer::Figures(..))));
        p.response_time_s = 1.0;
        p.gesture_error = 140.0;
        assert!(matches!(score(&p, 2, ask), Err(BadAnswer::Figures(..))));
    }
}
