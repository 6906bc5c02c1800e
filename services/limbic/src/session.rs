//! A scripted session played through the whole system, and what each region made of it: the
//! side-by-side comparison of the two computational models (thesis Table 4.4).
//!
//! The thesis reports one "training performance" percentage per region without saying how it
//! was computed. Here each region is scored on what it is for, against the value its input
//! stood for, the same way for both models:
//! - amygdala: does the emotion, just before the next answer, carry the label of the last
//!   answer's appraisal; and how long after an answer the label first gets there;
//! - hippocampus: does the recalled episodic response lie near the performance p (within 0.15),
//!   and how well the long-term field fits its input (J, eq 4.8);
//! - basal ganglia: is the state read from the field the state of its input point (eq 4.11),
//!   and the reward rew_bg the choices earned.

use bica_neural::noise;

use crate::emotion::Emotion;
use crate::equations::{BgState, bg_state};
use crate::error::ConfigError;
use crate::substrate::ModelKind;
use crate::system::{Event, LimbicParams, LimbicSystem, LimbicTick};

/// Answers one after another, `period_ms` apart.
#[derive(Debug, Clone, PartialEq)]
pub struct Script {
    /// The answers, in order.
    pub events: Vec<Event>,
    /// Time from one answer to the next (ms).
    pub period_ms: usize,
}

impl Script {
    /// The comparison's session: `per_phase` answers from a child doing well (0.4-1.2 s, error
    /// 1-5, correct), then as many doing poorly (4-8 s, error 30-80, wrong), then as many mixed
    /// (each a good or a poor answer by a coin), 1.5 s apart; times and errors uniform in their
    /// ranges, drawn from `seed`.
    pub fn three_phases(per_phase: usize, seed: u64) -> Self {
        let mut rng = noise::rng(seed);
        let mut draw = |lo: f32, hi: f32| lo + (hi - lo) * noise::uniform(&mut rng) as f32;
        let mut answer = |good: bool| {
            if good {
                Event {
                    response_time_s: draw(0.4, 1.2),
                    gesture_error: draw(1.0, 5.0),
                    correct: true,
                }
            } else {
                Event {
                    response_time_s: draw(4.0, 8.0),
                    gesture_error: draw(30.0, 80.0),
                    correct: false,
                }
            }
        };
        let mut events: Vec<Event> = (0..per_phase).map(|_| answer(true)).collect();
        events.extend((0..per_phase).map(|_| answer(false)));
        let mut coin = noise::rng(seed ^ 0x9e37_79b9_7f4a_7c15);
        events.extend((0..per_phase).map(|_| answer(noise::uniform(&mut coin) < 0.5)));
        Self {
            events,
            period_ms: 1500,
        }
    }
}

/// What one model made of a script.
#[derive(Debug, Clone, PartialEq)]
pub struct SessionReport {
    /// The model.
    pub model: ModelKind,
    /// Answers played.
    pub events: usize,
    /// Ticks run, of `tick_ms` each.
    pub ticks: u64,
    /// The tick's period (ms).
    pub tick_ms: f32,
    /// Fraction of answers after which the emotion, just before the next one, had the label of
    /// the answer's appraisal.
    pub emotion_agreement: f32,
    /// Mean time (ms) from an answer to the first tick its appraisal's label is the emotion's,
    /// over the answers where it got there.
    pub emotion_settle_ms: f32,
    /// Mean distance in the arousal-valence plane from the peak to the appraisal, just before
    /// the next answer.
    pub peak_error: f32,
    /// Fraction of answers after which the episodic response, just before the next one, lay
    /// within 0.15 of the performance p.
    pub recall_agreement: f32,
    /// Mean J (eq 4.8) just before each next answer.
    pub mean_cost: f32,
    /// Fraction of decisions whose state (read from the field) is the state of the basal
    /// ganglia's input point.
    pub state_agreement: f32,
    /// Decisions made.
    pub decisions: usize,
    /// Mean rew_bg (eq 4.12) over the decisions.
    pub mean_reward_bg: f32,
    /// At the end: the emotion, p, epi_resp and the last decision's state.
    pub final_emotion: Emotion,
    /// See `final_emotion`.
    pub final_performance: f32,
    /// See `final_emotion`.
    pub final_episodic_response: f32,
    /// See `final_emotion`; `None` when no decision was made.
    pub final_state: Option<BgState>,
}

/// Plays `script` through a fresh system built from `params`.
pub fn play(params: &LimbicParams, script: &Script) -> Result<SessionReport, ConfigError> {
    play_traced(params, script, |_| {})
}

/// [`play`], handing every tick to `trace` (for plots).
pub fn play_traced(
    params: &LimbicParams,
    script: &Script,
    trace: impl FnMut(&LimbicTick),
) -> Result<SessionReport, ConfigError> {
    play_at(params, script, 1000, trace)
}

/// [`play_traced`] on ticks of `period_us` (refused as the daemon's configuration would be when
/// the system cannot run at it). Each answer is followed by the ticks of the script's period
/// (rounded up to a whole tick).
pub fn play_at(
    params: &LimbicParams,
    script: &Script,
    period_us: u64,
    mut trace: impl FnMut(&LimbicTick),
) -> Result<SessionReport, ConfigError> {
    let mut system = LimbicSystem::with_period(params.clone(), period_us)?;
    let dt = system.period_ms();
    let ticks = (script.period_ms as u64 * 1000).div_ceil(period_us);
    let (a, bg) = (&params.amygdala, &params.basal_ganglia);
    let (mut agree, mut settle_sum, mut settled, mut peak_err) = (0usize, 0.0f64, 0usize, 0.0f64);
    let (mut recall_agree, mut cost_sum) = (0usize, 0.0f64);
    let (mut state_agree, mut decisions, mut reward_bg) = (0usize, 0usize, 0.0f64);
    let mut taken = 0usize;
    for event in &script.events {
        if !system.perceive(event) {
            continue;
        }
        taken += 1;
        let mut t = system.step(dt);
        // what the answer stood for: its appraisal's label, and the basal ganglia's input
        let (arousal, valence) = (t.amygdala.arousal, t.amygdala.valence);
        let label = a.regions.classify(arousal, valence);
        let (reward_am, performance) = (t.amygdala.reward, t.hippocampus.performance);
        let expected_state = bg_state(
            reward_am,
            performance,
            bg.reward_threshold,
            bg.performance_threshold,
        );
        let mut reached = None;
        for k in 1..=ticks {
            if k > 1 {
                t = system.step(dt);
            }
            trace(&t);
            if reached.is_none() && t.amygdala.emotion == label {
                reached = Some(k as f64 * f64::from(dt));
            }
            if let (true, Some(d)) = (t.decided_now, t.decision) {
                decisions += 1;
                state_agree += usize::from(d.state == expected_state);
                reward_bg += f64::from(d.reward_bg);
            }
        }
        if let Some(ms) = reached {
            settle_sum += ms;
            settled += 1;
        }
        agree += usize::from(t.amygdala.emotion == label);
        peak_err +=
            f64::from((t.amygdala.peak_arousal - arousal).hypot(t.amygdala.peak_valence - valence));
        let h = t.hippocampus;
        recall_agree += usize::from((h.episodic_response - h.performance).abs() <= 0.15);
        cost_sum += f64::from(h.cost);
    }
    let t = system.step(dt);
    let per = |n: usize, of: usize| if of == 0 { 0.0 } else { n as f32 / of as f32 };
    let mean = |sum: f64, of: usize| {
        if of == 0 {
            0.0
        } else {
            (sum / of as f64) as f32
        }
    };
    Ok(SessionReport {
        model: system.model(),
        events: taken,
        ticks: t.tick,
        tick_ms: dt,
        emotion_agreement: per(agree, taken),
        emotion_settle_ms: mean(settle_sum, settled),
        peak_error: mean(peak_err, taken),
        recall_agreement: per(recall_agree, taken),
        mean_cost: mean(cost_sum, taken),
        state_agreement: per(state_agree, decisions),
        decisions,
        mean_reward_bg: mean(reward_bg, decisions),
        final_emotion: t.amygdala.emotion,
        final_performance: t.hippocampus.performance,
        final_episodic_response: t.hippocampus.episodic_response,
        final_state: t.decision.map(|d| d.state),
    })
}

/// The same script played on each model in turn, the other parameters as given.
pub fn compare(params: &LimbicParams, script: &Script) -> Result<[SessionReport; 2], ConfigError> {
    let on = |kind: ModelKind| {
        let mut p = params.clone();
        p.model.kind = kind;
        play(&p, script)
    };
    Ok([on(ModelKind::Field)?, on(ModelKind::Mass)?])
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_script_has_three_phases_and_the_same_seed_gives_the_same_answers() {
        let s = Script::three_phases(10, 1);
        assert_eq!(s.events.len(), 30);
        assert!(
            s.events[..10]
                .iter()
                .all(|e| e.correct && e.response_time_s < 1.3)
        );
        assert!(
            s.events[10..20]
                .iter()
                .all(|e| !e.correct && e.gesture_error >= 30.0)
        );
        let mixed = s.events[20..].iter().filter(|e| e.correct).count();
        assert!((1..10).contains(&mixed), "{mixed} of 10 good");
        assert_eq!(s, Script::three_phases(10, 1));
        assert_ne!(s, Script::three_phases(10, 2));
    }

    #[test]
    fn both_models_play_the_same_session_and_each_region_does_its_job() {
        let script = Script::three_phases(12, 7);
        let reports = compare(&LimbicParams::default(), &script).unwrap();
        for (r, kind) in reports.iter().zip(ModelKind::ALL) {
            assert_eq!(r.model, kind);
            assert_eq!(r.events, 36);
            assert_eq!(r.decisions, 36, "{r:?}");
            // each region mostly reads its input right, on either model
            assert!(r.emotion_agreement > 0.6, "{r:?}");
            assert!(r.emotion_settle_ms > 1.0, "{r:?}");
            assert!(r.state_agreement > 0.6, "{r:?}");
            assert!(r.recall_agreement > 0.1, "{r:?}");
            assert!(r.mean_cost.is_finite() && r.mean_reward_bg > 0.0, "{r:?}");
        }
        // two models, two ways to the same places
        assert_ne!(reports[0].emotion_settle_ms, reports[1].emotion_settle_ms);
        // the same script: the same answers, hence the same performance at the end
        assert_eq!(reports[0].final_performance, reports[1].final_performance);
    }
}
