//! `bica report`: the interaction history's sessions as a report a person reads (Markdown):
//! per game and group the ability score and mean response time (Tables 4.2, 4.3), the
//! rehabilitation rate (Table 4.5), the ANOVA across the games and the paired t-tests between
//! the conditions.

use std::path::PathBuf;

use anyhow::Context;
use bica_history::History;
use bica_shm_types::task::Game;
use clap::Args;

/// `bica report`'s options.
#[derive(Debug, Args)]
pub struct ReportArgs {
    /// The sessions to report on (repeat for more); default: the latest session.
    #[arg(long = "session", value_name = "ID", conflicts_with = "all")]
    sessions: Vec<i64>,
    /// Every session in the history.
    #[arg(long)]
    all: bool,
    /// The interaction history (default: the scenario daemon's, under the state directory).
    #[arg(long, value_name = "FILE")]
    history: Option<PathBuf>,
    /// Where to write report.md (a directory, created private to you).
    #[arg(long, value_name = "DIR", default_value = "bica-report")]
    out: PathBuf,
}

/// Writes the report; returns the file written.
pub fn run(args: &ReportArgs) -> anyhow::Result<PathBuf> {
    let path = args
        .history
        .clone()
        .unwrap_or_else(bica_scenario::daemon::default_history_path);
    if !path.exists() {
        anyhow::bail!(
            "no interaction history at {}: play a session first (`bica run`), or name one with \
             --history",
            path.display()
        );
    }
    let history = History::open(&path)?;
    let all = history.all_sessions()?;
    let chosen: Vec<i64> = if args.all {
        all.iter().map(|s| s.id).collect()
    } else if args.sessions.is_empty() {
        all.last().map(|s| s.id).into_iter().collect()
    } else {
        for id in &args.sessions {
            if !all.iter().any(|s| s.id == *id) {
                anyhow::bail!(
                    "no session {id} in {} (it has {})",
                    path.display(),
                    match (all.first(), all.last()) {
                        (Some(a), Some(b)) => format!("sessions {} to {}", a.id, b.id),
                        _ => "no sessions".into(),
                    }
                );
            }
        }
        args.sessions.clone()
    };
    if chosen.is_empty() {
        anyhow::bail!("{} holds no session yet", path.display());
    }
    write_report(&history, &chosen, &args.out)
}

/// Writes `out/report.md` on the sessions `chosen` of `history` (`out` made private to you);
/// returns the file written.
pub(crate) fn write_report(
    history: &History,
    chosen: &[i64],
    out: &std::path::Path,
) -> anyhow::Result<PathBuf> {
    let rows = history.rows(Some(chosen))?;
    let games: Vec<&str> = Game::ALL.iter().map(|g| g.name()).collect();
    let tables = bica_report::tables::tables(&rows, &games);
    let title = if chosen.len() == 1 {
        format!("bica session report: session {}", chosen[0])
    } else {
        format!("bica session report: {} sessions", chosen.len())
    };
    let mut text = bica_report::markdown::render(&title, &rows, &tables, &games);
    bica_os::fs::private_output_dir(out).with_context(|| format!("--out {}", out.display()))?;
    let pictures = crate::report_pictures::draw(&rows, out).context("drawing the pictures")?;
    if !pictures.is_empty() {
        text.push_str("\n## The limbic system per event\n\n");
        for p in &pictures {
            let name = p
                .file
                .file_name()
                .map_or_else(String::new, |n| n.to_string_lossy().into_owned());
            text.push_str(&format!("### {}\n\n![{}]({name})\n\n", p.title, p.title));
        }
    }
    let file = out.join("report.md");
    bica_os::fs::write_private_atomically(&file, text.as_bytes())
        .with_context(|| format!("writing {}", file.display()))?;
    Ok(file)
}
