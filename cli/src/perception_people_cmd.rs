//! `bica perception train-people`: the gesture and face networks trained on the world's child
//! at play, labelled by the world's truth.

use std::path::Path;
use std::sync::atomic::{AtomicUsize, Ordering};

use anyhow::Context;
use rayon::prelude::*;

use bica_perception::gestures::model::PeopleModels;
use bica_perception::temporal::mlp::Training;
use bica_perception_lab::evaluate::{self, people};
use bica_perception_lab::people_training::{self, PersonSample};
use bica_perception_lab::play::{ChildProfile, PlaySettings};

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
            let samples = people_training::collect(s, p, seconds, PlaySettings::default())?;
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
        people_training::train(&samples, &t, trained).context("training the people networks")?;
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

/// `bica perception evaluate --people`: the person's recognition on plays of the world's child.
#[derive(Debug, Clone, clap::Args)]
pub struct PeopleArgs {
    /// Also score the people networks: each seed's play with a child of each profile, against
    /// the world's truth (answers, settled gestures, face presence, response times).
    #[arg(long)]
    pub people: bool,
    /// The people file to score (the embedded networks without it).
    #[arg(long, value_name = "FILE", requires = "people")]
    pub people_models: Option<std::path::PathBuf>,
    /// The first play's seed (5000 on: seeds `train-people` does not use by default).
    #[arg(long, default_value_t = 5000, requires = "people")]
    pub people_first_seed: u64,
    /// Seeds to play, each with both profiles.
    #[arg(long, default_value_t = 6, requires = "people")]
    pub people_plays: u32,
    /// Seconds of each play (5 to 600).
    #[arg(long, default_value_t = 60.0, requires = "people")]
    pub people_seconds: f64,
}

/// Scores the people networks as `args` ask, prints the figures, and returns the report's
/// section.
pub fn evaluate_people(args: &PeopleArgs) -> anyhow::Result<evaluate::report::Section> {
    let models = match &args.people_models {
        Some(path) => {
            let text = bica_os::fs::read_input_text(
                path,
                bica_os::fs::Input {
                    what: "a people models file",
                    max_bytes: 16 * 1024 * 1024,
                },
            )
            .with_context(|| format!("reading {}", path.display()))?;
            PeopleModels::from_toml(&path.display().to_string(), &text)?
        }
        None => PeopleModels::embedded()?,
    };
    let settings = people::PeopleSettings {
        first_seed: args.people_first_seed,
        plays: args.people_plays,
        seconds: args.people_seconds,
        threads: std::thread::available_parallelism().map_or(1, |n| n.get()),
    };
    eprintln!(
        "perception evaluate: {} plays of {} s from seed {} (both profiles)",
        2 * settings.plays,
        settings.seconds,
        settings.first_seed
    );
    let e = people::evaluate(&models, &settings, &|line| {
        eprintln!("perception evaluate: {line}");
    })?;
    print!("{}", people::summary_text(&e));
    Ok(people::section(&e))
}
