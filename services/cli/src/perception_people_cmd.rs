//! `bica perception train-people`: the gesture and face networks trained on the world's child
//! at play, labelled by the world's truth.

use std::path::Path;
use std::sync::atomic::{AtomicUsize, Ordering};

use anyhow::Context;
use rayon::prelude::*;

use bica_perception::gestures::training::{self, PersonSample};
use bica_perception::play::{ChildProfile, PlaySettings};
use bica_perception::temporal::mlp::Training;

/// The longest play the command runs (s): ten minutes of the world per seed and profile.
pub const MAX_SECONDS: f64 = 600.0;

/// Collects `plays` plays (each seed with both child profiles) of `seconds` from `first_seed`,
/// trains both networks, and writes the file.
pub fn train_people(
    out: &Path,
    plays: u32,
    first_seed: u64,
    seconds: f64,
    epochs: usize,
    seed: u64,
) -> anyhow::Result<()> {
    anyhow::ensure!(plays > 0, "--plays must be at least 1");
    anyhow::ensure!(
        (5.0..=MAX_SECONDS).contains(&seconds),
        "--seconds must be 5 to {MAX_SECONDS}, got {seconds}"
    );
    anyhow::ensure!(
        (1..=100_000).contains(&epochs),
        "--epochs must be 1 to 100000"
    );
    let jobs: Vec<(u64, ChildProfile)> = (0..u64::from(plays))
        .flat_map(|k| ChildProfile::BOTH.map(|p| (first_seed + k, p)))
        .collect();
    let done = AtomicUsize::new(0);
    let results: Vec<anyhow::Result<Vec<PersonSample>>> = jobs
        .par_iter()
        .map(|&(s, p)| {
            let samples = training::collect(s, p, seconds, PlaySettings::default())?;
            let n = done.fetch_add(1, Ordering::Relaxed) + 1;
            eprintln!(
                "perception train-people: {n}/{} plays ({} frames of seed {s}, {})",
                jobs.len(),
                samples.len(),
                p.name()
            );
            Ok(samples)
        })
        .collect();
    let mut samples = Vec::new();
    for r in results {
        samples.extend(r?);
    }
    anyhow::ensure!(!samples.is_empty(), "no frame showed the child");
    eprintln!(
        "perception train-people: training on {} frames ({} with a settled gesture)",
        samples.len(),
        samples.iter().filter(|s| s.gesture.is_some()).count()
    );
    let t = Training {
        epochs,
        seed,
        ..Training::default()
    };
    let trained = format!(
        "bica perception train-people: {plays} seeds from {first_seed} x both profiles, {seconds} s each, {} frames, {epochs} epochs, seed {seed}",
        samples.len()
    );
    let (m, report) =
        training::train(&samples, &t, trained).context("training the people networks")?;
    eprintln!(
        "perception train-people: gesture network right on {:.1}% of its {} training frames, face network on {:.1}% of {}",
        100.0 * report.gesture_accuracy,
        report.gesture_samples,
        100.0 * report.face_accuracy,
        report.face_samples
    );
    bica_os::fs::write_private_atomically(out, m.to_toml().as_bytes())
        .with_context(|| format!("writing {}", out.display()))?;
    eprintln!("perception train-people: written to {}", out.display());
    Ok(())
}
