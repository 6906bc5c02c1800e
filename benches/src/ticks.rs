//! The tick-latency harness (`bica bench ticks`).
//!
//! In one run on this machine's cores, side by side (the cyclictest method):
//! - a loop under the runtime ([`bica_runtime::PeriodicLoop`], with its statistics hand-over);
//! - a bare `clock_nanosleep(TIMER_ABSTIME)` loop, the baseline;
//!
//! both at the same period and priority on the same CPU, half a period apart so they never wake
//! together, while a second process ([`crate::load`]) publishes 1.5 MB frames at 30 Hz and burns
//! CPU. A third thread receives the load's 64 B and 1.5 MB frames and records their
//! publish-to-receive latency: with zero-copy transport the two are about the same.

use std::io::{IsTerminal, Write};
use std::path::{Path, PathBuf};
use std::process::{Child, Command};
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::{Duration, Instant};

use anyhow::{Context, anyhow};
use hdrhistogram::Histogram;
use iceoryx2::prelude::*;
use serde::Serialize;

use bica_rt_config::{DaemonConfig, OverrunPolicy, RtOutcome, SchedPolicy, SystemConfig};
use bica_runtime::clock::{now_ns, sleep_until_ns};
use bica_runtime::ipc::{Ipc, Svc};
use bica_runtime::periodic::{LiveCounters, PeriodicLoop};
use bica_runtime::stats::{MAX_TRACKABLE_NS, TickStats, stats_channel};
use bica_shm_types::KinectFrame;

use crate::probe::SmallProbe;

/// Options of `bica bench ticks`.
#[derive(Debug, Clone, clap::Args)]
pub struct TicksArgs {
    /// Length of the measurement.
    #[arg(long, default_value_t = 20.0)]
    pub seconds: f64,
    /// Period of both loops, microseconds.
    #[arg(long, default_value_t = 1000)]
    pub period_us: u64,
    /// SCHED_FIFO priority of both loops (1-99); without the privilege both run SCHED_OTHER.
    #[arg(long, default_value_t = 80)]
    pub priority: u8,
    /// CPU both loops are pinned to (default: the last one).
    #[arg(long)]
    pub cpu: Option<usize>,
    /// Share of each core the load process keeps busy, 0-100.
    #[arg(long, default_value_t = 50, value_parser = clap::value_parser!(u8).range(0..=100))]
    pub burn_percent: u8,
    /// Directory for the .hgrm histograms, the plot (ticks.png) and report.json.
    #[arg(long, default_value = "target/bench-ticks")]
    pub out: PathBuf,
    /// Print every figure as one JSON object on stdout (it is also written to `<out>/report.json`).
    #[arg(long)]
    pub json: bool,
}

/// Percentiles of one latency distribution, microseconds.
#[derive(Debug, Clone, Serialize)]
pub struct Figures {
    pub count: u64,
    pub p50_us: f64,
    pub p90_us: f64,
    pub p99_us: f64,
    pub p999_us: f64,
    pub max_us: f64,
}

impl Figures {
    pub(crate) fn of(h: &Histogram<u64>) -> Self {
        let us = |q: f64| {
            if h.is_empty() {
                0.0
            } else {
                h.value_at_quantile(q) as f64 / 1_000.0
            }
        };
        Self {
            count: h.len(),
            p50_us: us(0.5),
            p90_us: us(0.9),
            p99_us: us(0.99),
            p999_us: us(0.999),
            max_us: h.max() as f64 / 1_000.0,
        }
    }
}

/// One loop's result.
#[derive(Debug, Clone, Serialize)]
pub struct LoopResult {
    pub wake: Figures,
    pub deadline_misses: u64,
    pub missed_periods: u64,
}

/// Everything the harness measured.
#[derive(Debug, Clone, Serialize)]
pub struct Report {
    pub seconds: f64,
    pub period_us: u64,
    pub cpu: usize,
    pub fifo: bool,
    pub priority: u8,
    pub burn_percent: u8,
    pub runtime: LoopResult,
    pub baseline: LoopResult,
    /// runtime / baseline at each percentile.
    pub ratio: Ratios,
    pub transport_small: Figures,
    pub transport_large: Figures,
    pub small_bytes: usize,
    pub large_bytes: usize,
    /// large p50 / small p50.
    pub transport_p50_ratio: f64,
    /// Frames received out of order (must be 0).
    pub out_of_order: u64,
    pub load_exit: String,
    pub files: Vec<String>,
}

/// runtime / baseline per percentile.
#[derive(Debug, Clone, Serialize)]
pub struct Ratios {
    pub p50: f64,
    pub p90: f64,
    pub p99: f64,
    pub p999: f64,
    pub max: f64,
}

fn ratio(a: f64, b: f64) -> f64 {
    if b > 0.0 { a / b } else { f64::NAN }
}

fn histogram() -> Histogram<u64> {
    Histogram::new_with_bounds(1, MAX_TRACKABLE_NS, 3).expect("constant bounds")
}

/// Checks the options every harness shares; the CPU the loops run on.
pub(crate) fn check_common(
    seconds: f64,
    priority: u8,
    cpu: Option<usize>,
) -> anyhow::Result<usize> {
    if !(seconds.is_finite() && seconds > 0.0 && seconds <= 3600.0) {
        anyhow::bail!("--seconds must be within (0, 3600], got {seconds}");
    }
    if !(1..=99).contains(&priority) {
        anyhow::bail!("--priority must be within 1..=99, got {priority}");
    }
    let cpus = std::thread::available_parallelism().map_or(1, |n| n.get());
    let cpu = cpu.unwrap_or(cpus - 1);
    if cpu >= cpus {
        anyhow::bail!(
            "--cpu {cpu} does not exist (this machine has {cpus} CPUs: 0..={})",
            cpus - 1
        );
    }
    Ok(cpu)
}

/// Runs the harness and prints its report.
pub fn run(
    config: &SystemConfig,
    config_file: Option<&Path>,
    args: &TicksArgs,
) -> anyhow::Result<Report> {
    let cpu = check_common(args.seconds, args.priority, args.cpu)?;
    if args.period_us == 0 || args.period_us > 1_000_000 {
        anyhow::bail!(
            "--period-us must be within 1..=1000000, got {}",
            args.period_us
        );
    }
    let prefix = format!("bicabench{}_", std::process::id());
    let mut ipc_cfg = config.ipc.clone();
    ipc_cfg.prefix = prefix.clone();
    let loop_cfg = DaemonConfig {
        cpus: vec![cpu],
        sched: SchedPolicy::Fifo,
        priority: args.priority,
        lock_memory: true,
        ..DaemonConfig::new(args.period_us)
    };
    let mut outcome = RtOutcome::default();
    bica_rt_config::lock_memory(&loop_cfg, &mut outcome);
    let stop = Arc::new(AtomicBool::new(false));

    // 1. The transport receiver, before the load starts publishing.
    let receiver = start_receiver(&ipc_cfg, args.priority, &stop)?;
    // 2. The load process.
    let mut load = spawn_load(config_file, args.seconds, args.burn_percent, &prefix)?;
    std::thread::sleep(Duration::from_millis(300));
    // 3. Both loops, on one CPU, half a period apart.
    let start = now_ns() + 50_000_000;
    let live = Arc::new(LiveCounters::default());
    let (stats_tx, stats_rx) = stats_channel();
    let runtime_loop = spawn_runtime_loop(&loop_cfg, start, &stop, &live, stats_tx)?;
    let baseline_loop = spawn_baseline_loop(&loop_cfg, start, &stop)?;
    // 4. Wait, folding the runtime loop's statistics like a daemon's housekeeping does.
    let mut runtime_stats = TickStats::new();
    wait_folding(args, &live, &stats_rx, &mut runtime_stats);
    stop.store(true, Ordering::Relaxed);
    let (runtime_ok, loop_outcome) = runtime_loop
        .join()
        .map_err(|_| anyhow!("the runtime loop panicked"))?;
    let baseline = baseline_loop
        .join()
        .map_err(|_| anyhow!("the baseline loop panicked"))?;
    stats_rx.drain_into(&mut runtime_stats);
    let transport = receiver
        .join()
        .map_err(|_| anyhow!("the transport receiver panicked"))?
        .map_err(|e| anyhow!(e))?;
    let load_exit = finish_load(&mut load, Duration::from_secs(5));
    if !runtime_ok {
        anyhow::bail!("the runtime loop ended with an error");
    }
    warn_shortfalls(outcome.shortfalls, &loop_outcome);

    // 5. Report.
    let files = write_files(args, &runtime_stats, &baseline, &transport)?;
    let report = build_report(
        args,
        cpu,
        loop_outcome.fifo,
        &runtime_stats,
        &baseline,
        &transport,
        load_exit,
        files,
    );
    let report = write_json(&args.out, report)?;
    let mut out = std::io::stdout().lock();
    if args.json {
        writeln!(out, "{}", serde_json::to_string(&report)?)?;
    } else {
        print_report(&mut out, &report, &runtime_stats.wake, &baseline.wake)?;
    }
    out.flush()?;
    Ok(report)
}

/// Starts the thread that receives the load's frames; returns once it is subscribed.
fn start_receiver(
    ipc_cfg: &bica_rt_config::IpcConfig,
    priority: u8,
    stop: &Arc<AtomicBool>,
) -> anyhow::Result<std::thread::JoinHandle<Result<Transport, String>>> {
    let (ready_tx, ready_rx) = crossbeam_channel::bounded(1);
    let receiver = {
        let (ipc_cfg, stop) = (ipc_cfg.clone(), stop.clone());
        let priority = priority.saturating_sub(10).max(1);
        std::thread::Builder::new()
            .name("transport-rx".into())
            .spawn(move || receive_transport(&ipc_cfg, priority, &stop, ready_tx))?
    };
    ready_rx
        .recv_timeout(Duration::from_secs(10))
        .context("the transport receiver did not start")?
        .map_err(|e: String| anyhow!(e))?;
    Ok(receiver)
}

/// The loop under the runtime: [`PeriodicLoop`] with a trivial tick, from `start`.
fn spawn_runtime_loop(
    cfg: &DaemonConfig,
    start: u64,
    stop: &Arc<AtomicBool>,
    live: &Arc<LiveCounters>,
    stats_tx: bica_runtime::stats::StatsSender,
) -> anyhow::Result<std::thread::JoinHandle<(bool, RtOutcome)>> {
    let (cfg, stop, live) = (cfg.clone(), stop.clone(), live.clone());
    let period = cfg.period_us * 1_000;
    let (events_tx, events_rx) = crossbeam_channel::bounded(1024);
    Ok(std::thread::Builder::new()
        .name("rt-runtime".into())
        .spawn(move || {
            let _events_rx = events_rx;
            let mut outcome = RtOutcome::default();
            bica_rt_config::apply_thread_settings(&cfg, &mut outcome);
            bica_rt_config::prefault_stack(256 * 1024);
            let mut l = PeriodicLoop::new(
                period,
                period,
                OverrunPolicy::Skip,
                50_000_000,
                stats_tx,
                events_tx,
                live,
                stop,
            );
            let mut work = 0u64;
            let r = l.run::<std::convert::Infallible>(start, |t| {
                work = work.wrapping_add(t.index);
                Ok(())
            });
            std::hint::black_box(work);
            (r.is_ok(), outcome)
        })?)
}

/// The bare loop's result.
struct Baseline {
    wake: Histogram<u64>,
    misses: u64,
    skipped: u64,
}

/// The baseline: a bare `clock_nanosleep(TIMER_ABSTIME)` loop, half a period after `start`.
fn spawn_baseline_loop(
    cfg: &DaemonConfig,
    start: u64,
    stop: &Arc<AtomicBool>,
) -> anyhow::Result<std::thread::JoinHandle<Baseline>> {
    let (cfg, stop) = (cfg.clone(), stop.clone());
    let period = cfg.period_us * 1_000;
    Ok(std::thread::Builder::new()
        .name("rt-baseline".into())
        .spawn(move || {
            let mut outcome = RtOutcome::default();
            bica_rt_config::apply_thread_settings(&cfg, &mut outcome);
            bica_rt_config::prefault_stack(256 * 1024);
            let mut b = Baseline {
                wake: histogram(),
                misses: 0,
                skipped: 0,
            };
            let mut next = start + period / 2;
            while !stop.load(Ordering::Relaxed) {
                sleep_until_ns(next);
                let woke = now_ns();
                b.wake
                    .saturating_record((woke - next.min(woke)).min(MAX_TRACKABLE_NS));
                let end = now_ns();
                if end > next + period {
                    b.misses += 1;
                }
                next += period;
                if end >= next {
                    let k = (end - next) / period + 1;
                    next += k * period;
                    b.skipped += k;
                }
            }
            b
        })?)
}

/// Waits `--seconds`, folding the runtime loop's statistics into `stats`, with a progress line
/// on stderr (live on a terminal, every 5 s in a log).
fn wait_folding(
    args: &TicksArgs,
    live: &LiveCounters,
    stats_rx: &bica_runtime::stats::StatsReceiver,
    stats: &mut TickStats,
) {
    let began = Instant::now();
    let length = Duration::from_secs_f64(args.seconds);
    let mut last_progress = Instant::now();
    let tty = std::io::stderr().is_terminal();
    let every = Duration::from_secs(if tty { 1 } else { 5 });
    while began.elapsed() < length {
        std::thread::sleep(Duration::from_millis(50));
        stats_rx.drain_into(stats);
        if !args.json && last_progress.elapsed() >= every {
            last_progress = Instant::now();
            let line = format!(
                "bench ticks: {:>4.0}/{:.0} s, {} ticks",
                began.elapsed().as_secs_f64(),
                args.seconds,
                live.ticks.load(Ordering::Relaxed)
            );
            if tty {
                eprint!("\r{line}");
            } else {
                eprintln!("{line}");
            }
        }
    }
    if !args.json && tty {
        eprintln!();
    }
}

/// One warning for every real-time setting that was not in force.
fn warn_shortfalls(mut shortfalls: Vec<String>, loop_outcome: &RtOutcome) {
    shortfalls.extend(loop_outcome.shortfalls.iter().cloned());
    if !shortfalls.is_empty() {
        tracing::warn!(
            "{}",
            RtOutcome {
                shortfalls,
                ..Default::default()
            }
            .warning()
            .unwrap_or_default()
        );
    }
}

/// The four .hgrm files and the plot in `--out`; their paths.
fn write_files(
    args: &TicksArgs,
    runtime: &TickStats,
    baseline: &Baseline,
    transport: &Transport,
) -> anyhow::Result<Vec<String>> {
    std::fs::create_dir_all(&args.out)
        .with_context(|| format!("creating {}", args.out.display()))?;
    let mut files = Vec::new();
    for (name, h) in [
        ("runtime", &runtime.wake),
        ("baseline", &baseline.wake),
        ("transport-64B", &transport.small),
        ("transport-1.5MB", &transport.large),
    ] {
        let path = args.out.join(format!("{name}.hgrm"));
        std::fs::write(&path, crate::hgrm::percentile_distribution(h))
            .with_context(|| format!("writing {}", path.display()))?;
        files.push(path.display().to_string());
    }
    let plot_path = args.out.join("ticks.png");
    match crate::plot::draw(
        &plot_path,
        &runtime.wake,
        &baseline.wake,
        &transport.small,
        &transport.large,
        args.period_us,
    ) {
        Ok(()) => files.push(plot_path.display().to_string()),
        Err(e) => tracing::warn!("no plot: {e:#}"),
    }
    Ok(files)
}

#[allow(clippy::too_many_arguments)]
fn build_report(
    args: &TicksArgs,
    cpu: usize,
    fifo: bool,
    runtime: &TickStats,
    baseline: &Baseline,
    transport: &Transport,
    load_exit: String,
    files: Vec<String>,
) -> Report {
    let (rt, base) = (Figures::of(&runtime.wake), Figures::of(&baseline.wake));
    let (small, large) = (Figures::of(&transport.small), Figures::of(&transport.large));
    Report {
        seconds: args.seconds,
        period_us: args.period_us,
        cpu,
        fifo,
        priority: args.priority,
        burn_percent: args.burn_percent,
        ratio: Ratios {
            p50: ratio(rt.p50_us, base.p50_us),
            p90: ratio(rt.p90_us, base.p90_us),
            p99: ratio(rt.p99_us, base.p99_us),
            p999: ratio(rt.p999_us, base.p999_us),
            max: ratio(rt.max_us, base.max_us),
        },
        runtime: LoopResult {
            wake: rt,
            deadline_misses: runtime.misses,
            missed_periods: runtime.missed_periods,
        },
        baseline: LoopResult {
            wake: base,
            deadline_misses: baseline.misses,
            missed_periods: baseline.skipped,
        },
        transport_p50_ratio: ratio(large.p50_us, small.p50_us),
        transport_small: small,
        transport_large: large,
        small_bytes: std::mem::size_of::<SmallProbe>(),
        large_bytes: std::mem::size_of::<KinectFrame>(),
        out_of_order: transport.out_of_order,
        load_exit,
        files,
    }
}

/// Writes `report` to `<out>/report.json` (listing that file too) and hands it back.
fn write_json(out: &Path, mut report: Report) -> anyhow::Result<Report> {
    let json_path = out.join("report.json");
    report.files.push(json_path.display().to_string());
    std::fs::write(&json_path, serde_json::to_string_pretty(&report)?)
        .with_context(|| format!("writing {}", json_path.display()))?;
    Ok(report)
}

fn print_report(
    out: &mut impl Write,
    r: &Report,
    runtime: &Histogram<u64>,
    baseline: &Histogram<u64>,
) -> std::io::Result<()> {
    writeln!(
        out,
        "bica bench ticks: {} s, {} us period, CPU {}, {} priority {}, load process at {}% per core + 30 Hz 1.5 MB frames",
        r.seconds,
        r.period_us,
        r.cpu,
        if r.fifo {
            "SCHED_FIFO"
        } else {
            "SCHED_OTHER (no RT privilege)"
        },
        r.priority,
        r.burn_percent
    )?;
    writeln!(
        out,
        "\nwake-up latency (us)   count      p50      p90      p99    p99.9      max   misses  skipped"
    )?;
    for (name, l) in [("runtime loop", &r.runtime), ("bare baseline", &r.baseline)] {
        let w = &l.wake;
        writeln!(
            out,
            "{name:<20} {:>7} {:>8.1} {:>8.1} {:>8.1} {:>8.1} {:>8.1} {:>8} {:>8}",
            w.count,
            w.p50_us,
            w.p90_us,
            w.p99_us,
            w.p999_us,
            w.max_us,
            l.deadline_misses,
            l.missed_periods
        )?;
    }
    let q = &r.ratio;
    writeln!(
        out,
        "{:<20} {:>7} {:>8.2} {:>8.2} {:>8.2} {:>8.2} {:>8.2}",
        "ratio runtime/base", "", q.p50, q.p90, q.p99, q.p999, q.max
    )?;
    writeln!(
        out,
        "\ncross-process transport (us)  count      p50      p90      p99    p99.9      max"
    )?;
    for (name, f) in [
        (format!("{} B frame", r.small_bytes), &r.transport_small),
        (format!("{} B frame", r.large_bytes), &r.transport_large),
    ] {
        writeln!(
            out,
            "{name:<28} {:>6} {:>8.1} {:>8.1} {:>8.1} {:>8.1} {:>8.1}",
            f.count, f.p50_us, f.p90_us, f.p99_us, f.p999_us, f.max_us
        )?;
    }
    writeln!(
        out,
        "\nruntime p99 / baseline p99 = {:.2} (target <= 1.5)",
        q.p99
    )?;
    writeln!(
        out,
        "1.5 MB p50 / 64 B p50      = {:.2} (target <= 2.0)",
        r.transport_p50_ratio
    )?;
    writeln!(
        out,
        "frames out of order: {}; load process: {}",
        r.out_of_order, r.load_exit
    )?;
    writeln!(
        out,
        "\nruntime loop, percentile distribution:\n{}",
        crate::hgrm::percentile_distribution(runtime)
    )?;
    writeln!(
        out,
        "bare baseline, percentile distribution:\n{}",
        crate::hgrm::percentile_distribution(baseline)
    )?;
    writeln!(out, "files: {}", r.files.join(", "))
}

/// Starts the load process for `seconds` (plus one) at `burn_percent`.
pub(crate) fn spawn_load(
    config_file: Option<&Path>,
    seconds: f64,
    burn_percent: u8,
    prefix: &str,
) -> anyhow::Result<Child> {
    let exe = std::env::current_exe().context("locating the bica binary")?;
    let mut cmd = Command::new(exe);
    if let Some(f) = config_file {
        cmd.arg("--config").arg(f);
    }
    cmd.args(["bench", "load", "--prefix", prefix])
        .arg("--seconds")
        .arg(format!("{}", seconds + 1.0))
        .arg("--burn-percent")
        .arg(burn_percent.to_string());
    cmd.spawn().context("starting the load process")
}

/// Waits for the load process to end (stopping it after `grace`); how it ended.
pub(crate) fn finish_load(child: &mut Child, grace: Duration) -> String {
    let until = Instant::now() + grace;
    loop {
        match child.try_wait() {
            Ok(Some(s)) if s.success() => return "exited cleanly".into(),
            Ok(Some(s)) => return format!("failed: {s}"),
            Ok(None) if Instant::now() < until => std::thread::sleep(Duration::from_millis(20)),
            _ => {
                // our own unreaped child, so the pid is still its own
                let _ = bica_os::process::kill(child.id() as i32, bica_os::process::SIGTERM);
                let _ = child.wait();
                return "stopped by the harness".into();
            }
        }
    }
}

struct Transport {
    small: Histogram<u64>,
    large: Histogram<u64>,
    out_of_order: u64,
}

fn receive_transport(
    ipc_cfg: &bica_rt_config::IpcConfig,
    priority: u8,
    stop: &AtomicBool,
    ready: crossbeam_channel::Sender<Result<(), String>>,
) -> Result<Transport, String> {
    let setup = || -> anyhow::Result<_> {
        let rx_cfg = DaemonConfig {
            sched: SchedPolicy::Fifo,
            priority,
            ..DaemonConfig::new(1000)
        };
        let mut outcome = RtOutcome::default();
        bica_rt_config::apply_thread_settings(&rx_cfg, &mut outcome);
        let ipc = Ipc::new(ipc_cfg, "bench-rx")?;
        let small = &crate::probe_streams::small();
        let large = &crate::probe_streams::large();
        Ok((
            ipc.subscriber::<SmallProbe>(small)?,
            ipc.subscriber::<KinectFrame>(large)?,
            ipc.listener(small)?,
            ipc.listener(large)?,
            ipc,
        ))
    };
    let (mut small_sub, mut large_sub, small_l, large_l, _ipc) = match setup() {
        Ok(v) => {
            let _ = ready.send(Ok(()));
            v
        }
        Err(e) => {
            let msg = format!("transport receiver: {e:#}");
            let _ = ready.send(Err(msg.clone()));
            return Err(msg);
        }
    };
    let waitset = WaitSetBuilder::new()
        .signal_handling_mode(SignalHandlingMode::Disabled)
        .create::<Svc>()
        .map_err(|e| format!("{e:?}"))?;
    let g_small = waitset
        .attach_notification(&small_l)
        .map_err(|e| format!("{e:?}"))?;
    let g_large = waitset
        .attach_notification(&large_l)
        .map_err(|e| format!("{e:?}"))?;
    let mut t = Transport {
        small: histogram(),
        large: histogram(),
        out_of_order: 0,
    };
    let (mut last_small, mut last_large) = (0u64, 0u64);
    while !stop.load(Ordering::Relaxed) {
        let _ = waitset.wait_and_process_once_with_timeout(
            |id| {
                if id.has_event_from(&g_small) {
                    let _ = small_l.try_wait(|_| {});
                    record(
                        &mut small_sub,
                        &mut t.small,
                        &mut last_small,
                        &mut t.out_of_order,
                    );
                }
                if id.has_event_from(&g_large) {
                    let _ = large_l.try_wait(|_| {});
                    record(
                        &mut large_sub,
                        &mut t.large,
                        &mut last_large,
                        &mut t.out_of_order,
                    );
                }
                CallbackProgression::Continue
            },
            Duration::from_millis(100),
        );
    }
    Ok(t)
}

/// Records the publish-to-receive latency of every waiting frame, counting any that arrive out
/// of order.
fn record<T: bica_shm_types::Frame>(
    sub: &mut bica_runtime::FrameSubscriber<T>,
    latency: &mut Histogram<u64>,
    last_seq: &mut u64,
    out_of_order: &mut u64,
) {
    while let Ok(Some(sample)) = sub.receive() {
        let now = now_ns();
        let h = *sample.payload().header();
        latency.saturating_record(now.saturating_sub(h.published_ns).max(1));
        if h.seq <= *last_seq {
            *out_of_order += 1;
        }
        *last_seq = h.seq;
    }
}
