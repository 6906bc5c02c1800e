//! What one frame tells the limbic system: a [`Sight`] and the partner's answers written into
//! the `PerceptFrame` the daemon publishes (thesis 3.3.3, 4.2.1, Appendix A).
//!
//! The frame carries the latest answer until the next one: a consumer takes a new answer
//! number as one event. Between answers the frame still says what is seen now (the objects,
//! the gesture being made, the face).

use bica_shm_types::PerceptFrame;
use bica_shm_types::TaskRequest;
use bica_shm_types::percept::{MAX_OBJECTS, NONE, ObjectPercept, posture};

use crate::attention::Performance;
pub use crate::gestures::answers::HOLD_FRAMES;
use crate::gestures::answers::{Answer, Answers};
use crate::pipeline::Sight;

/// The shortest response time a frame reports, s: one Kinect frame. A gesture first seen in
/// its request's own frame answers with a response time of 0, where eq 4.1 (arousal from
/// 1 / t) is undefined and the limbic daemon refuses the event; a frame is the finest time
/// perception can tell apart.
pub const MIN_RESPONSE_S: f32 = 1.0 / 30.0;
/// Eq 3.4's window: the answers the windowed performance counts (a game's 10 trials).
pub const PERFORMANCE_WINDOW: usize = 10;

/// The partner's answers to the requests, frame by frame, and the latest one.
#[derive(Debug, Clone)]
pub struct Answering {
    answers: Answers,
    performance: Performance,
    latest: Option<(Answer, u64)>,
}

impl Answering {
    /// Answers held `hold_frames` frames; eq 3.4 over the last `window` answers.
    pub fn new(hold_frames: usize, window: usize) -> Self {
        Self {
            answers: Answers::new(hold_frames),
            performance: Performance::new(window),
            latest: None,
        }
    }

    /// One frame captured at `captured_ns` (the clock the request was stamped with) with the
    /// standing `request`: the answer it completes, if any.
    pub fn observe(
        &mut self,
        captured_ns: u64,
        request: &TaskRequest,
        sight: &Sight,
    ) -> Option<Answer> {
        let a = self
            .answers
            .observe(captured_ns, request, sight.person.as_ref())?;
        self.performance.push(a.correct);
        self.latest = Some((a, captured_ns));
        Some(a)
    }

    /// The latest answer and when its frame was captured.
    pub fn latest(&self) -> Option<(Answer, u64)> {
        self.latest
    }

    /// Eq 3.4 now.
    pub fn performance(&self) -> f32 {
        self.performance.value()
    }
}

/// Writes a frame's percept: what `sight` saw in the Kinect frame `source_seq`, and the latest
/// of `answering`'s answers. Every field is written, so a reused buffer keeps nothing of the
/// frame before.
pub fn fill(p: &mut PerceptFrame, source_seq: u64, sight: &Sight, answering: &Answering) {
    p.source_seq = source_seq;
    p.objects = [ObjectPercept::default(); MAX_OBJECTS];
    let mut count = 0;
    for (slot, seen) in p.objects.iter_mut().zip(sight.objects.iter().flatten()) {
        let o = &seen.object;
        *slot = ObjectPercept {
            colour: o.colour,
            shape: o.shape,
            location: [o.centroid.x, o.centroid.y, o.position.z],
            colour_class: seen.colour.id(),
            shape_class: seen.shape.id(),
            confidence: seen.confidence,
            position: o.position.to_array(),
            on_table: o.on_table.to_array(),
            target_m: seen.target.to_array(),
        };
        count += 1;
    }
    p.object_count = count;
    let person = sight.person.as_ref();
    p.gesture = person.map_or(NONE, |s| s.gesture.id());
    p.gesture_probability = person.map_or(0.0, |s| s.probability);
    p.face_present = u32::from(person.is_some_and(|s| s.face_present));
    p.pointing = [
        sight.pointing.map_or(0.0, |r| r.angle_deg.to_radians()),
        0.0,
        0.0,
    ];
    p.attention_object = sight.pointed.map_or(NONE, |i| i as u32);
    p.spoken_label = NONE;
    p.pointing_error = [0.0; 2];
    p.performance = answering.performance();
    p.posture = person.map_or(posture::UNKNOWN, |s| s.posture);
    match answering.latest() {
        Some((a, at_ns)) => {
            p.answer = a.number;
            p.answer_request = a.request;
            p.answer_asked = a.asked.id();
            p.answer_gesture = a.gesture.map_or(NONE, |g| g.id());
            p.gesture_error = a.error;
            p.response_time_s = a.response_time_s.max(MIN_RESPONSE_S);
            p.tf_event = u32::from(a.correct);
            p.answered_ns = at_ns;
        }
        None => {
            p.answer = 0;
            p.answer_request = 0;
            p.answer_asked = NONE;
            p.answer_gesture = NONE;
            p.gesture_error = 0.0;
            p.response_time_s = 0.0;
            p.tf_event = 0;
            p.answered_ns = 0;
        }
    }
}

#[cfg(test)]
mod tests {
    use bica_shm_types::task::{Colour, Gesture, Shape};
    use bytemuck::Zeroable;
    use glam::{Vec2, Vec3};

    use super::*;
    use crate::gestures::PersonSeen;
    use crate::gestures::features::FEATURES;
    use crate::gestures::model::PeopleModels;
    use crate::pipeline::{MAX_SEEN, Seen};
    use crate::temporal::mlp::MAX_CLASSES;
    use crate::visual_cortex::Object;
    use crate::visual_cortex::table::NoTable;

    const MS: u64 = 1_000_000;

    fn person(g: Gesture, p: f32, face: bool) -> PersonSeen {
        let mut posterior = [0.0; MAX_CLASSES];
        posterior[PeopleModels::class_of(g).unwrap()] = p;
        PersonSeen {
            gesture: g,
            probability: p,
            posterior,
            face_present: face,
            face_probability: if face { 0.9 } else { 0.1 },
            features: [0.0; FEATURES],
            cover: [0.0; 2],
            posture: posture::SEATED,
        }
    }

    fn sight(person: Option<PersonSeen>) -> Sight {
        Sight {
            table: Err(NoTable::Vertical),
            objects: [None; MAX_SEEN],
            count: 0,
            pointing: None,
            pointed: None,
            person,
        }
    }

    fn block(x: f32) -> Seen {
        Seen {
            object: Object {
                label: 1,
                pixels: 400,
                colour: [1.0, 0.1, 0.05],
                mean_rgb: [0.6, 0.06, 0.03],
                shape: [0.04, 0.04, 1.0],
                fill: 0.95,
                height_m: 0.04,
                flat_top: 0.9,
                bbox: [300, 200, 320, 220],
                centroid: Vec2::new(x, 210.0),
                position: Vec3::new(0.02, -0.3, 1.05),
                on_table: Vec2::new(1.0, -0.02),
            },
            colour: Colour::Green,
            shape: Shape::Cube,
            confidence: 0.8,
            target: Vec3::new(1.07, 0.02, -0.22),
        }
    }

    /// A request for `g` of no game (any gesture answers it).
    fn request(n: u32, g: Gesture, at_ms: u64) -> TaskRequest {
        TaskRequest {
            request: n,
            game: NONE,
            gesture: g.id(),
            requested_ns: at_ms * MS,
            timeout_ms: 2000,
            ..TaskRequest::none()
        }
    }

    fn junk() -> PerceptFrame {
        let mut p = PerceptFrame::zeroed();
        bytemuck::bytes_of_mut(&mut p).fill(0x5a);
        p
    }

    #[test]
    fn objects_and_the_person_now_are_written_and_nothing_stale_is_left() {
        let mut s = sight(Some(person(Gesture::Clapping, 0.7, false)));
        s.objects[0] = Some(block(310.0));
        s.objects[1] = Some(block(100.0));
        s.count = 2;
        s.pointed = Some(1);
        let mut p = junk();
        fill(&mut p, 42, &s, &Answering::new(3, 10));
        assert_eq!((p.source_seq, p.object_count), (42, 2));
        let o = &p.objects[1];
        assert_eq!(o.colour_class, Colour::Green.id());
        assert_eq!(o.shape_class, Shape::Cube.id());
        assert_eq!(o.location, [100.0, 210.0, 1.05]);
        assert_eq!(o.position, [0.02, -0.3, 1.05]);
        assert_eq!(o.on_table, [1.0, -0.02]);
        assert_eq!(o.target_m, [1.07, 0.02, -0.22]);
        assert_eq!(o.confidence, 0.8);
        for unused in &p.objects[2..] {
            assert_eq!(*unused, ObjectPercept::default());
        }
        assert_eq!(p.gesture, Gesture::Clapping.id());
        assert_eq!((p.gesture_probability, p.face_present), (0.7, 0));
        assert_eq!(p.attention_object, 1);
        // no answer yet
        assert_eq!((p.answer, p.answer_request, p.answered_ns), (0, 0, 0));
        assert_eq!((p.answer_asked, p.answer_gesture), (NONE, NONE));
        assert_eq!(
            (p.tf_event, p.performance, p.posture),
            (0, 0.0, posture::SEATED)
        );
        // no one tracked: no gesture, no face, no posture
        fill(&mut p, 43, &sight(None), &Answering::new(3, 10));
        assert_eq!((p.gesture, p.face_present, p.object_count), (NONE, 0, 0));
        assert_eq!(p.posture, posture::UNKNOWN);
        assert_eq!(p.attention_object, NONE);
    }

    #[test]
    fn each_answer_is_carried_until_the_next_with_eq_3_4_over_the_answers() {
        let mut a = Answering::new(2, 4);
        let mut p = junk();
        let r1 = request(7, Gesture::ShowHead, 1000);
        let head = sight(Some(person(Gesture::ShowHead, 0.8, true)));
        assert!(a.observe(1500 * MS, &r1, &head).is_none());
        let got = a.observe(1533 * MS, &r1, &head).unwrap();
        assert!(got.correct);
        fill(&mut p, 1, &head, &a);
        assert_eq!((p.answer, p.answer_request, p.tf_event), (1, 7, 1));
        assert_eq!(p.answer_asked, Gesture::ShowHead.id());
        assert_eq!(p.answer_gesture, Gesture::ShowHead.id());
        // onset at 1.5 s, asked at 1.0 s; p(asked) averaged 0.8: error 20
        assert!((p.response_time_s - 0.5).abs() < 1e-6);
        assert!((p.gesture_error - 20.0).abs() < 1e-3);
        assert_eq!(p.answered_ns, 1533 * MS);
        // eq 3.4 over a window of 4: one TF of 1
        assert_eq!(p.performance, 0.25);
        // later frames carry the same answer
        assert!(a.observe(1566 * MS, &r1, &head).is_none());
        fill(&mut p, 2, &sight(None), &a);
        assert_eq!((p.answer, p.tf_event, p.answered_ns), (1, 1, 1533 * MS));

        // the next request is left to time out: error 100, TF 0, the time-out as its time
        let r2 = request(8, Gesture::ArmsUp, 3000);
        assert!(a.observe(4000 * MS, &r2, &sight(None)).is_none());
        let late = a.observe(5000 * MS, &r2, &sight(None)).unwrap();
        assert_eq!(late.gesture, None);
        fill(&mut p, 3, &sight(None), &a);
        assert_eq!((p.answer, p.answer_request, p.tf_event), (2, 8, 0));
        assert_eq!((p.answer_gesture, p.gesture_error), (NONE, 100.0));
        assert_eq!(p.response_time_s, 2.0);
        assert_eq!(p.performance, 0.25, "(1 + 0) / 4");
    }

    #[test]
    fn a_gesture_seen_in_its_requests_own_frame_reports_one_frame_not_zero() {
        let mut a = Answering::new(2, 10);
        let r = request(1, Gesture::ArmsUp, 1000);
        let up = sight(Some(person(Gesture::ArmsUp, 0.9, true)));
        // the run began at the request's own frame: response time 0 in the answer
        assert!(a.observe(1000 * MS, &r, &up).is_none());
        let got = a.observe(1033 * MS, &r, &up).unwrap();
        assert_eq!(got.response_time_s, 0.0);
        let mut p = junk();
        fill(&mut p, 1, &up, &a);
        assert_eq!(p.response_time_s, MIN_RESPONSE_S);
    }
}
