//! The thesis's tables from trials (4.4): per condition (who asked), game and group, the
//! ability score (achieved / total, Tables 4.2 and 4.3) and the mean response time; the
//! rehabilitation rate (sum achieved / sum response time, Table 4.5), per cell and per group as
//! the thesis computed its Table 4.5 (each game's achieved trials per child, summed over the
//! games, over the games' mean response times summed); a one-way ANOVA of the
//! participants' ability scores across the four games; and paired t-tests between the two
//! conditions, per participant who played both, over everyone and within each group.
//!
//! A trial is achieved when the asked gesture was made (outcome correct). Response times are
//! those of the achieved trials: the time to do what was asked. A time-out has none, and a
//! wrong gesture's time is not the time to do what was asked.

use std::collections::{BTreeMap, BTreeSet};

use bica_history::{Outcome, TrialRow};

use crate::stats::{Anova, PairedT, StatsError, one_way_anova, paired_t};

/// Counts of one cell (condition, game, group) or of one participant's game.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct Cell {
    /// Trials achieved.
    pub achieved: u32,
    /// Trials played.
    pub total: u32,
    /// The achieved trials' response times, summed (s).
    pub response_sum_s: f64,
}

impl Cell {
    fn add(&mut self, outcome: Outcome, response_s: Option<f64>) {
        self.total += 1;
        if outcome == Outcome::Correct {
            self.achieved += 1;
            self.response_sum_s += response_s.unwrap_or(0.0);
        }
    }

    /// Achieved / total.
    pub fn ability(&self) -> Option<f64> {
        (self.total > 0).then(|| f64::from(self.achieved) / f64::from(self.total))
    }

    /// The achieved trials' mean response time (s).
    pub fn mean_response_s(&self) -> Option<f64> {
        (self.achieved > 0).then(|| self.response_sum_s / f64::from(self.achieved))
    }

    /// The rehabilitation rate: achieved trials per second of response (Table 4.5).
    pub fn rehabilitation_rate(&self) -> Option<f64> {
        (self.response_sum_s > 0.0).then(|| f64::from(self.achieved) / self.response_sum_s)
    }
}

/// (condition, game, group).
pub type CellKey = (String, String, String);

/// The report's numbers.
#[derive(Debug, Clone, PartialEq)]
pub struct Tables {
    /// Per condition, game and group.
    pub cells: BTreeMap<CellKey, Cell>,
    /// Per participant, condition and game.
    pub participants: BTreeMap<(String, String, String), Cell>,
    /// Per condition and group, the thesis's Table 4.5: over the games, the sum of each game's
    /// achieved trials per participant over the sum of the games' mean response times (with
    /// ten trials a game, "8/10 - 1.4 s" counts 8 and 1.4 s). `None` when nothing was achieved.
    pub group_rates: BTreeMap<(String, String), Option<f64>>,
    /// Per condition: the ANOVA of the participants' ability scores across the games.
    pub anova: BTreeMap<String, Result<Anova, StatsError>>,
    /// Teacher against robot, over all participants ...
    pub paired: Paired,
    /// ... and within each group (as the thesis tested its groups apart).
    pub paired_by_group: BTreeMap<String, Paired>,
}

/// Paired t-tests of the teacher's condition against the robot's, per participant.
#[derive(Debug, Clone, PartialEq)]
pub struct Paired {
    /// Over the participants who played under both: their ability score ...
    pub ability: Result<PairedT, StatsError>,
    /// ... and, over those who achieved a trial under both, their mean response time.
    pub response: Result<PairedT, StatsError>,
    /// The participants of the ability test, in order ...
    pub participants: Vec<String>,
    /// ... and of the response-time test.
    pub response_participants: Vec<String>,
}

/// The paired tests over the participants of `per` (participant, condition) that `keep`.
fn paired(per: &BTreeMap<(String, String), Cell>, keep: impl Fn(&str) -> bool) -> Paired {
    let (mut names, mut ability) = (Vec::new(), [vec![], vec![]]);
    let (mut response_names, mut response) = (Vec::new(), [vec![], vec![]]);
    let mut seen: Vec<&String> = per.keys().map(|(p, _)| p).filter(|p| keep(p)).collect();
    seen.dedup();
    for p in seen {
        let (Some(t), Some(r)) = (
            per.get(&(p.clone(), "teacher".into())),
            per.get(&(p.clone(), "robot".into())),
        ) else {
            continue;
        };
        // everyone who played under both is in the ability test (a child who achieved
        // nothing under one condition most of all); only those with a response time under
        // both can be in the response-time test
        if let (Some(at), Some(ar)) = (t.ability(), r.ability()) {
            names.push(p.clone());
            ability[0].push(at);
            ability[1].push(ar);
        }
        if let (Some(rt), Some(rr)) = (t.mean_response_s(), r.mean_response_s()) {
            response_names.push(p.clone());
            response[0].push(rt);
            response[1].push(rr);
        }
    }
    Paired {
        ability: paired_t(&ability[0], &ability[1]),
        response: paired_t(&response[0], &response[1]),
        participants: names,
        response_participants: response_names,
    }
}

/// The tables of `rows`, with the games in the order `games` names them (others after).
pub fn tables(rows: &[TrialRow], games: &[&str]) -> Tables {
    let mut cells: BTreeMap<CellKey, Cell> = BTreeMap::new();
    let mut participants: BTreeMap<(String, String, String), Cell> = BTreeMap::new();
    let mut who: BTreeMap<CellKey, BTreeSet<&str>> = BTreeMap::new();
    let mut group_of: BTreeMap<&str, &str> = BTreeMap::new();
    for r in rows {
        group_of.insert(&r.participant, &r.group);
        let (o, rt) = (r.trial.outcome, r.trial.response_s);
        let key = (r.asker.clone(), r.game.clone(), r.group.clone());
        who.entry(key.clone()).or_default().insert(&r.participant);
        cells.entry(key).or_default().add(o, rt);
        participants
            .entry((r.participant.clone(), r.asker.clone(), r.game.clone()))
            .or_default()
            .add(o, rt);
    }
    let mut order: Vec<String> = games.iter().map(|g| g.to_string()).collect();
    for (_, _, g) in participants.keys() {
        if !order.contains(g) {
            order.push(g.clone());
        }
    }
    let conditions: Vec<String> = {
        let mut c: Vec<String> = cells.keys().map(|k| k.0.clone()).collect();
        c.dedup();
        c
    };
    let mut sums: BTreeMap<(String, String), (f64, f64)> = BTreeMap::new();
    for (key, cell) in &cells {
        let (asker, _, group) = key;
        let e = sums.entry((asker.clone(), group.clone())).or_default();
        if let Some(rt) = cell.mean_response_s() {
            e.0 += f64::from(cell.achieved) / who[key].len() as f64;
            e.1 += rt;
        }
    }
    let group_rates = sums
        .into_iter()
        .map(|(k, (achieved, rt))| (k, (rt > 0.0).then(|| achieved / rt)))
        .collect();
    let mut anova = BTreeMap::new();
    for c in &conditions {
        let groups: Vec<Vec<f64>> = order
            .iter()
            .map(|g| {
                participants
                    .iter()
                    .filter(|((_, asker, game), _)| asker == c && game == g)
                    .filter_map(|(_, cell)| cell.ability())
                    .collect()
            })
            .filter(|v: &Vec<f64>| !v.is_empty())
            .collect();
        let refs: Vec<&[f64]> = groups.iter().map(|g| g.as_slice()).collect();
        anova.insert(c.clone(), one_way_anova(&refs));
    }
    // per participant and condition, over all their games
    let mut per: BTreeMap<(String, String), Cell> = BTreeMap::new();
    for ((p, asker, _), cell) in &participants {
        let e = per.entry((p.clone(), asker.clone())).or_default();
        e.achieved += cell.achieved;
        e.total += cell.total;
        e.response_sum_s += cell.response_sum_s;
    }
    let groups: BTreeSet<&str> = group_of.values().copied().collect();
    let paired_by_group = groups
        .into_iter()
        .map(|g| (g.to_string(), paired(&per, |p| group_of.get(p) == Some(&g))))
        .collect();
    Tables {
        cells,
        participants,
        group_rates,
        anova,
        paired: paired(&per, |_| true),
        paired_by_group,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use bica_history::Trial;

    /// A trial of `participant` (group from its name) in `game` under `asker`.
    fn row(participant: &str, asker: &str, game: &str, rt: Option<f64>) -> TrialRow {
        TrialRow {
            session: 1,
            participant: participant.into(),
            group: if participant.starts_with('a') {
                "adhd".into()
            } else {
                "normal".into()
            },
            asker: asker.into(),
            game: game.into(),
            trial: Trial {
                ordinal: 0,
                request: 1,
                asked: "arms-up".into(),
                requested_ns: 0,
                shown: None,
                response_s: rt,
                recognised: rt.map(|_| "arms-up".into()),
                gesture_error: rt.map(|_| 5.0),
                tf: rt.is_some(),
                outcome: if rt.is_some() {
                    Outcome::Correct
                } else {
                    Outcome::Timeout
                },
            },
            limbic: None,
        }
    }

    #[test]
    fn the_cells_rates_and_tests_are_the_hand_computed_ones() {
        // two normal children (n1, n2) and one with ADHD (a1), two games, both conditions
        let mut rows = Vec::new();
        let mut add = |p: &str, asker: &str, game: &str, rts: &[Option<f64>]| {
            for &rt in rts {
                rows.push(row(p, asker, game, rt));
            }
        };
        add("n1", "robot", "peek-a-boo", &[Some(2.0), Some(4.0)]);
        add("n2", "robot", "peek-a-boo", &[Some(3.0), None]);
        add("a1", "robot", "peek-a-boo", &[None, None]);
        add("n1", "robot", "just-imitate", &[Some(1.0), None]);
        add("n2", "robot", "just-imitate", &[None, None]);
        add("a1", "robot", "just-imitate", &[Some(5.0), Some(3.0)]);
        add("n1", "teacher", "peek-a-boo", &[Some(1.0), Some(1.0)]);
        add("n2", "teacher", "peek-a-boo", &[Some(2.0), Some(2.0)]);
        add("a1", "teacher", "peek-a-boo", &[Some(4.0), None]);
        let t = tables(&rows, &["peek-a-boo", "just-imitate"]);

        // robot, peek-a-boo, normal: 3 of 4 achieved, (2 + 4 + 3) / 3 = 3 s, 3 / 9 per s
        let c = t.cells[&("robot".into(), "peek-a-boo".into(), "normal".into())];
        assert_eq!((c.achieved, c.total), (3, 4));
        assert_eq!(c.ability(), Some(0.75));
        assert_eq!(c.mean_response_s(), Some(3.0));
        assert_eq!(c.rehabilitation_rate(), Some(3.0 / 9.0));
        // robot, peek-a-boo, ADHD: nothing achieved: no response time, no rate
        let c = t.cells[&("robot".into(), "peek-a-boo".into(), "adhd".into())];
        assert_eq!((c.ability(), c.mean_response_s()), (Some(0.0), None));
        assert_eq!(c.rehabilitation_rate(), None);

        // the thesis's Table 4.5 per group: robot, normal: peek-a-boo 3 achieved by 2
        // children, 3 s; just-imitate 1 by 2, 1 s: (1.5 + 0.5) / (3 + 1) = 0.5. Robot, ADHD:
        // peek-a-boo nothing (no time), just-imitate 2 by 1 child, 4 s: 2 / 4. Teacher,
        // normal: 4 by 2, 1.5 s: 2 / 1.5. Teacher, ADHD: 1 by 1, 4 s.
        let rate = |a: &str, g: &str| t.group_rates[&(a.to_string(), g.to_string())];
        assert_eq!(rate("robot", "normal"), Some(0.5));
        assert_eq!(rate("robot", "adhd"), Some(0.5));
        assert_eq!(rate("teacher", "normal"), Some(2.0 / 1.5));
        assert_eq!(rate("teacher", "adhd"), Some(0.25));
        // the thesis's own figures, its Table 4.2 normal column: (8 + 7 + 6 + 5) / (1.4 + 2.0
        // + 2.8 + 4.1) = 2.52
        let thesis: Vec<TrialRow> = [
            ("peek-a-boo", 8, 1.4),
            ("stand-up-sit-down", 7, 2.0),
            ("just-imitate", 6, 2.8),
            ("learn-our-body", 5, 4.1),
        ]
        .iter()
        .flat_map(|&(game, achieved, rt)| {
            (0..10).map(move |i| row("n1", "teacher", game, (i < achieved).then_some(rt)))
        })
        .collect();
        let t45 = tables(&thesis, &[]).group_rates[&("teacher".into(), "normal".into())];
        assert!((t45.unwrap() - 2.524).abs() < 0.001, "{t45:?}");

        // the robot's ANOVA over the participants' ability: peek-a-boo [1, 0.5, 0] (a1, n1,
        // n2 in name order: a1 0, n1 1, n2 0.5), just-imitate [1, 0.5, 0] (a1 1, n1 0.5,
        // n2 0): equal means (0.5): between 0, F 0, p 1
        let a = t.anova["robot"].as_ref().unwrap();
        assert_eq!((a.f, a.df_between, a.df_within), (0.0, 1.0, 4.0));
        assert!((a.p - 1.0).abs() < 1e-12);
        // the teacher's has one game only: refused
        assert!(t.anova["teacher"].is_err());

        // paired, teacher against robot, per participant over their games:
        //   ability: a1 0.5 vs 2/4 = 0.5; n1 1 vs 3/4; n2 1 vs 1/4: differences 0, 0.25, 0.75
        //   mean 1/3, sd sqrt(((1/3)^2 + (1/12)^2 + (5/12)^2) / 2) = sqrt(0.145833..)
        assert_eq!(t.paired.participants, ["a1", "n1", "n2"]);
        let p = t.paired.ability.as_ref().unwrap();
        let sd = ((1.0f64 / 9.0 + 1.0 / 144.0 + 25.0 / 144.0) / 2.0).sqrt();
        let want_t = (1.0 / 3.0) / (sd / 3f64.sqrt());
        assert!((p.t - want_t).abs() < 1e-9, "{p:?} vs {want_t}");
        assert!((p.mean_difference - 1.0 / 3.0).abs() < 1e-12);
        // 2 df: two-sided p = 1 - t / sqrt(2 + t^2)
        assert!((p.p - (1.0 - want_t / (2.0 + want_t * want_t).sqrt())).abs() < 1e-9);
        //   response: a1 4 vs (5 + 3) / 2 = 4; n1 1 vs (2 + 4 + 1) / 3 = 7/3; n2 2 vs 3:
        //   differences 0, -4/3, -1
        let r = t.paired.response.as_ref().unwrap();
        assert!((r.mean_difference - (-7.0 / 9.0)).abs() < 1e-12, "{r:?}");
        assert_eq!(t.paired.response_participants, ["a1", "n1", "n2"]);

        // within the normal group: ability differences 0.25, 0.75: mean 0.5, sd sqrt(0.125),
        // t = 0.5 / (sd / sqrt 2) = 2 on 1 df, p = 1 - 2 atan(2) / pi; response differences
        // -4/3, -1: mean -7/6, sd sqrt(1/18), t = -7; the ADHD group's one child: refused
        let n = &t.paired_by_group["normal"];
        let a = n.ability.as_ref().unwrap();
        assert!((a.t - 2.0).abs() < 1e-9, "{a:?}");
        let want_p = 1.0 - 2.0 * 2f64.atan() / std::f64::consts::PI;
        assert!((a.p - want_p).abs() < 1e-9, "{a:?} vs {want_p}");
        let r = n.response.as_ref().unwrap();
        assert!((r.t + 7.0).abs() < 1e-9, "{r:?}");
        assert_eq!(n.participants, ["n1", "n2"]);
        assert!(t.paired_by_group["adhd"].ability.is_err());
    }

    #[test]
    fn a_child_who_achieved_nothing_under_one_condition_still_counts_in_the_ability_test() {
        let rows = vec![
            row("n1", "teacher", "peek-a-boo", Some(1.0)),
            row("n1", "robot", "peek-a-boo", None),
            row("n2", "teacher", "peek-a-boo", Some(1.0)),
            row("n2", "robot", "peek-a-boo", Some(2.0)),
            row("n3", "teacher", "peek-a-boo", None),
            row("n3", "robot", "peek-a-boo", Some(3.0)),
        ];
        let t = tables(&rows, &["peek-a-boo"]);
        assert_eq!(t.paired.participants, ["n1", "n2", "n3"]);
        // differences 1, 0, -1: mean 0
        assert_eq!(t.paired.ability.as_ref().unwrap().mean_difference, 0.0);
        assert_eq!(t.paired.response_participants, ["n2"]);
        assert!(t.paired.response.is_err(), "one pair");
    }
}
