//! `bica perception`: the perception stages offline: labelled samples from the simulated world.

use std::path::PathBuf;
use std::sync::atomic::{AtomicU32, Ordering};

use anyhow::Context;
use clap::Subcommand;
use rayon::prelude::*;

use bica_perception::dataset::{self, Collector, Sample, Tally};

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
}

pub fn run(command: PerceptionCommand) -> anyhow::Result<()> {
    match command {
        PerceptionCommand::Dataset {
            out,
            scenes,
            first_seed,
            frames,
        } => collect(&out, scenes, first_seed, frames),
    }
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
