//! What a person does: answering requests, fidgeting between them, drifting off.
//!
//! On a new request (a new `request` number) the person draws, from their profile's figures
//! for the game and the asker ([`super::profiles`]), whether they will do what is asked and
//! their response time, counted from the first update that shows them the request (a person
//! asked for the gesture they are making answers at once: it is begun again and held). After it
//! they perform the asked gesture (and say the asked word); if they fail, they perform a wrong
//! gesture of the same game (and say a wrong word of the same kind), or else do nothing asked,
//! distracted, until the request's time-out. A teacher (role) answers only the teacher's
//! requests: that is the demonstration of the teacher condition. Between requests: idle
//! fidgeting, and now and then (a Poisson process, more often for ADHD) a distraction episode:
//! the head and torso turn away; sometimes the person gets up, walks off out of the camera's
//! view and comes back.
//!
//! Events happen at their own times whatever the update rate: `update` processes every event
//! due up to its time in order, so coarse and fine updates give the same behaviour.

use bica_shm_types::percept::NONE;
use bica_shm_types::task::{Asker, Game, Gesture, TaskRequest, Word};
use glam::{Quat, Vec3};
use rand::{RngExt, SeedableRng};
use rand_xoshiro::Xoshiro256PlusPlus;

use super::body::{self, Looks, Placement, Pose, Proportions};
use super::gestures::{self, GestureCtx};
use super::profiles;
use super::{Pending, Person, Walk};
use crate::scene::{Outcome, PersonConfig, Role, Scene};

/// A person's answer to a request.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Answer {
    /// The request's number.
    pub request: u32,
    /// The gesture performed.
    pub gesture: Gesture,
    /// The object it refers to, if any.
    pub object: Option<usize>,
    /// Whether it is what was asked.
    pub correct: bool,
    /// When the gesture began (simulated s).
    pub onset_s: f64,
}

/// A word being said.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Said {
    /// The word.
    pub word: Word,
    /// The voice (index into the word bank's voices, taken modulo their number).
    pub voice: u8,
    /// When it began (simulated s).
    pub started_s: f64,
    /// How long it lasts (s).
    pub duration_s: f64,
    /// The mouth (world).
    pub mouth: Vec3,
}

/// Roughly how long a word takes a child to say (s): 0.35 s a syllable, plus 0.1.
pub fn word_duration_s(w: Word) -> f64 {
    let syllables = match w {
        Word::Yellow | Word::Orange | Word::Purple | Word::Seven | Word::Zero => 2.0,
        Word::Cylinder => 3.0,
        _ => 1.0,
    };
    0.1 + 0.35 * syllables
}

/// A request's time-out when it gives none (s).
pub const DEFAULT_TIMEOUT_S: f64 = 10.0;
/// Speed of a walk off (m/s).
const WALK_SPEED: f32 = 0.8;

/// The words of the same kind as `w` (colours, shapes, yes/no, digits), as an id range.
fn word_kind(w: Word) -> (u32, u32) {
    match w.id() {
        0..=5 => (0, 6),
        6..=10 => (6, 11),
        11..=12 => (11, 13),
        _ => (13, 23),
    }
}

impl Person {
    /// A person as the scene configures them; `seed` sets their looks, voice (unless given),
    /// fidgeting and every draw of their behaviour.
    pub fn new(config: &PersonConfig, scene: &Scene, seed: u64) -> Person {
        let mut rng = Xoshiro256PlusPlus::seed_from_u64(seed ^ 0xB0D1_E5C0_FFEE_0000);
        let props = match config.role {
            Role::Child => Proportions::child(config.height_m),
            Role::Teacher => Proportions::adult(config.height_m),
        };
        let place = Placement {
            position: config.position,
            facing: config.facing,
            seat_height: config.chair.as_ref().map(|c| c.seat_height),
        };
        let pick = |rng: &mut Xoshiro256PlusPlus, n: usize| rng.random_range(0..n);
        let looks = Looks {
            skin: body::SKIN[pick(&mut rng, body::SKIN.len())],
            hair: body::HAIR[pick(&mut rng, body::HAIR.len())],
            shirt: body::CLOTHES[pick(&mut rng, body::CLOTHES.len())],
            trousers: body::CLOTHES[pick(&mut rng, body::CLOTHES.len())] * 0.8,
            shoes: Vec3::new(0.1, 0.1, 0.12) + Vec3::splat(rng.random_range(0.0..0.2)),
            long_sleeves: rng.random_bool(0.5),
        };
        let voice = config.voice.unwrap_or_else(|| rng.random_range(0..4u8));
        let phase = rng.random_range(0.0..std::f32::consts::TAU);
        let side = pick(&mut rng, 2);
        let mut objects = [Vec3::ZERO; bica_shm_types::world::MAX_TRUTH_OBJECTS];
        let object_count = scene.objects.len().min(objects.len());
        for (o, s) in objects.iter_mut().zip(&scene.objects) {
            *o = s.position;
        }
        let seated = config.seated && place.seat_height.is_some();
        let ctx = GestureCtx {
            sit: if seated { 1.0 } else { 0.0 },
            target: None,
            side,
            phase,
            away_yaw: 1.1,
        };
        let rest = gestures::target_pose(Gesture::Idle, &props, &place, &ctx, 0.0);
        let posed = body::pose_body(&props, &place, &rest);
        // how far to walk to leave the view: past the room's side walls' reach, at most 2.2 m
        let room = &scene.room;
        let walk_off_m = 2.2f32.min(
            (config.position.y - room.min.y)
                .max(room.max.y - config.position.y)
                .max(0.5)
                - 0.3,
        );
        let mut p = Person {
            role: config.role,
            profile: config.profile,
            condition: config.condition,
            props,
            place,
            looks,
            voice,
            rng,
            seated,
            objects,
            object_count,
            walk_off_m,
            gesture: Gesture::Idle,
            gesture_start_s: 0.0,
            from: rest,
            blend_s: 0.0,
            ctx,
            hold_until_s: None,
            attending: None,
            walk: None,
            drift_until_s: None,
            next_drift_s: 0.0,
            pending: None,
            last_request: 0,
            answering: 0,
            script: config.answers.clone(),
            taken: 0,
            answer: None,
            said: None,
            t: 0.0,
            pose: rest,
            posed,
        };
        p.next_drift_s = p.draw_next_drift(0.0);
        p
    }

    fn draw_next_drift(&mut self, from_s: f64) -> f64 {
        let rate = profiles::drift(self.profile).rate_hz;
        if rate <= 0.0 {
            return f64::INFINITY;
        }
        let u: f64 = self.rng.random_range(f64::EPSILON..1.0);
        from_s - u.ln() / rate
    }

    /// The body frame's point for a world point (at the person's place and facing).
    fn world_to_body(&self, v: Vec3) -> Vec3 {
        let rot = Quat::from_rotation_z(self.place.facing);
        rot.inverse() * (v - self.place.position.extend(0.0))
    }

    /// The posture at `t` under the current gesture and walk.
    fn pose_at(&self, t: f64) -> Pose {
        let dt = (t - self.gesture_start_s).max(0.0) as f32;
        let target = gestures::target_pose(self.gesture, &self.props, &self.place, &self.ctx, dt);
        let w = if self.blend_s > 0.0 {
            gestures::smoothstep(dt / self.blend_s)
        } else {
            1.0
        };
        let mut pose = self.from.lerp(&target, w);
        if let Some(walk) = &self.walk {
            let (y, moving, turn) = walk.at(t);
            pose.offset = glam::Vec2::new(0.0, y);
            pose.turn = turn;
            pose.step = if moving { 1.0 } else { 0.0 };
            pose.step_phase = (t * std::f64::consts::TAU * 1.8) as f32;
        }
        pose
    }

    /// Begins gesture `g` at time `t` (from wherever the body is then).
    fn start(&mut self, t: f64, g: Gesture, object: Option<usize>) {
        self.from = self.pose_at(t);
        self.from.step = 0.0;
        self.gesture = g;
        self.gesture_start_s = t;
        self.blend_s = gestures::reach_time(g);
        match g {
            Gesture::StandUp => self.seated = false,
            Gesture::SitDown if self.place.seat_height.is_some() => self.seated = true,
            _ => {}
        }
        let object = object.filter(|i| *i < self.object_count);
        self.ctx.target = object.map(|i| self.world_to_body(self.objects[i]));
        self.ctx.sit = if self.seated && self.walk.is_none() {
            1.0
        } else {
            0.0
        };
        self.attending = match g {
            Gesture::Pointing | Gesture::Looking => object,
            _ => None,
        };
        self.hold_until_s = gestures::hold_range(g).map(|(lo, hi)| {
            t + f64::from(gestures::reach_time(g)) + f64::from(self.rng.random_range(lo..=hi))
        });
        if g == Gesture::Idle && self.next_drift_s < t {
            self.next_drift_s = self.draw_next_drift(t);
        }
    }

    /// Starts a distraction episode at `t` lasting about `duration_s`, walking off or not.
    fn start_distraction(&mut self, t: f64, duration_s: f64, walk_off: bool) {
        self.ctx.away_yaw =
            if self.rng.random_bool(0.5) { 1.1 } else { -1.1 } * self.rng.random_range(0.8..1.2);
        if walk_off {
            let dir = if self.rng.random_bool(0.5) { 1.0 } else { -1.0 };
            let walk = Walk {
                start_s: t,
                out_s: t + 1.2,
                back_s: 0.0,
                dir,
                dist: self.walk_off_m,
                speed: WALK_SPEED,
            };
            let away = duration_s.max(1.0);
            let walk = Walk {
                back_s: walk.out_s + walk.walk_time() + away,
                ..walk
            };
            self.walk = Some(walk);
            self.drift_until_s = Some(walk.end_s());
        } else {
            self.drift_until_s = Some(t + duration_s);
        }
        self.start(t, Gesture::Distracted, None);
        if walk_off {
            // stand to walk
            self.ctx.sit = 0.0;
            self.blend_s = 1.2;
        }
    }

    /// Ends a walk early: walks straight back from where the person is at `t`.
    fn cut_walk(&mut self, t: f64) -> f64 {
        let Some(w) = self.walk else { return t };
        if t >= w.back_s {
            return w.end_s();
        }
        let (y, _, _) = w.at(t);
        let frac = f64::from((y / (w.dir * w.dist)).clamp(0.0, 1.0));
        // walking back now takes what remains of the way
        let back_s = t - (1.0 - frac) * w.walk_time();
        let w2 = Walk { back_s, ..w };
        self.walk = Some(w2);
        w2.end_s()
    }

    fn on_request(&mut self, t: f64, r: &TaskRequest) {
        self.last_request = r.request;
        let Some(game) = Game::from_id(r.game) else {
            return;
        };
        let Some(asked) = Gesture::from_id(r.gesture) else {
            return;
        };
        let asker = Asker::from_id(r.asker).unwrap_or(self.condition);
        if self.role == Role::Teacher && asker != Asker::Teacher {
            return;
        }
        self.answering = r.request;
        self.answer = None;
        let object = (r.object != NONE && (r.object as usize) < self.object_count)
            .then_some(r.object as usize);
        let word = (r.word != NONE).then(|| Word::from_id(r.word)).flatten();
        let timeout = if r.timeout_ms > 0 {
            f64::from(r.timeout_ms) / 1000.0
        } else {
            DEFAULT_TIMEOUT_S
        };
        if self.gesture == asked && self.walk.is_none() && object.is_none() {
            // asked for what they are doing (showing the face as they reveal it): the answer is
            // there at once, the gesture begun again and held
            self.pending = Some(Pending {
                request: r.request,
                due_s: t,
                gesture: Some(asked),
                object: None,
                correct: true,
                word,
                timeout_s: t + timeout,
            });
            return;
        }
        let f = profiles::figures(self.profile, game, asker);
        let scripted = self.script.last().map(|&last| {
            let o = self.script.get(self.taken).copied().unwrap_or(last);
            self.taken += 1;
            o
        });
        let success = match scripted {
            Some(o) => o == Outcome::Right,
            None => profiles::draw_success(&mut self.rng, &f),
        };
        let rt = profiles::draw_response_s(&mut self.rng, self.profile, &f);
        let (gesture, obj, correct, said) = if success {
            (Some(asked), object, true, word)
        } else if scripted.map_or_else(
            || {
                self.rng
                    .random_bool(profiles::drift(self.profile).wrong_gesture)
            },
            |o| o == Outcome::Wrong,
        ) {
            let (g, o) = self.wrong_gesture(game, asked, object);
            (Some(g), o, false, word.map(|w| self.wrong_word(w)))
        } else {
            (None, None, false, None)
        };
        // attention comes back: a distraction ends now, a walk turns back
        let mut due = t + rt;
        if self.walk.is_some() {
            due = due.max(self.cut_walk(t) + 0.3);
            self.drift_until_s = self.walk.map(|w| w.end_s());
        } else if self.gesture == Gesture::Distracted {
            self.drift_until_s = None;
            self.start(t, Gesture::Idle, None);
        }
        self.pending = Some(Pending {
            request: r.request,
            due_s: due,
            gesture,
            object: obj,
            correct,
            word: said,
            timeout_s: t + timeout,
        });
    }

    fn wrong_gesture(
        &mut self,
        game: Game,
        asked: Gesture,
        object: Option<usize>,
    ) -> (Gesture, Option<usize>) {
        if matches!(asked, Gesture::Pointing | Gesture::Looking) && self.object_count > 1 {
            // the same gesture at another object
            let k = self.rng.random_range(1..self.object_count);
            let o = (object.unwrap_or(0) + k) % self.object_count;
            return (asked, Some(o));
        }
        // not the posture the person is in already: a seated child cannot sit down, nor a
        // standing one stand up, for all to see
        let seated = self.seated;
        let possible = |g: &Gesture| match *g {
            Gesture::SitDown => !seated && *g != asked,
            Gesture::StandUp => seated && *g != asked,
            _ => *g != asked,
        };
        let list = game.gestures();
        let n = list.iter().filter(|g| possible(g)).count();
        if n == 0 {
            return (Gesture::Distracted, None);
        }
        let k = self.rng.random_range(0..n);
        let g = list.iter().copied().filter(|g| possible(g)).nth(k);
        (g.unwrap_or(Gesture::Distracted), None)
    }

    fn wrong_word(&mut self, w: Word) -> Word {
        let (lo, hi) = word_kind(w);
        let k = self.rng.random_range(1..hi - lo);
        let id = lo + (w.id() - lo + k) % (hi - lo);
        Word::from_id(id).unwrap_or(w)
    }

    /// Advances the behaviour to simulated time `t_s` (seconds; a time before the last one is
    /// taken as the last), given the latest request (`None` or number 0 if none yet). Each new
    /// request number is acted on once. No allocation.
    pub fn update(&mut self, t_s: f64, request: Option<&TaskRequest>) {
        let t = if t_s.is_finite() {
            t_s.max(self.t)
        } else {
            self.t
        };
        if let Some(r) = request
            && r.request != 0
            && r.request != self.last_request
        {
            // events due before the request came are processed first
            self.run_events(t);
            self.on_request(t, r);
        }
        self.run_events(t);
        self.t = t;
        self.pose = self.pose_at(t);
        self.posed = body::pose_body(&self.props, &self.place, &self.pose);
    }

    /// Processes every event due by `t`, earliest first.
    fn run_events(&mut self, t: f64) {
        // each event moves the state on; the bound only guards against a logic error
        for _ in 0..64 {
            let mut next = f64::INFINITY;
            let mut which = 0;
            let mut consider = |at: f64, k: u8| {
                if at <= t && at < next {
                    next = at;
                    which = k;
                }
            };
            if let Some(p) = &self.pending {
                consider(p.due_s, 1);
                if p.gesture.is_none() {
                    consider(p.timeout_s, 2);
                }
            }
            if let Some(h) = self.hold_until_s {
                consider(h, 3);
            }
            if let Some(d) = self.drift_until_s {
                consider(d, 4);
            }
            if self.pending.is_none()
                && self.gesture == Gesture::Idle
                && self.walk.is_none()
                && self.drift_until_s.is_none()
            {
                consider(self.next_drift_s.max(self.gesture_start_s), 5);
            }
            if which == 0 {
                return;
            }
            match which {
                1 => {
                    let Some(p) = self.pending else { return };
                    match p.gesture {
                        Some(g) => {
                            self.pending = None;
                            self.start(next, g, p.object);
                            self.answer = Some(Answer {
                                request: p.request,
                                gesture: g,
                                object: p.object,
                                correct: p.correct,
                                onset_s: next,
                            });
                            self.said = p.word.map(|w| (w, next));
                        }
                        None => {
                            // distracted, doing nothing asked, until the time-out
                            self.pending = Some(Pending {
                                due_s: f64::INFINITY,
                                ..p
                            });
                            let left = (p.timeout_s - next).max(0.5);
                            let walk = self.rng.random_bool(profiles::drift(self.profile).walk_off);
                            self.start_distraction(next, left, walk);
                            if !walk {
                                // the time-out ends it
                                self.drift_until_s = None;
                            }
                        }
                    }
                }
                2 => {
                    self.pending = None;
                    if self.walk.is_none() {
                        self.start(next, Gesture::Idle, None);
                    }
                }
                3 => {
                    self.hold_until_s = None;
                    let then = if self.gesture == Gesture::HideFace {
                        Gesture::ShowFace
                    } else {
                        Gesture::Idle
                    };
                    self.start(next, then, None);
                }
                4 => {
                    self.drift_until_s = None;
                    self.walk = None;
                    self.start(next, Gesture::Idle, None);
                    self.next_drift_s = self.draw_next_drift(next);
                }
                _ => {
                    let d = profiles::drift(self.profile);
                    let dur = self.rng.random_range(d.duration_s.0..=d.duration_s.1);
                    let walk = self.rng.random_bool(d.walk_off);
                    self.start_distraction(next, dur, walk);
                }
            }
        }
    }
}
