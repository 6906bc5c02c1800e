//! `bica perception`: the perception stages offline: labelled samples from the simulated world.

use std::path::PathBuf;
use std::sync::atomic::{AtomicU32, Ordering};

use anyhow::Context;
use clap::Subcommand;
use rayon::prelude::*;

use bica_perception::dataset::{self, Collector, Sample, Tally};
use bica_perception::temporal::mlp::{Mlp, Training};
use bica_perception::temporal::models::{self, Models};
use bica_shm_types::task::{Colour, Shape};

#[derive(Debug, Subcommand)]
pub enum PerceptionCommand {
    /// Collect labelled samples of the table's blocks from the simulated world, as CSV: each
    /// scene the default one with 3-6 blocks of random colours and shapes and widely varied
    /// lighting, seen by the thalamus and the visual cortex, each object labelled by the
    /// world's truth.
    Dataset {
        /// The CSV file to write (private to you; replaced if it exists).
        #[arg(long, value_name = "FILE")]
        out: PathBuf,
        /// Scenes to draw.
        #[arg(long, default_value_t = 200)]
        scenes: u32,
        /// The first scene's seed; the others follow it.
        #[arg(long, default_value_t = 1000)]
        first_seed: u64,
        /// The frames of each scene to look at (30 Hz frame numbers, comma-separated).
        #[arg(long, value_delimiter = ',', default_value = "15,45")]
        frames: Vec<u32>,
    },
    /// Train the temporal lobe's colour and shape networks (one hidden layer of 10, SGD with
    /// momentum) on a dataset, holding out a share of its scenes to report their accuracy on,
    /// and write the models file the daemon loads.
    Train {
        /// The dataset (CSV from `bica perception dataset`).
        #[arg(long, value_name = "FILE")]
        data: PathBuf,
        /// The models file to write (private to you; replaced if it exists).
        #[arg(long, value_name = "FILE")]
        out: PathBuf,
        /// The share of the scenes held out of training (0 to 0.9).
        #[arg(long, default_value_t = 0.3)]
        held_out: f64,
        /// Passes over the training samples.
        #[arg(long, default_value_t = 200)]
        epochs: usize,
        /// The seed of the split, the starting weights and the samples' order.
        #[arg(long, default_value_t = 1)]
        seed: u64,
    },
    /// Train the gesture and face networks (one hidden layer of 10, SGD with momentum) on the
    /// simulated child at play: each seed's scene with a child of each profile (normal, ADHD)
    /// answering the four games' requests, every frame labelled by the world's truth (the
    /// gesture held, whether the face shows); write the file the daemon loads.
    TrainPeople {
        /// The file to write (private to you; replaced if it exists).
        #[arg(long, value_name = "FILE")]
        out: PathBuf,
        /// Seeds to play (each with both profiles).
        #[arg(long, default_value_t = 20)]
        plays: u32,
        /// The first play's seed; the others follow it.
        #[arg(long, default_value_t = 1000)]
        first_seed: u64,
        /// Seconds of each play (5 to 600).
        #[arg(long, default_value_t = 34.0)]
        seconds: f64,
        /// Passes over the training frames.
        #[arg(long, default_value_t = 300)]
        epochs: usize,
        /// The seed of the starting weights and the frames' order.
        #[arg(long, default_value_t = 1)]
        seed: u64,
    },
}

pub fn run(command: PerceptionCommand) -> anyhow::Result<()> {
    match command {
        PerceptionCommand::Dataset {
            out,
            scenes,
            first_seed,
            frames,
        } => collect(&out, scenes, first_seed, frames),
        PerceptionCommand::Train {
            data,
            out,
            held_out,
            epochs,
            seed,
        } => train(&data, &out, held_out, epochs, seed),
        PerceptionCommand::TrainPeople {
            out,
            plays,
            first_seed,
            seconds,
            epochs,
            seed,
        } => crate::perception_people_cmd::train_people(
            &out, plays, first_seed, seconds, epochs, seed,
        ),
    }
}

/// The samples of a dataset file.
fn read_dataset(path: &std::path::Path) -> anyhow::Result<Vec<Sample>> {
    let text = std::fs::read_to_string(path)
        .with_context(|| format!("reading the dataset {}", path.display()))?;
    let samples = dataset::from_csv(&path.display().to_string(), &text)?;
    anyhow::ensure!(!samples.is_empty(), "{}: no samples", path.display());
    Ok(samples)
}

/// The scenes of `samples` split by a seeded shuffle: (training, held out).
fn split(samples: &[Sample], held_out: f64, seed: u64) -> (Vec<&Sample>, Vec<&Sample>) {
    use rand::SeedableRng;
    use rand::seq::SliceRandom;
    let mut scenes: Vec<u64> = samples.iter().map(|s| s.scene).collect();
    scenes.sort_unstable();
    scenes.dedup();
    scenes.shuffle(&mut rand_xoshiro::Xoshiro256PlusPlus::seed_from_u64(seed));
    let cut = ((scenes.len() as f64) * held_out).round() as usize;
    let test: std::collections::HashSet<u64> = scenes[..cut].iter().copied().collect();
    samples.iter().partition(|s| !test.contains(&s.scene))
}

fn train(
    data: &std::path::Path,
    out: &std::path::Path,
    held_out: f64,
    epochs: usize,
    seed: u64,
) -> anyhow::Result<()> {
    anyhow::ensure!(
        (0.0..=0.9).contains(&held_out),
        "--held-out must be 0 to 0.9, got {held_out}"
    );
    anyhow::ensure!(
        (1..=100_000).contains(&epochs),
        "--epochs must be 1 to 100000"
    );
    let samples = read_dataset(data)?;
    let (train, test) = split(&samples, held_out, seed);
    anyhow::ensure!(
        !train.is_empty(),
        "no training samples are left after the split"
    );
    let t = Training {
        epochs,
        seed,
        ..Training::default()
    };
    let colour_y = |s: &Sample| s.colour.id() as usize;
    let shape_y = |s: &Sample| s.shape.id() as usize;
    let fit = |name: &str, x: fn(&Sample) -> Vec<f32>, y: &dyn Fn(&Sample) -> usize, k: usize| {
        let xs: Vec<Vec<f32>> = train.iter().map(|s| x(s)).collect();
        let ys: Vec<usize> = train.iter().map(|s| y(s)).collect();
        let (m, losses) =
            Mlp::train(&xs, &ys, k, &t).with_context(|| format!("training the {name} network"))?;
        let acc = |set: &[&Sample]| {
            let right = set.iter().filter(|s| m.classify(&x(s)).0 == y(s)).count();
            right as f64 / set.len().max(1) as f64
        };
        eprintln!(
            "perception train: {name}: loss {:.3} -> {:.3}; right on {:.1}% of {} training and {:.1}% of {} held-out samples",
            losses.first().copied().unwrap_or(0.0),
            losses.last().copied().unwrap_or(0.0),
            100.0 * acc(&train),
            train.len(),
            100.0 * acc(&test),
            test.len()
        );
        anyhow::Ok(m)
    };
    let colour = fit(
        "colour",
        models::sample_colour,
        &colour_y,
        Colour::ALL.len(),
    )?;
    let shape = fit("shape", models::sample_shape, &shape_y, Shape::ALL.len())?;
    let trained = format!(
        "bica perception train: {} samples of {} ({} held out by scene), {epochs} epochs, seed {seed}",
        train.len(),
        data.file_name()
            .map_or_else(String::new, |n| n.to_string_lossy().into_owned()),
        test.len()
    );
    let m = Models::new(colour, shape, trained);
    bica_os::fs::write_private_atomically(out, m.to_toml().as_bytes())
        .with_context(|| format!("writing {}", out.display()))?;
    eprintln!("perception train: models written to {}", out.display());
    Ok(())
}

fn collect(
    out: &std::path::Path,
    scenes: u32,
    first: u64,
    mut frames: Vec<u32>,
) -> anyhow::Result<()> {
    anyhow::ensure!(scenes > 0, "--scenes must be at least 1");
    anyhow::ensure!(!frames.is_empty(), "--frames needs at least one frame");
    anyhow::ensure!(
        frames.iter().all(|&f| f <= 30 * 60),
        "--frames: at most frame 1800 (a minute)"
    );
    frames.sort_unstable();
    frames.dedup();
    let done = AtomicU32::new(0);
    let results: Vec<anyhow::Result<(Vec<Sample>, Tally)>> = (0..u64::from(scenes))
        .into_par_iter()
        .map_init(Collector::new, |c, k| {
            let before = c.tally;
            let samples = c.scene(first + k, &frames)?;
            let n = done.fetch_add(1, Ordering::Relaxed) + 1;
            if n.is_multiple_of(10) || n == scenes {
                eprintln!("perception dataset: {n}/{scenes} scenes");
            }
            let t = c.tally;
            Ok((
                samples,
                Tally {
                    scenes: t.scenes - before.scenes,
                    frames: t.frames - before.frames,
                    labelled: t.labelled - before.labelled,
                    unmatched: t.unmatched - before.unmatched,
                    missed: t.missed - before.missed,
                    no_table: t.no_table - before.no_table,
                },
            ))
        })
        .collect();
    let mut samples = Vec::new();
    let mut total = Tally::default();
    for r in results {
        let (s, t) = r?;
        samples.extend(s);
        total.scenes += t.scenes;
        total.frames += t.frames;
        total.labelled += t.labelled;
        total.unmatched += t.unmatched;
        total.missed += t.missed;
        total.no_table += t.no_table;
    }
    bica_os::fs::write_private_atomically(out, dataset::to_csv(&samples).as_bytes())
        .with_context(|| format!("writing {}", out.display()))?;
    eprintln!(
        "perception dataset: {} samples from {} scenes ({} frames) in {}; {} objects not one block's, {} visible blocks missed, {} frames without a table",
        samples.len(),
        total.scenes,
        total.frames,
        out.display(),
        total.unmatched,
        total.missed,
        total.no_table
    );
    Ok(())
}
