//! The `bica-perception` daemon's task: each 33 ms tick, the newest Kinect frame, read in place
//! in shared memory, through the [`Pipeline`], and one `PerceptFrame` out (thesis chapter 3,
//! 4.2.1). The standing `TaskRequest` is what the partner's answers are answers to.
//!
//! A tick allocates nothing: the pipeline's buffers are sized at start and the frames are
//! shared memory. A tick without a new Kinect frame publishes nothing, so a silent camera
//! shows as a silent percept stream, not as a stream of stale percepts. A frame that holds no
//! images is dropped and counted in the health frame.

use std::path::{Path, PathBuf};

use anyhow::Context;
use bica_runtime::daemon::Setup;
use bica_runtime::faults::faults;
use bica_runtime::{FramePublisher, FrameSubscriber, Task, Tick};
use bica_shm_types::{KinectFrame, PerceptFrame, TaskRequest};
use clap::Parser;

use crate::gestures::model::PeopleModels;
use crate::percept::{self, Answering, HOLD_FRAMES, PERFORMANCE_WINDOW};
use crate::pipeline::Pipeline;
use crate::temporal::models::Models;

/// The daemon's own options (`daemons.perception.args`).
#[derive(Debug, Parser)]
#[command(no_binary_name = true)]
struct Options {
    /// The colour and shape networks (a `bica perception train` file); default: the embedded.
    #[arg(long, value_name = "FILE")]
    models: Option<PathBuf>,
    /// The gesture and face networks (a `bica perception train-people` file); default: the
    /// embedded.
    #[arg(long, value_name = "FILE")]
    people: Option<PathBuf>,
    /// Eq 3.4's window: how many of the latest answers the windowed performance counts.
    #[arg(long, value_name = "N", default_value_t = PERFORMANCE_WINDOW as u64,
          value_parser = clap::value_parser!(u64).range(1..=crate::attention::MAX_WINDOW as u64))]
    performance_window: u64,
}

/// The perception daemon's task.
pub struct Perception {
    pipeline: Pipeline,
    answering: Answering,
    kinect: FrameSubscriber<KinectFrame>,
    requests: FrameSubscriber<TaskRequest>,
    percepts: FramePublisher<PerceptFrame>,
    /// The standing request (number 0: none yet).
    request: TaskRequest,
    last_seq: Option<u64>,
}

impl Task for Perception {
    fn tick(&mut self, _tick: &Tick) -> anyhow::Result<()> {
        if let Some(r) = self.requests.latest()? {
            self.request = *r.payload();
        }
        let Some(sample) = self.kinect.latest()? else {
            return Ok(());
        };
        let frame = sample.payload();
        let seq = frame.header.seq;
        if self.last_seq == Some(seq) {
            return Ok(());
        }
        self.last_seq = Some(seq);
        let sight = match self.pipeline.see(frame) {
            Ok(s) => s,
            Err(_) => {
                faults().refused_input("a Kinect frame without its colour or depth image");
                return Ok(());
            }
        };
        let captured_ns = frame.header.captured_ns;
        self.answering.observe(captured_ns, &self.request, &sight);
        let answering = &self.answering;
        self.percepts
            .publish(captured_ns, |p| percept::fill(p, seq, &sight, answering))?;
        Ok(())
    }
}

/// Reads a models file, or takes the embedded one.
fn load<T>(
    path: Option<&Path>,
    what: &str,
    embedded: impl FnOnce() -> Result<T, crate::temporal::models::ModelsError>,
    parse: impl FnOnce(&str, &str) -> Result<T, crate::temporal::models::ModelsError>,
) -> anyhow::Result<T> {
    match path {
        None => embedded().with_context(|| format!("the embedded {what}")),
        Some(p) => {
            let text = bica_os::fs::read_input_text(
                p,
                bica_os::fs::Input {
                    what: "a models file",
                    max_bytes: 16 * 1024 * 1024,
                },
            )
            .with_context(|| format!("reading the {what} {}", p.display()))?;
            // the parser's errors begin with the file's name
            parse(&p.display().to_string(), &text).with_context(|| format!("the {what}"))
        }
    }
}

/// Builds the task from the daemon's setup (on the loop thread, before the loop).
pub fn build(setup: &Setup) -> anyhow::Result<Perception> {
    let options = Options::try_parse_from(setup.args)
        .map_err(|e| anyhow::anyhow!("daemons.{}.args: {e}", setup.name))?;
    let models = load(
        options.models.as_deref(),
        "object models",
        Models::embedded,
        Models::from_toml,
    )?;
    let people = load(
        options.people.as_deref(),
        "people models",
        PeopleModels::embedded,
        PeopleModels::from_toml,
    )?;
    tracing::info!("perception models loaded");
    Ok(Perception {
        pipeline: Pipeline::new(models, people),
        answering: Answering::new(HOLD_FRAMES, options.performance_window as usize),
        kinect: setup.ipc.subscriber(setup.config.stream("kinect")?)?,
        requests: setup.ipc.subscriber(setup.config.stream("task_request")?)?,
        percepts: setup.ipc.publisher(setup.config.stream("percept")?)?,
        request: TaskRequest::none(),
        last_seq: None,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Issue 25's probe: a models file's errors named its path twice, and a FIFO hung the
    /// daemon before it could take SIGINT.
    #[test]
    fn a_bad_models_file_is_named_once_and_a_fifo_is_refused() {
        let dir = tempfile::tempdir().unwrap();
        let bad = dir.path().join("models.toml");
        std::fs::write(&bad, "format = \"bica-objects\"\nversion = 9999\n").unwrap();
        let e = format!(
            "{:#}",
            load(
                Some(&bad),
                "object models",
                Models::embedded,
                Models::from_toml
            )
            .unwrap_err()
        );
        let name = bad.display().to_string();
        assert_eq!(e.matches(&name).count(), 1, "{e}");
        let fifo = dir.path().join("fifo");
        assert!(
            std::process::Command::new("mkfifo")
                .arg(&fifo)
                .status()
                .unwrap()
                .success()
        );
        let e = format!(
            "{:#}",
            load(
                Some(&fifo),
                "people models",
                PeopleModels::embedded,
                PeopleModels::from_toml
            )
            .unwrap_err()
        );
        assert!(e.contains("a FIFO"), "{e}");
    }
}
