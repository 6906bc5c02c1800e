//! The `bica-scenario` daemon's task: the session's [`Course`] on a periodic loop (Appendix A),
//! its inputs read from shared memory and its outputs sent out.
//!
//! Each tick, without blocking or allocating:
//! 1. the newest percept, limbic state, action selection and servo states are read;
//! 2. the course takes its tick (the reaction, the record, the runner's next step:
//!    [`crate::course`]): a demonstration is asked of the motor daemon (a `GestureRequest`),
//!    a request of the child (a `TaskRequest`), the robot's words spoken (an `Utterance` and
//!    the voice), a trial handed to the history's writer thread ([`crate::record`]);
//! 3. the `ScenarioState` frame says where the session is.
//!
//! (The feedback gesture starts within a motor tick of the basal ganglia's choice; a plan's gap
//! of a few hundred milliseconds leaves it time to show as playing, which the next trial waits
//! for.)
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
use bica_shm_types::scenario::Say;
use bica_shm_types::task::Requester;
use bica_shm_types::{
    ActionSelection, GestureRequest, LimbicState, PerceptFrame, ScenarioState, ServoStates,
    TaskRequest, Utterance,
};
use clap::Parser;

use crate::course::{Course, LimbicView, Outputs};
use crate::plan::Plan;
use crate::record::{Record, Recorder};
use crate::resume::{self, OnOpen, Opened};
use crate::session::{Ask, Runner};
use crate::voice::{self, Out, Speech, Voice};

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

/// Where the course's outputs go: iceoryx2, the voice and the history's writer.
struct Wires {
    session: i64,
    recorder: Recorder,
    tasks: FramePublisher<TaskRequest>,
    shows: FramePublisher<GestureRequest>,
    speech: FramePublisher<Utterance>,
    voice: Voice,
    /// Utterances so far (the last one's number).
    utterances: u32,
}

impl Outputs for Wires {
    type Error = anyhow::Error;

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

    fn demonstrate(&mut self, ask: &Ask, now: u64) -> anyhow::Result<()> {
        self.shows.publish(now, |g| {
            g.request = ask.request;
            g.gesture = ask.gesture.id();
            g.requester = Requester::Scenario.id();
        })?;
        Ok(())
    }

    fn request(&mut self, ask: &Ask, now: u64) -> anyhow::Result<()> {
        self.tasks.publish(now, |t| {
            *t = TaskRequest::none();
            t.requested_ns = now;
            t.request = ask.request;
            t.game = ask.game.id();
            t.gesture = ask.gesture.id();
            t.asker = ask.asker.id();
            t.timeout_ms = ask.timeout_ms;
        })?;
        Ok(())
    }

    fn record(&mut self, r: Record) -> Result<(), Record> {
        self.recorder.push(r)
    }

    fn refused(&mut self) {
        faults().refused_input(
            "a percept's answer to the standing request that names another asked gesture, \
             an unknown gesture, or a response time or error out of range",
        );
    }
}

/// The scenario daemon's task.
pub struct Scenario {
    course: Course,
    wires: Wires,
    percepts: FrameSubscriber<PerceptFrame>,
    limbic: FrameSubscriber<LimbicState>,
    actions: FrameSubscriber<ActionSelection>,
    servos: FrameSubscriber<ServoStates>,
    states: FramePublisher<ScenarioState>,
}

impl Scenario {
    /// Reads the newest of every input.
    fn read(&mut self) -> anyhow::Result<()> {
        if let Some(p) = self.percepts.latest()? {
            self.course.see_percept(p.payload());
        }
        if let Some(l) = self.limbic.latest()? {
            self.course.see_limbic(LimbicView::of(l.payload()));
        }
        if let Some(a) = self.actions.latest()? {
            self.course.see_action(a.payload().tick);
        }
        if let Some(s) = self.servos.latest()? {
            let s = s.payload();
            self.course
                .see_motor(s.gesture_started, s.gesture_ended, s.playing != 0);
        }
        Ok(())
    }
}

impl Task for Scenario {
    fn tick(&mut self, tick: &Tick) -> anyhow::Result<()> {
        let now = now_ns();
        self.read()?;
        self.course.tick(now, &mut self.wires)?;
        let (recorded, backlog) = (
            self.wires.recorder.recorded(),
            self.wires.recorder.backlog(),
        );
        let course = &self.course;
        self.states
            .publish(tick.woke_ns, |s| course.fill_state(s, recorded, backlog))?;
        Ok(())
    }
}

impl Drop for Scenario {
    fn drop(&mut self) {
        // stopped (SIGTERM, SIGINT): what is finished is kept, a trial waiting for its
        // reaction without it, and a session cut short is abandoned
        let session = self.course.session();
        for r in self.course.stop(now_ns()).into_iter().flatten() {
            if self.wires.recorder.push(r).is_err() {
                tracing::warn!(
                    session,
                    "the history's queue is full at shutdown: a record is lost ({r:?})"
                );
            }
        }
        self.wires.recorder.finish();
        self.wires.voice.finish();
        tracing::info!(
            session,
            recorded = self.wires.recorder.recorded(),
            failures = self.wires.recorder.failures(),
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
    let espeak = match options.voice {
        Speech::Log => None,
        Speech::Auto => voice::find_espeak(),
        Speech::Espeak => Some(voice::find_espeak().context(
            "--voice espeak: espeak-ng is not on the PATH (install it, or use --voice log)",
        )?),
    };
    let out = match (espeak, options.voice_wav) {
        (Some(e), Some(dir)) => {
            bica_os::fs::private_output_dir(&dir)
                .with_context(|| format!("--voice-wav {}", dir.display()))?;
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
    let runner = Runner::resume(plan, place.0, place.1, first_request, now);
    Ok(Scenario {
        course: Course::new(
            runner,
            session,
            games,
            [recorded[1], recorded[2], recorded[3]],
        ),
        wires: Wires {
            session,
            recorder: Recorder::start(history).context("starting the history's writer")?,
            tasks: ipc.publisher(config.stream("task_request")?)?,
            shows: ipc.publisher(config.stream("gesture_request")?)?,
            speech: ipc.publisher(config.stream("speech")?)?,
            voice: Voice::start(out).context("starting the voice")?,
            utterances: 0,
        },
        percepts: ipc.subscriber(config.stream("percept")?)?,
        limbic: ipc.subscriber(config.stream("limbic_state")?)?,
        actions: ipc.subscriber(config.stream("action_selection")?)?,
        servos: ipc.subscriber(config.stream("servo_states")?)?,
        states: ipc.publisher(config.stream("scenario_state")?)?,
    })
}
