//! `bica-limbic`: the limbic system (amygdala, hippocampus, basal ganglia and their tissue) on
//! the 1 ms loop.
//!
//! Each tick it reads the newest percept without blocking; a new answer number is a new event
//! for the three regions. It publishes a [`LimbicState`] every tick and an [`ActionSelection`]
//! each time the basal ganglia commit to a choice. The memories are loaded at start (a damaged
//! or mismatched file is reported and set aside), copied out every `--save-every-s` seconds to
//! a writer thread that saves them atomically, and saved once more at shutdown.
//!
//! Daemon options go after `--` (`daemons.limbic.args` in the configuration):
//! `--params FILE` (limbic model parameters in TOML, over the built-in defaults),
//! `--memory FILE` (default `$XDG_STATE_HOME/bica/limbic.mem`, else
//! `~/.local/state/bica/limbic.mem`), `--save-every-s N` (default 60; 0 = at shutdown only).

use std::path::{Path, PathBuf};
use std::process::ExitCode;
use std::thread::JoinHandle;

use anyhow::Context;
use bica_limbic::memory::{self, Memories};
use bica_limbic::system::{Event, LimbicParams, LimbicSystem, LimbicTick};
use bica_runtime::clock::now_ns;
use bica_runtime::{DaemonSpec, FramePublisher, FrameSubscriber, Task, Tick};
use bica_shm_types::{ActionSelection, LINE_SNAPSHOT, LimbicState, PLANE_SNAPSHOT, PerceptFrame};
use clap::Parser;
use crossbeam_channel::{Receiver, Sender};

/// The daemon's own options.
#[derive(Debug, Parser)]
#[command(
    no_binary_name = true,
    about = "bica-limbic's options (after `--`, or `daemons.limbic.args`)"
)]
struct Options {
    /// Limbic model parameters (TOML), over the built-in defaults.
    #[arg(long, value_name = "FILE")]
    params: Option<PathBuf>,
    /// Where the memories are kept.
    #[arg(long, value_name = "FILE")]
    memory: Option<PathBuf>,
    /// Seconds between saves of the memories; 0 saves at shutdown only.
    #[arg(long, default_value_t = 60)]
    save_every_s: u64,
}

/// The default memory file: `$XDG_STATE_HOME/bica/limbic.mem`, else under `~/.local/state`.
fn default_memory_path() -> PathBuf {
    bica_runtime::paths::state_dir().join("limbic.mem")
}

/// The model's parameters from `path` over the defaults, or the defaults.
fn load_params(path: Option<&Path>) -> anyhow::Result<LimbicParams> {
    Ok(match path {
        Some(p) => LimbicParams::from_file(p)?,
        None => LimbicParams::default(),
    })
}

/// Saves memories off the loop thread: buffers go to the writer and come back to be reused.
struct Saver {
    to_writer: Option<Sender<Memories>>,
    spare: Receiver<Memories>,
    writer: Option<JoinHandle<()>>,
}

impl Saver {
    fn start(path: PathBuf, buffer: Memories) -> anyhow::Result<Self> {
        let (to_writer, jobs) = crossbeam_channel::bounded::<Memories>(2);
        let (give_back, spare) = crossbeam_channel::bounded::<Memories>(2);
        give_back.send(buffer).expect("an empty channel has room");
        let writer = std::thread::Builder::new()
            .name("limbic-memory".into())
            .spawn(move || {
                // Polled, not waited on: a receiver blocked in the channel registers with its
                // waker, and the loop thread's `try_send` would then take the waker's lock.
                loop {
                    let m = match jobs.try_recv() {
                        Ok(m) => m,
                        Err(crossbeam_channel::TryRecvError::Empty) => {
                            std::thread::sleep(std::time::Duration::from_millis(50));
                            continue;
                        }
                        Err(crossbeam_channel::TryRecvError::Disconnected) => return,
                    };
                    match memory::save(&path, &m) {
                        Ok(()) => tracing::debug!(path = %path.display(), "memories saved"),
                        Err(e) => tracing::warn!("{e}"),
                    }
                    let _ = give_back.try_send(m);
                }
            })
            .context("spawning the memory writer")?;
        Ok(Self {
            to_writer: Some(to_writer),
            spare,
            writer: Some(writer),
        })
    }

    /// From the loop thread: copies the memories into a spare buffer and hands it over, if a
    /// buffer is free (else the writer is still busy and this save is skipped). Never blocks,
    /// never allocates.
    fn offer(&self, system: &LimbicSystem) {
        if let (Ok(mut m), Some(tx)) = (self.spare.try_recv(), &self.to_writer) {
            system.copy_memories(&mut m);
            let _ = tx.try_send(m);
        }
    }

    /// At shutdown: one last save, waited for.
    fn finish(&mut self, system: &LimbicSystem) {
        if let Some(tx) = self.to_writer.take() {
            let mut m = system.empty_memories();
            system.copy_memories(&mut m);
            let _ = tx.send(m);
        }
        if let Some(w) = self.writer.take() {
            let _ = w.join();
        }
    }
}

/// Evenly spaced cells of a line of `cells`, `n` of them, ends included.
fn samples(cells: usize, n: usize) -> Vec<usize> {
    (0..n)
        .map(|k| (k * (cells - 1) + (n - 1) / 2) / (n - 1))
        .collect()
}

struct Limbic {
    system: LimbicSystem,
    percepts: FrameSubscriber<PerceptFrame>,
    states: FramePublisher<LimbicState>,
    actions: FramePublisher<ActionSelection>,
    /// The last answer number taken, and when its percept arrived.
    last_answer: Option<u32>,
    last_percept_ns: Option<u64>,
    started_ns: u64,
    saver: Saver,
    save_every_ticks: u64,
    dt_ms: f32,
    /// Snapshot sample cells: the planes' per axis, the lines'.
    plane_at: Vec<usize>,
    line_at: Vec<usize>,
}

impl Limbic {
    /// Takes the newest percept; a new answer is an event.
    fn read_percept(&mut self) -> anyhow::Result<()> {
        let Some(sample) = self.percepts.latest()? else {
            return Ok(());
        };
        let p = sample.payload();
        self.last_percept_ns = Some(now_ns());
        let new = p.answer != 0 && self.last_answer != Some(p.answer);
        // an answer already there when this process started may have been taken by an earlier
        // run: it is noted, not taken again
        let before_start = p.header.captured_ns < self.started_ns && self.last_answer.is_none();
        self.last_answer = Some(p.answer);
        if new && !before_start {
            self.system.perceive(&Event {
                response_time_s: p.response_time_s,
                gesture_error: p.gesture_error,
                correct: p.tf_event == 1,
            });
        }
        Ok(())
    }
}

/// Writes one tick's state frame.
fn fill_state(limbic: &Snapshotter, t: &LimbicTick, s: &mut LimbicState) {
    let (a, h) = (&t.amygdala, &t.hippocampus);
    let (events, refused) = limbic.system.events();
    s.tick = t.tick;
    s.events = events;
    s.refused_events = refused;
    s.arousal = a.arousal;
    s.valence = a.valence;
    s.emotion = a.emotion as u32;
    s.reward_amygdala = a.reward;
    s.amygdala_peak = [a.peak_arousal, a.peak_valence, a.peak_activity];
    s.performance = h.performance;
    s.cost = h.cost;
    s.recall = h.recall;
    s.episodic_response = h.episodic_response;
    s.hippocampus_peak = h.peak_activity;
    if let Some(d) = t.decision {
        s.bg_state = d.state as u32;
        s.action_set = d.set as u32;
        s.gesture = d.gesture as u32;
        s.reward_bg = d.reward_bg;
        s.bg_peak = [d.reward_am, d.performance, t.bg_peak_activity];
    } else {
        s.bg_peak[2] = t.bg_peak_activity;
    }
    s.rates_hz = t.tissue.rates_hz;
    s.mass_mv = t.tissue.mass_mv;
    s.percept_age_ms = limbic
        .last_percept_ns
        .map_or(-1.0, |at| now_ns().saturating_sub(at) as f32 / 1e6);
    let plane = |u: &[f32], cols: usize, out: &mut [f32; PLANE_SNAPSHOT * PLANE_SNAPSHOT]| {
        for (i, &r) in limbic.plane_at.iter().enumerate() {
            for (j, &c) in limbic.plane_at.iter().enumerate() {
                out[i * PLANE_SNAPSHOT + j] = u[r * cols + c];
            }
        }
    };
    let cells = limbic.system.amygdala().cells();
    plane(
        limbic.system.amygdala().field().activation(),
        cells,
        &mut s.amygdala_field,
    );
    plane(
        limbic.system.basal_ganglia().field().activation(),
        cells,
        &mut s.bg_field,
    );
    let (stm, ltm) = limbic.system.hippocampus().fields();
    for (k, &x) in limbic.line_at.iter().enumerate() {
        s.short_term_field[k] = stm.activation()[x];
        s.long_term_field[k] = ltm.activation()[x];
    }
}

/// What a state frame is filled from.
struct Snapshotter<'a> {
    system: &'a LimbicSystem,
    last_percept_ns: Option<u64>,
    plane_at: &'a [usize],
    line_at: &'a [usize],
}

impl Task for Limbic {
    fn tick(&mut self, tick: &Tick) -> anyhow::Result<()> {
        self.read_percept()?;
        let t = self.system.step(self.dt_ms);
        let view = Snapshotter {
            system: &self.system,
            last_percept_ns: self.last_percept_ns,
            plane_at: &self.plane_at,
            line_at: &self.line_at,
        };
        self.states
            .publish(tick.woke_ns, |s| fill_state(&view, &t, s))?;
        if t.decided_now
            && let Some(d) = t.decision
        {
            self.actions.publish(tick.woke_ns, |a| {
                a.tick = t.tick;
                a.action_set = d.set as u32;
                a.gesture = d.gesture as u32;
                a.bg_state = d.state as u32;
                a.explored = u32::from(d.explored);
                a.value = d.value;
                a.reward_amygdala = d.reward_am;
                a.performance = d.performance;
                a.reward_bg = d.reward_bg;
            })?;
        }
        if self.save_every_ticks > 0 && t.tick.is_multiple_of(self.save_every_ticks) {
            self.saver.offer(&self.system);
        }
        Ok(())
    }
}

impl Drop for Limbic {
    fn drop(&mut self) {
        self.saver.finish(&self.system);
    }
}

/// Loads the memories into `system`; a file that cannot be used is reported and set aside.
fn restore(system: &mut LimbicSystem, path: &Path) {
    let refused = match memory::load(path) {
        Ok(None) => {
            tracing::info!(path = %path.display(), "no saved memories: starting empty");
            return;
        }
        Ok(Some(m)) => match system.restore(&m, path) {
            Ok(()) => {
                tracing::info!(path = %path.display(), "memories loaded");
                return;
            }
            Err(e) => e,
        },
        Err(e) => e,
    };
    match memory::set_aside(path) {
        Ok(to) => tracing::warn!("{refused}; set aside as {}, starting empty", to.display()),
        Err(e) => tracing::warn!("{refused}; could not set it aside ({e}), starting empty"),
    }
}

fn main() -> ExitCode {
    bica_runtime::daemon::main(
        DaemonSpec {
            default_name: "limbic",
            watches: &["percept"],
        },
        |setup| {
            let options = Options::try_parse_from(setup.args)
                .map_err(|e| anyhow::anyhow!("daemons.{}.args: {e}", setup.name))?;
            let params = load_params(options.params.as_deref())?;
            let (cells, line_cells) = (params.amygdala.cells, params.hippocampus.cells);
            anyhow::ensure!(
                params.basal_ganglia.cells == cells,
                "limbic parameters: basal_ganglia.cells ({}) must equal amygdala.cells ({cells}) \
                 (one snapshot grid for both planes)",
                params.basal_ganglia.cells
            );
            let mut system = LimbicSystem::new(params)?;
            tracing::info!(model = system.model().name(), "limbic regions built");
            let path = options.memory.unwrap_or_else(default_memory_path);
            restore(&mut system, &path);
            let period_ms = setup.daemon.period_us as f32 / 1000.0;
            let save_every_ticks = (options.save_every_s * 1_000_000)
                .checked_div(setup.daemon.period_us)
                .unwrap_or(0);
            Ok(Limbic {
                saver: Saver::start(path, system.empty_memories())?,
                percepts: setup.ipc.subscriber(setup.config.stream("percept")?)?,
                states: setup.ipc.publisher(setup.config.stream("limbic_state")?)?,
                actions: setup
                    .ipc
                    .publisher(setup.config.stream("action_selection")?)?,
                system,
                last_answer: None,
                last_percept_ns: None,
                started_ns: now_ns(),
                save_every_ticks,
                dt_ms: period_ms,
                plane_at: samples(cells, PLANE_SNAPSHOT),
                line_at: samples(line_cells, LINE_SNAPSHOT),
            })
        },
    )
}
