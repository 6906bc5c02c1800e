//! What the chain measured against what the children did: per group, condition and game, the
//! ability score (achieved / total) and the mean response time of the achieved trials, each
//! measured (perception's answers, as the history holds them) and true (the truth frames), and
//! how far apart they are against the cell's sampling error.
//!
//! The sampling error is the spread the true value itself has from the children's chance: the
//! binomial standard error sqrt(p (1 - p) / n) of the true ability (p kept at least 1 / 2n from
//! 0 and 1, where a cell of all or nothing would give none), and the standard error s / sqrt(k)
//! of the true mean response time over its k achieved trials. A measurement agrees within
//! sampling error when it is at most [`WITHIN`] standard errors from the truth: perception's
//! own errors are then smaller than what a second set of children would change.
//!
//! Beside the cells, trial by trial: how many trials perception scored as they were (correct,
//! incorrect, timed out), each one it scored otherwise (what was measured, what was done), and
//! the error of the measured response time where both say correct.

use std::fmt::Write as _;

use bica_scenario::record::TrialRecord;
use bica_scenario::trial::Scored;
use bica_shm_types::task::{Asker, Game, Gesture};

use crate::simulate::Played;
use crate::truth::TrueAnswer;

/// How many standard errors a measurement may be from the truth.
pub const WITHIN: f64 = 2.0;
/// The fewest achieved trials whose mean response time is judged: the standard error of fewer
/// says little (two close values give almost none).
pub const MIN_JUDGED: usize = 5;

/// One cell: a group, a condition, a game.
#[derive(Debug, Clone, PartialEq)]
pub struct Cell {
    /// The group's name.
    pub group: &'static str,
    /// Who asked.
    pub asker: Asker,
    /// The game.
    pub game: Game,
    /// Trials.
    pub trials: u32,
    /// Achieved, as measured ...
    pub measured_achieved: u32,
    /// ... and truly.
    pub true_achieved: u32,
    /// Response times of the achieved trials (s), as measured ...
    pub measured_rt: Vec<f64>,
    /// ... and truly.
    pub true_rt: Vec<f64>,
}

fn mean(v: &[f64]) -> Option<f64> {
    (!v.is_empty()).then(|| v.iter().sum::<f64>() / v.len() as f64)
}

fn sd(v: &[f64]) -> Option<f64> {
    let m = mean(v)?;
    (v.len() >= 2)
        .then(|| (v.iter().map(|x| (x - m).powi(2)).sum::<f64>() / (v.len() - 1) as f64).sqrt())
}

impl Cell {
    /// The ability measured and true.
    pub fn ability(&self) -> (f64, f64) {
        let n = f64::from(self.trials.max(1));
        (
            f64::from(self.measured_achieved) / n,
            f64::from(self.true_achieved) / n,
        )
    }

    /// The true ability's standard error.
    pub fn ability_se(&self) -> f64 {
        let n = f64::from(self.trials.max(1));
        let p = self.ability().1.clamp(0.5 / n, 1.0 - 0.5 / n);
        (p * (1.0 - p) / n).sqrt()
    }

    /// The mean response times measured and true, where there are any.
    pub fn response(&self) -> (Option<f64>, Option<f64>) {
        (mean(&self.measured_rt), mean(&self.true_rt))
    }

    /// The true mean response time's standard error ([`MIN_JUDGED`] achieved trials at least).
    pub fn response_se(&self) -> Option<f64> {
        if self.true_rt.len() < MIN_JUDGED {
            return None;
        }
        Some(sd(&self.true_rt)? / (self.true_rt.len() as f64).sqrt())
    }

    /// Whether the measured ability is within [`WITHIN`] standard errors of the true.
    pub fn ability_agrees(&self) -> bool {
        let (m, t) = self.ability();
        (m - t).abs() <= WITHIN * self.ability_se() + 1e-12
    }

    /// Whether the measured mean response time is within [`WITHIN`] standard errors of the
    /// true; `None` where the cell has too few achieved trials to say.
    pub fn response_agrees(&self) -> Option<bool> {
        let (m, t) = self.response();
        Some((m? - t?).abs() <= WITHIN * self.response_se()?)
    }
}

/// The whole comparison.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Agreement {
    /// The cells, normal group first, teacher before robot, games in order.
    pub cells: Vec<Cell>,
    /// Trials scored as they were.
    pub outcomes_right: u32,
    /// Trials.
    pub trials: u32,
    /// Measured less true response time (s), over the trials both say achieved.
    pub rt_errors: Vec<f64>,
    /// The trials scored otherwise than they were, in the order played.
    pub mismatches: Vec<Mismatch>,
}

/// A trial scored otherwise than it was.
#[derive(Debug, Clone, PartialEq)]
pub struct Mismatch {
    /// Who played it ...
    pub participant: String,
    /// ... under whom ...
    pub asker: Asker,
    /// ... in which game ...
    pub game: Game,
    /// ... and which of its trials (from 1).
    pub trial: u32,
    /// What was asked.
    pub asked: Gesture,
    /// What was measured: the gesture recognised and its response time, `None` a time-out.
    pub measured: Option<(Gesture, f64)>,
    /// What the child began: the gesture and when, `None` nothing before the time-out.
    pub done: Option<(Gesture, f64)>,
}

impl Agreement {
    /// Every cell of `asker`'s condition (both with `None`) added up, as one.
    pub fn pooled(&self, asker: Option<Asker>) -> Cell {
        let mut all = Cell {
            group: "all",
            asker: asker.unwrap_or(Asker::Robot),
            game: Game::PeekABoo,
            trials: 0,
            measured_achieved: 0,
            true_achieved: 0,
            measured_rt: Vec::new(),
            true_rt: Vec::new(),
        };
        for c in self
            .cells
            .iter()
            .filter(|c| asker.is_none_or(|a| a == c.asker))
        {
            all.trials += c.trials;
            all.measured_achieved += c.measured_achieved;
            all.true_achieved += c.true_achieved;
            all.measured_rt.extend(&c.measured_rt);
            all.true_rt.extend(&c.true_rt);
        }
        all
    }

    /// The cells whose ability, and whose response time, disagree beyond sampling error.
    pub fn disagreeing(&self) -> (Vec<&Cell>, Vec<&Cell>) {
        (
            self.cells.iter().filter(|c| !c.ability_agrees()).collect(),
            self.cells
                .iter()
                .filter(|c| c.response_agrees() == Some(false))
                .collect(),
        )
    }

    /// The response-time error (s): its mean, its mean absolute value and its largest.
    pub fn rt_error(&self) -> Option<(f64, f64, f64)> {
        let abs: Vec<f64> = self.rt_errors.iter().map(|e| e.abs()).collect();
        Some((
            mean(&self.rt_errors)?,
            mean(&abs)?,
            abs.iter().copied().fold(0.0, f64::max),
        ))
    }
}

/// Whether the trial's measured outcome is the truth's.
fn same_outcome(t: &TrialRecord, truth: &TrueAnswer) -> bool {
    match t.scored {
        Scored::Correct(_) => truth.correct,
        Scored::Incorrect(_) => truth.made.is_some() && !truth.correct,
        Scored::Timeout => truth.made.is_none(),
    }
}

/// Compares every session played.
pub fn agreement(played: &[Played]) -> Agreement {
    let mut a = Agreement::default();
    for group in ["normal", "adhd"] {
        for asker in [Asker::Teacher, Asker::Robot] {
            for game in Game::ALL.iter().copied() {
                a.cells.push(Cell {
                    group,
                    asker,
                    game,
                    trials: 0,
                    measured_achieved: 0,
                    true_achieved: 0,
                    measured_rt: Vec::new(),
                    true_rt: Vec::new(),
                });
            }
        }
    }
    for p in played {
        let plan = &p.spec.plan;
        for (t, truth) in p.trials() {
            let Some(g) = plan.games.get(t.game_index as usize) else {
                continue;
            };
            a.trials += 1;
            if same_outcome(t, truth) {
                a.outcomes_right += 1;
            } else {
                a.mismatches.push(Mismatch {
                    participant: plan.participant.clone(),
                    asker: plan.asker,
                    game: g.game,
                    trial: t.ordinal + 1,
                    asked: t.asked,
                    measured: match t.scored {
                        Scored::Correct(x) | Scored::Incorrect(x) => {
                            Some((x.gesture, f64::from(x.response_s)))
                        }
                        Scored::Timeout => None,
                    },
                    done: truth.made.zip(truth.response_s),
                });
            }
            let measured = match t.scored {
                Scored::Correct(x) => Some(f64::from(x.response_s)),
                _ => None,
            };
            if let (Some(m), Some(r)) = (measured, truth.response_s.filter(|_| truth.correct)) {
                a.rt_errors.push(m - r);
            }
            let Some(cell) = a.cells.iter_mut().find(|c| {
                c.group == plan.group.name() && c.asker == plan.asker && c.game == g.game
            }) else {
                continue;
            };
            cell.trials += 1;
            if let Some(m) = measured {
                cell.measured_achieved += 1;
                cell.measured_rt.push(m);
            }
            if truth.correct {
                cell.true_achieved += 1;
                cell.true_rt.extend(truth.response_s);
            }
        }
    }
    a.cells.retain(|c| c.trials > 0);
    a
}

/// One cell's row of the tables, labelled `group` and `game`.
fn row(s: &mut String, group: &str, game: &str, c: &Cell) {
    let (m, t) = c.ability();
    let (mr, tr) = c.response();
    let f = |x: Option<f64>| x.map_or("-".into(), |v| format!("{v:.2}"));
    let agree = match (c.ability_agrees(), c.response_agrees()) {
        (true, Some(true) | None) => "yes",
        _ => "**no**",
    };
    let _ = writeln!(
        s,
        "| {group} | {game} | {} | {}/{} ({m:.2}) | {}/{} ({t:.2}) | {:.2} | {} | {} | {} | {agree} |",
        c.trials,
        c.measured_achieved,
        c.trials,
        c.true_achieved,
        c.trials,
        c.ability_se(),
        f(mr),
        f(tr),
        f(c.response_se()),
    );
}

/// The comparison as Markdown: a table per condition, then the trial-level figures.
pub fn markdown(a: &Agreement) -> String {
    let mut s = String::new();
    let _ = writeln!(
        s,
        "Measured (perception and the scenario, from the frames) against true (the world's \
         truth frames). A cell agrees when the measured value is within {WITHIN} standard \
         errors of the true one (the sampling error of the cell's trials).\n"
    );
    for asker in [Asker::Teacher, Asker::Robot] {
        let table = if asker == Asker::Teacher {
            "4.2"
        } else {
            "4.3"
        };
        let _ = writeln!(
            s,
            "### Commands from the {} (as Table {table})\n",
            asker.name()
        );
        let _ = writeln!(
            s,
            "| group | game | trials | ability measured | ability true | ± SE | mean RT measured (s) | mean RT true (s) | ± SE | agree |"
        );
        let _ = writeln!(s, "|---|---|---:|---:|---:|---:|---:|---:|---:|:---:|");
        for c in a.cells.iter().filter(|c| c.asker == asker) {
            row(&mut s, c.group, c.game.name(), c);
        }
        row(&mut s, "**all**", "", &a.pooled(Some(asker)));
        s.push('\n');
    }
    let _ = writeln!(
        s,
        "Trial by trial: {} of {} trials scored as they were ({:.1} %).",
        a.outcomes_right,
        a.trials,
        100.0 * f64::from(a.outcomes_right) / f64::from(a.trials.max(1))
    );
    if let Some((bias, m, max)) = a.rt_error() {
        let _ = writeln!(
            s,
            "Response time, measured less true, over the {} trials both call achieved: mean \
             {bias:+.3} s, mean absolute {m:.3} s, largest {max:.3} s.",
            a.rt_errors.len()
        );
    }
    if !a.mismatches.is_empty() {
        let _ = writeln!(
            s,
            "\n### The trials scored otherwise than they were\n\n| participant | asked by | game | \
             trial | asked | measured | the child began |\n|---|---|---|---:|---|---|---|"
        );
        let what = |x: Option<(Gesture, f64)>| {
            x.map_or("nothing (time-out)".into(), |(g, t)| {
                format!("{} at {t:.2} s", g.name())
            })
        };
        for m in &a.mismatches {
            let _ = writeln!(
                s,
                "| {} | {} | {} | {} | {} | {} | {} |",
                m.participant,
                m.asker.name(),
                m.game.name(),
                m.trial,
                m.asked.name(),
                what(m.measured),
                what(m.done)
            );
        }
        s.push('\n');
    }
    s
}
