//! The person's recognition measured (issue 14; thesis 4.2.1 and 4.3.2): the people networks
//! on plays of the world's child ([`crate::play`]) under seeds of their own, both profiles,
//! scored against the world's truth by [`crate::scoring::score_play`].
//!
//! - **Answers**: each request's answer against what the child did, the gesture they began in
//!   answer or a time-out (issue 14: at least 95 % recognised).
//! - **Settled gestures**: every frame with a skeleton whose gesture the body has settled into,
//!   by the truth's gesture and the one seen (a confusion matrix).
//! - **Face**: every frame's presence against the truth's (at least 98 %).
//! - **Response time**: perception's onset against the truth's start of the gesture, over the
//!   answers recognised as the gesture made.

use std::fmt::Write as _;
use std::sync::Mutex;
use std::sync::atomic::{AtomicUsize, Ordering};

use bica_shm_types::task::Gesture;

use super::report::Section;
use crate::play::ChildProfile;
use crate::scoring::{Outcome, PlayScore, score_play};
use bica_perception::gestures::model::{GESTURES, PeopleModels};

/// Issue 14's target for the answers recognised.
pub const TARGET_ANSWERS: f64 = 0.95;
/// Issue 14's target for the frames whose face presence is right.
pub const TARGET_FACE: f64 = 0.98;
/// The longest play (s).
pub const MAX_SECONDS: f64 = 600.0;

/// Which plays are scored.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PeopleSettings {
    /// The first play's seed (each seed is played with both profiles).
    pub first_seed: u64,
    /// Seeds.
    pub plays: u32,
    /// Seconds of each play.
    pub seconds: f64,
    /// Plays run at once (at least 1).
    pub threads: usize,
}

impl Default for PeopleSettings {
    /// Seeds from 5000, which no training uses (`train-people` starts at 1000).
    fn default() -> Self {
        Self {
            first_seed: 5000,
            plays: 6,
            seconds: 60.0,
            threads: 2,
        }
    }
}

/// One play's scores.
#[derive(Debug, Clone, PartialEq)]
pub struct PlayResult {
    /// Its seed.
    pub seed: u64,
    /// The child's profile.
    pub profile: ChildProfile,
    /// Its scores.
    pub score: PlayScore,
}

/// The plays' scores.
#[derive(Debug, Clone, PartialEq)]
pub struct PeopleEvaluation {
    /// What was played.
    pub settings: PeopleSettings,
    /// The networks' own account of their training.
    pub trained: String,
    /// Each play, in seed order, normal before ADHD.
    pub plays: Vec<PlayResult>,
}

impl PeopleEvaluation {
    /// The plays of `profile` (every play with `None`) added up.
    pub fn total(&self, profile: Option<ChildProfile>) -> PlayScore {
        let mut t = PlayScore::default();
        for p in &self.plays {
            if profile.is_none_or(|q| q == p.profile) {
                t.add(&p.score);
            }
        }
        t
    }
}

/// Why the plays could not be scored.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum PeopleEvalError {
    /// The settings ask for nothing, or for too much.
    #[error("people evaluation: {0}")]
    Settings(String),
    /// A play would not run.
    #[error("people evaluation: {0}")]
    Play(String),
}

/// Scores `models` on the plays of `settings`; `progress` hears a line as each play is done.
/// Plays run on `settings.threads` threads.
pub fn evaluate(
    models: &PeopleModels,
    settings: &PeopleSettings,
    progress: &(dyn Fn(&str) + Sync),
) -> Result<PeopleEvaluation, PeopleEvalError> {
    let bad = |why: String| Err(PeopleEvalError::Settings(why));
    if settings.plays == 0 {
        return bad("at least one play".into());
    }
    if !(5.0..=MAX_SECONDS).contains(&settings.seconds) {
        return bad(format!(
            "plays of 5 to {MAX_SECONDS} s, not {}",
            settings.seconds
        ));
    }
    let jobs: Vec<(u64, ChildProfile)> = (0..u64::from(settings.plays))
        .flat_map(|k| ChildProfile::BOTH.map(|p| (settings.first_seed.saturating_add(k), p)))
        .collect();
    let next = AtomicUsize::new(0);
    let done = AtomicUsize::new(0);
    let results = Mutex::new(Vec::with_capacity(jobs.len()));
    std::thread::scope(|scope| {
        for _ in 0..settings.threads.clamp(1, jobs.len()) {
            scope.spawn(|| {
                while let Some(&(seed, profile)) = jobs.get(next.fetch_add(1, Ordering::Relaxed)) {
                    let r = score_play(seed, profile, settings.seconds, models);
                    let n = done.fetch_add(1, Ordering::Relaxed) + 1;
                    if let Ok(s) = &r {
                        progress(&format!(
                            "people {n}/{}: seed {seed} {}: {} of {} answers, face {:.1}%",
                            jobs.len(),
                            profile.name(),
                            s.outcomes.iter().filter(|o| o.recognised()).count(),
                            s.outcomes.len(),
                            100.0 * s.face_share()
                        ));
                    }
                    let r = r.map_err(|e| PeopleEvalError::Play(e.to_string()));
                    if let Ok(mut v) = results.lock() {
                        v.push((seed, profile, r));
                    }
                }
            });
        }
    });
    let mut results = results
        .into_inner()
        .map_err(|_| PeopleEvalError::Play("a play's thread panicked".into()))?;
    if results.len() != jobs.len() {
        return Err(PeopleEvalError::Play(format!(
            "{} of {} plays finished",
            results.len(),
            jobs.len()
        )));
    }
    results.sort_by_key(|(seed, profile, _)| (*seed, *profile == ChildProfile::Adhd));
    let mut plays = Vec::with_capacity(results.len());
    for (seed, profile, r) in results {
        plays.push(PlayResult {
            seed,
            profile,
            score: r?,
        });
    }
    Ok(PeopleEvaluation {
        settings: *settings,
        trained: models.trained.clone(),
        plays,
    })
}

/// Perception's onset less the truth's start of the gesture (s), over the answers recognised
/// as the gesture the child made.
pub fn onset_errors(outcomes: &[Outcome]) -> Vec<f32> {
    outcomes
        .iter()
        .filter(|o| o.recognised() && o.answer.gesture.is_some())
        .filter_map(|o| o.performed_after_s.map(|t| o.answer.response_time_s - t))
        .collect()
}

/// Mean, smallest and largest of `v`, if it has any.
fn spread(v: &[f32]) -> Option<(f32, f32, f32)> {
    let n = v.len();
    (n > 0).then(|| {
        let mean = v.iter().sum::<f32>() / n as f32;
        let lo = v.iter().copied().fold(f32::INFINITY, f32::min);
        let hi = v.iter().copied().fold(f32::NEG_INFINITY, f32::max);
        (mean, lo, hi)
    })
}

fn share(right: usize, of: usize) -> String {
    if of == 0 {
        "-".into()
    } else {
        format!("{:.1}", 100.0 * right as f64 / of as f64)
    }
}

fn met(right: usize, of: usize, target: f64) -> &'static str {
    if of > 0 && right as f64 >= target * of as f64 {
        "met"
    } else {
        "not met"
    }
}

fn name(g: Option<Gesture>) -> &'static str {
    g.map_or("time-out", |g| g.name())
}

/// The figures per profile and in all, beside the targets: a markdown table.
pub fn summary_markdown(e: &PeopleEvaluation) -> String {
    let mut s = String::from("| | normal | ADHD | all | target | |\n|---|---|---|---|---|---|\n");
    let [n, a, all] = [
        e.total(Some(ChildProfile::Normal)),
        e.total(Some(ChildProfile::Adhd)),
        e.total(None),
    ];
    let right = |s: &PlayScore| s.outcomes.iter().filter(|o| o.recognised()).count();
    let _ = writeln!(
        s,
        "| answers recognised % | {} ({}/{}) | {} ({}/{}) | {} ({}/{}) | {:.0} | {} |",
        share(right(&n), n.outcomes.len()),
        right(&n),
        n.outcomes.len(),
        share(right(&a), a.outcomes.len()),
        right(&a),
        a.outcomes.len(),
        share(right(&all), all.outcomes.len()),
        right(&all),
        all.outcomes.len(),
        100.0 * TARGET_ANSWERS,
        met(right(&all), all.outcomes.len(), TARGET_ANSWERS)
    );
    let _ = writeln!(
        s,
        "| face presence right, % of frames | {} | {} | {} | {:.0} | {} |",
        share(n.face_right, n.frames),
        share(a.face_right, a.frames),
        share(all.face_right, all.frames),
        100.0 * TARGET_FACE,
        met(all.face_right, all.frames, TARGET_FACE)
    );
    let _ = writeln!(
        s,
        "| settled-gesture frames right % | {} | {} | {} | - | |",
        share(n.held_right, n.held),
        share(a.held_right, a.held),
        share(all.held_right, all.held)
    );
    let _ = writeln!(
        s,
        "| frames (settled) | {} ({}) | {} ({}) | {} ({}) | | |",
        n.frames, n.held, a.frames, a.held, all.frames, all.held
    );
    s
}

/// The section of the report.
pub fn section(e: &PeopleEvaluation) -> Section {
    let st = &e.settings;
    let all = e.total(None);
    let mut b = format!(
        "{} seeds from {} x both child profiles x {} s of play ({} requests), against the world's \
         truth; the networks: {}.\n\n",
        st.plays,
        st.first_seed,
        st.seconds,
        all.outcomes.len(),
        e.trained
    );
    b += &summary_markdown(e);
    b += "\nAn answer is recognised when it is the gesture the child began in answer, or a \
          time-out when the child let the request time out. A settled gesture is one the body \
          has had its time to move into (`reach_time`), on frames with a skeleton.\n\n";

    b += "### Answers by the gesture asked\n\n| asked | requests | recognised | did it |\n|---|---|---|---|\n";
    let mut asked: Vec<Gesture> = all.outcomes.iter().map(|o| o.answer.asked).collect();
    asked.sort_by_key(|g| g.id());
    asked.dedup();
    for g in asked {
        let of: Vec<&Outcome> = all
            .outcomes
            .iter()
            .filter(|o| o.answer.asked == g)
            .collect();
        let right = of.iter().filter(|o| o.recognised()).count();
        let did = of.iter().filter(|o| o.performed == Some(g)).count();
        let _ = writeln!(b, "| {} | {} | {right} | {did} |", g.name(), of.len());
    }
    let wrong: Vec<(&PlayResult, &Outcome)> = e
        .plays
        .iter()
        .flat_map(|p| p.score.outcomes.iter().map(move |o| (p, o)))
        .filter(|(_, o)| !o.recognised())
        .collect();
    if !wrong.is_empty() {
        b += "\nThe answers not recognised:\n\n| seed | profile | request | asked | the child did | seen |\n|---|---|---|---|---|---|\n";
        for (p, o) in wrong {
            let _ = writeln!(
                b,
                "| {} | {} | {} | {} | {} | {} |",
                p.seed,
                p.profile.name(),
                o.answer.request,
                o.answer.asked.name(),
                name(o.performed),
                name(o.answer.gesture)
            );
        }
    }

    b += "\n### Response time against the truth\n\n";
    let errs = onset_errors(&all.outcomes);
    match spread(&errs) {
        Some((mean, lo, hi)) => {
            let _ = writeln!(
                b,
                "Perception's onset less the truth's start of the gesture, over the {} answers \
                 recognised as the gesture made: mean {mean:.2} s, from {lo:.2} to {hi:.2} s (the \
                 body takes its time to reach a posture the network knows).",
                errs.len()
            );
        }
        None => b += "No answer was recognised as a gesture made.\n",
    }

    b += "\n### Settled-gesture frames (rows: the truth; columns: seen)\n\n| truth \\ seen |";
    for g in GESTURES {
        let _ = write!(b, " {} |", g.name());
    }
    b += " right % |\n|---|";
    b += &"---|".repeat(GESTURES.len() + 1);
    b.push('\n');
    for (t, g) in GESTURES.iter().enumerate() {
        if all.gestures.support(t) == 0 {
            continue;
        }
        let _ = write!(b, "| **{}** |", g.name());
        for p in 0..GESTURES.len() {
            let v = all.gestures.get(t, p);
            if t == p {
                let _ = write!(b, " **{v}** |");
            } else {
                let _ = write!(b, " {v} |");
            }
        }
        let r = all
            .gestures
            .recall(t)
            .map_or("-".into(), |r| format!("{:.1}", 100.0 * r));
        let _ = writeln!(b, " {r} |");
    }

    b += "\n### Face presence per frame\n\n| truth \\ seen | absent | present | right % |\n|---|---|---|---|\n";
    for (t, n) in ["absent", "present"].iter().enumerate() {
        let r = all
            .face
            .recall(t)
            .map_or("-".into(), |r| format!("{:.1}", 100.0 * r));
        let _ = writeln!(
            b,
            "| **{n}** | {} | {} | {r} |",
            all.face.get(t, 0),
            all.face.get(t, 1)
        );
    }
    b += "\nA frame without a skeleton reads as no face.\n";
    Section {
        title: "The person's gestures, answers and face (thesis 4.2.1, 4.3.2; issue 14)".into(),
        body: b,
    }
}

/// The figures for a terminal.
pub fn summary_text(e: &PeopleEvaluation) -> String {
    let mut s = format!(
        "{:<8} {:>14} {:>9} {:>10}\n",
        "people", "answers %", "face %", "settled %"
    );
    let rows = [
        ("normal", Some(ChildProfile::Normal)),
        ("ADHD", Some(ChildProfile::Adhd)),
        ("all", None),
    ];
    for (label, p) in rows {
        let t = e.total(p);
        let right = t.outcomes.iter().filter(|o| o.recognised()).count();
        let _ = writeln!(
            s,
            "{label:<8} {:>14} {:>9} {:>10}",
            format!(
                "{} ({right}/{})",
                share(right, t.outcomes.len()),
                t.outcomes.len()
            ),
            share(t.face_right, t.frames),
            share(t.held_right, t.held)
        );
    }
    let _ = writeln!(
        s,
        "{:<8} {:>14} {:>9} {:>10}",
        "target",
        format!("{:.0}", 100.0 * TARGET_ANSWERS),
        format!("{:.0}", 100.0 * TARGET_FACE),
        "-"
    );
    s
}

#[cfg(test)]
mod tests {
    use super::*;
    use bica_perception::gestures::answers::Answer;

    fn outcome(asked: Gesture, seen: Option<Gesture>, did: Option<Gesture>, rt: f32) -> Outcome {
        Outcome {
            answer: Answer {
                number: 1,
                request: 1,
                asked,
                gesture: seen,
                response_time_s: rt,
                error: 0.0,
                correct: seen == Some(asked),
            },
            performed: did,
            performed_after_s: did.map(|_| 1.0),
        }
    }

    /// A normal play with two answers, both right (one a time-out), and an ADHD play with one
    /// answer seen as the wrong gesture.
    fn evaluation() -> PeopleEvaluation {
        let mut normal = PlayScore {
            outcomes: vec![
                outcome(
                    Gesture::ArmsUp,
                    Some(Gesture::ArmsUp),
                    Some(Gesture::ArmsUp),
                    1.5,
                ),
                outcome(Gesture::Salute, None, None, 9.0),
            ],
            frames: 100,
            face_right: 99,
            held: 40,
            held_right: 38,
            ..PlayScore::default()
        };
        let arms = PeopleModels::class_of(Gesture::ArmsUp).unwrap();
        let face = PeopleModels::class_of(Gesture::ShowFace).unwrap();
        for _ in 0..38 {
            normal.gestures.add(arms, arms);
        }
        normal.gestures.add(arms, face);
        normal.gestures.add(arms, face);
        let adhd = PlayScore {
            outcomes: vec![outcome(
                Gesture::StandUp,
                Some(Gesture::ShowLeg),
                Some(Gesture::StandUp),
                1.2,
            )],
            frames: 100,
            face_right: 95,
            held: 10,
            held_right: 10,
            ..PlayScore::default()
        };
        PeopleEvaluation {
            settings: PeopleSettings::default(),
            trained: "by hand".into(),
            plays: vec![
                PlayResult {
                    seed: 5000,
                    profile: ChildProfile::Normal,
                    score: normal,
                },
                PlayResult {
                    seed: 5000,
                    profile: ChildProfile::Adhd,
                    score: adhd,
                },
            ],
        }
    }

    #[test]
    fn the_summary_sets_each_profile_beside_the_targets() {
        let e = evaluation();
        let t = e.total(None);
        assert_eq!((t.frames, t.face_right, t.outcomes.len()), (200, 194, 3));
        let md = summary_markdown(&e);
        let rows: Vec<&str> = md.lines().collect();
        // 2 of 2, 0 of 1, 2 of 3 = 66.7
        assert_eq!(
            rows[2],
            "| answers recognised % | 100.0 (2/2) | 0.0 (0/1) | 66.7 (2/3) | 95 | not met |"
        );
        // 99, 95, 194 of 200 = 97.0
        assert_eq!(
            rows[3],
            "| face presence right, % of frames | 99.0 | 95.0 | 97.0 | 98 | not met |"
        );
        // 38 of 40, 10 of 10, 48 of 50
        assert_eq!(
            rows[4],
            "| settled-gesture frames right % | 95.0 | 100.0 | 96.0 | - | |"
        );
        let text = summary_text(&e);
        assert!(
            text.lines().nth(3).unwrap().contains("66.7 (2/3)"),
            "{text}"
        );
    }

    #[test]
    fn the_section_names_the_misses_and_the_onsets() {
        let s = section(&evaluation());
        // the one miss, seen as showing a leg
        assert!(
            s.body
                .contains("| 5000 | adhd | 1 | stand-up | stand-up | show-leg |"),
            "{}",
            s.body
        );
        // arms up seen 1.5 s after the request, begun at 1.0: the one onset counted
        assert!(s.body.contains("over the 1 answers"), "{}", s.body);
        assert!(s.body.contains("mean 0.50 s"), "{}", s.body);
        // two arms-up frames seen as showing the face, in arms up's row
        let row = s
            .body
            .lines()
            .find(|l| l.starts_with("| **arms-up**"))
            .unwrap();
        assert!(row.starts_with("| **arms-up** | **38** | 0 |"), "{row}");
        assert!(row.ends_with(" 95.0 |"), "{row}");
    }

    #[test]
    fn onsets_count_only_the_gestures_recognised() {
        let e = evaluation();
        let errs = onset_errors(&e.total(None).outcomes);
        assert_eq!(errs, vec![0.5]);
    }

    #[test]
    fn settings_that_ask_for_nothing_are_refused() {
        let m = PeopleModels::embedded().unwrap();
        let quiet = |_: &str| {};
        let none = PeopleSettings {
            plays: 0,
            ..PeopleSettings::default()
        };
        assert!(matches!(
            evaluate(&m, &none, &quiet),
            Err(PeopleEvalError::Settings(_))
        ));
        let short = PeopleSettings {
            seconds: 2.0,
            ..PeopleSettings::default()
        };
        let e = evaluate(&m, &short, &quiet).unwrap_err().to_string();
        assert!(e.contains("5 to 600"), "{e}");
    }
}
