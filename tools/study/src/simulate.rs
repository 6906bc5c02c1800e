//! One session in simulated time, in this process: the world's child in the default scene,
//! bica's perception pipeline on every frame the world renders, the limbic system on its 1 ms
//! tick, the scenario's [`Course`] on its 10 ms tick (the daemons' own periods), and the robot's
//! timing ([`crate::robot`]). Nothing waits for a clock: a simulated second takes what its 30
//! frames, 1000 limbic ticks and 100 scenario ticks cost.
//!
//! The frames are captured at the Kinect's 30 Hz on the world's clock, which is also the clock
//! the requests are stamped with. Each percept reaches the limbic system in the tick its frame
//! was captured in, and the scenario at its next tick: the daemons' order, without their
//! transport delays (a millisecond or two on the host).

use bica_limbic::system::{Event, LimbicParams, LimbicSystem};
use bica_perception::gestures::model::PeopleModels;
use bica_perception::percept::{self, Answering, HOLD_FRAMES, PERFORMANCE_WINDOW};
use bica_perception::pipeline::Pipeline;
use bica_perception::temporal::models::Models;
use bica_perception_lab::play;
use bica_scenario::course::{Course, LimbicView, Outputs};
use bica_scenario::record::{Record, TrialRecord};
use bica_scenario::session::{
    Ask, DEMONSTRATION_WAIT_MS, NO_ANSWER_GRACE_MS, ROBOT_WAIT_MS, Runner,
};
use bica_shm_types::scenario::Say;
use bica_shm_types::{KinectFrame, PerceptFrame, TaskRequest, WorldTruth, kinect};
use bica_world::world::{CameraSide, PhysicsSide};

use crate::cohort::SessionSpec;
use crate::robot::Robot;
use crate::truth::{TrueAnswer, TruthWatch};

/// The scenario's tick (ms), as the daemon's.
pub const SCENARIO_TICK_MS: u64 = 10;
/// How long the robot's body settles in the physics before the session (s).
const SETTLE_S: f64 = 1.0;

/// Why a session could not be played.
#[derive(Debug, thiserror::Error)]
pub enum SimulateError {
    /// The world would not build.
    #[error("{participant}: the world: {why}")]
    World {
        /// Who.
        participant: String,
        /// What went wrong.
        why: String,
    },
    /// The limbic system would not build.
    #[error("the limbic system: {0}")]
    Limbic(String),
    /// The session never ended (a bug: every phase is bounded).
    #[error("{participant}: the session did not end in {seconds} s of simulated time")]
    Unended {
        /// Who.
        participant: String,
        /// The bound.
        seconds: u64,
    },
}

/// What a session played.
#[derive(Debug, Clone)]
pub struct Played {
    /// The session.
    pub spec: SessionSpec,
    /// Its records in order, as the daemon would hand them to the writer: session 0, and each
    /// trial's game given by its place in the plan (the history's rows are given on writing).
    pub records: Vec<Record>,
    /// What the child really did, per trial in order.
    pub truth: Vec<TrueAnswer>,
    /// Frames rendered and seen.
    pub frames: u64,
    /// Simulated time (ns).
    pub sim_ns: u64,
    /// Percept answers the scenario refused.
    pub refused: u32,
    /// Robot requests dropped after waiting too long.
    pub robot_dropped: u32,
}

impl Played {
    /// The trials with their truth.
    pub fn trials(&self) -> impl Iterator<Item = (&TrialRecord, &TrueAnswer)> {
        self.records
            .iter()
            .filter_map(|r| match r {
                Record::Trial(t) => Some(t),
                _ => None,
            })
            .zip(&self.truth)
    }
}

/// The course's outputs, kept in the process.
struct Kept {
    records: Vec<Record>,
    request: TaskRequest,
    robot: Robot,
    refused: u32,
}

impl Outputs for Kept {
    type Error = std::convert::Infallible;

    fn say(&mut self, _: Say, _: u32, _: &'static str, _: u64) -> Result<(), Self::Error> {
        // nobody in the simulated room reacts to words (the world's people answer requests)
        Ok(())
    }

    fn demonstrate(&mut self, ask: &Ask, now_ns: u64) -> Result<(), Self::Error> {
        self.robot.demonstrate(ask.request, ask.gesture, now_ns);
        Ok(())
    }

    fn request(&mut self, ask: &Ask, now_ns: u64) -> Result<(), Self::Error> {
        self.request = TaskRequest {
            requested_ns: now_ns,
            request: ask.request,
            game: ask.game.id(),
            gesture: ask.gesture.id(),
            asker: ask.asker.id(),
            timeout_ms: ask.timeout_ms,
            ..TaskRequest::none()
        };
        Ok(())
    }

    fn record(&mut self, r: Record) -> Result<(), Record> {
        self.records.push(r);
        Ok(())
    }

    fn refused(&mut self) {
        self.refused += 1;
    }
}

/// The longest a session of `spec` can take (s): every trial at its longest bounded wait.
fn bound_s(spec: &SessionSpec) -> u64 {
    let per_trial_ms = u64::from(ROBOT_WAIT_MS + DEMONSTRATION_WAIT_MS + NO_ANSWER_GRACE_MS)
        + bica_scenario::course::REACTION_WAIT_MS
        + u64::from(spec.plan.gap_ms)
        + spec
            .plan
            .games
            .iter()
            .map(|g| u64::from(g.timeout_ms))
            .max()
            .unwrap_or(0);
    10 + u64::from(spec.plan.trials()) * per_trial_ms / 1000
}

/// Plays `spec` with these networks and limbic parameters; `stop` is polled each simulated
/// second (a study stopped by its user).
pub fn simulate(
    spec: &SessionSpec,
    models: &Models,
    people: &PeopleModels,
    params: &LimbicParams,
    stop: &dyn Fn() -> bool,
) -> Result<Played, SimulateError> {
    let world_error = |why: String| SimulateError::World {
        participant: spec.child.participant.clone(),
        why,
    };
    let scene = play::scene(spec.child.seed, spec.child.profile())
        .map_err(|e| world_error(e.to_string()))?;
    // the robot stands still: its body settles once, and the camera sees it from there
    let mut physics = PhysicsSide::new(&scene).map_err(|e| world_error(e.to_string()))?;
    physics.hold(&bica_world::world::start_positions(&scene.robot.start_pose));
    while physics.body().sim_time_s() < SETTLE_S {
        physics.step();
    }
    let body = physics.view();
    let mut camera = CameraSide::new(scene).map_err(|e| world_error(e.to_string()))?;
    // the person's stages read the depth, the labels' skeletons and nothing of the colour
    camera.set_colour(false);
    let mut frame: Box<KinectFrame> = bytemuck::zeroed_box();
    let mut truth: Box<WorldTruth> = bytemuck::zeroed_box();
    let mut pipeline = Pipeline::new(models.clone(), people.clone());
    let mut answering = Answering::new(HOLD_FRAMES, PERFORMANCE_WINDOW);
    let mut percept: Box<PerceptFrame> = bytemuck::zeroed_box();
    let mut limbic =
        LimbicSystem::new(params.clone()).map_err(|e| SimulateError::Limbic(e.to_string()))?;
    let mut watch = TruthWatch::new();
    let runner = Runner::new(spec.plan.clone(), 1, 0);
    let games = (0..spec.plan.games.len() as i64).collect();
    let mut course = Course::new(runner, 0, games, [0; 3]);
    let mut out = Kept {
        records: Vec::with_capacity(2 * spec.plan.trials() as usize + 1),
        request: TaskRequest::none(),
        robot: Robot::new(),
        refused: 0,
    };
    let (mut frames, mut last_answer, mut new_percept) = (0u64, 0u32, false);
    let limit_ms = bound_s(spec) * 1000;
    let mut ms = 0u64;
    while !course.ended() {
        if ms >= limit_ms {
            return Err(SimulateError::Unended {
                participant: spec.child.participant.clone(),
                seconds: limit_ms / 1000,
            });
        }
        if ms.is_multiple_of(1000) && stop() {
            break;
        }
        let now = ms * 1_000_000;
        if now >= frames * kinect::FRAME_PERIOD_NS {
            let at = frames * kinect::FRAME_PERIOD_NS;
            camera.capture(
                at as f64 / 1e9,
                0,
                &body,
                Some(&out.request),
                &mut frame,
                &mut truth,
            );
            frame.header.seq = frames;
            frame.header.captured_ns = at;
            watch.observe(&truth, &out.request);
            if let Ok(sight) = pipeline.see_person(&frame) {
                answering.observe(at, &out.request, &sight);
                percept::fill(&mut percept, frames, &sight, &answering);
                new_percept = true;
            }
            frames += 1;
        }
        if new_percept {
            // the limbic daemon takes a new answer number as an event
            new_percept = false;
            if percept.answer != 0 && percept.answer != last_answer {
                last_answer = percept.answer;
                limbic.perceive(&Event {
                    response_time_s: percept.response_time_s,
                    gesture_error: percept.gesture_error,
                    correct: percept.tf_event == 1,
                });
            }
        }
        let t = limbic.step(1.0);
        if t.decided_now
            && let Some(d) = t.decision
        {
            course.see_action(t.tick);
            out.robot.feedback(d.gesture as u32, now);
        }
        out.robot.tick(now);
        if ms.is_multiple_of(SCENARIO_TICK_MS) {
            course.see_percept(&percept);
            course.see_limbic(LimbicView::of_tick(&t, limbic.events().0));
            let (started, ended, playing) = out.robot.states();
            course.see_motor(started, ended, playing);
            let Ok(()) = course.tick(now, &mut out);
        }
        ms += 1;
    }
    let trials: Vec<u32> = out
        .records
        .iter()
        .filter_map(|r| match r {
            Record::Trial(t) => Some(t.request),
            _ => None,
        })
        .collect();
    Ok(Played {
        spec: spec.clone(),
        truth: trials.iter().map(|&r| watch.of(r)).collect(),
        records: out.records,
        frames,
        sim_ns: ms * 1_000_000,
        refused: out.refused,
        robot_dropped: out.robot.dropped(),
    })
}
