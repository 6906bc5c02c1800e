//! `bica limbic watch`: the running limbic daemon's state, read from its shared-memory stream,
//! a line per interval, optionally with the amygdala's field drawn in the terminal.
//! `bica limbic compare`: one scripted session played offline on both computational models, the
//! regions' scores side by side (thesis Table 4.4), optionally plotted.

use std::path::Path;
use std::time::{Duration, Instant};

use anyhow::Context;
use bica_limbic::session::{Script, SessionReport, play_traced};
use bica_limbic::substrate::ModelKind;
use bica_limbic::system::LimbicParams;

use bica_limbic::emotion::Emotion;
use bica_limbic::equations::Gesture;
use bica_rt_config::SystemConfig;
use bica_runtime::Ipc;
use bica_shm_types::{LimbicState, PLANE_SNAPSHOT};

/// What `bica limbic` does.
#[derive(Debug, clap::Subcommand)]
pub enum LimbicCommand {
    /// Print the limbic daemon's state once per interval: emotion (A, V, label, rew_am),
    /// memory (p, epi_resp, J), the basal ganglia's last choice, the tissue's rates.
    Watch {
        /// Stop after this many lines (0: until Ctrl-C).
        #[arg(long, default_value_t = 0)]
        count: u64,
        /// Milliseconds between lines.
        #[arg(long, default_value_t = 1000)]
        interval_ms: u64,
        /// Also draw the amygdala's field (arousal up, valence right) in shades.
        #[arg(long)]
        map: bool,
        /// Give up when no state has come for this many seconds.
        #[arg(long, default_value_t = 10.0)]
        timeout_s: f64,
    },
    /// Play one scripted session (answers from a child doing well, then poorly, then mixed)
    /// through the limbic system on the neural-field model and on the neural-mass model, and
    /// print what each region made of it side by side (thesis Table 4.4). Runs offline, no
    /// daemons, as fast as the machine goes.
    Compare {
        /// Answers per phase (three phases).
        #[arg(long, default_value_t = 12)]
        per_phase: usize,
        /// Seed of the answers' times and errors.
        #[arg(long, default_value_t = 7)]
        seed: u64,
        /// Limbic parameters (TOML over the defaults; its model.kind is overridden).
        #[arg(long)]
        params: Option<std::path::PathBuf>,
        /// Also draw both sessions (amygdala peak, p, epi_resp over time) into this PNG.
        #[arg(long)]
        plot: Option<std::path::PathBuf>,
    },
}

/// One line of the state.
fn line(s: &LimbicState) -> String {
    let emotion = Emotion::from_number(s.emotion).map_or("?", Emotion::name);
    let gesture = Gesture::ALL
        .get(s.gesture as usize)
        .filter(|_| s.action_set != 0)
        .map_or("-", |g| g.name());
    format!(
        "tick {:>8}  events {:>4}  A {:+.2} V {:+.2} {:<9} rew_am {:.2}  p {:.2} epi {:.2} J {:.2}  \
         s{} a{} {:<16} rew_bg {:.2}  rates {:.0}/{:.0}/{:.0} Hz  percept {}",
        s.tick,
        s.events,
        s.arousal,
        s.valence,
        emotion,
        s.reward_amygdala,
        s.performance,
        s.episodic_response,
        s.cost,
        s.bg_state,
        s.action_set,
        gesture,
        s.reward_bg,
        s.rates_hz[0],
        s.rates_hz[1],
        s.rates_hz[2],
        if s.percept_age_ms < 0.0 {
            "none yet".to_owned()
        } else {
            format!("{:.0} ms ago", s.percept_age_ms)
        },
    )
}

/// The amygdala's snapshot as rows of shades, high arousal on top.
fn map(s: &LimbicState) -> String {
    const SHADES: &[u8] = b" .:-=+*#%@";
    let mut out = String::new();
    for r in (0..PLANE_SNAPSHOT).rev() {
        out.push_str("  |");
        for c in 0..PLANE_SNAPSHOT {
            let u = s.amygdala_field[r * PLANE_SNAPSHOT + c];
            // activation from -5 (rest) to +5 and above
            let k = (((u + 5.0) / 10.0).clamp(0.0, 1.0) * (SHADES.len() - 1) as f32) as usize;
            out.push(SHADES[k] as char);
            out.push(SHADES[k] as char);
        }
        out.push_str("|\n");
    }
    out
}

pub fn run(config: &SystemConfig, command: LimbicCommand) -> anyhow::Result<()> {
    match command {
        LimbicCommand::Watch {
            count,
            interval_ms,
            map,
            timeout_s,
        } => watch(config, count, interval_ms, map, timeout_s),
        LimbicCommand::Compare {
            per_phase,
            seed,
            params,
            plot,
        } => compare(per_phase, seed, params.as_deref(), plot.as_deref()),
    }
}

fn watch(
    config: &SystemConfig,
    count: u64,
    interval_ms: u64,
    draw: bool,
    timeout_s: f64,
) -> anyhow::Result<()> {
    anyhow::ensure!(
        timeout_s.is_finite() && timeout_s > 0.0,
        "--timeout-s must be a positive number of seconds, got {timeout_s}"
    );
    anyhow::ensure!(interval_ms > 0, "--interval-ms must be at least 1");
    let ipc = Ipc::new(&config.ipc, &format!("bica-watch-{}", std::process::id()))?;
    let mut states = ipc.subscriber::<LimbicState>(config.stream("limbic_state")?)?;
    let (mut printed, mut last_seen) = (0u64, Instant::now());
    loop {
        std::thread::sleep(Duration::from_millis(interval_ms));
        match states.latest()? {
            Some(sample) => {
                let s = sample.payload();
                last_seen = Instant::now();
                outln!("{}", line(s))?;
                if draw {
                    outln!("{}", map(s).trim_end_matches('\n'))?;
                }
                printed += 1;
                if count > 0 && printed >= count {
                    return Ok(());
                }
            }
            None if last_seen.elapsed().as_secs_f64() > timeout_s => {
                anyhow::bail!(
                    "no limbic state for {timeout_s} s on {}: is bica-limbic running (bica run)?",
                    config.stream("limbic_state")?.service
                );
            }
            None => {}
        }
    }
}

/// One model's session: its report, the wall time per tick, and a trace every 10 ms of (t s,
/// peak arousal, peak valence, p, epi_resp).
struct Played {
    report: SessionReport,
    tick_us: f64,
    trace: Vec<[f32; 5]>,
}

fn compare(
    per_phase: usize,
    seed: u64,
    params: Option<&Path>,
    plot: Option<&Path>,
) -> anyhow::Result<()> {
    anyhow::ensure!(
        (1..=1000).contains(&per_phase),
        "--per-phase must be 1..=1000 answers, got {per_phase}"
    );
    let base = match params {
        Some(path) => LimbicParams::from_file(path)?,
        None => LimbicParams::default(),
    };
    let script = Script::three_phases(per_phase, seed);
    let seconds = (script.events.len() * script.period_ms) as f64 / 1000.0;
    let mut played = Vec::new();
    for kind in ModelKind::ALL {
        eprint!(
            "playing {seconds:.0} s of answers on the {} model ... ",
            kind.name()
        );
        let mut p = base.clone();
        p.model.kind = kind;
        let mut trace = Vec::new();
        let started = Instant::now();
        let report = play_traced(&p, &script, |t| {
            if t.tick % 10 == 0 {
                let (a, h) = (&t.amygdala, &t.hippocampus);
                trace.push([
                    t.tick as f32 / 1000.0,
                    a.peak_arousal,
                    a.peak_valence,
                    h.performance,
                    h.episodic_response,
                ]);
            }
        })
        .with_context(|| format!("the {} model", kind.name()))?;
        let wall = started.elapsed().as_secs_f64();
        eprintln!("{wall:.1} s");
        played.push(Played {
            tick_us: wall * 1e6 / report.ticks.max(1) as f64,
            report,
            trace,
        });
    }
    outln!(
        "scripted session: {} answers ({per_phase} good, {per_phase} poor, {per_phase} mixed; \
         seed {seed}), {:.1} s apart, {seconds:.0} s of limbic time",
        script.events.len(),
        script.period_ms as f64 / 1000.0,
    )?;
    outln!("{}", table(&played).trim_end_matches('\n'))?;
    if let Some(file) = plot {
        draw_sessions(file, &played)?;
    }
    Ok(())
}

/// The side-by-side table, a row per score.
fn table(played: &[Played]) -> String {
    let row = |region: &str, what: &str, cell: &dyn Fn(&Played) -> String| {
        let cells: String = played.iter().map(|p| format!("{:>14}", cell(p))).collect();
        format!("{region:<14}{what:<34}{cells}\n")
    };
    let pct = |x: f32| format!("{:.1} %", 100.0 * x);
    let mut out = row("", "", &|p| p.report.model.name().to_owned());
    out += &row("amygdala", "emotion = appraisal's label", &|p| {
        pct(p.report.emotion_agreement)
    });
    out += &row("", "label reached after (ms)", &|p| {
        format!("{:.0}", p.report.emotion_settle_ms)
    });
    out += &row("", "peak to appraisal (A-V units)", &|p| {
        format!("{:.3}", p.report.peak_error)
    });
    out += &row("hippocampus", "epi_resp within 0.15 of p", &|p| {
        pct(p.report.recall_agreement)
    });
    out += &row("", "mean J (eq 4.8)", &|p| {
        format!("{:.3}", p.report.mean_cost)
    });
    out += &row("basal ganglia", "state = its input's state", &|p| {
        pct(p.report.state_agreement)
    });
    out += &row("", "mean rew_bg (eq 4.12)", &|p| {
        format!("{:.3}", p.report.mean_reward_bg)
    });
    out += &row("", "decisions", &|p| p.report.decisions.to_string());
    out += &row("at the end", "emotion", &|p| {
        p.report.final_emotion.name().to_owned()
    });
    out += &row("", "p / epi_resp", &|p| {
        format!(
            "{:.2} / {:.2}",
            p.report.final_performance, p.report.final_episodic_response
        )
    });
    out += &row("", "state", &|p| {
        p.report
            .final_state
            .map_or("-".to_owned(), |s| format!("s{}", s.index() + 1))
    });
    out += &row("compute", "wall time per tick (us)", &|p| {
        format!("{:.1}", p.tick_us)
    });
    out
}

/// Both sessions, one panel per model: the amygdala's peak (arousal, valence) and the
/// hippocampus's p and epi_resp over the session's time.
fn draw_sessions(file: &Path, played: &[Played]) -> anyhow::Result<()> {
    use plotters::prelude::*;
    let fail = |e: &dyn std::fmt::Debug| anyhow::anyhow!("drawing {}: {e:?}", file.display());
    let root = BitMapBackend::new(file, (1200, 800)).into_drawing_area();
    root.fill(&WHITE).map_err(|e| fail(&e))?;
    let t_end = played
        .iter()
        .filter_map(|p| p.trace.last())
        .map(|t| f64::from(t[0]))
        .fold(1.0, f64::max);
    let series: [(&str, usize, RGBColor); 4] = [
        ("peak arousal", 1, RGBColor(200, 30, 30)),
        ("peak valence", 2, RGBColor(30, 90, 200)),
        ("p", 3, RGBColor(30, 150, 60)),
        ("epi_resp", 4, RGBColor(150, 80, 160)),
    ];
    for (area, p) in root.split_evenly((played.len(), 1)).iter().zip(played) {
        let mut chart = ChartBuilder::on(area)
            .caption(
                format!(
                    "{} model: the amygdala's peak and the hippocampus's memory",
                    p.report.model.name()
                ),
                ("sans-serif", 20),
            )
            .margin(10)
            .x_label_area_size(35)
            .y_label_area_size(50)
            .build_cartesian_2d(0.0..t_end, -1.05..1.05)
            .map_err(|e| fail(&e))?;
        chart
            .configure_mesh()
            .x_desc("session time (s)")
            .draw()
            .map_err(|e| fail(&e))?;
        for (name, k, colour) in series {
            chart
                .draw_series(LineSeries::new(
                    p.trace.iter().map(|t| (f64::from(t[0]), f64::from(t[k]))),
                    colour.stroke_width(2),
                ))
                .map_err(|e| fail(&e))?
                .label(name)
                .legend(move |(x, y)| PathElement::new([(x, y), (x + 16, y)], colour));
        }
        chart
            .configure_series_labels()
            .position(SeriesLabelPosition::LowerLeft)
            .background_style(WHITE.mix(0.8))
            .border_style(BLACK)
            .draw()
            .map_err(|e| fail(&e))?;
    }
    root.present().map_err(|e| fail(&e))?;
    eprintln!("plot: {}", file.display());
    Ok(())
}
