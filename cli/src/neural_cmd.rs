//! `bica neural`: run one model of the neural substrate, print CSV, optionally draw a PNG.
//! (The pictures live here, not in the library: the models stay free of I/O.)

use std::io::Write;
use std::path::{Path, PathBuf};

use anyhow::{anyhow, bail};
use clap::{Args, Subcommand};
use plotters::prelude::*;

use bica_neural::field::{FieldParams, NeuralField, add_gaussian};
use bica_neural::izhikevich::{CellType, Population, Scheme};
use bica_neural::jansen_rit::{JansenRit, JansenRitParams};
use bica_neural::network::{IzhikevichNetwork, NetworkParams};

#[derive(Debug, Subcommand)]
pub enum NeuralCommand {
    /// One Izhikevich neuron under constant current: CSV t_ms,v_mv,spike (thesis Fig 2.2).
    Izhikevich(IzhArgs),
    /// Izhikevich's 1000-neuron network: CSV t_ms,neuron of every spike (a raster).
    Network(NetArgs),
    /// A 1-D dynamic neural field preset with a stimulus: CSV step,x,u snapshots (Fig 2.7-2.8).
    Field(FieldArgs),
    /// A Jansen-Rit neural mass: CSV t_ms,y_mv of its output (Fig 2.5-2.6).
    JansenRit(JrArgs),
}

/// Longest simulation of `--ms`: 1000 s of model time (the network prints about 8 spikes per
/// ms; a plot keeps one point per ms or spike, so its memory stays in tens of MB).
const MAX_MS: u32 = 1_000_000;

/// Most steps of `bica neural field`.
const MAX_STEPS: u32 = 10_000_000;

/// Columns of the field's heat map at most: the PNG is 1000 pixels wide, so more steps are
/// sampled, not kept.
const HEAT_MAP_COLUMNS: u32 = 1000;

/// A parser of a finite number within `lo..=hi`, whose error names the range.
fn finite_in(lo: f64, hi: f64) -> impl Fn(&str) -> Result<f64, String> + Clone + Send + Sync {
    move |s: &str| {
        let v: f64 = s
            .trim()
            .parse()
            .map_err(|_| format!("`{s}` is not a number"))?;
        if v.is_finite() && (lo..=hi).contains(&v) {
            Ok(v)
        } else {
            Err(format!("{s} is not within {lo}..={hi}"))
        }
    }
}

/// [`finite_in`] for an `f32` option.
fn finite_f32_in(lo: f32, hi: f32) -> impl Fn(&str) -> Result<f32, String> + Clone + Send + Sync {
    let parse = finite_in(f64::from(lo), f64::from(hi));
    move |s: &str| parse(s).map(|v| v as f32)
}

#[derive(Debug, Args)]
pub struct IzhArgs {
    /// Cell type: regular-spiking (rs), intrinsically-bursting (ib), chattering (ch),
    /// fast-spiking (fs), low-threshold-spiking (lts), thalamo-cortical (tc), resonator (rz).
    #[arg(long = "type", default_value = "regular-spiking")]
    cell: String,
    /// Input current, -50 to 50 (the paper's figures use 0 to 20; beyond 50 the half-step
    /// scheme leaves the model's range).
    #[arg(long, default_value_t = 10.0, allow_negative_numbers = true,
          value_parser = finite_in(-50.0, 50.0))]
    current: f64,
    /// Milliseconds to simulate (1 to 1,000,000).
    #[arg(long, default_value_t = 1000, value_parser = clap::value_parser!(u32).range(1..=i64::from(MAX_MS)))]
    ms: u32,
    /// Forward-Euler sub-steps per ms instead of the paper's half-step scheme (100 = 0.01 ms;
    /// 1 to 1000).
    #[arg(long, value_parser = clap::value_parser!(u32).range(1..=1000))]
    euler_substeps: Option<u32>,
    /// Also draw the membrane potential to this PNG.
    #[arg(long, value_name = "FILE")]
    plot: Option<PathBuf>,
}

#[derive(Debug, Args)]
pub struct NetArgs {
    /// Milliseconds to simulate (1 to 1,000,000).
    #[arg(long, default_value_t = 1000, value_parser = clap::value_parser!(u32).range(1..=i64::from(MAX_MS)))]
    ms: u32,
    /// Seed of weights, heterogeneity and noise.
    #[arg(long, default_value_t = 1)]
    seed: u64,
    /// Also draw the spike raster to this PNG.
    #[arg(long, value_name = "FILE")]
    plot: Option<PathBuf>,
}

#[derive(Debug, Args)]
pub struct FieldArgs {
    /// detection, memory or selection (COSIVINA's one-layer presets).
    #[arg(long, default_value = "detection")]
    preset: String,
    /// Steps (dt = 1, tau = 20; 1 to 10,000,000).
    #[arg(long, default_value_t = 400, value_parser = clap::value_parser!(u32).range(1..=i64::from(MAX_STEPS)))]
    steps: u32,
    /// Stimulus amplitude, -100 to 100 (width 5); selection gets two, at x = 25 and 75.
    #[arg(long, default_value_t = 8.0, allow_negative_numbers = true,
          value_parser = finite_f32_in(-100.0, 100.0))]
    stimulus: f32,
    /// The stimulus is switched off after this many steps.
    #[arg(long, default_value_t = 200)]
    stimulus_steps: u32,
    /// Print a snapshot every this many steps (at least 1).
    #[arg(long, default_value_t = 10, value_parser = clap::value_parser!(u32).range(1..))]
    every: u32,
    /// Also draw the field over time (heat map; at most 1000 sampled steps) to this PNG.
    #[arg(long, value_name = "FILE")]
    plot: Option<PathBuf>,
}

#[derive(Debug, Args)]
pub struct JrArgs {
    /// External input p, 0 to 10,000 pulses/s (the thesis's range is 120 to 320).
    #[arg(long, default_value_t = 220.0, value_parser = finite_in(0.0, 10_000.0))]
    p: f64,
    /// Milliseconds to simulate (1 to 1,000,000).
    #[arg(long, default_value_t = 2000, value_parser = clap::value_parser!(u32).range(1..=i64::from(MAX_MS)))]
    ms: u32,
    /// Also draw the output to this PNG.
    #[arg(long, value_name = "FILE")]
    plot: Option<PathBuf>,
}

/// Runs one model, CSV on stdout. A write error (a reader that went away included) ends it.
pub fn run(cmd: NeuralCommand) -> anyhow::Result<()> {
    let stdout = std::io::stdout();
    let mut out = std::io::BufWriter::new(stdout.lock());
    match cmd {
        NeuralCommand::Izhikevich(a) => izhikevich(&mut out, a)?,
        NeuralCommand::Network(a) => network(&mut out, a)?,
        NeuralCommand::Field(a) => field(&mut out, a)?,
        NeuralCommand::JansenRit(a) => jansen_rit(&mut out, a)?,
    }
    out.flush()?;
    Ok(())
}

fn izhikevich(out: &mut impl Write, a: IzhArgs) -> anyhow::Result<()> {
    let cell = CellType::from_name(&a.cell).ok_or_else(|| {
        anyhow!(
            "unknown --type {:?}; one of: {}",
            a.cell,
            CellType::ALL.map(|t| t.name()).join(", ")
        )
    })?;
    let scheme = match a.euler_substeps {
        Some(n) => Scheme::Euler { substeps: n },
        None => Scheme::Paper,
    };
    let mut p = Population::uniform(1, cell.params(), scheme)?;
    // the trace is kept only for a picture
    let mut trace = Vec::with_capacity(if a.plot.is_some() { a.ms as usize } else { 0 });
    let mut fired = Vec::with_capacity(1);
    writeln!(out, "t_ms,v_mv,spike")?;
    for t in 0..a.ms {
        p.step(1.0, &[a.current], &mut fired);
        let spike = !fired.is_empty();
        // a spike is drawn at its peak, as in the paper's figures
        let v = if spike {
            bica_neural::izhikevich::V_PEAK
        } else {
            p.v[0]
        };
        writeln!(out, "{t},{v:.3},{}", u8::from(spike))?;
        if a.plot.is_some() {
            trace.push((f64::from(t), v));
        }
    }
    if let Some(file) = a.plot {
        line_plot(
            &file,
            &format!("Izhikevich {} neuron, I = {}", cell.name(), a.current),
            "membrane potential (mV)",
            &trace,
        )?;
    }
    Ok(())
}

fn network(out: &mut impl Write, a: NetArgs) -> anyhow::Result<()> {
    let mut net = IzhikevichNetwork::new(NetworkParams {
        seed: a.seed,
        ..Default::default()
    })?;
    let mut spikes = Vec::new();
    writeln!(out, "t_ms,neuron")?;
    for t in 0..a.ms {
        for &i in net.step(&[]) {
            writeln!(out, "{t},{i}")?;
            if a.plot.is_some() {
                spikes.push((t, i));
            }
        }
    }
    if let Some(file) = a.plot {
        raster(
            &file,
            &spikes,
            a.ms,
            net.len() as u32,
            net.excitatory() as u32,
        )?;
    }
    Ok(())
}

fn field(out: &mut impl Write, a: FieldArgs) -> anyhow::Result<()> {
    let params = FieldParams::preset(&a.preset).ok_or_else(|| {
        anyhow!(
            "unknown --preset {:?}; one of: detection, memory, selection",
            a.preset
        )
    })?;
    let params = FieldParams {
        noise: if a.preset == "selection" { 1.0 } else { 0.0 },
        ..params
    };
    let mut f = NeuralField::new(params)?;
    let mut input = vec![0.0; params.cols];
    let centres: &[f32] = if a.preset == "selection" {
        &[25.0, 75.0]
    } else {
        &[50.0]
    };
    for &c in centres {
        add_gaussian(
            &mut input,
            1,
            params.cols,
            params.border,
            0.0,
            c,
            a.stimulus,
            5.0,
        );
    }
    // The heat map keeps every `stride`-th step, at most HEAT_MAP_COLUMNS of them, so memory
    // does not grow with --steps.
    let stride = a.steps.div_ceil(HEAT_MAP_COLUMNS);
    let mut rows = Vec::new();
    writeln!(out, "step,x,u")?;
    for step in 0..a.steps {
        f.step(1.0, if step < a.stimulus_steps { &input } else { &[] });
        if step % a.every == 0 {
            for (x, u) in f.activation().iter().enumerate() {
                writeln!(out, "{step},{x},{u:.4}")?;
            }
        }
        if a.plot.is_some() && step % stride == 0 {
            rows.push(f.activation().to_vec());
        }
    }
    if let Some(file) = a.plot {
        heat_map(
            &file,
            &format!(
                "{} field (stimulus off after step {})",
                a.preset, a.stimulus_steps
            ),
            &rows,
            stride as usize,
        )?;
    }
    Ok(())
}

fn jansen_rit(out: &mut impl Write, a: JrArgs) -> anyhow::Result<()> {
    let mut m = JansenRit::new(JansenRitParams {
        p: a.p,
        ..Default::default()
    })?;
    let mut trace = Vec::with_capacity(if a.plot.is_some() { a.ms as usize } else { 0 });
    writeln!(out, "t_ms,y_mv")?;
    for t in 0..a.ms {
        let y = m.step(0.001, 0.0);
        writeln!(out, "{t},{y:.4}")?;
        if a.plot.is_some() {
            trace.push((f64::from(t), y));
        }
    }
    if let Some(file) = a.plot {
        line_plot(
            &file,
            &format!("Jansen-Rit neural mass, p = {}", a.p),
            "y1 - y2 (mV)",
            &trace,
        )?;
    }
    Ok(())
}

fn fail<E: std::fmt::Debug>(e: E) -> anyhow::Error {
    anyhow!("drawing: {e:?}")
}

fn line_plot(file: &Path, title: &str, y_label: &str, points: &[(f64, f64)]) -> anyhow::Result<()> {
    // plotters never ends laying out an axis over an infinite or inverted range: draw the
    // finite points, and refuse when there are none
    let finite = || points.iter().filter(|p| p.0.is_finite() && p.1.is_finite());
    let Some((lo, hi)) = finite().fold(None, |range: Option<(f64, f64)>, p| {
        Some(range.map_or((p.1, p.1), |(lo, hi)| (lo.min(p.1), hi.max(p.1))))
    }) else {
        bail!("nothing to draw into {}: no finite value", file.display());
    };
    let pad = ((hi - lo) * 0.05).max(1e-3);
    let t_end = finite().map(|p| p.0).fold(1.0, f64::max);
    let root = BitMapBackend::new(file, (1000, 400)).into_drawing_area();
    root.fill(&WHITE).map_err(fail)?;
    let mut chart = ChartBuilder::on(&root)
        .caption(title, ("sans-serif", 22))
        .margin(12)
        .x_label_area_size(40)
        .y_label_area_size(60)
        .build_cartesian_2d(0.0..t_end, (lo - pad)..(hi + pad))
        .map_err(fail)?;
    chart
        .configure_mesh()
        .x_desc("time (ms)")
        .y_desc(y_label)
        .draw()
        .map_err(fail)?;
    chart
        .draw_series(LineSeries::new(finite().copied(), BLUE.stroke_width(1)))
        .map_err(fail)?;
    root.present().map_err(fail)?;
    eprintln!("plot: {}", file.display());
    Ok(())
}

fn raster(
    file: &Path,
    spikes: &[(u32, u32)],
    ms: u32,
    neurons: u32,
    excitatory: u32,
) -> anyhow::Result<()> {
    let root = BitMapBackend::new(file, (1000, 600)).into_drawing_area();
    root.fill(&WHITE).map_err(fail)?;
    let mut chart = ChartBuilder::on(&root)
        .caption(
            "Izhikevich network: spike raster (excitatory blue, inhibitory red)",
            ("sans-serif", 22),
        )
        .margin(12)
        .x_label_area_size(40)
        .y_label_area_size(60)
        .build_cartesian_2d(0u32..ms.max(1), 0u32..neurons)
        .map_err(fail)?;
    chart
        .configure_mesh()
        .x_desc("time (ms)")
        .y_desc("neuron")
        .draw()
        .map_err(fail)?;
    chart
        .draw_series(spikes.iter().map(|&(t, i)| {
            let colour = if i < excitatory { BLUE } else { RED };
            Pixel::new((t, i), colour)
        }))
        .map_err(fail)?;
    root.present().map_err(fail)?;
    eprintln!("plot: {}", file.display());
    Ok(())
}

/// `rows[k]` is the field at step `k * stride`.
fn heat_map(file: &Path, title: &str, rows: &[Vec<f32>], stride: usize) -> anyhow::Result<()> {
    let (columns, cells) = (rows.len(), rows.first().map_or(0, Vec::len));
    if columns == 0 || cells == 0 {
        bail!("nothing to draw");
    }
    let steps = columns * stride;
    let Some((lo, hi)) = rows.iter().flatten().filter(|u| u.is_finite()).fold(
        None,
        |range: Option<(f32, f32)>, &u| {
            Some(range.map_or((u, u), |(lo, hi)| (lo.min(u), hi.max(u))))
        },
    ) else {
        bail!("nothing to draw into {}: no finite value", file.display());
    };
    let root = BitMapBackend::new(file, (1000, 500)).into_drawing_area();
    root.fill(&WHITE).map_err(fail)?;
    let mut chart = ChartBuilder::on(&root)
        .caption(
            format!("{title}: u from {lo:.1} (blue) to {hi:.1} (red)"),
            ("sans-serif", 20),
        )
        .margin(12)
        .x_label_area_size(40)
        .y_label_area_size(60)
        .build_cartesian_2d(0..steps, 0..cells)
        .map_err(fail)?;
    chart
        .configure_mesh()
        .x_desc("step")
        .y_desc("field position x")
        .disable_mesh()
        .draw()
        .map_err(fail)?;
    let span = (hi - lo).max(1e-6);
    chart
        .draw_series(rows.iter().enumerate().flat_map(|(t, row)| {
            row.iter().enumerate().map(move |(x, &u)| {
                let k = f64::from(((u - lo) / span).clamp(0.0, 1.0));
                let colour = RGBColor(
                    (255.0 * k) as u8,
                    (255.0 * (1.0 - (2.0 * k - 1.0).abs())) as u8,
                    (255.0 * (1.0 - k)) as u8,
                );
                let t = t * stride;
                Rectangle::new([(t, x), (t + stride, x + 1)], colour.filled())
            })
        }))
        .map_err(fail)?;
    root.present().map_err(fail)?;
    eprintln!("plot: {}", file.display());
    Ok(())
}
