//! `bica perception`: the perception stages offline: labelled samples from the simulated world,
//! the temporal lobe's networks trained on them, and its classifiers compared.

use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicU32, Ordering};

use anyhow::Context;
use clap::Subcommand;
use rayon::prelude::*;

use bica_perception::temporal::mlp::{Mlp, Training};
use bica_perception::temporal::models::Models;
use bica_perception_lab::dataset::{self, Collector, Sample, Tally};
use bica_perception_lab::evaluate::{self, Model, Settings, report};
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
    /// gesture held, whether the face shows); write the file the daemon loads. The embedded
    /// networks were trained with these defaults.
    TrainPeople {
        /// The file to write (private to you; replaced if it exists).
        #[arg(long, value_name = "FILE")]
        out: PathBuf,
        /// Seeds to play (each with both profiles).
        #[arg(long, default_value_t = 16)]
        plays: u32,
        /// The first play's seed; the others follow it.
        #[arg(long, default_value_t = 1000)]
        first_seed: u64,
        /// Seconds of each play (5 to 600).
        #[arg(long, default_value_t = 60.0)]
        seconds: f64,
        /// Passes over the training frames.
        #[arg(long, default_value_t = 300)]
        epochs: usize,
        /// The seed of the starting weights and the frames' order.
        #[arg(long, default_value_t = 1)]
        seed: u64,
    },
    /// Train the robot's pointing regression (thesis 3.3.2.2: an MLP with one hidden layer of
    /// 10, SGD with momentum) on postures of its own arm (the robot description's kinematics),
    /// from a target's location in the torso frame to the shoulder's pitch and roll, and write
    /// the models file the motor daemon points with. The embedded default was trained with
    /// these defaults.
    TrainPointing {
        /// The file to write (private to you; replaced if it exists).
        #[arg(long, value_name = "FILE")]
        out: PathBuf,
        /// The robot description (URDF) whose arm to train for; the embedded one by default.
        #[arg(long, value_name = "FILE")]
        urdf: Option<PathBuf>,
        /// Postures to train on.
        #[arg(long, default_value_t = 2000)]
        samples: usize,
        /// Other postures to report the share pointed at on.
        #[arg(long, default_value_t = 1000)]
        test: usize,
        /// Passes over the postures.
        #[arg(long, default_value_t = 400)]
        epochs: usize,
        /// The seed of the postures, the starting weights and their order.
        #[arg(long, default_value_t = 1)]
        seed: u64,
    },
    /// Compare the temporal lobe's classifiers (thesis Table 3.1): the MLP, an SVM, kNN, naive
    /// Bayes and a decision tree on the MLP's features, and a small CNN on the objects' image
    /// patches, each trained on one set and scored on another for colour and shape. Prints
    /// the table (measured beside the thesis's figures) to stdout; with --report, writes
    /// evaluation.md (the table, the confusion matrices, per-class ROC areas), roc.png and
    /// confusion.png (the MLP's and CNN's, Fig 3.14).
    ///
    /// Either --train and --test (a test set made with other seeds, e.g. `bica perception
    /// dataset --first-seed 5000`: scenes never used in training), or --data with a share of
    /// its scenes held out. With --pointing, the pointing sections too (Table 3.2's
    /// regressions, the person's pointed object on plays of unseen seeds); with --people, the
    /// person's gestures, answers and face on plays of the world's child. Either alone runs only
    /// its sections.
    Evaluate {
        /// The training set (CSV from `bica perception dataset`).
        #[arg(long, value_name = "FILE", requires = "test", conflicts_with = "data")]
        train: Option<PathBuf>,
        /// The test set.
        #[arg(long, value_name = "FILE", requires = "train", conflicts_with = "data")]
        test: Option<PathBuf>,
        /// One dataset, split by scene into training and test sets.
        #[arg(long, value_name = "FILE", required_unless_present_any = ["train", "pointing", "people"])]
        data: Option<PathBuf>,
        /// With --data: the share of its scenes held out for the test (0.05 to 0.9).
        #[arg(long, default_value_t = 0.3)]
        held_out: f64,
        /// The seed of the split (with --data) and of every model's training.
        #[arg(long, default_value_t = 1)]
        seed: u64,
        /// The MLP's passes over the training samples.
        #[arg(long, default_value_t = 200)]
        epochs: usize,
        /// The CNN's passes over the training samples.
        #[arg(long, default_value_t = 30)]
        cnn_epochs: usize,
        /// The models to compare (comma-separated).
        #[arg(
            long,
            value_enum,
            value_delimiter = ',',
            default_value = "svm,knn,tree,bayes,mlp,cnn"
        )]
        models: Vec<ModelArg>,
        /// A directory (created private to you; a symbolic link is refused) for
        /// evaluation.md, roc.png and confusion.png; files there of those names are replaced.
        #[arg(long, value_name = "DIR")]
        report: Option<PathBuf>,
        /// Add the pointing sections.
        #[arg(long)]
        pointing: bool,
        /// Pointing: plays of the person's pointing (each seed with both profiles).
        #[arg(long, default_value_t = 6)]
        pointing_plays: u32,
        /// Pointing: the first play's seed (the training sets use 1000-1299).
        #[arg(long, default_value_t = 7000)]
        pointing_first_seed: u64,
        /// Pointing: seconds of each play (5 to 600).
        #[arg(long, default_value_t = 40.0)]
        pointing_seconds: f64,
        #[command(flatten)]
        people: crate::perception_people_cmd::PeopleArgs,
    },
    /// Print what the running perception daemon sees, a line per interval: the objects with
    /// their classes, the person's gesture and face, the object pointed at, the latest answer
    /// and eq 3.4's performance. With --plot, also the annotated view as a PNG, rewritten each
    /// interval.
    Watch {
        /// Also draw the annotated view into this PNG (private to you; a link is refused):
        /// the colour image, each object's classes at its place, the skeleton, the pointing
        /// ray, the gesture, the face and the latest answer.
        #[arg(long, value_name = "FILE")]
        plot: Option<PathBuf>,
        /// Stop after this many lines (0: until Ctrl-C).
        #[arg(long, default_value_t = 0)]
        count: u64,
        /// Milliseconds between lines.
        #[arg(long, default_value_t = 1000)]
        interval_ms: u64,
        /// Give up when no percept has come for this many seconds.
        #[arg(long, default_value_t = 10.0)]
        timeout_s: f64,
    },
}

/// A model's name on the command line.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum ModelArg {
    /// Support vector machine (RBF kernel, one against the rest).
    Svm,
    /// k nearest neighbours (k = 5).
    Knn,
    /// Decision tree (Gini).
    Tree,
    /// Gaussian naive Bayes.
    Bayes,
    /// The thesis's MLP (one hidden layer of 10).
    Mlp,
    /// The CNN on the image patches.
    Cnn,
}

impl From<ModelArg> for Model {
    fn from(m: ModelArg) -> Self {
        match m {
            ModelArg::Svm => Model::Svm,
            ModelArg::Knn => Model::Knn,
            ModelArg::Tree => Model::DecisionTree,
            ModelArg::Bayes => Model::NaiveBayes,
            ModelArg::Mlp => Model::Mlp,
            ModelArg::Cnn => Model::Cnn,
        }
    }
}

pub fn run(command: PerceptionCommand, config: Option<&Path>) -> anyhow::Result<()> {
    match command {
        PerceptionCommand::Watch {
            plot,
            count,
            interval_ms,
            timeout_s,
        } => crate::perception_watch::watch(
            &bica_runtime::daemon::load_config(config)?,
            count,
            interval_ms,
            plot.as_deref(),
            timeout_s,
        ),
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
        PerceptionCommand::TrainPointing {
            out,
            urdf,
            samples,
            test,
            epochs,
            seed,
        } => crate::perception_pointing_cmd::train_pointing(
            &out,
            urdf.as_deref(),
            samples,
            test,
            epochs,
            seed,
        ),
        PerceptionCommand::Evaluate {
            train,
            test,
            data,
            held_out,
            seed,
            epochs,
            cnn_epochs,
            models,
            report,
            pointing,
            pointing_plays,
            pointing_first_seed,
            pointing_seconds,
            people,
        } => {
            let sets = match (train, test, data) {
                (Some(train), Some(test), None) => Some(Sets::Two { train, test }),
                (None, None, Some(data)) => Some(Sets::Split {
                    data,
                    held_out,
                    seed,
                }),
                (None, None, None) if pointing || people.people => None,
                _ => anyhow::bail!("give either --train and --test, or --data"),
            };
            anyhow::ensure!(
                !pointing || (5.0..=600.0).contains(&pointing_seconds),
                "--pointing-seconds must be 5 to 600"
            );
            let mut ms: Vec<Model> = Vec::new();
            for m in models {
                let m = Model::from(m);
                if !ms.contains(&m) {
                    ms.push(m);
                }
            }
            if let Some(dir) = &report {
                // before the minutes of work: a report that cannot be written is said at once
                prepare_report_dir(dir)?;
            }
            let mut r = report::Report::new("bica perception evaluate", format!("seed {seed}"));
            if let Some(sets) = &sets {
                compare(
                    sets,
                    seed,
                    epochs,
                    cnn_epochs,
                    ms,
                    report.as_deref(),
                    &mut r,
                )?;
            }
            if pointing {
                let sections = crate::perception_pointing_cmd::sections(
                    &evaluate::pointing::PointingSettings {
                        seed,
                        plays: pointing_plays,
                        first_seed: pointing_first_seed,
                        seconds: pointing_seconds,
                        ..Default::default()
                    },
                )?;
                for section in sections {
                    r.push(section);
                }
            }
            if people.people {
                r.push(crate::perception_people_cmd::evaluate_people(&people)?);
            }
            if let Some(dir) = &report {
                let md = dir.join("evaluation.md");
                bica_os::fs::write_private_atomically(&md, r.to_markdown().as_bytes())
                    .with_context(|| format!("writing {}", md.display()))?;
                eprintln!("perception evaluate: report written to {}", md.display());
            }
            Ok(())
        }
    }
}

/// Where `evaluate` takes its sets from.
enum Sets {
    /// A training and a test file.
    Two { train: PathBuf, test: PathBuf },
    /// One file split by scene.
    Split {
        data: PathBuf,
        held_out: f64,
        seed: u64,
    },
}

fn compare(
    sets: &Sets,
    seed: u64,
    epochs: usize,
    cnn_epochs: usize,
    models: Vec<Model>,
    report_dir: Option<&std::path::Path>,
    r: &mut report::Report,
) -> anyhow::Result<()> {
    anyhow::ensure!(
        (1..=100_000).contains(&epochs),
        "--epochs must be 1 to 100000"
    );
    anyhow::ensure!(
        (1..=10_000).contains(&cnn_epochs),
        "--cnn-epochs must be 1 to 10000"
    );
    let (train_set, test_set, how) = match sets {
        Sets::Two { train, test } => (
            read_dataset(train)?,
            read_dataset(test)?,
            format!(
                "trained on `{}`, tested on `{}`",
                train.display(),
                test.display()
            ),
        ),
        Sets::Split {
            data,
            held_out,
            seed,
        } => {
            anyhow::ensure!(
                (0.05..=0.9).contains(held_out),
                "--held-out must be 0.05 to 0.9, got {held_out}"
            );
            let samples = read_dataset(data)?;
            let (a, b) = split(&samples, *held_out, *seed);
            let (a, b): (Vec<Sample>, Vec<Sample>) = (
                a.into_iter().cloned().collect(),
                b.into_iter().cloned().collect(),
            );
            (
                a,
                b,
                format!(
                    "`{}` split by scene, {held_out} of its scenes held out for the test (seed {seed})",
                    data.display()
                ),
            )
        }
    };
    let train: Vec<&Sample> = train_set.iter().collect();
    let test: Vec<&Sample> = test_set.iter().collect();
    anyhow::ensure!(
        !train.is_empty(),
        "no training samples are left after the split"
    );
    anyhow::ensure!(!test.is_empty(), "no test samples are left after the split");
    let settings = Settings {
        mlp: Training {
            epochs,
            seed,
            ..Training::default()
        },
        cnn: evaluate::cnn::CnnTraining {
            epochs: cnn_epochs,
            seed,
            ..Default::default()
        },
        classifiers: evaluate::classifiers::ClassifierSettings {
            seed,
            ..Default::default()
        },
        models,
    };
    eprintln!(
        "perception evaluate: {} training and {} test samples; {} models, colour and shape",
        train.len(),
        test.len(),
        settings.models.len()
    );
    let e = evaluate::evaluate(&train, &test, &settings, &mut |line| {
        eprintln!("perception evaluate: {line}");
    })?;
    if e.shared_scenes > 0 {
        eprintln!(
            "perception evaluate: warning: {} test scenes are also in the training set",
            e.shared_scenes
        );
    }
    print!("{}", report::table_text(&e));
    if let Some(dir) = report_dir {
        let mut pictures = Vec::new();
        if crate::perception_pictures::roc(&dir.join("roc.png"), &e)? {
            pictures.push(("roc.png", "ROC curves of the MLP and the CNN (Fig 3.14)"));
        }
        if crate::perception_pictures::confusion(&dir.join("confusion.png"), &e)? {
            pictures.push(("confusion.png", "confusion matrices of the MLP and the CNN"));
        }
        r.preamble = format!(
            "{how}; seed {seed}, MLP {epochs} epochs, CNN {cnn_epochs} epochs. Thesis figures: Table 3.1 (its own data: 122 samples)."
        );
        r.push(report::classification_section(&e, &pictures));
    }
    Ok(())
}

/// Makes the report's directory, private (see [`bica_os::fs::private_output_dir`]).
fn prepare_report_dir(dir: &std::path::Path) -> anyhow::Result<()> {
    bica_os::fs::private_output_dir(dir).with_context(|| format!("--report {}", dir.display()))
}

/// The samples of a dataset file.
fn read_dataset(path: &std::path::Path) -> anyhow::Result<Vec<Sample>> {
    let text = bica_os::fs::read_input_text(
        path,
        bica_os::fs::Input {
            what: "a dataset",
            max_bytes: 1024 * 1024 * 1024,
        },
    )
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
        bica_perception_lab::dataset::sample_colour,
        &colour_y,
        Colour::ALL.len(),
    )?;
    let shape = fit(
        "shape",
        bica_perception_lab::dataset::sample_shape,
        &shape_y,
        Shape::ALL.len(),
    )?;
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
