//! The world-beside-limbic harness (`bica bench world`): the limbic system's tick at 1 kHz
//! under the runtime's loop (SCHED_FIFO, pinned, memory locked, as `bica bench limbic` runs it),
//! measured in alternating segments without and with the simulated world running beside it in
//! its own process (`bica world run`: physics at 400 Hz, rendering at 30 Hz). One run, the same
//! loop throughout, so the two figures share the machine's state; what differs is only the
//! world.

use std::io::{BufRead, BufReader, Write};
use std::path::PathBuf;
use std::process::{Child, ChildStdout, Command, Stdio};
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::{Duration, Instant};

use anyhow::{Context, anyhow};
use serde::Serialize;

use bica_limbic::system::{LimbicParams, LimbicSystem};
use bica_runtime::stats::{StatsReceiver, TickStats, stats_channel};

use crate::limbic::{LimbicArgs, loop_config, spawn_limbic_loop};
use crate::ticks::{Figures, check_common};

/// Options of `bica bench world`.
#[derive(Debug, Clone, clap::Args)]
pub struct WorldArgs {
    /// Length of the measurement (all segments).
    #[arg(long, default_value_t = 40.0)]
    pub seconds: f64,
    /// Segments, alternately without and with the world (an even number, at least 2).
    #[arg(long, default_value_t = 4)]
    pub segments: u32,
    /// SCHED_FIFO priority of the limbic loop (1-99).
    #[arg(long, default_value_t = 80)]
    pub priority: u8,
    /// CPU the limbic loop is pinned to (default: the last one).
    #[arg(long)]
    pub cpu: Option<usize>,
    /// Directory for report.json.
    #[arg(long, default_value = "target/bench-world")]
    pub out: PathBuf,
    /// Print the report as one JSON object on stdout.
    #[arg(long)]
    pub json: bool,
}

/// What one run measured.
#[derive(Debug, Clone, Serialize)]
pub struct WorldReport {
    pub seconds: f64,
    pub segments: u32,
    pub cpu: usize,
    pub fifo: bool,
    /// The limbic tick's execution time without the world.
    pub exec_without: Figures,
    /// ... and with the world running.
    pub exec_with: Figures,
    /// Wake-up latency without and with.
    pub wake_without: Figures,
    pub wake_with: Figures,
    /// exec p99 with / without.
    pub exec_p99_ratio: f64,
    pub deadline_misses_without: u64,
    pub deadline_misses_with: u64,
    /// The world's camera frames (render, skeletons, audio; wall clock, 2 render threads by
    /// default), as `bica world run` reports them at its end: one entry per segment with the
    /// world, beside the limbic loop.
    pub render_segments: Vec<RenderFigures>,
    /// The worst segment's p99, ms.
    pub render_p99_ms: f64,
}

/// One world run's camera frame times.
#[derive(Debug, Clone, Copy, Serialize, PartialEq)]
pub struct RenderFigures {
    pub frames: u64,
    pub p50_ms: f64,
    pub p99_ms: f64,
    pub max_ms: f64,
}

impl RenderFigures {
    /// Reads `bica world run`'s line "render: N frames timed (...), p50 X ms, p99 Y ms, max Z ms".
    fn parse(line: &str) -> Option<Self> {
        let rest = line.trim().strip_prefix("render: ")?;
        let frames = rest.split_whitespace().next()?.parse().ok()?;
        let after = |key: &str| -> Option<f64> {
            let at = rest.find(key)? + key.len();
            rest[at..].split_whitespace().next()?.parse().ok()
        };
        Some(Self {
            frames,
            p50_ms: after("p50 ")?,
            p99_ms: after("p99 ")?,
            max_ms: after("max ")?,
        })
    }
}

/// Settling time after the world starts or stops, not counted.
const SETTLE: Duration = Duration::from_millis(700);

/// Runs the harness and prints its report.
pub fn run(config_file: Option<&std::path::Path>, args: &WorldArgs) -> anyhow::Result<WorldReport> {
    let cpu = check_common(args.seconds, args.priority, args.cpu)?;
    anyhow::ensure!(
        args.segments >= 2 && args.segments.is_multiple_of(2),
        "--segments must be an even number, at least 2, got {}",
        args.segments
    );
    let limbic_args = LimbicArgs::beside(
        args.seconds,
        args.priority,
        cpu,
        args.out.clone(),
        args.json,
    );
    let loop_cfg = loop_config(config_file, &limbic_args, cpu)?;
    let mut outcome = bica_rt_config::RtOutcome::default();
    bica_rt_config::lock_memory(&loop_cfg, &mut outcome);

    // the world gets a system of its own: a private configuration with its own name prefix
    let scratch = tempfile::Builder::new()
        .prefix("bica-bench-world-")
        .tempdir()
        .context("creating a scratch directory")?;
    let world_config = scratch.path().join("world.toml");
    let mut text = match config_file {
        Some(p) => bica_os::fs::read_input_text(
            p,
            bica_os::fs::Input {
                what: "a configuration",
                max_bytes: 1024 * 1024,
            },
        )
        .with_context(|| format!("reading {}", p.display()))?,
        None => String::new(),
    };
    text.push_str(&format!(
        "\n[ipc]\nprefix = \"bicabenchworld{}_\"\n",
        std::process::id()
    ));
    bica_os::fs::write_private_atomically(&world_config, text.as_bytes())
        .context("writing the world's configuration")?;

    let system = LimbicSystem::new(LimbicParams::default())?;
    let stop = Arc::new(AtomicBool::new(false));
    let (stats_tx, stats_rx) = stats_channel();
    let looped = spawn_limbic_loop(&loop_cfg, system, 400, &stop, stats_tx)?;
    let segment = Duration::from_secs_f64(args.seconds / f64::from(args.segments));
    let (mut without, mut with) = (TickStats::new(), TickStats::new());
    let mut render_segments = Vec::new();
    let mut result = Ok(());
    for k in 0..args.segments {
        let world_on = k % 2 == 1;
        let mut world = None;
        if world_on {
            match start_world(&world_config) {
                Ok(c) => world = Some(c),
                Err(e) => {
                    result = Err(e);
                    break;
                }
            }
        }
        discard(&stats_rx, SETTLE);
        let bucket = if world_on { &mut with } else { &mut without };
        fold_for(&stats_rx, bucket, segment);
        if !args.json {
            eprintln!(
                "bench world: segment {}/{} ({}) done",
                k + 1,
                args.segments,
                if world_on {
                    "with the world"
                } else {
                    "without"
                }
            );
        }
        if let Some(w) = world {
            match stop_world(w) {
                Some(r) => render_segments.push(r),
                None => {
                    result = Err(anyhow!(
                        "`bica world run` ended without reporting its frame times"
                    ));
                    break;
                }
            }
        }
    }
    stop.store(true, Ordering::Relaxed);
    let (_answers, loop_outcome) = looped
        .join()
        .map_err(|_| anyhow!("the limbic loop panicked"))??;
    result?;
    let exec_without = Figures::of(&without.exec);
    let exec_with = Figures::of(&with.exec);
    let report = WorldReport {
        seconds: args.seconds,
        segments: args.segments,
        cpu,
        fifo: loop_outcome.fifo,
        exec_p99_ratio: exec_with.p99_us / exec_without.p99_us.max(1e-3),
        exec_without,
        exec_with,
        wake_without: Figures::of(&without.wake),
        wake_with: Figures::of(&with.wake),
        deadline_misses_without: without.misses,
        deadline_misses_with: with.misses,
        render_p99_ms: render_segments.iter().map(|r| r.p99_ms).fold(0.0, f64::max),
        render_segments,
    };
    let path = args.out.join("report.json");
    // a private file in a private directory, never written through a link
    bica_os::fs::write_private_atomically(&path, serde_json::to_string_pretty(&report)?.as_bytes())
        .with_context(|| format!("writing {}", path.display()))?;
    let mut out = std::io::stdout().lock();
    if args.json {
        writeln!(out, "{}", serde_json::to_string(&report)?)?;
    } else {
        writeln!(
            out,
            "limbic tick beside the world (CPU {cpu}, {}):",
            if report.fifo {
                "SCHED_FIFO"
            } else {
                "SCHED_OTHER"
            }
        )?;
        for (name, e, w, m) in [
            (
                "without the world",
                &report.exec_without,
                &report.wake_without,
                report.deadline_misses_without,
            ),
            (
                "with the world",
                &report.exec_with,
                &report.wake_with,
                report.deadline_misses_with,
            ),
        ] {
            writeln!(
                out,
                "  {name:<18} exec p50 {:>6.1} us  p99 {:>6.1} us  max {:>7.1} us | wake p99 {:>6.1} us | {m} misses",
                e.p50_us, e.p99_us, e.max_us, w.p99_us
            )?;
        }
        writeln!(
            out,
            "  exec p99 with / without: {:.2}",
            report.exec_p99_ratio
        )?;
        for (k, r) in report.render_segments.iter().enumerate() {
            writeln!(
                out,
                "  world camera frame, segment {}: {} frames, p50 {:.2} ms, p99 {:.2} ms, max {:.2} ms",
                2 * k + 2,
                r.frames,
                r.p50_ms,
                r.p99_ms,
                r.max_ms
            )?;
        }
        writeln!(out, "  report: {}", path.display())?;
    }
    Ok(report)
}

/// A running `bica world run`, and its stdout after the first line.
struct World {
    child: Child,
    stdout: BufReader<ChildStdout>,
}

/// Starts `bica world run` and waits until it prints its servo port (it is up).
fn start_world(config: &std::path::Path) -> anyhow::Result<World> {
    let exe = std::env::current_exe().context("locating the bica binary")?;
    let mut child = Command::new(exe)
        .arg("--config")
        .arg(config)
        .args(["world", "run", "--status-every-s", "0"])
        .stdin(Stdio::null())
        .stdout(Stdio::piped())
        .stderr(Stdio::inherit())
        .spawn()
        .context("starting `bica world run`")?;
    let stdout = child.stdout.take().context("the world's stdout")?;
    let mut world = World {
        child,
        stdout: BufReader::new(stdout),
    };
    let mut line = String::new();
    let read = world.stdout.read_line(&mut line);
    match read {
        Ok(n) if n > 0 && line.starts_with('/') => Ok(world),
        _ => {
            stop_world(world);
            Err(anyhow!(
                "`bica world run` did not start (it printed {line:?})"
            ))
        }
    }
}

/// Stops the world (SIGTERM, then SIGKILL after 5 s) and reads its frame times from the rest
/// of its stdout.
fn stop_world(mut world: World) -> Option<RenderFigures> {
    let _ = bica_os::process::kill(world.child.id() as i32, bica_os::process::SIGTERM);
    // the reader ends when the world closes its stdout, that is when it exits
    let reader = std::thread::spawn(move || {
        let mut found = None;
        for line in world.stdout.lines().map_while(Result::ok) {
            if let Some(r) = RenderFigures::parse(&line) {
                found = Some(r);
            }
        }
        found
    });
    let until = Instant::now() + Duration::from_secs(5);
    let mut exited = false;
    while Instant::now() < until {
        if let Ok(Some(_)) = world.child.try_wait() {
            exited = true;
            break;
        }
        std::thread::sleep(Duration::from_millis(20));
    }
    if !exited {
        let _ = world.child.kill();
        let _ = world.child.wait();
    }
    reader.join().ok().flatten()
}

fn discard(rx: &StatsReceiver, d: Duration) {
    let mut trash = TickStats::new();
    fold_for(rx, &mut trash, d);
}

fn fold_for(rx: &StatsReceiver, into: &mut TickStats, d: Duration) {
    let until = Instant::now() + d;
    while Instant::now() < until {
        std::thread::sleep(Duration::from_millis(20));
        rx.drain_into(into);
    }
    rx.drain_into(into);
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_worlds_frame_time_line_is_read_and_anything_else_is_not() {
        let r = RenderFigures::parse(
            "render: 291 frames timed (after the first 10), p50 5.18 ms, p99 6.31 ms, max 7.42 ms\n",
        );
        assert_eq!(
            r,
            Some(RenderFigures {
                frames: 291,
                p50_ms: 5.18,
                p99_ms: 6.31,
                max_ms: 7.42
            })
        );
        for bad in [
            "/dev/pts/3",
            "render: many frames, p50 5 ms, p99 6 ms, max 7 ms",
            "render: 3 frames timed, p50 5.1 ms, max 7 ms",
        ] {
            assert_eq!(RenderFigures::parse(bad), None, "{bad}");
        }
    }
}
