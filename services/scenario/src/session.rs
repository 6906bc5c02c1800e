//! A session's course (Appendix A's loop): each game of the plan in turn, each trial a request
//! for one of the game's gestures, waited for until perception answers it (with the gesture
//! made, or a time-out), scored, then the gap, then the next.
//!
//! A trial asks for the next of its game's [`Game::asked`] gestures.
//!
//! Pure logic, driven by the daemon's ticks: [`Runner::tick`] takes the time and the newest
//! percept and says what to do. Perception decides when a request has timed out (it sees the
//! frames); should no answer come at all (perception down), the runner scores the trial a
//! time-out itself once [`NO_ANSWER_GRACE_MS`] past the request's own time-out, and says so.
//!
//! Still to come (issue 15): the robot's demonstration before a request, the limbic system's
//! reaction after it, and the voice.

use bica_shm_types::PerceptFrame;
use bica_shm_types::task::{Asker, Game, Gesture};

use crate::plan::Plan;
use crate::trial::{BadAnswer, Scored, score};

/// How long past a request's time-out the runner waits for perception's answer.
pub const NO_ANSWER_GRACE_MS: u32 = 2_000;

/// A request to make.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Ask {
    /// The `TaskRequest` number (new for each trial).
    pub request: u32,
    /// The plan's game index.
    pub game_index: usize,
    /// The game.
    pub game: Game,
    /// The trial within the game, from 0.
    pub trial: u32,
    /// The gesture asked.
    pub gesture: Gesture,
    /// Its time-out (ms).
    pub timeout_ms: u32,
    /// Who asks.
    pub asker: Asker,
}

/// What a tick asks of the daemon.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Step {
    /// Nothing new.
    Wait,
    /// Publish this request (at the tick's time).
    Ask(Ask),
    /// A trial ended.
    Scored {
        /// The request it was.
        ask: Ask,
        /// How it ended.
        scored: Scored,
        /// Whether perception answered it (false: no answer came at all).
        perceived: bool,
    },
    /// A percept's answer to the standing request was refused (counted; the trial goes on).
    Refused(BadAnswer),
    /// The plan is played to its end.
    Done,
}

#[derive(Debug, Clone, Copy, PartialEq)]
enum Phase {
    /// The next request is due at this time.
    Before(u64),
    /// A request stands since `since_ns`.
    Waiting { ask: Ask, since_ns: u64 },
    /// Played out.
    Done,
}

/// A session being played.
#[derive(Debug, Clone)]
pub struct Runner {
    plan: Plan,
    game: usize,
    trial: u32,
    next_request: u32,
    phase: Phase,
}

impl Runner {
    /// A session of `plan` starting at `now_ns`, its requests numbered from `first_request`
    /// (above any number used before, so perception never confuses an old answer for a new).
    pub fn new(plan: Plan, first_request: u32, now_ns: u64) -> Self {
        Self {
            plan,
            game: 0,
            trial: 0,
            next_request: first_request.max(1),
            phase: Phase::Before(now_ns),
        }
    }

    /// The plan played.
    pub fn plan(&self) -> &Plan {
        &self.plan
    }

    /// The request standing, if one does.
    pub fn standing(&self) -> Option<Ask> {
        match self.phase {
            Phase::Waiting { ask, .. } => Some(ask),
            _ => None,
        }
    }

    /// One tick at `now_ns` with the newest percept.
    pub fn tick(&mut self, now_ns: u64, percept: Option<&PerceptFrame>) -> Step {
        match self.phase {
            Phase::Done => Step::Done,
            Phase::Before(due) if now_ns < due => Step::Wait,
            Phase::Before(_) => {
                let Some(g) = self.plan.games.get(self.game) else {
                    self.phase = Phase::Done;
                    return Step::Done;
                };
                let list = g.game.asked();
                let ask = Ask {
                    request: self.next_request,
                    game_index: self.game,
                    game: g.game,
                    trial: self.trial,
                    gesture: list[self.trial as usize % list.len()],
                    timeout_ms: g.timeout_ms,
                    asker: self.plan.asker,
                };
                self.next_request = self.next_request.wrapping_add(1).max(1);
                self.phase = Phase::Waiting {
                    ask,
                    since_ns: now_ns,
                };
                Step::Ask(ask)
            }
            Phase::Waiting { ask, since_ns } => {
                let answer = percept.map(|p| score(p, ask.request, ask.gesture));
                let (scored, perceived) = match answer {
                    Some(Err(bad)) => return Step::Refused(bad),
                    Some(Ok(Some(s))) => (s, true),
                    _ => {
                        let limit = u64::from(ask.timeout_ms + NO_ANSWER_GRACE_MS) * 1_000_000;
                        if now_ns.saturating_sub(since_ns) < limit {
                            return Step::Wait;
                        }
                        (Scored::Timeout, false)
                    }
                };
                self.advance(now_ns);
                Step::Scored {
                    ask,
                    scored,
                    perceived,
                }
            }
        }
    }

    /// On to the next trial, or game, after the gap.
    fn advance(&mut self, now_ns: u64) {
        self.trial += 1;
        if self
            .plan
            .games
            .get(self.game)
            .is_none_or(|g| self.trial >= g.trials)
        {
            self.game += 1;
            self.trial = 0;
        }
        self.phase = if self.game < self.plan.games.len() {
            Phase::Before(now_ns + u64::from(self.plan.gap_ms) * 1_000_000)
        } else {
            Phase::Done
        };
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use bica_shm_types::percept::NONE;
    use bytemuck::Zeroable;

    const MS: u64 = 1_000_000;

    fn plan() -> Plan {
        Plan::embedded()
            .over(
                "test",
                "gap_ms = 500\n[[games]]\ngame = \"peek-a-boo\"\ntrials = 3\ntimeout_ms = 4000\n\
                 [[games]]\ngame = \"learn-our-body\"\ntrials = 1\n",
            )
            .unwrap()
    }

    fn answer(ask: &Ask, made: Option<Gesture>) -> PerceptFrame {
        let mut p = PerceptFrame::zeroed();
        p.answer = ask.request;
        p.answer_request = ask.request;
        p.answer_asked = ask.gesture.id();
        p.answer_gesture = made.map_or(NONE, |g| g.id());
        p.response_time_s = 2.0;
        p.gesture_error = 5.0;
        p
    }

    fn ask(r: &mut Runner, now: u64) -> Ask {
        match r.tick(now, None) {
            Step::Ask(a) => a,
            other => panic!("no request at {now}: {other:?}"),
        }
    }

    #[test]
    fn a_plan_is_played_trial_by_trial_with_its_gaps() {
        let mut r = Runner::new(plan(), 41, 0);
        // the first request at once: peek-a-boo's gestures in turn
        let a = ask(&mut r, 0);
        assert_eq!((a.request, a.game, a.trial), (41, Game::PeekABoo, 0));
        assert_eq!(
            (a.gesture, a.timeout_ms, a.asker),
            (Gesture::HideFace, 4000, Asker::Robot)
        );
        assert_eq!(r.standing(), Some(a));
        // an old answer (request 40) carried by the percept is not this trial's
        let mut old = answer(&a, Some(Gesture::HideFace));
        old.answer_request = 40;
        assert_eq!(r.tick(100 * MS, Some(&old)), Step::Wait);
        // answered right
        let s = r.tick(2_000 * MS, Some(&answer(&a, Some(Gesture::HideFace))));
        assert!(
            matches!(
                s,
                Step::Scored {
                    scored: Scored::Correct(_),
                    perceived: true,
                    ..
                }
            ),
            "{s:?}"
        );
        // the gap: nothing until 500 ms later, then the next gesture
        assert_eq!(r.tick(2_499 * MS, None), Step::Wait);
        let b = ask(&mut r, 2_500 * MS);
        assert_eq!((b.request, b.trial, b.gesture), (42, 1, Gesture::ShowFace));
        // perception's time-out
        let s = r.tick(7_000 * MS, Some(&answer(&b, None)));
        assert!(matches!(
            s,
            Step::Scored {
                scored: Scored::Timeout,
                perceived: true,
                ..
            }
        ));
        // a wrong gesture
        let c = ask(&mut r, 7_500 * MS);
        assert_eq!((c.trial, c.gesture), (2, Gesture::HideFace));
        let s = r.tick(8_000 * MS, Some(&answer(&c, Some(Gesture::Clapping))));
        assert!(matches!(
            s,
            Step::Scored {
                scored: Scored::Incorrect(_),
                ..
            }
        ));
        // the next game
        let d = ask(&mut r, 8_500 * MS);
        assert_eq!(
            (d.game, d.game_index, d.trial, d.gesture),
            (Game::LearnOurBody, 1, 0, Gesture::ShowChest)
        );
        // no answer ever: scored a time-out by the runner, past the grace
        let limit = 8_500 * MS + u64::from(d.timeout_ms + NO_ANSWER_GRACE_MS) * MS;
        assert_eq!(r.tick(limit - 1, None), Step::Wait);
        let s = r.tick(limit, None);
        assert!(matches!(
            s,
            Step::Scored {
                scored: Scored::Timeout,
                perceived: false,
                ..
            }
        ));
        assert_eq!(r.tick(limit + 10_000 * MS, None), Step::Done);
        assert_eq!(r.standing(), None);
    }

    #[test]
    fn a_bad_answer_is_refused_and_the_trial_goes_on() {
        let mut r = Runner::new(plan(), 1, 0);
        let a = ask(&mut r, 0);
        let mut bad = answer(&a, Some(Gesture::HideFace));
        bad.answer_asked = Gesture::ArmsUp.id();
        assert!(matches!(
            r.tick(MS, Some(&bad)),
            Step::Refused(BadAnswer::Asked { .. })
        ));
        assert_eq!(r.standing(), Some(a));
        let s = r.tick(2 * MS, Some(&answer(&a, Some(Gesture::HideFace))));
        assert!(matches!(s, Step::Scored { .. }));
    }
}
