//! A request's answer (thesis Appendix A: "while (until gesture performed) ... if Rec_Gest == a:
//! calculate response time, Perf = true, else false"): the first gesture the person holds after
//! the request, or the request's time-out.
//!
//! - **The game's gestures**: a request names its game, and its answer is one of the game's
//!   gestures ([`Game::gestures`], the asked one among them) or nothing: each frame's gesture
//!   is the likeliest of those, idle and distracted, its probability taken among them. A child
//!   sitting back down on the chair during just imitate is not answering, and hands on the
//!   chest the network finds nearer to hands over the face are the chest in getting to learn
//!   our body, where no face is hidden. A request without a known game takes any gesture.
//! - **Onset**: a gesture other than idle or distracted recognised with a probability of at
//!   least [`MIN_PROBABILITY`] in `hold_frames` frames in a row; its onset is where the body
//!   began to move into it ([`super::onset`]: back from the run's first frame to the last
//!   still frame, not before the request), and the response time runs from the request to it.
//! - **Begun after the request**: a gesture the person was already making in the frame before
//!   the request came (still holding the last answer, say) answers nothing until it has ended;
//!   the same gesture made again afterwards counts. A gesture first seen in the request's own
//!   frame counts from there, with a response time of 0; so does the asked gesture itself,
//!   when the person is making it as the request comes (showing the face as they reveal it).
//! - **Error**: how far the answer is from what was asked: 100 times one minus the asked
//!   gesture's mean probability over the run (0 for a clear right answer, 100 for a clear wrong
//!   one), the amygdala's `e` (eq 4.2 reads it as larger-is-worse; its valence is 0 at e = 18).
//! - **TF**: the recognised gesture is the asked one.
//! - **Time-out**: no gesture held before the request stops standing: an answer of no gesture,
//!   the time-out as its response time, error 100, TF false.
//!
//! Each request gets one answer; answers are numbered from 1.

use bica_shm_types::TaskRequest;
use bica_shm_types::task::{Game, Gesture};

use super::PersonSeen;
use super::model::PeopleModels;
use super::onset::Movement;

/// Frames a gesture must be held to be an answer: half a second.
pub const HOLD_FRAMES: usize = 15;

/// The largest error.
pub const MAX_ERROR: f32 = 100.0;
/// A frame counts toward a gesture's run when the network gives it at least this: a body
/// passing through a posture on its way to another is seen less surely.
pub const MIN_PROBABILITY: f32 = 0.5;

/// One answer.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Answer {
    /// Its number, from 1.
    pub number: u32,
    /// The request's number.
    pub request: u32,
    /// What was asked.
    pub asked: Gesture,
    /// The gesture made, or `None` at the time-out.
    pub gesture: Option<Gesture>,
    /// From the request to the gesture's onset (or the time-out), s.
    pub response_time_s: f32,
    /// 0 (clearly the asked gesture) to 100 (clearly not).
    pub error: f32,
    /// The TF bit: the asked gesture was made.
    pub correct: bool,
}

/// The standing request.
#[derive(Debug, Clone, Copy)]
struct Asked {
    number: u32,
    gesture: Gesture,
    requested_ns: u64,
    timeout_ns: u64,
}

/// A run of frames recognised as one gesture.
#[derive(Debug, Clone, Copy)]
struct Run {
    gesture: Gesture,
    start_ns: u64,
    frames: usize,
    asked_probability: f32,
}

/// Requests' answers, frame by frame.
#[derive(Debug, Clone)]
pub struct Answers {
    hold_frames: usize,
    asked: Option<Asked>,
    answered: bool,
    run: Option<Run>,
    count: u32,
    /// The gesture made in the previous frame, and the one carried over into the standing
    /// request from before it (which answers nothing until it ends).
    last: Option<Gesture>,
    carried: Option<Gesture>,
    /// The recent postures, where the onset is found.
    movement: Movement,
}

impl Answers {
    /// Answers whose gestures must be held `hold_frames` frames (at least 1).
    pub fn new(hold_frames: usize) -> Self {
        Self {
            hold_frames: hold_frames.max(1),
            asked: None,
            answered: false,
            run: None,
            count: 0,
            last: None,
            carried: None,
            movement: Movement::new(),
        }
    }

    /// Answers given so far.
    pub fn count(&self) -> u32 {
        self.count
    }

    /// One frame at `now_ns` (the request's clock) with the standing `request` (number 0: none)
    /// and what was seen of the person: the answer this frame completes, if any. A request with
    /// an unknown gesture id is not answered.
    pub fn observe(
        &mut self,
        now_ns: u64,
        request: &TaskRequest,
        seen: Option<&PersonSeen>,
    ) -> Option<Answer> {
        self.movement.push(now_ns, seen.map(|s| &s.features));
        let asked_now = Gesture::from_id(request.gesture);
        let game = Game::from_id(request.game).filter(|_| request.request != 0);
        let made = seen.map(|s| within(s, game, asked_now)).filter(|c| {
            c.probability >= MIN_PROBABILITY
                && !matches!(c.gesture, Gesture::Idle | Gesture::Distracted)
        });
        let before = std::mem::replace(&mut self.last, made.map(|c| c.gesture));
        if request.request == 0 {
            return None;
        }
        if self.asked.is_none_or(|a| a.number != request.request) {
            // a gesture carried over answers nothing until it ends, unless it is the one asked
            self.carried = before.filter(|g| Some(*g) != asked_now);
            self.asked = asked_now.map(|gesture| Asked {
                number: request.request,
                gesture,
                requested_ns: request.requested_ns,
                timeout_ns: u64::from(request.timeout_ms) * 1_000_000,
            });
            self.answered = false;
            self.run = None;
        }
        let asked = self.asked?;
        if self.answered {
            return None;
        }
        if self.carried.is_some() && self.last != self.carried {
            self.carried = None;
        }
        let made = made.filter(|c| Some(c.gesture) != self.carried);
        match made {
            Some(s) => {
                let p = s.asked_probability;
                let run = match self.run {
                    Some(r) if r.gesture == s.gesture => Run {
                        frames: r.frames + 1,
                        asked_probability: r.asked_probability + p,
                        ..r
                    },
                    _ => Run {
                        gesture: s.gesture,
                        start_ns: now_ns,
                        frames: 1,
                        asked_probability: p,
                    },
                };
                self.run = Some(run);
                if run.frames >= self.hold_frames {
                    let onset = self.movement.start_of(run.start_ns, asked.requested_ns);
                    let rt = onset.saturating_sub(asked.requested_ns) as f32 / 1e9;
                    let error = MAX_ERROR * (1.0 - run.asked_probability / run.frames as f32);
                    let error = error.clamp(0.0, MAX_ERROR);
                    return Some(self.finish(asked, Some(run.gesture), rt, error));
                }
            }
            None => self.run = None,
        }
        let waited = now_ns.saturating_sub(asked.requested_ns);
        (asked.timeout_ns > 0 && waited >= asked.timeout_ns)
            .then(|| self.finish(asked, None, asked.timeout_ns as f32 / 1e9, MAX_ERROR))
    }

    fn finish(&mut self, asked: Asked, gesture: Option<Gesture>, rt: f32, error: f32) -> Answer {
        self.answered = true;
        self.run = None;
        self.count += 1;
        Answer {
            number: self.count,
            request: asked.number,
            asked: asked.gesture,
            gesture,
            response_time_s: rt,
            error,
            correct: gesture == Some(asked.gesture),
        }
    }
}

/// A frame's gesture as a request of `game` asking `asked` reads it.
#[derive(Debug, Clone, Copy)]
struct Choice {
    gesture: Gesture,
    probability: f32,
    asked_probability: f32,
}

/// The likeliest of `game`'s gestures, `asked`, idle and distracted in `seen`, with its and the
/// asked gesture's probabilities taken among them; without a game, the network's own choice.
fn within(seen: &PersonSeen, game: Option<Game>, asked: Option<Gesture>) -> Choice {
    let of = |g: Gesture| PeopleModels::class_of(g).map_or(0.0, |c| seen.posterior[c]);
    let asked_raw = asked.map_or(0.0, of);
    let Some(game) = game else {
        return Choice {
            gesture: seen.gesture,
            probability: seen.probability,
            asked_probability: asked_raw,
        };
    };
    // the game's gestures, idle, distracted and the asked one, each once (most 5 + 3)
    let mut set = [Gesture::Idle; 8];
    let mut n = 0;
    let rest = [Gesture::Idle, Gesture::Distracted];
    for &g in game.gestures().iter().chain(&rest).chain(asked.as_ref()) {
        if n < set.len() && !set[..n].contains(&g) {
            set[n] = g;
            n += 1;
        }
    }
    let (mut best, mut mass) = ((Gesture::Idle, 0.0f32), 0.0);
    for &g in &set[..n] {
        let p = of(g);
        mass += p;
        if p > best.1 {
            best = (g, p);
        }
    }
    if mass <= 0.0 {
        return Choice {
            gesture: Gesture::Idle,
            probability: 0.0,
            asked_probability: 0.0,
        };
    }
    Choice {
        gesture: best.0,
        probability: best.1 / mass,
        asked_probability: asked_raw / mass,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::gestures::features::FEATURES;
    use crate::temporal::mlp::MAX_CLASSES;

    const MS: u64 = 1_000_000;

    fn seen(g: Gesture, p: f32) -> PersonSeen {
        let mut posterior = [0.0; MAX_CLASSES];
        let c = PeopleModels::class_of(g).unwrap();
        posterior[c] = p;
        PersonSeen {
            gesture: g,
            probability: p,
            posterior,
            face_present: true,
            face_probability: 1.0,
            features: [0.0; FEATURES],
            cover: [0.0; 2],
            posture: bica_shm_types::percept::posture::UNKNOWN,
        }
    }

    /// A game id no game has.
    const NONE_GAME: u32 = u32::MAX;

    /// A request for `g` of no game (any gesture answers it).
    fn request(n: u32, g: Gesture, at_ms: u64) -> TaskRequest {
        TaskRequest {
            request: n,
            game: NONE_GAME,
            gesture: g.id(),
            requested_ns: at_ms * MS,
            timeout_ms: 5000,
            ..TaskRequest::none()
        }
    }

    /// A frame whose network gives these gestures these probabilities.
    fn mixed(ps: &[(Gesture, f32)]) -> PersonSeen {
        let mut s = seen(ps[0].0, ps[0].1);
        s.posterior = [0.0; MAX_CLASSES];
        for &(g, p) in ps {
            s.posterior[PeopleModels::class_of(g).unwrap()] = p;
        }
        s
    }

    #[test]
    fn an_answer_is_one_of_the_requests_games_gestures() {
        let in_game = |n: u32, game: Game, g: Gesture| TaskRequest {
            game: game.id(),
            ..request(n, g, 0)
        };
        // hands on the chest the network finds nearer hands over the face: in learn our body,
        // the chest, its probability among the game's gestures (0.3 of 0.4)
        let chest = mixed(&[
            (Gesture::HideFace, 0.6),
            (Gesture::ShowChest, 0.3),
            (Gesture::Idle, 0.1),
        ]);
        let mut a = Answers::new(3);
        let r = in_game(1, Game::LearnOurBody, Gesture::ShowChest);
        let got = (0..3)
            .find_map(|k| a.observe(k * 33 * MS, &r, Some(&chest)))
            .unwrap();
        assert_eq!(got.gesture, Some(Gesture::ShowChest));
        assert!(got.correct && (got.error - 25.0).abs() < 1e-3, "{got:?}");
        // a request of no known game takes the network's choice
        let mut a = Answers::new(3);
        let r = TaskRequest {
            game: NONE_GAME,
            ..request(1, Gesture::ShowChest, 0)
        };
        let got = (0..3)
            .find_map(|k| a.observe(k * 33 * MS, &r, Some(&chest)))
            .unwrap();
        assert_eq!((got.gesture, got.correct), (Some(Gesture::HideFace), false));
        // sitting back down during just imitate answers nothing; the arms up after it does
        let mut a = Answers::new(3);
        let r = in_game(1, Game::JustImitate, Gesture::ArmsUp);
        let sitting = mixed(&[(Gesture::SitDown, 0.95), (Gesture::Idle, 0.05)]);
        for k in 0..10 {
            assert_eq!(a.observe(k * 33 * MS, &r, Some(&sitting)), None);
        }
        let got = (10..13)
            .find_map(|k| a.observe(k * 33 * MS, &r, Some(&seen(Gesture::ArmsUp, 0.9))))
            .unwrap();
        assert_eq!((got.gesture, got.correct), (Some(Gesture::ArmsUp), true));
        // a gesture asked outside its game's vocabulary can still be made
        let mut a = Answers::new(3);
        let r = in_game(1, Game::PeekABoo, Gesture::Salute);
        let got = (0..3)
            .find_map(|k| a.observe(k * 33 * MS, &r, Some(&seen(Gesture::Salute, 0.9))))
            .unwrap();
        assert!(got.correct, "{got:?}");
    }

    #[test]
    fn a_held_gesture_is_the_answer_with_its_onset_and_error() {
        let mut a = Answers::new(3);
        let r = request(1, Gesture::ArmsUp, 1000);
        // idle for a while, a one-frame flicker of clapping, then arms up held
        assert_eq!(
            a.observe(1000 * MS, &r, Some(&seen(Gesture::Idle, 0.9))),
            None
        );
        assert_eq!(
            a.observe(1033 * MS, &r, Some(&seen(Gesture::Clapping, 0.6))),
            None
        );
        assert_eq!(
            a.observe(1066 * MS, &r, Some(&seen(Gesture::Idle, 0.9))),
            None
        );
        assert_eq!(
            a.observe(2500 * MS, &r, Some(&seen(Gesture::ArmsUp, 0.9))),
            None
        );
        assert_eq!(
            a.observe(2533 * MS, &r, Some(&seen(Gesture::ArmsUp, 0.8))),
            None
        );
        let got = a
            .observe(2566 * MS, &r, Some(&seen(Gesture::ArmsUp, 1.0)))
            .unwrap();
        assert_eq!(got.gesture, Some(Gesture::ArmsUp));
        assert!(got.correct && got.number == 1 && got.request == 1);
        // onset 2.5 s after a request at 1.0 s
        assert!((got.response_time_s - 1.5).abs() < 1e-6);
        // the asked gesture's probability averaged 0.9: error 10
        assert!((got.error - 10.0).abs() < 1e-3, "{}", got.error);
        // one answer per request
        assert_eq!(
            a.observe(2600 * MS, &r, Some(&seen(Gesture::ArmsUp, 1.0))),
            None
        );
    }

    #[test]
    fn a_wrong_gesture_is_a_false_answer_with_a_large_error() {
        let mut a = Answers::new(2);
        let r = request(4, Gesture::Salute, 0);
        a.observe(100 * MS, &r, Some(&seen(Gesture::ShowHead, 0.95)));
        let got = a
            .observe(133 * MS, &r, Some(&seen(Gesture::ShowHead, 0.95)))
            .unwrap();
        assert_eq!(got.gesture, Some(Gesture::ShowHead));
        assert!(!got.correct);
        // the salute's probability was 0 throughout
        assert_eq!(got.error, MAX_ERROR);
    }

    #[test]
    fn no_gesture_before_the_time_out_is_a_timed_out_answer_and_the_next_request_counts_anew() {
        let mut a = Answers::new(2);
        let r = request(1, Gesture::StandUp, 0);
        assert_eq!(a.observe(4999 * MS, &r, None), None);
        let got = a
            .observe(5000 * MS, &r, Some(&seen(Gesture::Idle, 1.0)))
            .unwrap();
        assert_eq!(
            (got.gesture, got.correct, got.error),
            (None, false, MAX_ERROR)
        );
        assert!((got.response_time_s - 5.0).abs() < 1e-6);
        // the next request: a run begun under the old one does not carry over
        let r2 = request(2, Gesture::StandUp, 6000);
        assert_eq!(
            a.observe(6000 * MS, &r2, Some(&seen(Gesture::StandUp, 1.0))),
            None
        );
        let got = a
            .observe(6033 * MS, &r2, Some(&seen(Gesture::StandUp, 1.0)))
            .unwrap();
        assert_eq!((got.number, got.request, got.correct), (2, 2, true));
        assert_eq!(got.response_time_s, 0.0);
        assert_eq!(a.count(), 2);
    }

    #[test]
    fn a_gesture_still_held_from_before_the_request_answers_nothing_until_made_anew() {
        let mut a = Answers::new(2);
        let up = seen(Gesture::ArmsUp, 1.0);
        // arms up answered request 1 and are still up when request 2 comes
        let r1 = request(1, Gesture::ArmsUp, 0);
        assert_eq!(a.observe(100 * MS, &r1, Some(&up)), None);
        assert!(a.observe(133 * MS, &r1, Some(&up)).is_some());
        let r2 = request(2, Gesture::ShowHead, 1000);
        for k in 0..10 {
            assert_eq!(a.observe((1000 + 33 * k) * MS, &r2, Some(&up)), None);
        }
        // the arms come down, then go up again: that is an answer, a wrong one
        assert_eq!(
            a.observe(1400 * MS, &r2, Some(&seen(Gesture::Idle, 1.0))),
            None
        );
        assert_eq!(a.observe(1433 * MS, &r2, Some(&up)), None);
        let got = a.observe(1466 * MS, &r2, Some(&up)).unwrap();
        assert_eq!((got.request, got.gesture), (2, Some(Gesture::ArmsUp)));
        assert!(!got.correct);
        assert!((got.response_time_s - 0.433).abs() < 1e-3);
        // another gesture right away is not carried: it counts at once
        let r3 = request(3, Gesture::Clapping, 2000);
        let clap = seen(Gesture::Clapping, 1.0);
        assert_eq!(a.observe(2000 * MS, &r3, Some(&clap)), None);
        assert!(a.observe(2033 * MS, &r3, Some(&clap)).unwrap().correct);
    }

    #[test]
    fn the_asked_gesture_already_made_as_the_request_comes_answers_it_at_once() {
        let mut a = Answers::new(2);
        let show = seen(Gesture::ShowFace, 1.0);
        // the face shown before request 1 comes, and still as it does
        let r0 = TaskRequest::none();
        assert_eq!(a.observe(900 * MS, &r0, Some(&show)), None);
        let r1 = request(1, Gesture::ShowFace, 1000);
        assert_eq!(a.observe(1000 * MS, &r1, Some(&show)), None);
        let got = a.observe(1033 * MS, &r1, Some(&show)).unwrap();
        assert!(got.correct);
        assert_eq!(got.response_time_s, 0.0);
    }

    #[test]
    fn no_request_or_an_unknown_gesture_gets_no_answer() {
        let mut a = Answers::new(1);
        let none = TaskRequest::none();
        assert_eq!(a.observe(0, &none, Some(&seen(Gesture::ArmsUp, 1.0))), None);
        let mut bad = request(3, Gesture::ArmsUp, 0);
        bad.gesture = 999;
        assert_eq!(
            a.observe(10 * MS, &bad, Some(&seen(Gesture::ArmsUp, 1.0))),
            None
        );
        assert_eq!(a.observe(9_000 * MS, &bad, None), None);
    }
}
