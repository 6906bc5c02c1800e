//! The robot's body in the study: when it plays what, not how it moves.
//!
//! The study does not move the simulated Bioloid: its body stands still in the world, so the
//! Kinect on its head does not move either. What the session needs of the motor daemon is when
//! a demonstration starts and ends and when the robot is busy with a feedback gesture; each
//! gesture takes its motion's length in the motor daemon's own library, under the motor's
//! arbitration ([`bica_motor::control`]): a demonstration is never cut; a demonstration asked
//! during feedback waits for it; feedback asked during a demonstration waits for it and a newer
//! feedback replaces one waiting or playing; a request that waited
//! [`bica_motor::control::MAX_WAIT_NS`] is dropped.

use bica_motor::control::MAX_WAIT_NS;
use bica_motor::gestures::{self, Gesture};
use bica_motor::mtn::MotionFile;
use bica_shm_types::task;

/// What plays.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Playing {
    /// A demonstration, its `GestureRequest` number.
    Demonstration(u32),
    /// The limbic system's feedback.
    Feedback,
}

/// A request waiting for the robot.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
struct Waiting {
    gesture: Gesture,
    number: u32,
    since_ns: u64,
}

/// The robot's timing.
#[derive(Debug, Clone)]
pub struct Robot {
    library: MotionFile,
    playing: Option<(Playing, u64)>,
    demonstration: Option<Waiting>,
    feedback: Option<Waiting>,
    started: u32,
    ended: u32,
    dropped: u32,
}

impl Default for Robot {
    fn default() -> Self {
        Self::new()
    }
}

impl Robot {
    /// A robot at rest, with the motor daemon's gesture library.
    pub fn new() -> Self {
        Self {
            library: gestures::library(),
            playing: None,
            demonstration: None,
            feedback: None,
            started: 0,
            ended: 0,
            dropped: 0,
        }
    }

    /// How long `g` plays (s).
    pub fn duration_s(&self, g: Gesture) -> f64 {
        let page = Gesture::ALL
            .iter()
            .position(|x| *x == g)
            .map_or(0, |i| i + 1);
        self.library.duration_s(page).unwrap_or(0.0)
    }

    /// The scenario asks it to show `gesture` (request `number`) at `now_ns`; a gesture the
    /// robot cannot show is over at once, unplayed.
    pub fn demonstrate(&mut self, number: u32, gesture: task::Gesture, now_ns: u64) {
        match Gesture::demonstrating(gesture) {
            Some(g) => {
                self.demonstration = Some(Waiting {
                    gesture: g,
                    number,
                    since_ns: now_ns,
                })
            }
            None => self.ended = number,
        }
    }

    /// The basal ganglia chose feedback gesture `n` (the limbic numbering) at `now_ns`.
    pub fn feedback(&mut self, n: u32, now_ns: u64) {
        let Some(g) = Gesture::from_limbic(n) else {
            return;
        };
        if matches!(self.playing, Some((Playing::Feedback, _))) && self.demonstration.is_none() {
            // the newer reaction wins
            self.playing = None;
        }
        self.feedback = Some(Waiting {
            gesture: g,
            number: 0,
            since_ns: now_ns,
        });
    }

    /// Moves on to `now_ns`: what ends ends, what waits starts.
    pub fn tick(&mut self, now_ns: u64) {
        if let Some((what, until)) = self.playing
            && now_ns >= until
        {
            if let Playing::Demonstration(n) = what {
                self.ended = n;
            }
            self.playing = None;
        }
        for slot in [&mut self.demonstration, &mut self.feedback] {
            if slot.is_some_and(|w| now_ns.saturating_sub(w.since_ns) >= MAX_WAIT_NS) {
                if let Some(w) = slot.take()
                    && w.number != 0
                {
                    self.ended = w.number;
                }
                self.dropped += 1;
            }
        }
        if self.playing.is_some() {
            return;
        }
        // a waiting demonstration first, then the feedback
        let (next, what) = match (self.demonstration.take(), self.feedback.take()) {
            (Some(d), f) => {
                self.feedback = f;
                self.started = d.number;
                (d, Playing::Demonstration(d.number))
            }
            (None, Some(f)) => (f, Playing::Feedback),
            (None, None) => return,
        };
        let ns = (self.duration_s(next.gesture) * 1e9) as u64;
        self.playing = Some((what, now_ns + ns));
    }

    /// The last demonstration started, the last one over, and whether anything plays (the
    /// motor's `ServoStates` fields).
    pub fn states(&self) -> (u32, u32, bool) {
        (self.started, self.ended, self.playing.is_some())
    }

    /// Requests dropped after waiting too long.
    pub fn dropped(&self) -> u32 {
        self.dropped
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const S: u64 = 1_000_000_000;

    #[test]
    fn a_demonstration_plays_its_motion_and_feedback_waits_for_it() {
        let mut r = Robot::new();
        let arms = r.duration_s(Gesture::ArmsUp);
        assert!(arms > 0.5, "{arms}");
        r.demonstrate(7, task::Gesture::ArmsUp, 0);
        r.tick(0);
        assert_eq!(r.states(), (7, 0, true));
        // feedback asked during it waits
        r.feedback(0, S / 2);
        r.tick(S / 2);
        assert_eq!(r.states(), (7, 0, true));
        let end = (arms * 1e9) as u64;
        r.tick(end - 1);
        assert_eq!(r.states().1, 0);
        // over: the feedback follows at once
        r.tick(end);
        assert_eq!(r.states(), (7, 7, true));
        let fb = r.duration_s(Gesture::from_limbic(0).unwrap());
        r.tick(end + (fb * 1e9) as u64);
        assert_eq!(r.states(), (7, 7, false));
    }

    #[test]
    fn a_demonstration_asked_during_feedback_waits_and_one_it_cannot_show_is_over_at_once() {
        let mut r = Robot::new();
        r.feedback(1, 0);
        r.tick(0);
        assert_eq!(r.states(), (0, 0, true));
        r.demonstrate(3, task::Gesture::ShowHead, S / 10);
        r.tick(S / 10);
        assert_eq!(r.states(), (0, 0, true), "the feedback is not cut");
        let fb = r.duration_s(Gesture::from_limbic(1).unwrap());
        r.tick((fb * 1e9) as u64);
        assert_eq!(r.states(), (3, 0, true));
        // pointing is not a demonstration: over, never started
        let mut r = Robot::new();
        r.demonstrate(4, task::Gesture::Pointing, 0);
        r.tick(0);
        assert_eq!(r.states(), (0, 4, false));
    }

    #[test]
    fn newer_feedback_replaces_the_playing_one() {
        let mut r = Robot::new();
        r.feedback(0, 0);
        r.tick(0);
        r.feedback(2, S / 10);
        r.tick(S / 10);
        let fb = r.duration_s(Gesture::from_limbic(2).unwrap());
        let end = S / 10 + (fb * 1e9) as u64;
        r.tick(end - 1);
        assert!(r.states().2);
        r.tick(end);
        assert!(!r.states().2);
    }
}
