//! A session's course as a tick runs it, apart from how its inputs arrive and its outputs
//! leave: the daemon feeds it frames from shared memory and sends its outputs to iceoryx2, the
//! voice and the history's writer; `bica study` feeds it from components in its own process on
//! simulated time. Both therefore play sessions by the same rules.
//!
//! Each tick, without blocking or allocating:
//! 1. a record the writer had no room for is offered again;
//! 2. a finished trial waiting for the limbic system's reaction takes it: the state after the
//!    event its answer made and the basal ganglia's choice that followed ([`REACTION_WAIT_MS`]
//!    at most; then it is recorded without one, and counted). The event is watched for from
//!    the request on, and the reaction whether or not the writer has room, so a slow disk
//!    delays a record but never costs it its reaction;
//! 3. the trial goes to the writer, once it has room;
//! 4. the [`Runner`] moves on: a demonstration is asked for, a request made, an answer scored,
//!    each with the robot's words.
//!
//! The next trial waits for the last one's reaction and record, and for the robot to finish the
//! feedback gesture it plays (at most [`crate::session::ROBOT_WAIT_MS`]): the gap is at least the
//! plan's, longer when the limbic system, the robot or the disk is slow.

use bica_limbic::system::LimbicTick;
use bica_shm_types::scenario::{Phase, Say};
use bica_shm_types::{LimbicState, PerceptFrame, ScenarioState};

use crate::plan::Role;
use crate::record::{LimbicRecord, Record, TrialRecord};
use crate::session::{Ask, Runner, Seen, Step};
use crate::trial::Scored;
use crate::voice;

/// How long a scored trial waits for the limbic system's reaction (its event and the basal
/// ganglia's choice after it) before it is recorded without it.
pub const REACTION_WAIT_MS: u64 = 5_000;

/// What the course sends out.
pub trait Outputs {
    /// Why an output failed (which ends the tick).
    type Error;
    /// Says `text` (of `kind`, in the trial of `request`; 0 outside one).
    fn say(
        &mut self,
        kind: Say,
        request: u32,
        text: &'static str,
        now_ns: u64,
    ) -> Result<(), Self::Error>;
    /// Asks the robot to show `ask`'s gesture (numbered as the request to come).
    fn demonstrate(&mut self, ask: &Ask, now_ns: u64) -> Result<(), Self::Error>;
    /// Makes the request `ask`, stamped `now_ns`.
    fn request(&mut self, ask: &Ask, now_ns: u64) -> Result<(), Self::Error>;
    /// Hands `r` to the history's writer: given back when there is no room for it now.
    fn record(&mut self, r: Record) -> Result<(), Record>;
    /// An answer to the standing request was refused (a bad frame from another process).
    fn refused(&mut self);
}

/// What the latest limbic state says, as the reaction needs it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LimbicView {
    /// The limbic system's tick.
    pub tick: u64,
    /// Events it has taken.
    pub events: u64,
    /// Its state then.
    pub snapshot: LimbicRecord,
}

impl LimbicView {
    /// From the limbic daemon's state frame.
    pub fn of(s: &LimbicState) -> Self {
        Self {
            tick: s.tick,
            events: s.events,
            snapshot: LimbicRecord {
                arousal: s.arousal,
                valence: s.valence,
                emotion: s.emotion,
                rew_am: s.reward_amygdala,
                performance: s.performance,
                epi_resp: s.episodic_response,
                cost_j: s.cost,
                bg_state: s.bg_state,
                action_set: s.action_set,
                gesture: s.gesture,
                rew_bg: s.reward_bg,
            },
        }
    }

    /// From a limbic system's tick in this process, `events` taken so far (the fields the
    /// daemon's state frame copies from the same tick).
    pub fn of_tick(t: &LimbicTick, events: u64) -> Self {
        let (a, h) = (&t.amygdala, &t.hippocampus);
        let d = t.decision;
        Self {
            tick: t.tick,
            events,
            snapshot: LimbicRecord {
                arousal: a.arousal,
                valence: a.valence,
                emotion: a.emotion as u32,
                rew_am: a.reward,
                performance: h.performance,
                epi_resp: h.episodic_response,
                cost_j: h.cost,
                bg_state: d.map_or(0, |d| d.state as u32),
                action_set: d.map_or(0, |d| d.set as u32),
                gesture: d.map_or(0, |d| d.gesture as u32),
                rew_bg: d.map_or(0.0, |d| d.reward_bg),
            },
        }
    }
}

/// A scored trial waiting for the limbic system's reaction.
#[derive(Debug, Clone, Copy)]
struct Reaction {
    record: TrialRecord,
    since_ns: u64,
    /// The limbic system's event count when the request was made ...
    events_before: u64,
    /// ... and the tick of the first state past it (the answer's event).
    event_tick: Option<u64>,
    /// The reaction once complete (`Some(None)`: waited too long), kept until the writer has
    /// room: how long the writer takes is no part of the wait for the limbic system.
    done: Option<Option<LimbicRecord>>,
}

impl Reaction {
    /// The reaction, once complete (`Some(None)`: waited too long).
    fn poll(
        &mut self,
        now_ns: u64,
        limbic: Option<&LimbicView>,
        action_tick: Option<u64>,
    ) -> Option<Option<LimbicRecord>> {
        if let Some(l) = limbic {
            if l.events < self.events_before {
                // the limbic daemon restarted: its count starts again
                self.events_before = 0;
            }
            if self.event_tick.is_none() && l.events > self.events_before {
                self.event_tick = Some(l.tick);
            }
            if let (Some(e), Some(a)) = (self.event_tick, action_tick)
                && a >= e
                && l.tick >= a
            {
                return Some(Some(l.snapshot));
            }
        }
        (now_ns.saturating_sub(self.since_ns) >= REACTION_WAIT_MS * 1_000_000).then_some(None)
    }
}

/// The score so far, and the last trial finished.
#[derive(Debug, Clone, Copy, Default)]
struct Score {
    correct: u32,
    incorrect: u32,
    timeouts: u32,
    without_limbic: u32,
    done: u32,
    last_trial: Option<TrialRecord>,
}

/// The emotion's and the chosen gesture's names of a limbic record.
pub fn reaction_names(l: &LimbicRecord) -> (&'static str, &'static str) {
    (
        bica_limbic::emotion::Emotion::from_number(l.emotion).map_or("?", |e| e.name()),
        bica_limbic::equations::Gesture::ALL
            .get(l.gesture as usize)
            .map_or("?", |g| g.name()),
    )
}

/// A session being played.
#[derive(Debug, Clone)]
pub struct Course {
    runner: Runner,
    session: i64,
    games: Vec<i64>,
    percept: Option<PerceptFrame>,
    limbic: Option<LimbicView>,
    action_tick: Option<u64>,
    /// The motor's last `GestureRequest` started and ended, and whether it plays.
    gesture_started: u32,
    gesture_ended: u32,
    robot_busy: bool,
    /// The demonstration asked for has been seen started.
    demo_started: bool,
    /// The request standing: when it was made, and the limbic system's events then.
    asked: Option<(Ask, u64, u64)>,
    /// The tick of the first limbic state past the standing request's event count: watched
    /// from the request on, even while the course waits for the writer, so that an answer
    /// scored late is still paired with the event it made.
    asked_event_tick: Option<u64>,
    reaction: Option<Reaction>,
    /// A record the writer had no room for.
    outbox: Option<Record>,
    score: Score,
    session_trials: u32,
    ended: bool,
}

impl Course {
    /// The session `session` (its games' rows `games`, in the plan's order) played by `runner`;
    /// `recorded` holds the trials already in the history: correct, incorrect and timed out.
    pub fn new(runner: Runner, session: i64, games: Vec<i64>, recorded: [u32; 3]) -> Self {
        let session_trials = runner.plan().trials();
        Self {
            runner,
            session,
            games,
            percept: None,
            limbic: None,
            action_tick: None,
            gesture_started: 0,
            gesture_ended: 0,
            robot_busy: false,
            demo_started: false,
            asked: None,
            asked_event_tick: None,
            reaction: None,
            outbox: None,
            score: Score {
                correct: recorded[0],
                incorrect: recorded[1],
                timeouts: recorded[2],
                ..Score::default()
            },
            session_trials,
            ended: false,
        }
    }

    /// The session's row in the history.
    pub fn session(&self) -> i64 {
        self.session
    }

    /// The session's course.
    pub fn runner(&self) -> &Runner {
        &self.runner
    }

    /// Trials finished: scored and recorded (handed to the writer) with their reaction.
    pub fn trials_done(&self) -> u32 {
        self.score.done
    }

    /// Whether the plan is played to its end and the end recorded (handed to the writer: an
    /// end held back by a full queue is not yet).
    pub fn ended(&self) -> bool {
        self.ended && self.outbox.is_none()
    }

    /// The newest percept.
    pub fn see_percept(&mut self, p: &PerceptFrame) {
        self.percept = Some(*p);
    }

    /// The newest limbic state.
    pub fn see_limbic(&mut self, v: LimbicView) {
        self.limbic = Some(v);
    }

    /// The basal ganglia's newest choice, made at limbic tick `tick`.
    pub fn see_action(&mut self, tick: u64) {
        self.action_tick = Some(tick);
    }

    /// The motor's newest servo states: the last `GestureRequest` numbers started and ended,
    /// and whether a gesture plays.
    pub fn see_motor(&mut self, started: u32, ended: u32, playing: bool) {
        (self.gesture_started, self.gesture_ended, self.robot_busy) = (started, ended, playing);
    }

    /// One tick at `now_ns`.
    pub fn tick<O: Outputs>(&mut self, now_ns: u64, out: &mut O) -> Result<(), O::Error> {
        if let (Some((_, _, before)), Some(l)) = (self.asked.as_mut(), self.limbic.as_ref()) {
            if l.events < *before {
                // the limbic daemon restarted: its count starts again
                *before = 0;
            }
            if self.asked_event_tick.is_none() && l.events > *before {
                self.asked_event_tick = Some(l.tick);
            }
        }
        if let Some(r) = self.outbox.take() {
            self.record(r, out);
        }
        // the reaction is watched for whether or not the writer has room; the trial is handed
        // over once it is complete and the writer has room
        if let Some(mut re) = self.reaction.take() {
            if re.done.is_none() {
                re.done = re.poll(now_ns, self.limbic.as_ref(), self.action_tick);
            }
            match re.done {
                Some(limbic) if self.outbox.is_none() => {
                    self.score.without_limbic += u32::from(limbic.is_none());
                    let record = TrialRecord {
                        limbic,
                        ..re.record
                    };
                    self.score.done += 1;
                    self.score.last_trial = Some(record);
                    self.record(Record::Trial(record), out);
                }
                _ => self.reaction = Some(re),
            }
        }
        if self.reaction.is_none() && self.outbox.is_none() {
            // the demonstration is over when the motor ends its request: played if it was
            // seen started
            let shown = match self.runner.current() {
                Some(a) if self.runner.showing() => {
                    self.demo_started |= self.gesture_started == a.request;
                    (self.gesture_ended == a.request).then_some(self.demo_started)
                }
                _ => None,
            };
            let seen = Seen {
                percept: self.percept.as_ref(),
                shown,
                robot_busy: self.robot_busy,
            };
            let step = self.runner.tick(now_ns, seen);
            self.on_step(step, now_ns, out)?;
        }
        Ok(())
    }

    /// Hands a record to the writer, or keeps it for the next tick.
    fn record<O: Outputs>(&mut self, r: Record, out: &mut O) {
        if let Err(r) = out.record(r) {
            self.outbox = Some(r);
        }
    }

    /// A trial's first words: the game's name when it begins, then what to do.
    fn announce<O: Outputs>(ask: &Ask, now: u64, out: &mut O) -> Result<(), O::Error> {
        if ask.trial == 0 {
            out.say(Say::Game, ask.request, voice::game_intro(ask.game), now)?;
        }
        out.say(
            Say::Prompt,
            ask.request,
            voice::prompt(ask.game, ask.gesture),
            now,
        )
    }

    fn on_step<O: Outputs>(&mut self, step: Step, now: u64, out: &mut O) -> Result<(), O::Error> {
        match step {
            Step::Wait => {}
            Step::Demonstrate(ask) => {
                // the words with the showing; the request follows it
                Self::announce(&ask, now, out)?;
                self.demo_started = false;
                out.demonstrate(&ask, now)?;
            }
            Step::Ask(ask) => {
                if ask.shown.is_none() {
                    Self::announce(&ask, now, out)?;
                }
                let events = self.limbic.map_or(0, |l| l.events);
                self.asked = Some((ask, now, events));
                self.asked_event_tick = None;
                self.record(
                    Record::Asked {
                        session: self.session,
                        request: ask.request,
                    },
                    out,
                );
                out.request(&ask, now)?;
            }
            Step::Scored { ask, scored, .. } => {
                let (requested_ns, events_before, event_tick) = match self.asked.take() {
                    Some((a, at, events)) if a.request == ask.request => {
                        (at, events, self.asked_event_tick.take())
                    }
                    _ => (now, self.limbic.map_or(0, |l| l.events), None),
                };
                let s = &mut self.score;
                let said = match scored {
                    Scored::Correct(_) => {
                        s.correct += 1;
                        Say::Correct
                    }
                    Scored::Incorrect(_) => {
                        s.incorrect += 1;
                        Say::Incorrect
                    }
                    Scored::Timeout => {
                        s.timeouts += 1;
                        Say::Timeout
                    }
                };
                out.say(said, ask.request, voice::feedback(said), now)?;
                let game = self.games.get(ask.game_index).copied().unwrap_or(0);
                self.reaction = Some(Reaction {
                    record: TrialRecord {
                        game,
                        game_index: ask.game_index as u32,
                        ordinal: ask.trial,
                        request: ask.request,
                        asked: ask.gesture,
                        requested_ns,
                        shown: ask.shown,
                        scored,
                        limbic: None,
                    },
                    since_ns: now,
                    events_before,
                    event_tick,
                    done: None,
                });
            }
            Step::Refused(_) => out.refused(),
            Step::Done => {
                if !self.ended {
                    self.ended = true;
                    out.say(Say::Farewell, 0, voice::feedback(Say::Farewell), now)?;
                    self.record(
                        Record::End {
                            session: self.session,
                            abandoned: false,
                            ended_ns: now,
                        },
                        out,
                    );
                }
            }
        }
        Ok(())
    }

    /// Where the trial is.
    pub fn phase(&self) -> Phase {
        if self.reaction.is_some() {
            Phase::Reacting
        } else if self.runner.done() && self.ended() {
            Phase::Done
        } else if self.runner.showing() {
            Phase::Demonstrating
        } else if self.runner.standing().is_some() {
            Phase::Waiting
        } else {
            Phase::Gap
        }
    }

    /// Writes the session's state, the writer having committed `recorded` records with
    /// `backlog` waiting.
    pub fn fill_state(&self, s: &mut ScenarioState, recorded: u64, backlog: u64) {
        let phase = self.phase();
        let (game_index, trial) = self.runner.place();
        let current = self.runner.current();
        let plan = self.runner.plan();
        let game = plan
            .games
            .get(game_index.min(plan.games.len().saturating_sub(1)));
        let request = current.map_or_else(
            || self.reaction.map_or(0, |r| r.record.request),
            |a| a.request,
        );
        let score = self.score;
        let last_game = score
            .last_trial
            .and_then(|t| plan.games.get(t.game_index as usize))
            .map_or(0, |g| g.game.id());
        s.session = self.session as u64;
        s.request = request;
        s.phase = phase as u32;
        s.game = game.map_or(0, |g| g.game.id());
        s.game_index = game_index as u32;
        s.trial = trial;
        s.game_trials = game.map_or(0, |g| g.trials);
        s.role = u32::from(game.is_some_and(|g| g.role == Role::Observer));
        s.asked = current.map_or(bica_shm_types::percept::NONE, |a| a.gesture.id());
        s.correct = score.correct;
        s.incorrect = score.incorrect;
        s.timeouts = score.timeouts;
        s.session_trials = self.session_trials;
        s.recorded = recorded.min(u64::from(u32::MAX)) as u32;
        s.backlog = backlog.min(u64::from(u32::MAX)) as u32;
        s.without_limbic = score.without_limbic;
        s.trials_done = score.done;
        if let Some(t) = score.last_trial {
            s.last_game = last_game;
            s.last_trial = t.ordinal;
            s.last_asked = t.asked.id();
            let (answered, outcome) = match t.scored {
                Scored::Correct(a) => (Some(a), 1),
                Scored::Incorrect(a) => (Some(a), 2),
                Scored::Timeout => (None, 3),
            };
            // the outcome of the trial the other `last_*` fields describe
            s.last_outcome = outcome;
            s.last_made = answered.map_or(bica_shm_types::percept::NONE, |a| a.gesture.id());
            s.last_response_s = answered.map_or(0.0, |a| a.response_s);
            if let Some(l) = &t.limbic {
                let (feeling, reaction) = reaction_names(l);
                s.last_feeling.set(feeling);
                s.last_reaction.set(reaction);
            }
        }
    }

    /// What is left to record when the course stops at `now_ns`: a record the writer had no
    /// room for, a trial scored and still waiting for its reaction or for the writer (kept
    /// with its reaction if that came, without it otherwise), and a
    /// session cut short, closed as abandoned (not left open for a daemon to continue: that
    /// is for a killed one).
    pub fn stop(&mut self, now_ns: u64) -> [Option<Record>; 3] {
        let end = (!self.ended).then(|| {
            self.ended = true;
            Record::End {
                session: self.session,
                abandoned: true,
                ended_ns: now_ns,
            }
        });
        [
            self.outbox.take(),
            self.reaction.take().map(|re| {
                Record::Trial(TrialRecord {
                    limbic: re.done.flatten(),
                    ..re.record
                })
            }),
            end,
        ]
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::plan::Plan;

    const MS: u64 = 1_000_000;

    /// Outputs whose writer takes `room` records, then has no room.
    struct Full {
        room: usize,
        records: Vec<Record>,
    }

    impl Outputs for Full {
        type Error = std::convert::Infallible;
        fn say(&mut self, _: Say, _: u32, _: &'static str, _: u64) -> Result<(), Self::Error> {
            Ok(())
        }
        fn demonstrate(&mut self, _: &Ask, _: u64) -> Result<(), Self::Error> {
            Ok(())
        }
        fn request(&mut self, _: &Ask, _: u64) -> Result<(), Self::Error> {
            Ok(())
        }
        fn record(&mut self, r: Record) -> Result<(), Record> {
            if self.records.len() >= self.room {
                return Err(r);
            }
            self.records.push(r);
            Ok(())
        }
        fn refused(&mut self) {}
    }

    #[test]
    fn a_session_has_not_ended_while_its_end_waits_for_room_in_the_writers_queue() {
        let plan = Plan::embedded()
            .over(
                "test",
                "gap_ms = 0\n[[games]]\ngame = \"stand-up-sit-down\"\ntrials = 1\ntimeout_ms = 1000\n",
            )
            .unwrap();
        let mut c = Course::new(Runner::new(plan, 1, 0), 7, vec![3], [0; 3]);
        // room for the request and the trial, not for the end
        let mut out = Full {
            room: 2,
            records: Vec::new(),
        };
        // the request, no answer, the runner's own time-out, no limbic reaction: the trial
        // scored and recorded, the session over, its end held back
        let mut now = 0;
        for _ in 0..2_000 {
            let Ok(()) = c.tick(now, &mut out);
            now += 10 * MS;
        }
        assert!(c.runner().done(), "the plan is played");
        assert_eq!(out.records.len(), 2);
        assert!(!c.ended(), "ended with its end unwritten");
        assert_ne!(c.phase(), Phase::Done);
        // room again: the end
        out.room = 3;
        let Ok(()) = c.tick(now, &mut out);
        assert!(c.ended());
        assert_eq!(c.phase(), Phase::Done);
        assert!(
            matches!(
                out.records[..],
                [
                    Record::Asked { .. },
                    Record::Trial(_),
                    Record::End {
                        session: 7,
                        abandoned: false,
                        ..
                    }
                ]
            ),
            "{:?}",
            out.records
        );
    }

    /// Outputs whose writer has no room until `open`, remembering what was shown and asked.
    #[derive(Default)]
    struct Slow {
        open: bool,
        records: Vec<Record>,
        shown: Option<u32>,
        asked: Option<Ask>,
    }

    impl Outputs for Slow {
        type Error = std::convert::Infallible;
        fn say(&mut self, _: Say, _: u32, _: &'static str, _: u64) -> Result<(), Self::Error> {
            Ok(())
        }
        fn demonstrate(&mut self, a: &Ask, _: u64) -> Result<(), Self::Error> {
            self.shown = Some(a.request);
            Ok(())
        }
        fn request(&mut self, a: &Ask, _: u64) -> Result<(), Self::Error> {
            self.asked = Some(*a);
            Ok(())
        }
        fn record(&mut self, r: Record) -> Result<(), Record> {
            if !self.open {
                return Err(r);
            }
            self.records.push(r);
            Ok(())
        }
        fn refused(&mut self) {}
    }

    /// Found under load: a writer slower than the session (its queue full) made an answered
    /// trial's reaction time out, and the trial was recorded without it.
    #[test]
    fn a_reaction_that_comes_while_the_writer_has_no_room_is_kept() {
        let plan = Plan::embedded()
            .over(
                "test",
                "gap_ms = 0\n[[games]]\ngame = \"just-imitate\"\ntrials = 1\ntimeout_ms = 10000\n",
            )
            .unwrap();
        let mut c = Course::new(Runner::new(plan, 1, 0), 7, vec![3], [0; 3]);
        let mut out = Slow::default();
        let snapshot = LimbicRecord {
            arousal: 0.7,
            valence: 0.6,
            emotion: 1,
            rew_am: 1.0,
            performance: 0.5,
            epi_resp: 0.2,
            cost_j: 0.1,
            bg_state: 1,
            action_set: 2,
            gesture: 3,
            rew_bg: 0.4,
        };
        let (mut now, mut tick) = (0u64, 0u64);
        let mut percept: PerceptFrame = bytemuck::Zeroable::zeroed();
        let mut events = 0;
        let mut answered_at = None;
        // the writer stays full for 20 s of session, four times the reaction's wait
        for _ in 0..3_000 {
            now += 10 * MS;
            tick += 10;
            out.open = now >= 20_000 * MS;
            if let Some(r) = out.shown.take() {
                c.see_motor(r, r, false);
            }
            if let Some(a) = out.asked.take() {
                percept.answer = 1;
                percept.answer_request = a.request;
                percept.answer_asked = a.gesture.id();
                percept.answer_gesture = a.gesture.id();
                percept.response_time_s = 1.0;
                events = 1;
                answered_at = Some(tick);
            }
            c.see_percept(&percept);
            c.see_limbic(LimbicView {
                tick,
                events,
                snapshot,
            });
            if let Some(at) = answered_at
                && tick >= at + 100
            {
                c.see_action(at + 100);
            }
            let Ok(()) = c.tick(now, &mut out);
            if c.ended() {
                break;
            }
        }
        assert!(c.ended(), "{:?}", out.records);
        let trials: Vec<_> = out
            .records
            .iter()
            .filter_map(|r| match r {
                Record::Trial(t) => Some(*t),
                _ => None,
            })
            .collect();
        assert_eq!(trials.len(), 1, "{:?}", out.records);
        assert_eq!(trials[0].limbic, Some(snapshot), "{:?}", trials[0]);
    }
}
