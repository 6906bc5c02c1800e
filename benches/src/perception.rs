//! The perception-beside-limbic harness (`bica bench perception`), issue 14's placement figure:
//! the limbic system's tick at 1 kHz under the runtime's loop (SCHED_FIFO, pinned, memory
//! locked, as `bica bench limbic` runs it), measured in alternating segments without and with
//! perception's 30 Hz loop running beside it, and perception's own tick.
//!
//! Perception runs as the daemon's tick does (the pipeline, the answers, the percept filled)
//! in a loop of its own under the runtime (SCHED_FIFO below the limbic loop, unpinned, as
//! `bica run`'s default places it), on world frames rendered before the measurement starts
//! (the child of an unseen seed playing the games, cycled). It reads them from memory rather
//! than from shared memory and publishes nothing: the transport's cost is `bica bench ticks`'s.
//! Without perception its loop still wakes every 33 ms and returns at once.

use std::io::Write;
use std::path::PathBuf;
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::{Duration, Instant};

use anyhow::{Context, anyhow};
use serde::Serialize;

use bica_limbic::system::{LimbicParams, LimbicSystem};
use bica_perception::gestures::model::PeopleModels;
use bica_perception::percept::{self, Answering, HOLD_FRAMES, PERFORMANCE_WINDOW};
use bica_perception::pipeline::Pipeline;
use bica_perception::temporal::models::Models;
use bica_perception_lab::play::{ChildProfile, Play, PlaySettings, scene};
use bica_rt_config::{DaemonConfig, OverrunPolicy, RtOutcome, SchedPolicy};
use bica_runtime::clock::now_ns;
use bica_runtime::periodic::{LiveCounters, PeriodicLoop};
use bica_runtime::stats::{StatsReceiver, TickStats, stats_channel};
use bica_shm_types::{KinectFrame, PerceptFrame, TaskRequest};

use crate::limbic::{LimbicArgs, loop_config, spawn_limbic_loop};
use crate::ticks::{Figures, check_common};

/// Options of `bica bench perception`.
#[derive(Debug, Clone, clap::Args)]
pub struct PerceptionArgs {
    /// Length of the measurement (all segments).
    #[arg(long, default_value_t = 40.0)]
    pub seconds: f64,
    /// Segments, alternately without and with perception (an even number, at least 2).
    #[arg(long, default_value_t = 4)]
    pub segments: u32,
    /// SCHED_FIFO priority of the limbic loop (1-99).
    #[arg(long, default_value_t = 80)]
    pub priority: u8,
    /// SCHED_FIFO priority of perception's loop (1-99; the default configuration's is 30).
    #[arg(long, default_value_t = 30)]
    pub perception_priority: u8,
    /// CPU the limbic loop is pinned to (default: the last one).
    #[arg(long)]
    pub cpu: Option<usize>,
    /// World frames rendered before measuring and cycled through (a tenth of a second of play
    /// apart).
    #[arg(long, default_value_t = 60, value_parser = clap::value_parser!(u32).range(1..=600))]
    pub frames: u32,
    /// The scene's seed (the embedded networks were trained on others).
    #[arg(long, default_value_t = 5000)]
    pub seed: u64,
    /// Directory for report.json, the histograms and perception.png.
    #[arg(long, default_value = "target/bench-perception")]
    pub out: PathBuf,
    /// Print the report as one JSON object on stdout.
    #[arg(long)]
    pub json: bool,
}

/// Perception's tick budget at p99 (issue 14).
pub const PERCEPTION_BUDGET_US: f64 = 10_000.0;
/// Perception's period, as the daemon's.
const PERIOD_NS: u64 = 33_333_333;
/// Settling time after perception starts or stops, not counted.
const SETTLE: Duration = Duration::from_millis(500);

/// What one run measured.
#[derive(Debug, Clone, Serialize)]
pub struct PerceptionReport {
    pub seconds: f64,
    pub segments: u32,
    pub cpu: usize,
    pub fifo: bool,
    pub perception_fifo: bool,
    pub frames: u32,
    pub seed: u64,
    /// The limbic tick's execution time without perception.
    pub exec_without: Figures,
    /// ... and with perception running.
    pub exec_with: Figures,
    pub wake_without: Figures,
    pub wake_with: Figures,
    /// Limbic exec p99 with / without (issue 14: within 1.10).
    pub exec_p99_ratio: f64,
    pub deadline_misses_without: u64,
    pub deadline_misses_with: u64,
    /// Perception's tick execution time (segments with perception).
    pub perception_exec: Figures,
    pub perception_deadline_misses: u64,
    pub files: Vec<String>,
}

/// Renders `n` world frames a tenth of a second apart, after the child has settled.
fn render(n: u32, seed: u64, quiet: bool) -> anyhow::Result<Vec<Box<KinectFrame>>> {
    let mut play = Play::new(
        scene(seed, ChildProfile::Normal).context("the bench's scene")?,
        seed,
        PlaySettings::default(),
    )
    .context("the bench's world")?;
    let mut frames = Vec::with_capacity(n as usize);
    for k in 0..(60 + 3 * n) {
        let f = play.step();
        if k >= 60 && (k - 60).is_multiple_of(3) {
            let mut b: Box<KinectFrame> = bytemuck::zeroed_box();
            bytemuck::bytes_of_mut(&mut *b).copy_from_slice(bytemuck::bytes_of(f.kinect));
            frames.push(b);
            if !quiet && frames.len().is_multiple_of(20) {
                eprintln!("bench perception: rendered {}/{n} frames", frames.len());
            }
        }
    }
    Ok(frames)
}

/// Perception's loop: the daemon's tick over `frames` while `on`; the real-time settings in
/// force.
fn spawn_perception_loop(
    priority: u8,
    frames: Vec<Box<KinectFrame>>,
    on: Arc<AtomicBool>,
    stop: Arc<AtomicBool>,
    stats_tx: bica_runtime::stats::StatsSender,
) -> anyhow::Result<std::thread::JoinHandle<anyhow::Result<RtOutcome>>> {
    let mut pipeline = Pipeline::new(Models::embedded()?, PeopleModels::embedded()?);
    // a first pass outside the measurement: every buffer is touched
    for f in &frames {
        let _ = pipeline.see(f);
    }
    let cfg = DaemonConfig {
        sched: SchedPolicy::Fifo,
        priority,
        lock_memory: true,
        ..DaemonConfig::new(PERIOD_NS / 1_000)
    };
    Ok(std::thread::Builder::new()
        .name("rt-perception".into())
        .spawn(move || -> anyhow::Result<RtOutcome> {
            let mut outcome = RtOutcome::default();
            bica_rt_config::apply_thread_settings(&cfg, &mut outcome);
            bica_rt_config::prefault_stack(256 * 1024);
            let (events_tx, _events_rx) = crossbeam_channel::bounded(1024);
            let mut l = PeriodicLoop::new(
                PERIOD_NS,
                PERIOD_NS,
                OverrunPolicy::Skip,
                50_000_000,
                stats_tx,
                events_tx,
                Arc::new(LiveCounters::default()),
                stop,
            );
            let mut answering = Answering::new(HOLD_FRAMES, PERFORMANCE_WINDOW);
            let request = TaskRequest::none();
            let mut out: Box<PerceptFrame> = bytemuck::zeroed_box();
            let mut k = 0usize;
            l.run::<std::convert::Infallible>(now_ns() + 50_000_000, |_| {
                if !on.load(Ordering::Relaxed) {
                    return Ok(());
                }
                let f = &frames[k % frames.len()];
                k += 1;
                if let Ok(sight) = pipeline.see(f) {
                    answering.observe(f.header.captured_ns, &request, &sight);
                    percept::fill(&mut out, f.header.seq, &sight, &answering);
                    std::hint::black_box(&*out);
                }
                Ok(())
            })
            .map_err(|e| anyhow!("{e}"))?;
            Ok(outcome)
        })?)
}

/// Folds both loops' statistics for `d`, draining both often: a receiver left undrained runs
/// its sender out of spare boxes, and one box would then mix ticks of two segments.
fn fold_both(
    limbic_rx: &StatsReceiver,
    limbic: &mut TickStats,
    perception_rx: &StatsReceiver,
    perception: &mut TickStats,
    d: Duration,
) {
    let until = Instant::now() + d;
    loop {
        limbic_rx.drain_into(limbic);
        perception_rx.drain_into(perception);
        if Instant::now() >= until {
            return;
        }
        std::thread::sleep(Duration::from_millis(20));
    }
}

/// Runs the harness and prints its report.
pub fn run(
    config_file: Option<&std::path::Path>,
    args: &PerceptionArgs,
) -> anyhow::Result<PerceptionReport> {
    let cpu = check_common(args.seconds, args.priority, args.cpu)?;
    anyhow::ensure!(
        args.segments >= 2 && args.segments.is_multiple_of(2),
        "--segments must be an even number, at least 2, got {}",
        args.segments
    );
    anyhow::ensure!(
        (1..=99).contains(&args.perception_priority),
        "--perception-priority must be within 1..=99, got {}",
        args.perception_priority
    );
    let limbic_args = LimbicArgs::beside(
        args.seconds,
        args.priority,
        cpu,
        args.out.clone(),
        args.json,
    );
    let loop_cfg = loop_config(config_file, &limbic_args, cpu)?;
    let frames = render(args.frames, args.seed, args.json)?;
    let mut outcome = RtOutcome::default();
    bica_rt_config::lock_memory(&loop_cfg, &mut outcome);

    let stop = Arc::new(AtomicBool::new(false));
    let on = Arc::new(AtomicBool::new(false));
    let (perception_tx, perception_rx) = stats_channel();
    let perceiving = spawn_perception_loop(
        args.perception_priority,
        frames,
        on.clone(),
        stop.clone(),
        perception_tx,
    )?;
    let (stats_tx, stats_rx) = stats_channel();
    let system = LimbicSystem::new(LimbicParams::default())?;
    let looped = spawn_limbic_loop(&loop_cfg, system, 400, &stop, stats_tx)?;
    let segment = Duration::from_secs_f64(args.seconds / f64::from(args.segments));
    let (mut without, mut with, mut perception) =
        (TickStats::new(), TickStats::new(), TickStats::new());
    for k in 0..args.segments {
        let perception_on = k % 2 == 1;
        on.store(perception_on, Ordering::Relaxed);
        let mut trash = TickStats::new();
        fold_both(
            &stats_rx,
            &mut trash,
            &perception_rx,
            &mut TickStats::new(),
            SETTLE,
        );
        let (bucket, theirs) = if perception_on {
            (&mut with, &mut perception)
        } else {
            // perception's loop still ticks, idle: not its figure
            (&mut without, &mut trash)
        };
        fold_both(&stats_rx, bucket, &perception_rx, theirs, segment);
        if !args.json {
            eprintln!(
                "bench perception: segment {}/{} ({}) done",
                k + 1,
                args.segments,
                if perception_on {
                    "with perception"
                } else {
                    "without"
                }
            );
        }
    }
    on.store(false, Ordering::Relaxed);
    stop.store(true, Ordering::Relaxed);
    let (_answers, loop_outcome) = looped
        .join()
        .map_err(|_| anyhow!("the limbic loop panicked"))??;
    let perception_outcome = perceiving
        .join()
        .map_err(|_| anyhow!("the perception loop panicked"))??;
    for w in [
        outcome.warning(),
        loop_outcome.warning(),
        perception_outcome.warning(),
    ]
    .into_iter()
    .flatten()
    {
        tracing::warn!("{w}");
    }

    bica_os::fs::private_output_dir(&args.out)
        .with_context(|| format!("--out {}", args.out.display()))?;
    let mut files = Vec::new();
    for (name, h) in [
        ("limbic-without", &without.exec),
        ("limbic-with", &with.exec),
        ("perception", &perception.exec),
    ] {
        let path = args.out.join(format!("{name}.hgrm"));
        bica_os::fs::write_private_atomically(
            &path,
            crate::hgrm::percentile_distribution(h).as_bytes(),
        )
        .with_context(|| format!("writing {}", path.display()))?;
        files.push(path.display().to_string());
    }
    let plot = args.out.join("perception.png");
    match crate::plot::draw_perception(&plot, &without.exec, &with.exec, &perception.exec) {
        Ok(()) => files.push(plot.display().to_string()),
        Err(e) => tracing::warn!("no plot: {e:#}"),
    }
    let exec_without = Figures::of(&without.exec);
    let exec_with = Figures::of(&with.exec);
    let report = PerceptionReport {
        seconds: args.seconds,
        segments: args.segments,
        cpu,
        fifo: loop_outcome.fifo,
        perception_fifo: perception_outcome.fifo,
        frames: args.frames,
        seed: args.seed,
        exec_p99_ratio: exec_with.p99_us / exec_without.p99_us.max(1e-3),
        exec_without,
        exec_with,
        wake_without: Figures::of(&without.wake),
        wake_with: Figures::of(&with.wake),
        deadline_misses_without: without.misses,
        deadline_misses_with: with.misses,
        perception_exec: Figures::of(&perception.exec),
        perception_deadline_misses: perception.misses,
        files,
    };
    let path = args.out.join("report.json");
    bica_os::fs::write_private_atomically(&path, serde_json::to_string_pretty(&report)?.as_bytes())
        .with_context(|| format!("writing {}", path.display()))?;
    print(args, &report, &path)?;
    Ok(report)
}

fn print(
    args: &PerceptionArgs,
    r: &PerceptionReport,
    path: &std::path::Path,
) -> anyhow::Result<()> {
    let mut out = std::io::stdout().lock();
    if args.json {
        writeln!(out, "{}", serde_json::to_string(r)?)?;
        return Ok(());
    }
    let class = |fifo: bool| if fifo { "SCHED_FIFO" } else { "SCHED_OTHER" };
    writeln!(
        out,
        "limbic tick beside perception (limbic on CPU {}, {}; perception {}, {} frames of seed {}):",
        r.cpu,
        class(r.fifo),
        class(r.perception_fifo),
        r.frames,
        r.seed
    )?;
    for (name, e, w, m) in [
        (
            "without perception",
            &r.exec_without,
            &r.wake_without,
            r.deadline_misses_without,
        ),
        (
            "with perception",
            &r.exec_with,
            &r.wake_with,
            r.deadline_misses_with,
        ),
    ] {
        writeln!(
            out,
            "  {name:<19} exec p50 {:>6.1} us  p99 {:>6.1} us  max {:>7.1} us | wake p99 {:>6.1} us | {m} misses",
            e.p50_us, e.p99_us, e.max_us, w.p99_us
        )?;
    }
    writeln!(
        out,
        "  limbic exec p99 with / without: {:.2} (issue 14: at most 1.10)",
        r.exec_p99_ratio
    )?;
    let p = &r.perception_exec;
    writeln!(
        out,
        "  perception tick: {} ticks, p50 {:.2} ms, p99 {:.2} ms, max {:.2} ms, {} deadline misses (budget p99 10 ms)",
        p.count,
        p.p50_us / 1e3,
        p.p99_us / 1e3,
        p.max_us / 1e3,
        r.perception_deadline_misses
    )?;
    writeln!(out, "  report: {}", path.display())?;
    Ok(())
}
