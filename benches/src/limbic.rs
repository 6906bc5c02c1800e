//! The limbic deadline harness (`bica bench limbic`): the limbic system's tick under the
//! runtime's periodic loop at 1 kHz (SCHED_FIFO, pinned to one CPU, memory locked), fed a
//! scripted session (alternating runs of ten fast, accurate answers and ten slow, wrong ones),
//! while the load process publishes 1.5 MB frames at 30 Hz and burns CPU on every core, as the
//! perception daemon will. It records the execution time of every tick (what the deadline
//! monitor sees) and the wake-up latency.

use std::io::Write;
use std::path::{Path, PathBuf};
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::{Duration, Instant};

use anyhow::{Context, anyhow};
use serde::Serialize;

use bica_limbic::system::{Event, LimbicParams, LimbicSystem};
use bica_rt_config::{DaemonConfig, OverrunPolicy, RtOutcome, SchedPolicy};
use bica_runtime::clock::now_ns;
use bica_runtime::periodic::{LiveCounters, PeriodicLoop};
use bica_runtime::stats::{TickStats, stats_channel};

use crate::idle::{CpuResumeLatency, IdleResidency, IdleSnapshot};
use crate::ticks::{Figures, check_common, finish_load, spawn_load};

/// Options of `bica bench limbic`.
#[derive(Debug, Clone, clap::Args)]
pub struct LimbicArgs {
    /// Length of the measurement.
    #[arg(long, default_value_t = 20.0)]
    pub seconds: f64,
    /// SCHED_FIFO priority of the loop (1-99); without the privilege it runs SCHED_OTHER.
    #[arg(long, default_value_t = 80)]
    pub priority: u8,
    /// CPU the loop is pinned to (default: the last one).
    #[arg(long)]
    pub cpu: Option<usize>,
    /// Share of each core the load process keeps busy, 0-100.
    #[arg(long, default_value_t = 50, value_parser = clap::value_parser!(u8).range(0..=100))]
    pub burn_percent: u8,
    /// Limbic model parameters (TOML over the defaults, as the daemon's `--params`).
    #[arg(long, value_name = "FILE")]
    pub params: Option<PathBuf>,
    /// A new answer every this many milliseconds.
    #[arg(long, default_value_t = 400)]
    pub answer_every_ms: u64,
    /// CPU wake-up latency (us) to request of the kernel while measuring, as the daemon does
    /// (default: the configuration's `[daemons.limbic] wake_latency_us`).
    #[arg(long, value_name = "US", conflicts_with = "no_wake_latency",
          value_parser = clap::value_parser!(u32).range(0..=2_000_000_000))]
    pub wake_latency_us: Option<u32>,
    /// Request no wake-up latency, whatever the configuration says (to see what it is worth).
    #[arg(long)]
    pub no_wake_latency: bool,
    /// Hold the wake-up latency for the loop's CPU only (per-CPU PM QoS,
    /// `cpuN/power/pm_qos_resume_latency_us`, restored at the end) instead of system-wide.
    #[arg(long, conflicts_with = "no_wake_latency")]
    pub loop_cpu_only: bool,
    /// Directory for exec.hgrm, wake.hgrm, limbic.png and report.json.
    #[arg(long, default_value = "target/bench-limbic")]
    pub out: PathBuf,
    /// Print the report as one JSON object on stdout.
    #[arg(long)]
    pub json: bool,
}

impl LimbicArgs {
    /// The limbic loop as the beside-harnesses (`bench world`, `bench perception`) run it:
    /// on `cpu`, no load process, no wake-up latency request, answers every 400 ms.
    pub(crate) fn beside(seconds: f64, priority: u8, cpu: usize, out: PathBuf, json: bool) -> Self {
        Self {
            seconds,
            priority,
            cpu: Some(cpu),
            burn_percent: 0,
            params: None,
            answer_every_ms: 400,
            wake_latency_us: None,
            no_wake_latency: true,
            loop_cpu_only: false,
            out,
            json,
        }
    }
}

/// The tick's execution-time budget at p99 (issue 4), drawn on the plot.
pub const EXEC_BUDGET_US: f64 = 250.0;

/// What one run measured.
#[derive(Debug, Clone, Serialize)]
pub struct LimbicReport {
    pub seconds: f64,
    pub cpu: usize,
    pub fifo: bool,
    /// The CPU wake-up latency (us) held with the kernel while measuring, if any.
    pub wake_latency_us: Option<u32>,
    /// Where it was held: "system" (`/dev/cpu_dma_latency`) or "loop_cpu"; none without one.
    pub wake_latency_scope: Option<&'static str>,
    /// Time the CPUs spent in each idle state while measuring (empty without cpuidle).
    pub idle: Vec<IdleResidency>,
    pub model: &'static str,
    pub answers: u64,
    /// Execution time per tick.
    pub exec: Figures,
    /// Wake-up latency per tick.
    pub wake: Figures,
    pub deadline_misses: u64,
    pub missed_periods: u64,
    pub load_exit: String,
    pub files: Vec<String>,
}

/// The `k`-th answer of the script: runs of ten good answers, then ten poor ones.
fn answer(k: u64) -> Event {
    if (k / 10).is_multiple_of(2) {
        Event {
            response_time_s: 0.5,
            gesture_error: 2.0,
            correct: true,
        }
    } else {
        Event {
            response_time_s: 5.0,
            gesture_error: 50.0,
            correct: false,
        }
    }
}

/// A wake-up latency limit in force: system-wide or for the loop's CPU.
enum WakeHold {
    System(#[allow(dead_code)] bica_rt_config::WakeLatencyRequest),
    LoopCpu(#[allow(dead_code)] CpuResumeLatency),
}

/// Runs the harness and prints its report; `config_file` goes to the load process.
pub fn run(config_file: Option<&Path>, args: &LimbicArgs) -> anyhow::Result<LimbicReport> {
    let cpu = check_common(args.seconds, args.priority, args.cpu)?;
    if args.answer_every_ms == 0 {
        anyhow::bail!("--answer-every-ms must be at least 1");
    }
    // built here, so that a bad value is refused before anything starts
    let system = LimbicSystem::new(match &args.params {
        Some(p) => LimbicParams::from_file(p)?,
        None => LimbicParams::default(),
    })?;
    let model = system.model().name();
    let loop_cfg = loop_config(config_file, args, cpu)?;
    let wake_latency_us = loop_cfg.wake_latency_us;
    let mut outcome = RtOutcome::default();
    bica_rt_config::lock_memory(&loop_cfg, &mut outcome);
    let (hold, scope) = hold_wake_latency(&loop_cfg, args.loop_cpu_only, cpu, &mut outcome);

    let prefix = format!("bicalimbic{}_", std::process::id());
    let mut load = spawn_load(config_file, args.seconds, args.burn_percent, &prefix)?;
    std::thread::sleep(Duration::from_millis(300));

    let idle_before = IdleSnapshot::now();
    let stop = Arc::new(AtomicBool::new(false));
    let (stats_tx, stats_rx) = stats_channel();
    let looped = spawn_limbic_loop(&loop_cfg, system, args.answer_every_ms, &stop, stats_tx)?;
    let mut stats = TickStats::new();
    wait_folding(args, &stats_rx, &mut stats);
    stop.store(true, Ordering::Relaxed);
    let (answers, loop_outcome) = looped
        .join()
        .map_err(|_| anyhow!("the limbic loop panicked"))??;
    let idle = idle_before.residency_until(&IdleSnapshot::now(), cpu);
    stats_rx.drain_into(&mut stats);
    let load_exit = finish_load(&mut load, Duration::from_secs(5));
    drop(hold);
    for w in [outcome.warning(), loop_outcome.warning()]
        .into_iter()
        .flatten()
    {
        tracing::warn!("{w}");
    }

    let files = write_histograms(&args.out, &stats)?;
    let mut report = LimbicReport {
        seconds: args.seconds,
        cpu,
        fifo: loop_outcome.fifo,
        wake_latency_us: scope.and(wake_latency_us),
        wake_latency_scope: scope,
        idle,
        model,
        answers,
        exec: Figures::of(&stats.exec),
        wake: Figures::of(&stats.wake),
        deadline_misses: stats.misses,
        missed_periods: stats.missed_periods,
        load_exit,
        files,
    };
    draw(&args.out, &mut report, &stats);
    write_report(args, &report)?;
    Ok(report)
}

/// The loop's settings: the daemon's, pinned to `cpu`, with the wake-up latency the options or
/// else the configuration (`config_file`, or the embedded default) ask for.
pub(crate) fn loop_config(
    config_file: Option<&Path>,
    args: &LimbicArgs,
    cpu: usize,
) -> anyhow::Result<DaemonConfig> {
    let config = match config_file {
        Some(path) => bica_rt_config::load(path)?,
        None => bica_rt_config::load_default()?,
    };
    let wake_latency_us = if args.no_wake_latency {
        None
    } else {
        args.wake_latency_us
            .or_else(|| config.daemons.get("limbic").and_then(|d| d.wake_latency_us))
    };
    Ok(DaemonConfig {
        cpus: vec![cpu],
        sched: SchedPolicy::Fifo,
        priority: args.priority,
        lock_memory: true,
        wake_latency_us,
        ..DaemonConfig::new(PERIOD_NS / 1_000)
    })
}

/// `<out>/report.json`, and the report on stdout (one JSON line with `--json`, else a table).
fn write_report(args: &LimbicArgs, report: &LimbicReport) -> anyhow::Result<()> {
    let json_path = args.out.join("report.json");
    std::fs::write(&json_path, serde_json::to_string_pretty(report)?)
        .with_context(|| format!("writing {}", json_path.display()))?;
    let mut out = std::io::stdout().lock();
    if args.json {
        writeln!(out, "{}", serde_json::to_string(report)?)?;
    } else {
        print_report(&mut out, report, &args.out)?;
    }
    out.flush()?;
    Ok(())
}

/// The loop's period: 1 ms, as the daemon's.
const PERIOD_NS: u64 = 1_000_000;

/// Holds the configured wake-up latency, system-wide or for `cpu` only; what is held and where
/// ("system", "loop_cpu"). What cannot be held is a shortfall in `outcome`.
fn hold_wake_latency(
    loop_cfg: &DaemonConfig,
    loop_cpu_only: bool,
    cpu: usize,
    outcome: &mut RtOutcome,
) -> (Option<WakeHold>, Option<&'static str>) {
    match loop_cfg.wake_latency_us {
        None => (None, None),
        Some(us) if loop_cpu_only => match CpuResumeLatency::hold(cpu, us) {
            Ok(h) => (Some(WakeHold::LoopCpu(h)), Some("loop_cpu")),
            Err(e) => {
                outcome.shortfalls.push(format!(
                    "CPU {cpu}'s wake-up latency of {us} us not set ({e})"
                ));
                (None, None)
            }
        },
        Some(_) => match bica_rt_config::request_wake_latency(loop_cfg, outcome) {
            Some(r) => (Some(WakeHold::System(r)), Some("system")),
            None => (None, None),
        },
    }
}

/// The limbic system's tick in the runtime's loop, a new answer every `every` ticks; returns
/// the answers given and what of the real-time settings was in force.
pub(crate) fn spawn_limbic_loop(
    cfg: &DaemonConfig,
    mut system: LimbicSystem,
    every: u64,
    stop: &Arc<AtomicBool>,
    stats_tx: bica_runtime::stats::StatsSender,
) -> anyhow::Result<std::thread::JoinHandle<anyhow::Result<(u64, RtOutcome)>>> {
    let (cfg, stop) = (cfg.clone(), stop.clone());
    Ok(std::thread::Builder::new().name("rt-limbic".into()).spawn(
        move || -> anyhow::Result<(u64, RtOutcome)> {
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
            let mut answers = 0u64;
            l.run::<std::convert::Infallible>(now_ns() + 50_000_000, |t| {
                if t.index.is_multiple_of(every) {
                    system.perceive(&answer(answers));
                    answers += 1;
                }
                std::hint::black_box(system.step(1.0));
                Ok(())
            })
            .map_err(|e| anyhow!("{e}"))?;
            Ok((answers, outcome))
        },
    )?)
}

/// Waits `--seconds`, folding the loop's statistics into `stats`, a progress line every 5 s.
fn wait_folding(
    args: &LimbicArgs,
    stats_rx: &bica_runtime::stats::StatsReceiver,
    stats: &mut TickStats,
) {
    let began = Instant::now();
    let mut last = Instant::now();
    while began.elapsed() < Duration::from_secs_f64(args.seconds) {
        std::thread::sleep(Duration::from_millis(50));
        stats_rx.drain_into(stats);
        if !args.json && last.elapsed() >= Duration::from_secs(5) {
            last = Instant::now();
            eprintln!(
                "bench limbic: {:>4.0}/{:.0} s, {} ticks",
                began.elapsed().as_secs_f64(),
                args.seconds,
                stats.ticks
            );
        }
    }
}

/// exec.hgrm and wake.hgrm in `out`; their paths.
fn write_histograms(out: &Path, stats: &TickStats) -> anyhow::Result<Vec<String>> {
    std::fs::create_dir_all(out).with_context(|| format!("creating {}", out.display()))?;
    let mut files = Vec::new();
    for (name, h) in [("exec", &stats.exec), ("wake", &stats.wake)] {
        let path = out.join(format!("{name}.hgrm"));
        std::fs::write(&path, crate::hgrm::percentile_distribution(h))
            .with_context(|| format!("writing {}", path.display()))?;
        files.push(path.display().to_string());
    }
    Ok(files)
}

/// limbic.png in `out`, listed in the report's files when drawn.
fn draw(out: &Path, report: &mut LimbicReport, stats: &TickStats) {
    let plot_path = out.join("limbic.png");
    let title = format!(
        "limbic tick at 1 kHz, {} model{}",
        report.model,
        report
            .wake_latency_us
            .map_or(String::new(), |us| format!(", wake-up latency {us} us"))
    );
    match crate::plot::draw_limbic(&plot_path, &title, &stats.exec, &stats.wake, EXEC_BUDGET_US) {
        Ok(()) => report.files.push(plot_path.display().to_string()),
        // the figures are the result; a missing font is not worth losing them for
        Err(e) => tracing::warn!("no plot: {e:#}"),
    }
}

fn print_report(out: &mut impl Write, r: &LimbicReport, dir: &Path) -> std::io::Result<()> {
    let wake_request = match (r.wake_latency_us, r.wake_latency_scope) {
        (Some(us), Some("loop_cpu")) => format!("wake-up latency {us} us on CPU {} only", r.cpu),
        (Some(us), _) => format!("wake-up latency {us} us requested"),
        _ => "no wake-up latency request".to_owned(),
    };
    writeln!(
        out,
        "limbic tick ({} model) at 1 kHz on CPU {} ({}, {wake_request}), {} answers, load: {}",
        r.model,
        r.cpu,
        if r.fifo { "SCHED_FIFO" } else { "SCHED_OTHER" },
        r.answers,
        r.load_exit
    )?;
    writeln!(
        out,
        "{:<10} {:>8} {:>9} {:>9} {:>9} {:>9} {:>9}",
        "us", "ticks", "p50", "p90", "p99", "p99.9", "max"
    )?;
    for (name, f) in [("execution", &r.exec), ("wake-up", &r.wake)] {
        writeln!(
            out,
            "{name:<10} {:>8} {:>9.1} {:>9.1} {:>9.1} {:>9.1} {:>9.1}",
            f.count, f.p50_us, f.p90_us, f.p99_us, f.p999_us, f.max_us
        )?;
    }
    if !r.idle.is_empty() {
        writeln!(
            out,
            "idle state        all CPUs (CPU-s, entries)   CPU {} (s, entries)",
            r.cpu
        )?;
        for i in &r.idle {
            writeln!(
                out,
                "{:<16} {:>10.2} {:>12}   {:>10.2} {:>12}",
                i.state, i.all_cpus_s, i.all_cpus_entries, i.loop_cpu_s, i.loop_cpu_entries
            )?;
        }
    }
    writeln!(
        out,
        "deadline misses {}, skipped periods {}; histograms in {}",
        r.deadline_misses,
        r.missed_periods,
        dir.display()
    )
}
