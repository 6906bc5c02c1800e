//! `bica-fixture`: a test stand-in for the daemons later issues build (perception, limbic).
//!
//! A periodic daemon that reads the newest Kinect frame each tick and watches the Kinect stream
//! for silence, on the real runtime. Daemon arguments (after `--`):
//! - `--exit-after-ms N`: end with an error after N ms (to exhaust a restart budget).
//! - `--percepts`: stand in for perception instead: publish a percept every tick, with a new
//!   answer (fast, accurate and correct: 0.5 s, error 2) every `--answer-every-ms N` (500).
//! - `--requests GAME:GESTURE,GESTURE,...`: stand in for the scenario manager instead: ask the
//!   gestures in turn (cycling) as `TaskRequest`s of that game, each with a time-out of
//!   `--timeout-ms N` (8000); the next is asked `--gap-ms N` (1500) after perception's percept
//!   carries the answer, or after the time-out and the gap when none comes.

#![forbid(unsafe_code)]

use std::process::ExitCode;

use anyhow::{Context, bail};

use bica_runtime::clock::now_ns;
use bica_runtime::{DaemonSpec, FramePublisher, FrameSubscriber, Task, Tick};
use bica_shm_types::task::{Asker, Game, Gesture};
use bica_shm_types::{KinectFrame, PerceptFrame, TaskRequest};

enum Mode {
    /// Reads Kinect frames.
    Watch(FrameSubscriber<KinectFrame>),
    /// Publishes percepts with a new answer every `every_ns`.
    Percepts {
        frames: Box<FramePublisher<PerceptFrame>>,
        every_ns: u64,
        next_ns: u64,
        answer: u32,
    },
    /// Asks `gestures` of `game` in turn.
    Requests(Box<Asking>),
}

/// The scenario manager's stand-in.
struct Asking {
    requests: FramePublisher<TaskRequest>,
    percepts: FrameSubscriber<PerceptFrame>,
    game: Game,
    gestures: Vec<Gesture>,
    timeout_ms: u32,
    gap_ns: u64,
    /// The standing request's number (0 before the first) and when the next is due.
    number: u32,
    next_ns: u64,
}

impl Asking {
    fn tick(&mut self, now: u64) -> anyhow::Result<()> {
        if let Some(p) = self.percepts.latest()?
            && self.number > 0
            && p.payload().answer_request == self.number
        {
            // answered: the next comes after the gap, once
            self.next_ns = self.next_ns.min(now + self.gap_ns);
        }
        if now < self.next_ns {
            return Ok(());
        }
        self.number += 1;
        let gesture = self.gestures[(self.number as usize - 1) % self.gestures.len()];
        let (number, game, timeout_ms) = (self.number, self.game, self.timeout_ms);
        self.requests.publish(now, |r| {
            *r = TaskRequest {
                header: r.header,
                requested_ns: now,
                request: number,
                game: game.id(),
                gesture: gesture.id(),
                asker: Asker::Robot.id(),
                timeout_ms,
                ..TaskRequest::none()
            };
        })?;
        self.next_ns = now + u64::from(timeout_ms) * 1_000_000 + self.gap_ns;
        Ok(())
    }
}

/// `GAME:GESTURE,GESTURE,...` by their vocabulary names.
fn asked(text: &str) -> anyhow::Result<(Game, Vec<Gesture>)> {
    let (game, list) = text
        .split_once(':')
        .context("--requests wants GAME:GESTURE,GESTURE,...")?;
    let game = Game::from_name(game).with_context(|| format!("--requests: no game {game:?}"))?;
    let gestures = list
        .split(',')
        .map(|g| Gesture::from_name(g).with_context(|| format!("--requests: no gesture {g:?}")))
        .collect::<anyhow::Result<Vec<_>>>()?;
    Ok((game, gestures))
}

struct Fixture {
    mode: Mode,
    seen: u64,
    exit_at_ns: Option<u64>,
}

impl Task for Fixture {
    fn tick(&mut self, tick: &Tick) -> anyhow::Result<()> {
        match &mut self.mode {
            Mode::Watch(frames) => {
                if frames.latest()?.is_some() {
                    self.seen += 1;
                }
            }
            Mode::Percepts {
                frames,
                every_ns,
                next_ns,
                answer,
            } => {
                if tick.woke_ns >= *next_ns {
                    *answer += 1;
                    *next_ns = tick.woke_ns + *every_ns;
                }
                let answer = *answer;
                frames.publish(now_ns(), |p| {
                    p.answer = answer;
                    p.gesture = 0;
                    p.gesture_error = 2.0;
                    p.response_time_s = 0.5;
                    p.tf_event = 1;
                    p.performance = 1.0;
                })?;
            }
            Mode::Requests(asking) => asking.tick(tick.woke_ns)?,
        }
        if self.exit_at_ns.is_some_and(|t| tick.woke_ns >= t) {
            bail!("asked to fail after a while (--exit-after-ms)");
        }
        Ok(())
    }
}

fn main() -> ExitCode {
    bica_runtime::daemon::main(
        DaemonSpec {
            default_name: "fixture",
            watches: &["kinect"],
        },
        |setup| {
            let mut exit_at_ns = None;
            let (mut percepts, mut every_ms) = (false, 500u64);
            let (mut requests, mut timeout_ms, mut gap_ms) = (None, 8000u32, 1500u64);
            let mut args = setup.args.iter();
            while let Some(a) = args.next() {
                match a.as_str() {
                    "--percepts" => percepts = true,
                    "--answer-every-ms" => {
                        every_ms = args
                            .next()
                            .context("--answer-every-ms needs a value")?
                            .parse()
                            .context("--answer-every-ms")?;
                    }
                    "--requests" => {
                        requests = Some(asked(args.next().context("--requests needs a value")?)?);
                    }
                    "--timeout-ms" => {
                        timeout_ms = args
                            .next()
                            .context("--timeout-ms needs a value")?
                            .parse()
                            .context("--timeout-ms")?;
                    }
                    "--gap-ms" => {
                        gap_ms = args
                            .next()
                            .context("--gap-ms needs a value")?
                            .parse()
                            .context("--gap-ms")?;
                    }
                    "--exit-after-ms" => {
                        let ms: u64 = args
                            .next()
                            .context("--exit-after-ms needs a value")?
                            .parse()
                            .context("--exit-after-ms")?;
                        exit_at_ns = Some(now_ns() + ms * 1_000_000);
                    }
                    other => bail!("unknown fixture argument {other:?}"),
                }
            }
            let mode = if let Some((game, gestures)) = requests {
                Mode::Requests(Box::new(Asking {
                    requests: setup.ipc.publisher(setup.config.stream("task_request")?)?,
                    percepts: setup.ipc.subscriber(setup.config.stream("percept")?)?,
                    game,
                    gestures,
                    timeout_ms,
                    gap_ns: gap_ms * 1_000_000,
                    number: 0,
                    next_ns: now_ns() + gap_ms * 1_000_000,
                }))
            } else if percepts {
                Mode::Percepts {
                    frames: Box::new(setup.ipc.publisher(setup.config.stream("percept")?)?),
                    every_ns: every_ms * 1_000_000,
                    next_ns: 0,
                    answer: 0,
                }
            } else {
                Mode::Watch(setup.ipc.subscriber(setup.config.stream("kinect")?)?)
            };
            Ok(Fixture {
                mode,
                seen: 0,
                exit_at_ns,
            })
        },
    )
}
