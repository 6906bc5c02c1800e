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

#[derive(Debug, Args)]
pub struct IzhArgs {
    /// Cell type: regular-spiking (rs), intrinsically-bursting (ib), chattering (ch),
    /// fast-spiking (fs), low-threshold-spiking (lts), thalamo-cortical (tc), resonator (rz).
    #[arg(long = "type", default_value = "regular-spiking")]
    cell: String,
    /// Input current.
    #[arg(long, default_value_t = 10.0)]
    current: f64,
    /// Milliseconds to simulate.
    #[arg(long, default_value_t = 1000)]
    ms: u32,
    /// Forward-Euler sub-steps per ms instead of the paper's half-step scheme (100 = 0.01 ms).
    #[arg(long)]
    euler_substeps: Option<u32>,
    /// Also draw the membrane potential to this PNG.
    #[arg(long, value_name = "FILE")]
    plot: Option<PathBuf>,
}

#[derive(Debug, Args)]
pub struct NetArgs {
    /// Milliseconds to simulate.
    #[arg(long, default_value_t = 1000)]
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
    /// Steps (dt = 1, tau = 20).
    #[arg(long, default_value_t = 400)]
    steps: u32,
    /// Stimulus amplitude (width 5); selection gets two, at x = 25 and 75.
    #[arg(long, default_value_t = 8.0)]
    stimulus: f32,
    /// The stimulus is switched off after this many steps.
    #[arg(long, default_value_t = 200)]
    stimulus_steps: u32,
    /// Print a snapshot every this many steps.
    #[arg(long, default_value_t = 10)]
    every: u32,
    /// Also draw the field over time (heat map) to this PNG.
    #[arg(long, value_name = "FILE")]
    plot: Option<PathBuf>,
}

#[derive(Debug, Args)]
pub struct JrArgs {
    /// External input p (pulses/s).
    #[arg(long, default_value_t = 220.0)]
    p: f64,
    /// Milliseconds to simulate.
    #[arg(long, default_value_t = 2000)]
    ms: u32,
    /// Also draw the output to this PNG.
    #[arg(long, value_name = "FILE")]
    plot: Option<PathBuf>,
}

pub fn run(cmd: NeuralCommand) -> anyhow::Result<()> {
    let stdout = std::io::stdout();
    let mut out = std::io::BufWriter::new(stdout.lock());
    match cmd {
        NeuralCommand::Izhikevich(a) => {
            let cell = CellType::from_name(&a.cell).ok_or_else(|| {
                anyhow!(
                    "unknown --type {:?}; one of: {}",
                    a.cell,
                    CellType::ALL.map(|t| t.name()).join(", ")
                )
            })?;
            if !a.current.is_finite() {
                bail!("--current must be a finite number");
            }
            let scheme = match a.euler_substeps {
                Some(0) => bail!("--euler-substeps must be at least 1"),
                Some(n) => Scheme::Euler { substeps: n },
                None => Scheme::Paper,
            };
            let mut p = Population::uniform(1, cell.params(), scheme)?;
            let (mut fired, mut trace) = (Vec::with_capacity(1), Vec::with_capacity(a.ms as usize));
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
                trace.push((f64::from(t), v));
            }
            if let Some(file) = a.plot {
                line_plot(
                    &file,
                    &format!("Izhikevich {} neuron, I = {}", cell.name(), a.current),
                    "membrane potential (mV)",
                    &trace,
                )?;
            }
        }
        NeuralCommand::Network(a) => {
            let mut net = IzhikevichNetwork::new(NetworkParams {
                seed: a.seed,
                ..Default::default()
            })?;
            let mut spikes = Vec::new();
            writeln!(out, "t_ms,neuron")?;
            for t in 0..a.ms {
                for &i in net.step(&[]) {
                    writeln!(out, "{t},{i}")?;
                    spikes.push((t, i));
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
        }
        NeuralCommand::Field(a) => {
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
            if !a.stimulus.is_finite() || a.every == 0 {
                bail!("--stimulus must be finite and --every at least 1");
            }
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
            let mut rows = Vec::new();
            writeln!(out, "step,x,u")?;
            for step in 0..a.steps {
                f.step(1.0, if step < a.stimulus_steps { &input } else { &[] });
                if step % a.every == 0 {
                    for (x, u) in f.activation().iter().enumerate() {
                        writeln!(out, "{step},{x},{u:.4}")?;
                    }
                }
                rows.push(f.activation().to_vec());
            }
            if let Some(file) = a.plot {
                heat_map(
                    &file,
                    &format!(
                        "{} field (stimulus off after step {})",
                        a.preset, a.stimulus_steps
                    ),
                    &rows,
                )?;
            }
        }
        NeuralCommand::JansenRit(a) => {
            let mut m = JansenRit::new(JansenRitParams {
                p: a.p,
                ..Default::default()
            })?;
            let mut trace = Vec::with_capacity(a.ms as usize);
            writeln!(out, "t_ms,y_mv")?;
            for t in 0..a.ms {
                let y = m.step(0.001, 0.0);
                writeln!(out, "{t},{y:.4}")?;
                trace.push((f64::from(t), y));
            }
            if let Some(file) = a.plot {
                line_plot(
                    &file,
                    &format!("Jansen-Rit neural mass, p = {}", a.p),
                    "y1 - y2 (mV)",
                    &trace,
                )?;
            }
        }
    }
    out.flush()?;
    Ok(())
}

fn fail<E: std::fmt::Debug>(e: E) -> anyhow::Error {
    anyhow!("drawing: {e:?}")
}

fn line_plot(file: &Path, title: &str, y_label: &str, points: &[(f64, f64)]) -> anyhow::Result<()> {
    let (lo, hi) = points.iter().fold((f64::MAX, f64::MIN), |(lo, hi), p| {
        (lo.min(p.1), hi.max(p.1))
    });
    let pad = ((hi - lo) * 0.05).max(1e-3);
    let t_end = points.last().map_or(1.0, |p| p.0.max(1.0));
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
        .draw_series(LineSeries::new(
            points.iter().copied(),
            BLUE.stroke_width(1),
        ))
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

fn heat_map(file: &Path, title: &str, rows: &[Vec<f32>]) -> anyhow::Result<()> {
    let (steps, cells) = (rows.len(), rows.first().map_or(0, Vec::len));
    if steps == 0 || cells == 0 {
        bail!("nothing to draw");
    }
    let (lo, hi) = rows
        .iter()
        .flatten()
        .fold((f32::MAX, f32::MIN), |(lo, hi), &u| (lo.min(u), hi.max(u)));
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
                let k = f64::from((u - lo) / span);
                let colour = RGBColor(
                    (255.0 * k) as u8,
                    (255.0 * (1.0 - (2.0 * k - 1.0).abs())) as u8,
                    (255.0 * (1.0 - k)) as u8,
                );
                Rectangle::new([(t, x), (t + 1, x + 1)], colour.filled())
            })
        }))
        .map_err(fail)?;
    root.present().map_err(fail)?;
    eprintln!("plot: {}", file.display());
    Ok(())
}
