//! A session's course (Appendix A's loop): each game of the plan in turn, each trial a request
//! for one of the game's gestures, waited for until perception answers it (with the gesture
//! made, or a time-out), scored, then the gap, then the next.
//!
//! A trial asks for the next of its game's [`Game::asked`] gestures, except in stand-up
//! sit-down: there a seated child is asked to stand up and a standing one to sit down (asking a
//! seated child to sit down asks for nothing anyone could see). The runner knows the child's
//! posture from what perception sees of their hips (the percept's `posture`) and, where that
//! says neither (no one tracked, or between the two), from the answers it scored: seated at the
//! session's start (the child is seated when the session begins, as in the thesis's sessions),
//! standing after a stand-up it recognised, seated after a sit-down. A stand-up perception
//! missed so leaves a standing child asked to sit, not to stand again. Where the robot is the
//! game's demonstrator, it first shows the gesture ([`Step::Demonstrate`]); the request is made
//! once the motor daemon says the demonstration is over (or after [`DEMONSTRATION_WAIT_MS`]),
//! so the response time counts from the end of the showing. Stand-up sit-down is never
//! demonstrated: the thesis's robot gives those commands by voice (4.3), and a Bioloid that
//! sits down and stands up at every trial risks a fall for nothing the child needs to see.
//!
//! Pure logic, driven by the daemon's ticks: [`Runner::tick`] takes the time, the newest
//! percept and whether the demonstration is over, and says what to do. Perception decides when
//! a request has timed out (it sees the frames); should no answer come at all (perception
//! down), the runner scores the trial a time-out itself once [`NO_ANSWER_GRACE_MS`] past the
//! request's own time-out, and says so.

use bica_shm_types::PerceptFrame;
use bica_shm_types::percept::posture;
use bica_shm_types::task::{Asker, Game, Gesture};

use crate::plan::{Plan, Role};
use crate::trial::{BadAnswer, Scored, score};

/// How long past a request's time-out the runner waits for perception's answer.
pub const NO_ANSWER_GRACE_MS: u32 = 2_000;
/// How long the runner waits for the motor daemon to say a demonstration is over before it
/// asks anyway (a gesture takes 2-5 s; the motor daemon drops a request it could not start in
/// 10 s).
pub const DEMONSTRATION_WAIT_MS: u32 = 20_000;

/// How long a trial due waits for the robot to finish what it is playing (the limbic
/// system's reaction to the last answer) before it begins anyway.
pub const ROBOT_WAIT_MS: u32 = 10_000;

/// Whether the robot shows `game`'s gestures when it is the demonstrator.
pub fn demonstrates(game: Game) -> bool {
    game != Game::StandUpSitDown
}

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
    /// The robot's role in the game.
    pub role: Role,
    /// Whether the robot showed the gesture first: `None` where it does not demonstrate,
    /// `Some(false)` where it was asked to and the motor daemon did not play it.
    pub shown: Option<bool>,
}

/// What a tick sees.
#[derive(Debug, Clone, Copy, Default)]
pub struct Seen<'a> {
    /// The newest percept, if any.
    pub percept: Option<&'a PerceptFrame>,
    /// The motor daemon says the demonstration asked for is over: played (`Some(true)`), or
    /// refused or dropped unplayed (`Some(false)`).
    pub shown: Option<bool>,
    /// The robot is playing a gesture (the motor daemon's `playing`).
    pub robot_busy: bool,
}

/// What a tick asks of the daemon.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Step {
    /// Nothing new.
    Wait,
    /// Ask the motor daemon to show this trial's gesture (a `GestureRequest` numbered as the
    /// request to come).
    Demonstrate(Ask),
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
    /// The robot shows the gesture, since `since_ns`.
    Showing { ask: Ask, since_ns: u64 },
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
    /// The number of the last answer refused: a percept repeats its latest answer until the
    /// next, and one refused answer is refused once, then waited past like no answer.
    refused: Option<u32>,
    /// Whether the child sits, as perception last saw it or, unseen, the answers scored say.
    seated: bool,
}

impl Runner {
    /// A session of `plan` starting at `now_ns`, its requests numbered from `first_request`
    /// (above any number used before, so perception never confuses an old answer for a new).
    pub fn new(plan: Plan, first_request: u32, now_ns: u64) -> Self {
        Self::resume(plan, 0, 0, first_request, now_ns)
    }

    /// A session of `plan` continued at game `game`, trial `trial` (the trials before it are
    /// played), its next request due at `now_ns`; a place past a game's end is the next game's
    /// start, and one past the plan's end is the end.
    pub fn resume(plan: Plan, game: usize, trial: u32, first_request: u32, now_ns: u64) -> Self {
        let mut r = Self {
            plan,
            game,
            trial,
            next_request: first_request.max(1),
            phase: Phase::Before(now_ns),
            refused: None,
            seated: true,
        };
        while r
            .plan
            .games
            .get(r.game)
            .is_some_and(|g| r.trial >= g.trials)
        {
            r.game += 1;
            r.trial = 0;
        }
        if r.game >= r.plan.games.len() {
            r.phase = Phase::Done;
        }
        r
    }

    /// Where the session is: the game's index in the plan and the trial in it (past the last
    /// game when done).
    pub fn place(&self) -> (usize, u32) {
        (self.game, self.trial)
    }

    /// The trial under way (shown or asked), if one is.
    pub fn current(&self) -> Option<Ask> {
        match self.phase {
            Phase::Showing { ask, .. } | Phase::Waiting { ask, .. } => Some(ask),
            _ => None,
        }
    }

    /// Whether the robot is showing a gesture.
    pub fn showing(&self) -> bool {
        matches!(self.phase, Phase::Showing { .. })
    }

    /// Whether the plan is played to its end.
    pub fn done(&self) -> bool {
        self.phase == Phase::Done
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

    /// One tick at `now_ns` with what it sees.
    pub fn tick(&mut self, now_ns: u64, seen: Seen) -> Step {
        match seen.percept.map(|p| p.posture) {
            Some(posture::STANDING) => self.seated = false,
            Some(posture::SEATED) => self.seated = true,
            _ => {}
        }
        match self.phase {
            Phase::Done => Step::Done,
            Phase::Before(due) if now_ns < due => Step::Wait,
            Phase::Before(due)
                if seen.robot_busy && now_ns - due < u64::from(ROBOT_WAIT_MS) * 1_000_000 =>
            {
                Step::Wait
            }
            Phase::Before(_) => {
                let Some(g) = self.plan.games.get(self.game) else {
                    self.phase = Phase::Done;
                    return Step::Done;
                };
                let list = g.game.asked();
                let gesture = match g.game {
                    Game::StandUpSitDown if self.seated => Gesture::StandUp,
                    Game::StandUpSitDown => Gesture::SitDown,
                    _ => list[self.trial as usize % list.len()],
                };
                let ask = Ask {
                    request: self.next_request,
                    game_index: self.game,
                    game: g.game,
                    trial: self.trial,
                    gesture,
                    timeout_ms: g.timeout_ms,
                    asker: self.plan.asker,
                    role: g.role,
                    shown: None,
                };
                self.next_request = self.next_request.wrapping_add(1).max(1);
                if g.role == Role::Demonstrator && demonstrates(g.game) {
                    self.phase = Phase::Showing {
                        ask,
                        since_ns: now_ns,
                    };
                    return Step::Demonstrate(ask);
                }
                self.ask(ask, now_ns)
            }
            Phase::Showing { ask, since_ns } => {
                let waited = now_ns.saturating_sub(since_ns);
                let shown = match seen.shown {
                    Some(shown) => shown,
                    None if waited >= u64::from(DEMONSTRATION_WAIT_MS) * 1_000_000 => false,
                    None => return Step::Wait,
                };
                let ask = Ask {
                    shown: Some(shown),
                    ..ask
                };
                self.ask(ask, now_ns)
            }
            Phase::Waiting { ask, since_ns } => {
                let answer = seen
                    .percept
                    .map(|p| (p.answer, score(p, ask.request, ask.gesture)));
                let (scored, perceived) = match answer {
                    Some((number, Err(bad))) if self.refused != Some(number) => {
                        self.refused = Some(number);
                        return Step::Refused(bad);
                    }
                    Some((_, Ok(Some(s)))) => (s, true),
                    _ => {
                        let limit = u64::from(ask.timeout_ms + NO_ANSWER_GRACE_MS) * 1_000_000;
                        if now_ns.saturating_sub(since_ns) < limit {
                            return Step::Wait;
                        }
                        (Scored::Timeout, false)
                    }
                };
                if let Scored::Correct(a) | Scored::Incorrect(a) = scored {
                    match a.gesture {
                        Gesture::StandUp => self.seated = false,
                        Gesture::SitDown => self.seated = true,
                        _ => {}
                    }
                }
                self.advance(now_ns);
                Step::Scored {
                    ask,
                    scored,
                    perceived,
                }
            }
        }
    }

    fn ask(&mut self, ask: Ask, now_ns: u64) -> Step {
        self.phase = Phase::Waiting {
            ask,
            since_ns: now_ns,
        };
        Step::Ask(ask)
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
                 role = \"observer\"\n[[games]]\ngame = \"learn-our-body\"\ntrials = 1\n\
                 role = \"observer\"\n",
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

    fn heard(p: &PerceptFrame) -> Seen<'_> {
        Seen {
            percept: Some(p),
            ..Seen::default()
        }
    }

    fn ask(r: &mut Runner, now: u64) -> Ask {
        match r.tick(now, Seen::default()) {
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
        assert_eq!(r.tick(100 * MS, heard(&old)), Step::Wait);
        // answered right
        let s = r.tick(2_000 * MS, heard(&answer(&a, Some(Gesture::HideFace))));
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
        assert_eq!(r.tick(2_499 * MS, Seen::default()), Step::Wait);
        let b = ask(&mut r, 2_500 * MS);
        assert_eq!((b.request, b.trial, b.gesture), (42, 1, Gesture::ShowFace));
        // perception's time-out
        let s = r.tick(7_000 * MS, heard(&answer(&b, None)));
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
        let s = r.tick(8_000 * MS, heard(&answer(&c, Some(Gesture::Clapping))));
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
        assert_eq!(r.tick(limit - 1, Seen::default()), Step::Wait);
        let s = r.tick(limit, Seen::default());
        assert!(matches!(
            s,
            Step::Scored {
                scored: Scored::Timeout,
                perceived: false,
                ..
            }
        ));
        assert_eq!(r.tick(limit + 10_000 * MS, Seen::default()), Step::Done);
        assert_eq!(r.standing(), None);
    }

    #[test]
    fn a_bad_answer_is_refused_and_the_trial_goes_on() {
        let mut r = Runner::new(plan(), 1, 0);
        let a = ask(&mut r, 0);
        let mut bad = answer(&a, Some(Gesture::HideFace));
        bad.answer_asked = Gesture::ArmsUp.id();
        assert!(matches!(
            r.tick(MS, heard(&bad)),
            Step::Refused(BadAnswer::Asked { .. })
        ));
        assert_eq!(r.standing(), Some(a));
        let s = r.tick(2 * MS, heard(&answer(&a, Some(Gesture::HideFace))));
        assert!(matches!(s, Step::Scored { .. }));
    }

    #[test]
    fn a_bad_answer_repeated_by_every_percept_is_refused_once_and_the_trial_still_times_out() {
        let mut r = Runner::new(plan(), 1, 0);
        let a = ask(&mut r, 0);
        let mut bad = answer(&a, Some(Gesture::HideFace));
        bad.response_time_s = f32::NAN;
        assert!(matches!(r.tick(MS, heard(&bad)), Step::Refused(_)));
        let limit = u64::from(a.timeout_ms + NO_ANSWER_GRACE_MS) * MS;
        assert_eq!(r.tick(2 * MS, heard(&bad)), Step::Wait);
        assert_eq!(r.tick(limit - 1, heard(&bad)), Step::Wait);
        assert!(matches!(
            r.tick(limit, heard(&bad)),
            Step::Scored {
                scored: Scored::Timeout,
                perceived: false,
                ..
            }
        ));
    }

    #[test]
    fn a_demonstrator_shows_the_gesture_before_asking_and_never_in_stand_up_sit_down() {
        let plan = Plan::embedded()
            .over(
                "test",
                "gap_ms = 0\n[[games]]\ngame = \"just-imitate\"\ntrials = 1\n\
                 [[games]]\ngame = \"stand-up-sit-down\"\ntrials = 1\n",
            )
            .unwrap();
        let mut r = Runner::new(plan.clone(), 1, 0);
        let shown = match r.tick(0, Seen::default()) {
            Step::Demonstrate(a) => a,
            other => panic!("{other:?}"),
        };
        assert_eq!(
            (shown.gesture, shown.role),
            (Gesture::ArmsUp, Role::Demonstrator)
        );
        assert!(r.showing());
        assert_eq!(r.standing(), None, "no request while the robot shows");
        assert_eq!(r.tick(3_000 * MS, Seen::default()), Step::Wait);
        // the motor daemon says it is over: the request, numbered as the demonstration
        let done = Seen {
            shown: Some(true),
            ..Seen::default()
        };
        let asked = Ask {
            shown: Some(true),
            ..shown
        };
        assert_eq!(r.tick(3_500 * MS, done), Step::Ask(asked));
        let s = r.tick(5_000 * MS, heard(&answer(&shown, Some(Gesture::ArmsUp))));
        assert!(matches!(s, Step::Scored { .. }), "{s:?}");
        // stand-up sit-down: asked at once, once the robot's reaction to the answer is over
        let busy = Seen {
            robot_busy: true,
            ..Seen::default()
        };
        assert_eq!(r.tick(5_000 * MS, busy), Step::Wait);
        let b = ask(&mut r, 6_000 * MS);
        assert_eq!(
            (b.game, b.request, b.shown),
            (Game::StandUpSitDown, 2, None)
        );
        // a demonstration the motor daemon never confirms: asked after the wait
        let mut r = Runner::new(plan, 1, 0);
        assert!(matches!(r.tick(0, Seen::default()), Step::Demonstrate(_)));
        let wait = u64::from(DEMONSTRATION_WAIT_MS) * MS;
        assert_eq!(r.tick(wait - 1, Seen::default()), Step::Wait);
        assert!(matches!(
            r.tick(wait, Seen::default()),
            Step::Ask(Ask {
                shown: Some(false),
                ..
            })
        ));
        // one the motor daemon refused: asked at once, not shown
        let mut r = Runner::new(
            Plan::embedded()
                .over("test", "[[games]]\ngame = \"just-imitate\"\n")
                .unwrap(),
            1,
            0,
        );
        assert!(matches!(r.tick(0, Seen::default()), Step::Demonstrate(_)));
        let refused = Seen {
            shown: Some(false),
            ..Seen::default()
        };
        assert!(matches!(
            r.tick(MS, refused),
            Step::Ask(Ask {
                shown: Some(false),
                ..
            })
        ));
    }

    #[test]
    fn a_robot_still_playing_delays_the_next_trial_at_most_its_wait() {
        let mut r = Runner::new(plan(), 1, 0);
        let busy = Seen {
            robot_busy: true,
            ..Seen::default()
        };
        assert_eq!(r.tick(0, busy), Step::Wait);
        let wait = u64::from(ROBOT_WAIT_MS) * MS;
        assert_eq!(r.tick(wait - 1, busy), Step::Wait);
        assert!(matches!(r.tick(wait, busy), Step::Ask(_)));
    }

    #[test]
    fn stand_up_sit_down_asks_a_seated_child_to_stand_and_a_standing_one_to_sit() {
        let plan = Plan::embedded()
            .over(
                "test",
                "gap_ms = 0\n[[games]]\ngame = \"stand-up-sit-down\"\ntrials = 5\n",
            )
            .unwrap();
        let mut r = Runner::new(plan, 1, 0);
        // seated at the start: stand up; not done (a time-out) keeps them seated
        let a = ask(&mut r, 0);
        assert_eq!(a.gesture, Gesture::StandUp);
        assert!(matches!(
            r.tick(MS, heard(&answer(&a, None))),
            Step::Scored { .. }
        ));
        let b = ask(&mut r, 2 * MS);
        assert_eq!(b.gesture, Gesture::StandUp);
        r.tick(3 * MS, heard(&answer(&b, Some(Gesture::StandUp))));
        // standing: sit down; a wrong answer that stands them up or sits them down counts too
        let c = ask(&mut r, 4 * MS);
        assert_eq!(c.gesture, Gesture::SitDown);
        r.tick(5 * MS, heard(&answer(&c, Some(Gesture::ArmsUp))));
        let d = ask(&mut r, 6 * MS);
        assert_eq!(d.gesture, Gesture::SitDown);
        r.tick(7 * MS, heard(&answer(&d, Some(Gesture::SitDown))));
        assert_eq!(ask(&mut r, 8 * MS).gesture, Gesture::StandUp);
    }

    #[test]
    fn the_posture_perception_sees_outweighs_the_answers_scored() {
        let plan = Plan::embedded()
            .over(
                "test",
                "gap_ms = 0\n[[games]]\ngame = \"stand-up-sit-down\"\ntrials = 4\n",
            )
            .unwrap();
        let mut r = Runner::new(plan, 1, 0);
        // a stand-up perception did not recognise (a time-out), but it sees the child standing
        let a = ask(&mut r, 0);
        assert_eq!(a.gesture, Gesture::StandUp);
        let mut p = answer(&a, None);
        p.posture = posture::STANDING;
        r.tick(MS, heard(&p));
        match r.tick(2 * MS, heard(&p)) {
            Step::Ask(b) => assert_eq!(b.gesture, Gesture::SitDown),
            other => panic!("{other:?}"),
        }
        // a sit-down scored, but the child is seen standing still: sit down again
        let b = r.current().unwrap();
        let mut p = answer(&b, Some(Gesture::SitDown));
        p.posture = posture::STANDING;
        r.tick(3 * MS, heard(&p));
        match r.tick(4 * MS, heard(&p)) {
            Step::Ask(c) => assert_eq!(c.gesture, Gesture::SitDown),
            other => panic!("{other:?}"),
        }
        // neither seen (between, or no one tracked): the answer scored decides
        let c = r.current().unwrap();
        let p = answer(&c, Some(Gesture::SitDown));
        assert_eq!(p.posture, posture::UNKNOWN);
        r.tick(5 * MS, heard(&p));
        assert_eq!(ask(&mut r, 6 * MS).gesture, Gesture::StandUp);
    }

    #[test]
    fn a_resumed_session_continues_at_its_place_and_past_the_end_is_done() {
        let mut r = Runner::resume(plan(), 0, 2, 90, 0);
        let a = ask(&mut r, 0);
        // trial 2 of peek-a-boo asks its gestures' third in turn
        assert_eq!(
            (a.request, a.game, a.trial, a.gesture),
            (90, Game::PeekABoo, 2, Gesture::HideFace)
        );
        // a place at a game's end is the next game's start
        let mut r = Runner::resume(plan(), 0, 3, 5, 0);
        assert_eq!(r.place(), (1, 0));
        assert_eq!(ask(&mut r, 0).game, Game::LearnOurBody);
        let mut r = Runner::resume(plan(), 1, 1, 5, 0);
        assert!(r.done());
        assert_eq!(r.tick(0, Seen::default()), Step::Done);
    }
}
