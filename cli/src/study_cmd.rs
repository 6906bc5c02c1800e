//! `bica study`: the thesis's study (16 children, 10 typically developing and 6 with ADHD; the
//! four games, ten trials each; commands from the teacher, then from the robot) played in
//! simulated time by bica's own components ([`bica_study`]), into a new interaction history,
//! with the report `bica report --all` writes on it and the comparison of what was measured
//! with what the world's children did.

use std::path::PathBuf;
use std::sync::atomic::AtomicBool;
use std::time::Instant;

use anyhow::Context;
use bica_history::History;
use bica_study::cohort::StudySettings;
use clap::Args;

/// `bica study`'s options.
#[derive(Debug, Args)]
pub struct StudyArgs {
    /// Typically developing children.
    #[arg(long, default_value_t = 10, value_name = "N")]
    normal: u32,
    /// Children with ADHD.
    #[arg(long, default_value_t = 6, value_name = "N")]
    adhd: u32,
    /// Trials per game.
    #[arg(long, default_value_t = 10, value_name = "N",
          value_parser = clap::value_parser!(u32).range(1..=100))]
    trials: u32,
    /// The first child's seed (the world's scene and behaviour; the others follow it).
    #[arg(long, default_value_t = 1)]
    seed: u64,
    /// Sessions played at once (default: the CPUs this process may use).
    #[arg(long, value_name = "N", value_parser = clap::value_parser!(u64).range(1..=256))]
    threads: Option<u64>,
    /// Where to write study.db (a new interaction history), report.md and agreement.md (a
    /// directory, created private to you; it must not hold a study.db already).
    #[arg(long, value_name = "DIR", default_value = "bica-study")]
    out: PathBuf,
}

/// Plays the study; returns the files written.
pub fn run(args: &StudyArgs, progress: &(dyn Fn(&str) + Sync)) -> anyhow::Result<Vec<PathBuf>> {
    let settings = StudySettings {
        normal: args.normal,
        adhd: args.adhd,
        trials: args.trials,
        seed: args.seed,
    };
    // the settings are checked before anything is created
    let specs = bica_study::study::specs(&settings)?;
    bica_os::fs::private_output_dir(&args.out)
        .with_context(|| format!("--out {}", args.out.display()))?;
    let db = args.out.join("study.db");
    if db.symlink_metadata().is_ok() {
        anyhow::bail!(
            "{} exists: a study writes a new history (remove it, or choose another --out)",
            db.display()
        );
    }
    let models = bica_perception::temporal::models::Models::embedded()
        .context("the embedded object models")?;
    let people = bica_perception::gestures::model::PeopleModels::embedded()
        .context("the embedded people models")?;
    let params = bica_limbic::system::LimbicParams::default();
    let threads = args.threads.map_or_else(
        || std::thread::available_parallelism().map_or(1, |n| n.get()),
        |n| n as usize,
    );
    let trials: u32 = specs.iter().map(|s| s.plan.trials()).sum();
    progress(&format!(
        "study: {} sessions ({} children under both conditions), {trials} trials, {threads} at \
         a time",
        specs.len(),
        settings.normal + settings.adhd
    ));
    let stop = AtomicBool::new(false);
    let runner = bica_study::study::Runner {
        settings,
        threads,
        models: &models,
        people: &people,
        params: &params,
        stop: &stop,
    };
    let started = Instant::now();
    let played = runner.play(progress)?;
    let mut history = History::open(&db)?;
    let ids = bica_study::study::write(&mut history, &played)?;
    let report = crate::report_cmd::write_report(&history, &ids, &args.out)?;
    let agreement = bica_study::agreement::agreement(&played);
    let text = format!(
        "# bica study: measured against true\n\nA simulation: {} sessions in simulated time \
         (seed {}), {:.0} s on this machine.\n\n{}",
        played.len(),
        args.seed,
        started.elapsed().as_secs_f64(),
        bica_study::agreement::markdown(&agreement)
    );
    let file = args.out.join("agreement.md");
    bica_os::fs::write_private_atomically(&file, text.as_bytes())
        .with_context(|| format!("writing {}", file.display()))?;
    let (abilities, times) = agreement.disagreeing();
    progress(&format!(
        "study: done in {:.0} s; {} of {} trials scored as they were; cells beyond sampling \
         error: {} in ability, {} in response time",
        started.elapsed().as_secs_f64(),
        agreement.outcomes_right,
        agreement.trials,
        abilities.len(),
        times.len()
    ));
    Ok(vec![db, report, file])
}
