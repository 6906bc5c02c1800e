//! The `bica-scenario` daemon's task: the session's course on a periodic loop (Appendix A).
//!
//! Each tick, without blocking or allocating:
//! 1. the newest percept, limbic state, action selection and servo states are read;
//! 2. a finished trial waiting for the limbic system's reaction takes it: the state frame
//!    after the event its answer made and the basal ganglia's choice that followed
//!    ([`REACTION_WAIT_MS`] at most; then it is recorded without one, and counted);
//! 3. the trial goes to the history's writer thread ([`crate::record`]);
//! 4. the [`Runner`] moves on: a demonstration is asked of the motor daemon (a
//!    `GestureRequest`), a request of the child (a `TaskRequest`), an answer scored;
//! 5. the `ScenarioState` frame says where the session is.
//!
//! The next trial waits for the last one's reaction and record, and for the robot to finish
//! the feedback gesture it plays (at most [`crate::session::ROBOT_WAIT_MS`]): the gap is at
//! least the plan's, longer when the limbic system, the robot or the disk is slow. (The
//! feedback starts within a motor tick of the basal ganglia's choice; a plan's gap of a few
//! hundred milliseconds leaves it time to show as playing.)
//!
//! Daemon options go after `--` (`daemons.scenario.args`): `--session FILE` (a session plan
//! over the embedded default), `--history FILE` (default `$XDG_STATE_HOME/bica/history.db`),
//! `--open-session continue|close` (what to do with a session a killed daemon left open),
//! `--voice auto|espeak|log` (how the robot speaks: [`crate::voice`]).

use std::path::PathBuf;

use anyhow::Context;
use bica_history::History;
use bica_runtime::clock::now_ns;
use bica_runtime::faults::faults;
use bica_runtime::{FramePublisher, FrameSubscriber, Setup, Task, Tick};
use bica_shm_types::scenario::Phase;
use bica_shm_types::scenario::Say;
use bica_shm_types::task::Requester;
use bica_shm_types::{
    ActionSelection, GestureRequest, LimbicState, PerceptFrame, ScenarioState, ServoStates,
    TaskRequest, Utterance,
};
use clap::Parser;

use crate::plan::{Plan, Role};
use crate::record::{LimbicRecord, Record, Recorder, TrialRecord};
use crate::resume::{self, OnOpen, Opened};
use crate::session::{Ask, Runner, Seen, Step};
use crate::trial::Scored;
use crate::voice::{self, Out, Speech, Voice};

/// How long a scored trial waits for the limbic system's reaction (its event and the basal
/// ganglia's choice after it) before it is recorded without it.
pub const REACTION_WAIT_MS: u64 = 5_000;

/// The daemon's own options.
#[derive(Debug, Parser)]
#[command(
    no_binary_name = true,
    about = "bica-scenario's options (after `--`, or `daemons.scenario.args`)"
)]
pub struct Options {
    /// The session plan (TOML), read over the embedded default.
    #[arg(long, value_name = "FILE")]
    pub session: Option<PathBuf>,
    /// The interaction history (SQLite).
    #[arg(long, value_name = "FILE")]
    pub history: Option<PathBuf>,
    /// What to do with a session a killed daemon left open.
    #[arg(long, value_enum, default_value_t = OnOpen::Continue)]
    pub open_session: OnOpen,
    /// How the robot speaks its prompts and feedback.
    #[arg(long, value_enum, default_value_t = Speech::Auto)]
    pub voice: Speech,
    /// Speak into a WAV file per utterance in this directory (made private to you) instead of
    /// to the speakers: a recording of the session. Needs espeak-ng.
    #[arg(long, value_name = "DIR")]
    pub voice_wav: Option<PathBuf>,
}

/// The default history: `$XDG_STATE_HOME/bica/history.db`, else under `~/.local/state`.
pub fn default_history_path() -> PathBuf {
    bica_runtime::paths::state_dir().join("history.db")
}

/// What the latest limbic state says, as the reaction needs it.
#[derive(Debug, Clone, Copy)]
struct LimbicView {
    tick: u64,
    events: u64,
    snapshot: LimbicRecord,
}

impl LimbicView {
    fn of(s: &LimbicState) -> Self {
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
}

/// A scored trial waiting for the limbic system's reaction.
#[derive(Debug, Clone, Copy)]
struct Reaction {
    record: TrialRecord,
    since_ns: u64,
    /// The limbic system's event count when the request was made ...
    events_before: u64,
    /// ... and the tick of the first state frame past it (the answer's event).
    event_tick: Option<u64>,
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
fn reaction_names(l: &LimbicRecord) -> (&'static str, &'static str) {
    (
        bica_limbic::emotion::Emotion::from_number(l.emotion).map_or("?", |e| e.name()),
        bica_limbic::equations::Gesture::ALL
            .get(l.gesture as usize)
            .map_or("?", |g| g.name()),
    )
}

/// The scenario daemon's task.
pub struct Scenario {
    runner: Runner,
    recorder: Recorder,
    session: i64,
    games: Vec<i64>,
    percepts: FrameSubscriber<PerceptFrame>,
    limbic: FrameSubscriber<LimbicState>,
    actions: FrameSubscriber<ActionSelection>,
    servos: FrameSubscriber<ServoStates>,
    tasks: FramePublisher<TaskRequest>,
    shows: FramePublisher<GestureRequest>,
    states: FramePublisher<ScenarioState>,
    speech: FramePublisher<Utterance>,
    voice: Voice,
    /// Utterances so far (the last one's number).
    utterances: u32,
    percept: Option<PerceptFrame>,
    limbic_view: Option<LimbicView>,
    action_tick: Option<u64>,
    /// The motor daemon's last `GestureRequest` started and ended, and whether it plays.
    gesture_started: u32,
    gesture_ended: u32,
    robot_busy: bool,
    /// The demonstration asked for has been seen started.
    demo_started: bool,
    /// The request standing: when it was made, and the limbic system's events then.
    asked: Option<(Ask, u64, u64)>,
    reaction: Option<Reaction>,
    /// A record the writer's queue had no room for.
    outbox: Option<Record>,
    score: Score,
    session_trials: u32,
    ended: bool,
}

impl Scenario {
    /// Reads the newest of every input.
    fn read(&mut self) -> anyhow::Result<()> {
        if let Some(p) = self.percepts.latest()? {
            self.percept = Some(*p.payload());
        }
        if let Some(l) = self.limbic.latest()? {
            self.limbic_view = Some(LimbicView::of(l.payload()));
        }
        if let Some(a) = self.actions.latest()? {
            self.action_tick = Some(a.payload().tick);
        }
        if let Some(s) = self.servos.latest()? {
            let s = s.payload();
            (self.gesture_started, self.gesture_ended) = (s.gesture_started, s.gesture_ended);
            self.robot_busy = s.playing != 0;
        }
        Ok(())
    }

    /// Says `text`: an `Utterance` frame for whoever listens, and the voice speaks it.
    fn say(&mut self, kind: Say, request: u32, text: &'static str, now: u64) -> anyhow::Result<()> {
        self.utterances += 1;
        let number = self.utterances;
        self.speech.publish(now, |u| {
            u.number = number;
            u.kind = kind as u32;
            u.request = request;
            u.text.set(text);
        })?;
        self.voice.say(self.session, request, kind, text);
        Ok(())
    }

    /// A trial's first words: the game's name when it begins, then what to do.
    fn announce(&mut self, ask: &Ask, now: u64) -> anyhow::Result<()> {
        if ask.trial == 0 {
            self.say(Say::Game, ask.request, voice::game_intro(ask.game), now)?;
        }
        self.say(
            Say::Prompt,
            ask.request,
            voice::prompt(ask.game, ask.gesture),
            now,
        )
    }

    /// Hands a record to the writer, or keeps it for the next tick.
    fn record(&mut self, r: Record) {
        if let Err(r) = self.recorder.push(r) {
            self.outbox = Some(r);
        }
    }

    fn on_step(&mut self, step: Step, now: u64) -> anyhow::Result<()> {
        match step {
            Step::Wait => {}
            Step::Demonstrate(ask) => {
                // the words with the showing; the request follows it
                self.announce(&ask, now)?;
                self.demo_started = false;
                self.shows.publish(now, |g| {
                    g.request = ask.request;
                    g.gesture = ask.gesture.id();
                    g.requester = Requester::Scenario.id();
                })?;
            }
            Step::Ask(ask) => {
                if ask.shown.is_none() {
                    self.announce(&ask, now)?;
                }
                let events = self.limbic_view.map_or(0, |l| l.events);
                self.asked = Some((ask, now, events));
                self.record(Record::Asked {
                    session: self.session,
                    request: ask.request,
                });
                self.tasks.publish(now, |t| {
                    *t = TaskRequest::none();
                    t.requested_ns = now;
                    t.request = ask.request;
                    t.game = ask.game.id();
                    t.gesture = ask.gesture.id();
                    t.asker = ask.asker.id();
                    t.timeout_ms = ask.timeout_ms;
                })?;
            }
            Step::Scored { ask, scored, .. } => {
                let (requested_ns, events_before) = match self.asked.take() {
                    Some((a, at, events)) if a.request == ask.request => (at, events),
                    _ => (now, self.limbic_view.map_or(0, |l| l.events)),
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
                self.say(said, ask.request, voice::feedback(said), now)?;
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
                    event_tick: None,
                });
            }
            Step::Refused(_) => faults().refused_input(
                "a percept's answer to the standing request that names another asked gesture, \
                 an unknown gesture, or a response time or error out of range",
            ),
            Step::Done => {
                if !self.ended {
                    self.ended = true;
                    self.say(Say::Farewell, 0, voice::feedback(Say::Farewell), now)?;
                    self.record(Record::End {
                        session: self.session,
                        abandoned: false,
                        ended_ns: now,
                    });
                }
            }
        }
        Ok(())
    }

    fn phase(&self) -> Phase {
        if self.reaction.is_some() {
            Phase::Reacting
        } else if self.runner.done() && self.ended {
            Phase::Done
        } else if self.runner.showing() {
            Phase::Demonstrating
        } else if self.runner.standing().is_some() {
            Phase::Waiting
        } else {
            Phase::Gap
        }
    }

    fn publish_state(&mut self, now: u64) -> anyhow::Result<()> {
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
        let (score, session, trials) = (self.score, self.session, self.session_trials);
        let last_game = score
            .last_trial
            .and_then(|t| plan.games.get(t.game_index as usize))
            .map_or(0, |g| g.game.id());
        let (recorded, backlog) = (self.recorder.recorded(), self.recorder.backlog());
        self.states.publish(now, |s| {
            s.session = session as u64;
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
            s.session_trials = trials;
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
        })?;
        Ok(())
    }
}

impl Task for Scenario {
    fn tick(&mut self, tick: &Tick) -> anyhow::Result<()> {
        let now = now_ns();
        self.read()?;
        if let Some(r) = self.outbox.take() {
            self.record(r);
        }
        // a trial waits for its reaction only while the writer has room for it
        if self.outbox.is_none()
            && let Some(mut re) = self.reaction.take()
        {
            match re.poll(now, self.limbic_view.as_ref(), self.action_tick) {
                None => self.reaction = Some(re),
                Some(limbic) => {
                    self.score.without_limbic += u32::from(limbic.is_none());
                    let record = TrialRecord {
                        limbic,
                        ..re.record
                    };
                    self.score.done += 1;
                    self.score.last_trial = Some(record);
                    self.record(Record::Trial(record));
                }
            }
        }
        if self.reaction.is_none() && self.outbox.is_none() {
            // the demonstration is over when the motor daemon ends its request: played if it
            // was seen started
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
            let step = self.runner.tick(now, seen);
            self.on_step(step, now)?;
        }
        self.publish_state(tick.woke_ns)
    }
}

impl Drop for Scenario {
    fn drop(&mut self) {
        // stopped (SIGTERM, SIGINT): what is finished is kept; a session cut short is
        // abandoned, not left open for a daemon to continue (that is for a killed one)
        // a trial scored and still waiting for its reaction is kept, without the snapshot
        let pending = [
            self.outbox.take(),
            self.reaction.take().map(|re| Record::Trial(re.record)),
        ];
        for r in pending.into_iter().flatten() {
            if self.recorder.push(r).is_err() {
                tracing::warn!(
                    session = self.session,
                    "the history's queue is full at shutdown: a trial is not recorded"
                );
            }
        }
        if !self.ended {
            let end = Record::End {
                session: self.session,
                abandoned: true,
                ended_ns: now_ns(),
            };
            if self.recorder.push(end).is_err() {
                tracing::warn!(
                    session = self.session,
                    "the history's queue is full at shutdown: the session stays open"
                );
            }
        }
        self.recorder.finish();
        self.voice.finish();
        tracing::info!(
            session = self.session,
            recorded = self.recorder.recorded(),
            failures = self.recorder.failures(),
            "scenario stopped"
        );
    }
}

/// Builds the task from the daemon's setup (on the loop thread, before the loop).
pub fn build(setup: &Setup) -> anyhow::Result<Scenario> {
    let options = Options::try_parse_from(setup.args)
        .map_err(|e| anyhow::anyhow!("daemons.{}.args: {e}", setup.name))?;
    let plan = match &options.session {
        Some(p) => Plan::from_file(p)?,
        None => Plan::embedded(),
    };
    let path = options.history.unwrap_or_else(default_history_path);
    let mut history = History::open(&path)?;
    let ipc = setup.ipc;
    let config = setup.config;
    // the last request on the stream (history 1), so the first of this run is above it
    let mut last_requests: FrameSubscriber<TaskRequest> =
        ipc.subscriber(config.stream("task_request")?)?;
    let last_seen = last_requests.latest()?.map_or(0, |r| r.payload().request);
    drop(last_requests);
    let now = now_ns();
    let Opened {
        session,
        games,
        plan,
        place,
        first_request,
        continued,
        recorded,
        abandoned,
    } = resume::open(&mut history, &plan, options.open_session, last_seen, now)
        .with_context(|| format!("opening a session in {}", path.display()))?;
    for id in &abandoned {
        tracing::warn!(session = id, "a session left open was closed as abandoned");
    }
    if continued {
        tracing::info!(
            session,
            game = place.0,
            trial = place.1,
            recorded = recorded[0],
            "continuing the session a stopped daemon left open"
        );
    } else {
        tracing::info!(
            session,
            participant = %plan.participant,
            trials = plan.trials(),
            history = %path.display(),
            "session begun"
        );
    }
    let session_trials = plan.trials();
    let espeak = match options.voice {
        Speech::Log => None,
        Speech::Auto => voice::find_espeak(),
        Speech::Espeak => Some(voice::find_espeak().context(
            "--voice espeak: espeak-ng is not on the PATH (install it, or use --voice log)",
        )?),
    };
    let out = match (espeak, options.voice_wav) {
        (Some(e), Some(dir)) => {
            voice::private_dir(&dir).with_context(|| format!("--voice-wav {}", dir.display()))?;
            Out::Wav(e, dir)
        }
        (None, Some(dir)) => anyhow::bail!(
            "--voice-wav {}: needs espeak-ng (not on the PATH, or --voice log)",
            dir.display()
        ),
        (Some(e), None) => Out::Speakers(e),
        (None, None) => Out::Log,
    };
    match &out {
        Out::Log => tracing::info!("no espeak-ng: the robot's words are logged"),
        Out::Speakers(e) => tracing::info!(espeak = %e.display(), "the robot speaks"),
        Out::Wav(_, d) => tracing::info!(dir = %d.display(), "the robot speaks into WAV files"),
    }
    Ok(Scenario {
        runner: Runner::resume(plan, place.0, place.1, first_request, now),
        recorder: Recorder::start(history).context("starting the history's writer")?,
        session,
        games,
        percepts: ipc.subscriber(config.stream("percept")?)?,
        limbic: ipc.subscriber(config.stream("limbic_state")?)?,
        actions: ipc.subscriber(config.stream("action_selection")?)?,
        servos: ipc.subscriber(config.stream("servo_states")?)?,
        tasks: ipc.publisher(config.stream("task_request")?)?,
        shows: ipc.publisher(config.stream("gesture_request")?)?,
        states: ipc.publisher(config.stream("scenario_state")?)?,
        speech: ipc.publisher(config.stream("speech")?)?,
        voice: Voice::start(out).context("starting the voice")?,
        utterances: 0,
        percept: None,
        limbic_view: None,
        action_tick: None,
        gesture_started: 0,
        gesture_ended: 0,
        robot_busy: false,
        demo_started: false,
        asked: None,
        reaction: None,
        outbox: None,
        score: Score {
            correct: recorded[1],
            incorrect: recorded[2],
            timeouts: recorded[3],
            ..Score::default()
        },
        session_trials,
        ended: false,
    })
}
