//! The report as Markdown, for a person to read without the terminal: the sessions it covers,
//! Tables 4.2-4.3 (ability and mean response time per game and group, one table per
//! condition), Table 4.5 (the rehabilitation rate), the ANOVA and the paired t-tests, each test
//! either with its figures or with why it could not be computed on this history.

use std::fmt::Write;

use bica_history::TrialRow;

use crate::stats::StatsError;
use crate::tables::{Cell, Tables};

/// The groups, in the report's column order.
const GROUPS: [&str; 2] = ["normal", "adhd"];

fn cell_text(c: Option<&Cell>) -> String {
    match c {
        None => "-".into(),
        Some(c) => {
            let rt = c
                .mean_response_s()
                .map_or_else(|| "-".into(), |t| format!("{t:.2} s"));
            format!(
                "{:.2} ({}/{}) · {rt}",
                c.ability().unwrap_or(0.0),
                c.achieved,
                c.total
            )
        }
    }
}

/// A group as the report names it.
fn group_name(g: &str) -> &str {
    if g == "adhd" { "ADHD" } else { g }
}

fn test_text<T>(r: &Result<T, StatsError>, ok: impl Fn(&T) -> String) -> String {
    match r {
        Ok(v) => ok(v),
        Err(e) => format!("not computed: {e}"),
    }
}

/// The report of `rows` (their `tables`), games in `games`' order, titled `title`.
pub fn render(title: &str, rows: &[TrialRow], t: &Tables, games: &[&str]) -> String {
    let mut out = String::new();
    let _ = writeln!(out, "# {title}\n");
    let mut sessions: Vec<(i64, &str, &str, &str)> = rows
        .iter()
        .map(|r| {
            (
                r.session,
                r.participant.as_str(),
                r.group.as_str(),
                r.asker.as_str(),
            )
        })
        .collect();
    sessions.dedup();
    let _ = writeln!(
        out,
        "{} trials of {} session(s). A trial is achieved when the asked gesture was made; \
         response times are the achieved trials'.\n",
        rows.len(),
        sessions.len()
    );
    let _ = writeln!(
        out,
        "| session | participant | group | asked by |\n|---:|---|---|---|"
    );
    for (id, p, g, a) in &sessions {
        let _ = writeln!(out, "| {id} | {p} | {g} | {a} |");
    }
    let conditions: Vec<&String> = t.anova.keys().collect();
    for c in &conditions {
        let table = if c.as_str() == "teacher" {
            "Table 4.2"
        } else {
            "Table 4.3"
        };
        let _ = writeln!(
            out,
            "\n## Asked by the {c} (as the thesis's {table})\n\nAbility score (achieved / total) \
             and mean response time, per game and group.\n"
        );
        let _ = writeln!(out, "| game | normal | ADHD |\n|---|---|---|");
        for g in games {
            let cells: Vec<String> = GROUPS
                .iter()
                .map(|grp| {
                    cell_text(
                        t.cells
                            .get(&(c.to_string(), g.to_string(), grp.to_string())),
                    )
                })
                .collect();
            let _ = writeln!(out, "| {g} | {} | {} |", cells[0], cells[1]);
        }
        let anova = test_text(&t.anova[*c], |a| {
            format!(
                "F({}, {}) = {:.3}, p = {:.4}",
                a.df_between, a.df_within, a.f, a.p
            )
        });
        let _ = writeln!(
            out,
            "\nOne-way ANOVA of the participants' ability scores across the games: {anova}."
        );
    }
    let _ = writeln!(
        out,
        "\n## Rehabilitation rate (as the thesis's Table 4.5)\n\nAs the thesis computed it, \
         per group: over the games, each game's achieved trials per child summed, over the \
         games' mean response times summed (with ten trials a game, \"8/10 - 1.4 s\" adds 8 \
         and 1.4 s).\n"
    );
    let _ = writeln!(out, "| asked by | normal | ADHD |\n|---|---|---|");
    for c in &conditions {
        let rates: Vec<String> = GROUPS
            .iter()
            .map(|grp| {
                t.group_rates
                    .get(&(c.to_string(), grp.to_string()))
                    .copied()
                    .flatten()
                    .map_or_else(|| "-".into(), |r| format!("{r:.2}"))
            })
            .collect();
        let _ = writeln!(out, "| {c} | {} | {} |", rates[0], rates[1]);
    }
    let _ = writeln!(
        out,
        "\nPer game: achieved trials per second of response, sum achieved / sum response \
         time.\n"
    );
    let _ = writeln!(
        out,
        "| asked by | game | normal | ADHD |\n|---|---|---|---|"
    );
    for c in &conditions {
        for g in games {
            let rates: Vec<String> = GROUPS
                .iter()
                .map(|grp| {
                    t.cells
                        .get(&(c.to_string(), g.to_string(), grp.to_string()))
                        .and_then(Cell::rehabilitation_rate)
                        .map_or_else(|| "-".into(), |r| format!("{r:.3}"))
                })
                .collect();
            let _ = writeln!(out, "| {c} | {g} | {} | {} |", rates[0], rates[1]);
        }
    }
    let pair = |r: &Result<crate::stats::PairedT, StatsError>| {
        test_text(r, |p| {
            format!(
                "t({}) = {:.3}, p = {:.4} (mean difference {:.3})",
                p.df, p.t, p.p, p.mean_difference
            )
        })
    };
    let _ = writeln!(
        out,
        "\n## Teacher against robot (paired t-tests)\n\nTeacher minus robot, per participant, \
         over everyone and within each group (as the thesis tested its groups):\n"
    );
    let mut all = vec![("everyone".to_string(), &t.paired)];
    for (g, p) in &t.paired_by_group {
        all.push((format!("the {} group", group_name(g)), p));
    }
    for (who, p) in all {
        let _ = writeln!(
            out,
            "- {who}: ability score, over the {} who played under both conditions: {}; mean \
             response time, over the {} who achieved a trial under both: {}",
            p.participants.len(),
            pair(&p.ability),
            p.response_participants.len(),
            pair(&p.response)
        );
    }
    out
}
