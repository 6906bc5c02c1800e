//! The `bica-limbic` daemon's logic: the limbic system on its loop (`daemons.limbic.period_us`,
//! 1 ms by default; one the system cannot run at is refused at setup), fed by percepts, its
//! memories saved off the loop after every change.
//!
//! Each tick it reads the newest percept without blocking; a new answer number is a new event
//! for the three regions. It publishes a [`LimbicState`] every tick and an [`ActionSelection`]
//! each time the basal ganglia commit to a choice. The memories are loaded at start (a damaged
//! or mismatched file is reported and set aside). Every change of them (an event taken, the
//! choice that follows it and teaches the basal ganglia) is copied out to a writer thread
//! (SCHED_OTHER, off the loop's CPUs) that saves it atomically, so a crash loses at most the
//! change being written; `--save-every-s` adds periodic saves, and one more is made at shutdown.
//! The state frame says how many changes there were and how many the file holds.
//!
//! Daemon options go after `--` (`daemons.limbic.args` in the configuration):
//! `--params FILE` (limbic model parameters in TOML, over the built-in defaults),
//! `--memory FILE` (default `$XDG_STATE_HOME/bica/limbic.mem`, else
//! `~/.local/state/bica/limbic.mem`), `--save-every-s N` (default 60; 0 = only after changes
//! and at shutdown).

use std::path::{Path, PathBuf};
use std::sync::Arc;
use std::sync::atomic::{AtomicU64, Ordering};
use std::thread::{JoinHandle, Thread};
use std::time::Duration;

use anyhow::Context;
use bica_runtime::clock::now_ns;
use bica_runtime::faults::faults;
use bica_runtime::{FramePublisher, FrameSubscriber, Setup, Task, Tick};
use bica_shm_types::{ActionSelection, LINE_SNAPSHOT, LimbicState, PLANE_SNAPSHOT, PerceptFrame};
use clap::Parser;
use crossbeam_channel::{Receiver, Sender};

use crate::memory::{self, Memories};
use crate::system::{Event, LimbicParams, LimbicSystem, LimbicTick};

/// The name of the memory writer thread (as `/proc/<pid>/task/*/comm` shows it).
pub const WRITER_THREAD: &str = "limbic-memory";

/// The daemon's own options.
#[derive(Debug, Parser)]
#[command(
    no_binary_name = true,
    about = "bica-limbic's options (after `--`, or `daemons.limbic.args`)"
)]
pub struct Options {
    /// Limbic model parameters (TOML), over the built-in defaults.
    #[arg(long, value_name = "FILE")]
    pub params: Option<PathBuf>,
    /// Where the memories are kept.
    #[arg(long, value_name = "FILE")]
    pub memory: Option<PathBuf>,
    /// Seconds between periodic saves of the memories, besides the save after every change;
    /// 0 = no periodic saves.
    #[arg(long, default_value_t = 60)]
    pub save_every_s: u64,
}

/// Ticks of `period_us` between periodic saves every `save_every_s` seconds (0 = none); an
/// interval too long to count in microseconds is refused by name.
pub fn save_every_ticks(save_every_s: u64, period_us: u64) -> anyhow::Result<u64> {
    let us = save_every_s.checked_mul(1_000_000).with_context(|| {
        format!(
            "--save-every-s {save_every_s} is too large (at most {} s)",
            u64::MAX / 1_000_000
        )
    })?;
    Ok(us.checked_div(period_us).unwrap_or(0))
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

/// Memories on their way to the writer, with the number of changes they hold.
struct Job {
    memories: Memories,
    changes: u64,
}

/// Saves memories off the loop thread: one buffer circulates between the loop, which copies the
/// memories into it, and the writer, which saves it and gives it back.
pub struct Saver {
    to_writer: Option<Sender<Job>>,
    spare: Receiver<Job>,
    writer: Option<JoinHandle<()>>,
    /// The writer thread, woken after a hand-over (`unpark` neither locks nor allocates).
    wake: Thread,
    /// Changes noted so far, and how many the last buffer handed over held.
    changes: u64,
    offered: u64,
    /// Changes the file holds, written by the writer after each successful save.
    saved: Arc<AtomicU64>,
}

impl Saver {
    /// Starts the writer thread for `path`, with `buffer` (shaped for the system) to circulate.
    pub fn start(path: PathBuf, buffer: Memories) -> anyhow::Result<Self> {
        // The writer never blocks in these channels (it polls and parks), so a send or receive
        // on the loop thread never takes a waker's lock.
        let (to_writer, jobs) = crossbeam_channel::bounded::<Job>(1);
        let (give_back, spare) = crossbeam_channel::bounded::<Job>(1);
        give_back
            .send(Job {
                memories: buffer,
                changes: 0,
            })
            .expect("an empty channel has room");
        let saved = Arc::new(AtomicU64::new(0));
        let writer = {
            let saved = saved.clone();
            bica_runtime::daemon::spawn_off_loop(WRITER_THREAD, move || {
                loop {
                    let job = match jobs.try_recv() {
                        Ok(job) => job,
                        Err(crossbeam_channel::TryRecvError::Empty) => {
                            // woken by each hand-over; the timeout only bounds a lost wake-up
                            std::thread::park_timeout(Duration::from_secs(1));
                            continue;
                        }
                        Err(crossbeam_channel::TryRecvError::Disconnected) => return,
                    };
                    match memory::save(&path, &job.memories) {
                        Ok(()) => {
                            saved.fetch_max(job.changes, Ordering::Relaxed);
                            tracing::debug!(path = %path.display(), changes = job.changes, "memories saved");
                        }
                        Err(e) => tracing::warn!("{e}"),
                    }
                    let _ = give_back.try_send(job);
                }
            })
            .context("spawning the memory writer")?
        };
        Ok(Self {
            to_writer: Some(to_writer),
            spare,
            wake: writer.thread().clone(),
            writer: Some(writer),
            changes: 0,
            offered: 0,
            saved,
        })
    }

    /// Notes that the memories changed: they are saved as soon as the writer is free.
    pub fn changed(&mut self) {
        self.changes += 1;
    }

    /// From the loop thread, every tick: if there are changes not handed over yet and the
    /// buffer is back from the writer, copies the memories into it and hands it over. Never
    /// blocks, never allocates.
    pub fn offer(&mut self, system: &LimbicSystem) {
        if self.changes == self.offered {
            return;
        }
        if let (Ok(mut job), Some(tx)) = (self.spare.try_recv(), &self.to_writer) {
            system.copy_memories(&mut job.memories);
            job.changes = self.changes;
            if tx.try_send(job).is_ok() {
                self.offered = self.changes;
                self.wake.unpark();
            }
        }
    }

    /// (changes noted, changes the file holds).
    pub fn progress(&self) -> (u64, u64) {
        (self.changes, self.saved.load(Ordering::Relaxed))
    }

    /// At shutdown: one last save, waited for.
    pub fn finish(&mut self, system: &LimbicSystem) {
        if let Some(tx) = self.to_writer.take() {
            let mut memories = system.empty_memories();
            system.copy_memories(&mut memories);
            self.changes += 1;
            let _ = tx.send(Job {
                memories,
                changes: self.changes,
            });
        }
        self.wake.unpark();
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

/// The limbic daemon's task.
pub struct Limbic {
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
    /// Snapshot sample cells: the planes' per axis, the lines'.
    plane_at: Vec<usize>,
    line_at: Vec<usize>,
}

impl Limbic {
    /// Takes the newest percept; a new answer is an event. An event with a NaN, infinite or
    /// negative response time or error is refused and counted (in the state frame and the
    /// health frame).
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
            let taken = self.system.perceive(&Event {
                response_time_s: p.response_time_s,
                gesture_error: p.gesture_error,
                correct: p.tf_event == 1,
            });
            if taken {
                self.saver.changed();
            } else {
                faults().refused_input(
                    "a percept's answer whose response time is not a finite number > 0 or whose \
                     gesture error is not a finite number >= 0 (the event was not taken)",
                );
            }
        }
        Ok(())
    }
}

/// What a state frame is filled from.
struct Snapshotter<'a> {
    system: &'a LimbicSystem,
    last_percept_ns: Option<u64>,
    memory: (u64, u64),
    plane_at: &'a [usize],
    line_at: &'a [usize],
}

/// Writes one tick's state frame.
fn fill_state(limbic: &Snapshotter, t: &LimbicTick, s: &mut LimbicState) {
    let (a, h) = (&t.amygdala, &t.hippocampus);
    let (events, refused) = limbic.system.events();
    s.tick = t.tick;
    s.events = events;
    s.refused_events = refused;
    (s.memory_changes, s.memory_saved) = limbic.memory;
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

impl Task for Limbic {
    fn tick(&mut self, tick: &Tick) -> anyhow::Result<()> {
        self.read_percept()?;
        let t = self.system.step(self.system.period_ms());
        if t.decided_now && t.decision.is_some() {
            // the choice taught the basal ganglia the last answer's reward
            self.saver.changed();
        }
        if self.save_every_ticks > 0 && t.tick.is_multiple_of(self.save_every_ticks) {
            self.saver.changed();
        }
        self.saver.offer(&self.system);
        let view = Snapshotter {
            system: &self.system,
            last_percept_ns: self.last_percept_ns,
            memory: self.saver.progress(),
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
        Ok(())
    }
}

impl Drop for Limbic {
    fn drop(&mut self) {
        self.saver.finish(&self.system);
    }
}

/// Loads the memories into `system`. A damaged file of ours, or one made for other parameters,
/// is reported and set aside, and the daemon starts empty. It does not start when the file is
/// not its to take (another user's, or no regular file: see [`memory::load`]), nor when a file
/// it cannot use cannot be set aside either: the next save would replace memories it never
/// read.
fn restore(system: &mut LimbicSystem, path: &Path) -> anyhow::Result<()> {
    let refused = match memory::load(path) {
        Ok(None) => {
            tracing::info!(path = %path.display(), "no saved memories: starting empty");
            return Ok(());
        }
        Ok(Some(m)) => match system.restore(&m, path) {
            Ok(()) => {
                tracing::info!(path = %path.display(), "memories loaded");
                return Ok(());
            }
            Err(e) => e,
        },
        Err(e @ (memory::MemoryError::Untrusted { .. } | memory::MemoryError::Io { .. })) => {
            return Err(anyhow::Error::new(e).context("--memory"));
        }
        Err(e) => e,
    };
    let to = memory::set_aside(path).with_context(|| {
        format!("{refused}; it could not be set aside, so it is kept and the daemon stops")
    })?;
    tracing::warn!("{refused}; set aside as {}, starting empty", to.display());
    Ok(())
}

/// Builds the task from the daemon's setup (on the loop thread).
pub fn build(setup: &Setup) -> anyhow::Result<Limbic> {
    let options = Options::try_parse_from(setup.args)
        .map_err(|e| anyhow::anyhow!("daemons.{}.args: {e}", setup.name))?;
    let save_every_ticks = save_every_ticks(options.save_every_s, setup.daemon.period_us)
        .with_context(|| format!("daemons.{}.args", setup.name))?;
    let params = load_params(options.params.as_deref())?;
    let (cells, line_cells) = (params.amygdala.cells, params.hippocampus.cells);
    anyhow::ensure!(
        params.basal_ganglia.cells == cells,
        "limbic parameters: basal_ganglia.cells ({}) must equal amygdala.cells ({cells}) \
         (one snapshot grid for both planes)",
        params.basal_ganglia.cells
    );
    // the tick's period reaches the regions and their tissue; one they cannot take is refused
    let mut system = LimbicSystem::with_period(params, setup.daemon.period_us).map_err(|e| {
        // the error names the embedded configuration's section; a renamed daemon has its own
        if e.region == "daemons.limbic" && setup.name != "limbic" {
            anyhow::anyhow!("{e} (here daemons.{}.period_us)", setup.name)
        } else {
            e.into()
        }
    })?;
    tracing::info!(
        model = system.model().name(),
        period_us = setup.daemon.period_us,
        "limbic regions built"
    );
    let path = options.memory.unwrap_or_else(default_memory_path);
    restore(&mut system, &path)?;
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
        plane_at: samples(cells, PLANE_SNAPSHOT),
        line_at: samples(line_cells, LINE_SNAPSHOT),
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_save_interval_too_long_to_count_is_refused_by_name() {
        assert_eq!(save_every_ticks(60, 1000).unwrap(), 60_000);
        assert_eq!(save_every_ticks(0, 1000).unwrap(), 0);
        let max = u64::MAX / 1_000_000;
        assert_eq!(save_every_ticks(max, 1_000_000).unwrap(), max);
        let e = save_every_ticks(max + 1, 1000).unwrap_err().to_string();
        assert!(
            e.contains("--save-every-s") && e.contains("too large"),
            "{e}"
        );
        let e = save_every_ticks(u64::MAX, 1000).unwrap_err().to_string();
        assert!(e.contains(&u64::MAX.to_string()), "{e}");
    }

    /// A memory path the daemon may not take stops it before anything is saved: no `.tmp`
    /// beside a directory at the path, nothing replaced.
    #[test]
    fn a_memory_path_that_is_no_file_of_ours_stops_the_daemon() {
        let d = dir("untrusted");
        let at = d.join("limbic.mem");
        std::fs::create_dir(&at).unwrap();
        let mut system = LimbicSystem::new(LimbicParams::default()).unwrap();
        let e = format!("{:#}", restore(&mut system, &at).unwrap_err());
        assert!(e.contains("--memory") && e.contains("a directory"), "{e}");
        let left: Vec<_> = std::fs::read_dir(&d)
            .unwrap()
            .map(|e| e.unwrap().file_name())
            .collect();
        assert_eq!(left, ["limbic.mem"], "nothing beside it");
        // a damaged file of ours is set aside, and the daemon starts empty
        let f = d.join("damaged.mem");
        bica_os::fs::write_private_atomically(&f, b"not memories").unwrap();
        restore(&mut system, &f).unwrap();
        assert!(!f.exists());
    }

    fn dir(name: &str) -> PathBuf {
        tempfile::Builder::new()
            .prefix(&format!("bica-saver-{name}-"))
            .tempdir()
            .unwrap()
            .keep()
    }

    #[test]
    fn every_change_reaches_the_file_without_a_periodic_save() {
        let d = dir("changes");
        let path = d.join("limbic.mem");
        let mut system = LimbicSystem::new(LimbicParams::default()).unwrap();
        let mut saver = Saver::start(path.clone(), system.empty_memories()).unwrap();
        let until = std::time::Instant::now() + Duration::from_secs(15);
        for answer in 0..3 {
            assert!(system.perceive(&Event {
                response_time_s: 0.5,
                gesture_error: 2.0,
                correct: true,
            }));
            saver.changed();
            // the ticks after it, to its choice; each offers what is not saved yet
            let mut decided = false;
            while !decided {
                let t = system.step(1.0);
                if t.decided_now {
                    saver.changed();
                    decided = true;
                }
                saver.offer(&system);
            }
            // nothing more happens: the last changes still reach the file, soon
            while saver.progress().1 < saver.progress().0 {
                assert!(
                    std::time::Instant::now() < until,
                    "answer {answer}: {:?} saved",
                    saver.progress()
                );
                saver.offer(&system);
                std::thread::sleep(Duration::from_millis(1));
            }
            let mut now = system.empty_memories();
            system.copy_memories(&mut now);
            assert_eq!(memory::load(&path).unwrap(), Some(now), "answer {answer}");
        }
        saver.finish(&system);
        std::fs::remove_dir_all(d).unwrap();
    }
}
