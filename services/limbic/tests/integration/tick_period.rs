//! The limbic system at a 2 ms and a 0.5 ms tick against its 1 ms dynamics: the same scripted
//! session (nine answers, good, poor and mixed, 1.5 s apart) played at each tick, compared at the
//! times both runs have a tick. The bounds are set from measurements with margin (docs/limbic.md,
//! "Other tick periods"); `cargo test -p bica-limbic --test integration tick_period --
//! --ignored --nocapture` prints the measurements, and the differences between two network
//! seeds at 1 ms.
//!
//! What is compared, and why so:
//! - the regions (fields, labels, choices) point by point: they are deterministic, and a
//!   tick changes only their first-order steps;
//! - the long-term memory field of the hippocampus by the time it spends apart: it has a slow
//!   transition whose timing is ill-conditioned (it moves by tenths of a second with the tick,
//!   not steadily), so it is bounded in time, not in value;
//! - the tissue's masses point by point, and the rhythms of masses and rates by the crossings
//!   of their mean: a tissue run at the wrong rate keeps its levels but not its time scale;
//! - the tissue's rates by their level per answer: the spiking network is chaotic, so its spikes
//!   part soon after its input differs at all, as they do with another seed.

use std::sync::OnceLock;

use bica_limbic::emotion::Emotion;
use bica_limbic::session::{Script, SessionReport, play_at};
use bica_limbic::substrate::{ModelKind, ModelParams};
use bica_limbic::system::{LimbicParams, LimbicTick};

/// A played session: its report and every tick.
struct Run {
    report: SessionReport,
    ticks: Vec<LimbicTick>,
}

fn script() -> Script {
    Script::three_phases(3, 7)
}

fn run(kind: ModelKind, period_us: u64, seed: u64) -> Run {
    let mut params = LimbicParams {
        model: ModelParams::of(kind),
        ..LimbicParams::default()
    };
    params.tissue.network.seed = seed;
    let mut ticks = Vec::new();
    let report = play_at(&params, &script(), period_us, |t| ticks.push(*t)).unwrap();
    Run { report, ticks }
}

/// The 1 ms run of each model, played once per test process (cargo test runs them all in one;
/// cargo-nextest gives each its own).
fn reference(kind: ModelKind) -> &'static Run {
    static FIELD: OnceLock<Run> = OnceLock::new();
    static MASS: OnceLock<Run> = OnceLock::new();
    let cell = match kind {
        ModelKind::Field => &FIELD,
        ModelKind::Mass => &MASS,
    };
    cell.get_or_init(|| run(kind, 1000, 1))
}

/// How far one run is from another.
#[derive(Debug)]
struct Differences {
    /// Both made the same choices (state, set, gesture, explored) at the same times.
    same_choices: bool,
    /// Largest difference of a choice's rew_bg.
    reward_bg: f32,
    /// Both went through the same emotions in the same order.
    same_emotions: bool,
    /// Largest shift of a change of emotion (ms).
    emotion_shift_ms: f64,
    /// Fraction of the ticks with another emotion.
    other_emotion: f64,
    /// Largest distance of the amygdala's peak place, in arousal or valence.
    peak_place: f32,
    /// 99th percentile of the difference of the amygdala's and the basal ganglia's peak
    /// activation, and the largest.
    peak_activity_p99: f32,
    peak_activity_max: f32,
    /// Time (ms) the hippocampus's peak activation or recall were 0.5 or more apart, and the
    /// last time they were.
    hippocampus_apart_ms: f64,
    hippocampus_last_apart_ms: f64,
    /// The session's scores: time to the label (ms); the fractions and counts are compared
    /// equal.
    settle_ms: f32,
    same_scores: bool,
    /// 99th percentile of the masses' potentials' difference (mV), over ticks and regions.
    mass_p99: f32,
    /// Largest difference of a mass's crossings of its mean, per answer.
    mass_crossings: usize,
    /// The rates' crossings of their mean over the session, the run's per the reference's.
    rate_crossings: f64,
    /// Largest relative difference of a region's mean rate over an answer's 1.5 s.
    rate_per_answer: f64,
}

/// The ticks of `a` at the times of `b`'s (all of `b`'s when `a`'s grid is finer).
fn at_common_times<'a>(a: &'a Run, b: &'a Run) -> Vec<(&'a LimbicTick, &'a LimbicTick)> {
    let (fine, coarse, swapped) = if a.ticks.len() >= b.ticks.len() {
        (a, b, false)
    } else {
        (b, a, true)
    };
    let mut pairs = Vec::new();
    let mut i = 0;
    for c in &coarse.ticks {
        while fine.ticks[i].time_ms < c.time_ms {
            i += 1;
        }
        assert_eq!(fine.ticks[i].time_ms, c.time_ms, "the grids share times");
        pairs.push(if swapped {
            (c, &fine.ticks[i])
        } else {
            (&fine.ticks[i], c)
        });
    }
    pairs
}

fn percentile_99(mut v: Vec<f32>) -> f32 {
    v.sort_by(f32::total_cmp);
    v[v.len() * 99 / 100]
}

/// The emotions in order, each with the time it began.
fn emotions(r: &Run) -> Vec<(f64, Emotion)> {
    let mut out: Vec<(f64, Emotion)> = Vec::new();
    for t in &r.ticks {
        if out.last().is_none_or(|&(_, e)| e != t.amygdala.emotion) {
            out.push((t.time_ms, t.amygdala.emotion));
        }
    }
    out
}

/// Per answer (the 1.5 s after it), per region: the mean of `of`, and its crossings of it.
fn per_answer(r: &Run, of: impl Fn(&LimbicTick) -> [f32; 3]) -> Vec<([f64; 3], [usize; 3])> {
    let period = f64::from(script().period_ms as u32);
    let mut out = Vec::new();
    let mut chunk: Vec<[f32; 3]> = Vec::new();
    let mut flush = |chunk: &mut Vec<[f32; 3]>| {
        let mut mean = [0.0; 3];
        let mut crossings = [0; 3];
        for k in 0..3 {
            let m = chunk.iter().map(|x| f64::from(x[k])).sum::<f64>() / chunk.len() as f64;
            mean[k] = m;
            crossings[k] = chunk
                .windows(2)
                .filter(|w| (f64::from(w[0][k]) >= m) != (f64::from(w[1][k]) >= m))
                .count();
        }
        out.push((mean, crossings));
        chunk.clear();
    };
    let mut end = period;
    for t in &r.ticks {
        if t.time_ms > end {
            flush(&mut chunk);
            end += period;
        }
        chunk.push(of(t));
    }
    flush(&mut chunk);
    out
}

fn differences(a: &Run, b: &Run) -> Differences {
    let pairs = at_common_times(a, b);
    let choices = |r: &Run| -> Vec<_> {
        r.ticks
            .iter()
            .filter(|t| t.decided_now)
            .filter_map(|t| {
                t.decision.map(|d| {
                    (
                        t.time_ms,
                        d.state,
                        d.set,
                        d.gesture,
                        d.explored,
                        d.reward_bg,
                    )
                })
            })
            .collect()
    };
    let (ca, cb) = (choices(a), choices(b));
    let same_choices = ca.len() == cb.len()
        && ca
            .iter()
            .zip(&cb)
            .all(|(x, y)| (x.0, x.1, x.2, x.3, x.4) == (y.0, y.1, y.2, y.3, y.4));
    let reward_bg = ca
        .iter()
        .zip(&cb)
        .fold(0.0f32, |m, (x, y)| m.max((x.5 - y.5).abs()));
    let (ea, eb) = (emotions(a), emotions(b));
    let same_emotions = ea.len() == eb.len() && ea.iter().zip(&eb).all(|(x, y)| x.1 == y.1);
    let emotion_shift_ms = ea
        .iter()
        .zip(&eb)
        .fold(0.0f64, |m, (x, y)| m.max((x.0 - y.0).abs()));
    let n = pairs.len() as f64;
    let other_emotion = pairs
        .iter()
        .filter(|(x, y)| x.amygdala.emotion != y.amygdala.emotion)
        .count() as f64
        / n;
    let peak_place = pairs.iter().fold(0.0f32, |m, (x, y)| {
        m.max((x.amygdala.peak_arousal - y.amygdala.peak_arousal).abs())
            .max((x.amygdala.peak_valence - y.amygdala.peak_valence).abs())
    });
    let activity: Vec<f32> = pairs
        .iter()
        .flat_map(|(x, y)| {
            [
                (x.amygdala.peak_activity - y.amygdala.peak_activity).abs(),
                (x.bg_peak_activity - y.bg_peak_activity).abs(),
            ]
        })
        .collect();
    let peak_activity_max = activity.iter().fold(0.0f32, |m, &d| m.max(d));
    let apart: Vec<f64> = pairs
        .iter()
        .filter(|(x, y)| {
            let (x, y) = (&x.hippocampus, &y.hippocampus);
            (x.peak_activity - y.peak_activity).abs() >= 0.5 || (x.recall - y.recall).abs() >= 0.5
        })
        .map(|(x, _)| x.time_ms)
        .collect();
    let spacing = pairs[1].0.time_ms - pairs[0].0.time_ms;
    let (ra, rb) = (&a.report, &b.report);
    let same_scores = (
        ra.events,
        ra.decisions,
        ra.emotion_agreement,
        ra.state_agreement,
    ) == (
        rb.events,
        rb.decisions,
        rb.emotion_agreement,
        rb.state_agreement,
    );
    let mass_p99 = percentile_99(
        pairs
            .iter()
            .flat_map(|(x, y)| (0..3).map(|k| (x.tissue.mass_mv[k] - y.tissue.mass_mv[k]).abs()))
            .collect(),
    );
    let (ma, mb) = (
        per_answer(a, |t| t.tissue.mass_mv),
        per_answer(b, |t| t.tissue.mass_mv),
    );
    let mass_crossings = ma
        .iter()
        .zip(&mb)
        .flat_map(|(x, y)| (0..3).map(|k| x.1[k].abs_diff(y.1[k])))
        .max()
        .unwrap();
    let (qa, qb) = (
        per_answer(a, |t| t.tissue.rates_hz),
        per_answer(b, |t| t.tissue.rates_hz),
    );
    let total = |q: &[([f64; 3], [usize; 3])]| q.iter().flat_map(|x| x.1).sum::<usize>() as f64;
    let rate_per_answer = qa
        .iter()
        .zip(&qb)
        .flat_map(|(x, y)| (0..3).map(|k| (x.0[k] - y.0[k]).abs() / x.0[k]))
        .fold(0.0f64, f64::max);
    Differences {
        same_choices,
        reward_bg,
        same_emotions,
        emotion_shift_ms,
        other_emotion,
        peak_place,
        peak_activity_p99: percentile_99(activity),
        peak_activity_max,
        hippocampus_apart_ms: apart.len() as f64 * spacing,
        hippocampus_last_apart_ms: apart.last().copied().unwrap_or(0.0),
        settle_ms: (ra.emotion_settle_ms - rb.emotion_settle_ms).abs(),
        same_scores,
        mass_p99,
        mass_crossings,
        rate_crossings: total(&qb) / total(&qa),
        rate_per_answer,
    }
}

/// The bounds, from the differences measured at 2 ms and 0.5 ms on both models (in
/// docs/limbic.md) with a margin of about 2 to 3.
fn assert_within_tolerance(kind: ModelKind, period_us: u64) {
    let other = run(kind, period_us, 1);
    assert_eq!(other.report.tick_ms, period_us as f32 / 1000.0);
    let d = differences(reference(kind), &other);
    let at = format!("{kind:?} at {period_us} us against 1 ms: {d:#?}");
    // the regions: the same choices and emotions, a little earlier or later
    assert!(d.same_choices && d.reward_bg <= 0.1, "choices: {at}");
    assert!(
        d.same_emotions && d.emotion_shift_ms <= 10.0 && d.other_emotion <= 0.01,
        "emotions: {at}"
    );
    assert!(d.same_scores && d.settle_ms <= 2.0, "scores: {at}");
    assert!(
        d.peak_place <= 1.0 / 30.0,
        "amygdala peak within a cell: {at}"
    );
    assert!(
        d.peak_activity_p99 <= 0.4 && d.peak_activity_max <= 0.6,
        "peak activations: {at}"
    );
    let end_ms = other.ticks.last().unwrap().time_ms;
    assert!(
        d.hippocampus_apart_ms <= 3000.0 && d.hippocampus_last_apart_ms < end_ms - 1500.0,
        "hippocampus: {at}"
    );
    // the tissue: the masses' waves, and the rhythm and level of the rates
    assert!(d.mass_p99 <= 0.5 && d.mass_crossings <= 3, "masses: {at}");
    assert!(
        (0.9..=1.1).contains(&d.rate_crossings),
        "rates' rhythm: {at}"
    );
    assert!(d.rate_per_answer <= 0.25, "rates' level: {at}");
}

#[test]
fn the_field_model_at_a_2_ms_tick_matches_its_1_ms_dynamics() {
    assert_within_tolerance(ModelKind::Field, 2000);
}

#[test]
fn the_mass_model_at_a_2_ms_tick_matches_its_1_ms_dynamics() {
    assert_within_tolerance(ModelKind::Mass, 2000);
}

#[test]
fn the_field_model_at_a_half_ms_tick_matches_its_1_ms_dynamics() {
    assert_within_tolerance(ModelKind::Field, 500);
}

#[test]
fn the_mass_model_at_a_half_ms_tick_matches_its_1_ms_dynamics() {
    assert_within_tolerance(ModelKind::Mass, 500);
}

/// The measurements behind the bounds, and what another network seed changes at 1 ms.
#[test]
#[ignore = "prints measurements (seconds); run with --ignored --nocapture"]
fn measure_the_differences() {
    for kind in ModelKind::ALL {
        let reference = reference(kind);
        println!(
            "{kind:?}, another network seed at 1 ms: {:#?}",
            differences(reference, &run(kind, 1000, 2))
        );
        for period_us in [2000, 500] {
            println!(
                "{kind:?} at {period_us} us: {:#?}",
                differences(reference, &run(kind, period_us, 1))
            );
        }
    }
}
