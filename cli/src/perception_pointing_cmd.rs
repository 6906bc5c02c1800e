//! `bica perception train-pointing` (the robot's pointing regression, written as the models file
//! the motor daemon points with) and the pointing sections of `bica perception evaluate`.

use std::path::Path;

use anyhow::Context;

use bica_hw::pointing::Arm;
use bica_perception::robot_pointing::{self, DEFAULT_REGION};
use bica_perception_lab::evaluate::pointing::{self, PointingSettings};
use bica_perception_lab::evaluate::report;

/// Trains the MLP 1x10 on `samples` postures of the robot's arm (and reports its share right
/// on `test` others), and writes the models file.
pub fn train_pointing(
    out: &Path,
    urdf: Option<&Path>,
    samples: usize,
    test: usize,
    epochs: usize,
    seed: u64,
) -> anyhow::Result<()> {
    anyhow::ensure!(
        (10..=1_000_000).contains(&samples),
        "--samples must be 10 to 1000000"
    );
    anyhow::ensure!(
        (1..=1_000_000).contains(&test),
        "--test must be 1 to 1000000"
    );
    anyhow::ensure!(
        (1..=100_000).contains(&epochs),
        "--epochs must be 1 to 100000"
    );
    let arm = arm_of(urdf)?;
    let train = robot_pointing::samples(&arm, &DEFAULT_REGION, samples, seed);
    let held = robot_pointing::samples(&arm, &DEFAULT_REGION, test, seed.wrapping_add(1 << 32));
    anyhow::ensure!(
        train.len() == samples && held.len() == test,
        "the arm's postures reach too little of the region to draw the samples from"
    );
    let t = bica_perception::temporal::mlp::Training {
        epochs,
        seed,
        ..robot_pointing::default_training()
    };
    eprintln!("perception train-pointing: {samples} postures, {epochs} epochs");
    let (net, losses) =
        robot_pointing::train_net(&train, &t).context("training the pointing network")?;
    let predicted: Vec<[f32; 2]> = held
        .iter()
        .map(|p| net.predict(p.target.to_array()))
        .collect();
    let misses = robot_pointing::misses(&arm, &held, &predicted);
    eprintln!(
        "perception train-pointing: loss {:.5} -> {:.5}; {:.1}% of {test} unseen targets pointed at within {} cm",
        losses.first().copied().unwrap_or(0.0),
        losses.last().copied().unwrap_or(0.0),
        100.0 * robot_pointing::right_share(&misses),
        robot_pointing::HIT_M * 100.0
    );
    let trained = format!(
        "bica perception train-pointing: {samples} postures of the arm (seed {seed}), {epochs} epochs"
    );
    let m = robot_pointing::models(&arm, DEFAULT_REGION, net, trained);
    bica_os::fs::write_private_atomically(out, m.to_toml().as_bytes())
        .with_context(|| format!("writing {}", out.display()))?;
    eprintln!(
        "perception train-pointing: models written to {}",
        out.display()
    );
    Ok(())
}

fn arm_of(urdf: Option<&Path>) -> anyhow::Result<Arm> {
    Ok(match urdf {
        Some(p) => Arm::of(&bica_hw::bioloid::Bioloid::from_file(p)?)?,
        None => Arm::embedded(),
    })
}

/// The pointing sections: Table 3.2 and the person's pointed object; prints their tables.
pub fn sections(s: &PointingSettings) -> anyhow::Result<Vec<report::Section>> {
    let e = pointing::evaluate(s, &mut |line| eprintln!("perception evaluate: {line}"))?;
    print!("{}", pointing::table_text(&e));
    Ok(pointing::sections(&e))
}
