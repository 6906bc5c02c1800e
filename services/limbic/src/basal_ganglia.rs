//! The basal ganglia (thesis 4.2.4, eq 4.11-4.13): a Gaussian input at (rew_am, p) drives a 2-D
//! field over the reward x performance plane; once the field has settled after an event, the
//! state is read where its peak lies (eq 4.11), the action set from the state and the peak's
//! place (eq 4.13), and the gesture within the set from the procedural memory, a table of
//! learned values per state and gesture. Each new event's reward rew_bg (eq 4.12) teaches the
//! value of the gesture chosen before it, by temporal differences (the thesis's TD box):
//! `Q(s, g) += alpha (rew_bg + gamma max_{g' in set(s')} Q(s', g') - Q(s, g))`.
//!
//! The plane: rew_am along the columns over [0, `reward_max`], p along the rows over [0, 1]
//! (the axis order of eq 4.11 as read in [`crate::equations::bg_state`]).

use bica_neural::field::FieldParams;

use crate::substrate::{ModelParams, Substrate};
use bica_neural::noise::{self, Rng};
use serde::{Deserialize, Serialize};

use crate::equations::{ActionSet, BgState, Gesture, action_set, bg_reward, bg_state};
use crate::error::{Checks, ConfigError};
use crate::plane::{Axis, centroid_near, centroid_reach, peak, scaled_preset, square_plane};

/// The basal ganglia's parameters.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct BasalGangliaParams {
    /// Cells along each axis of the plane (the field's kernel widths are in cells: scale them
    /// with it).
    pub cells: usize,
    /// The field's dynamics (time in ms; size and border set here: `cells` each way, zero).
    pub field: FieldParams,
    /// The largest rew_am on the plane (eq 4.3's reward is at most ad / min_distance).
    pub reward_max: f32,
    /// Peak of the Gaussian input.
    pub input_amplitude: f32,
    /// Widths of the Gaussian input along rew_am and along p.
    pub input_sigma_reward: f32,
    /// See `input_sigma_reward`.
    pub input_sigma_performance: f32,
    /// eq 4.11's thresholds: on rew_am...
    pub reward_threshold: f32,
    /// ... and on p.
    pub performance_threshold: f32,
    /// The dopamine gain `dp` of eq 4.12.
    pub dopamine: f32,
    /// The least distance in eq 4.12 (keeps the reward finite).
    pub min_distance: f32,
    /// How long after an event the field settles before the choice (ms).
    pub decision_delay_ms: f32,
    /// TD learning rate alpha.
    pub learning_rate: f32,
    /// TD discount gamma.
    pub discount: f32,
    /// Chance of trying a random gesture of the set instead of the best one.
    pub exploration: f32,
    /// Seed of the exploration.
    pub seed: u64,
}

impl Default for BasalGangliaParams {
    fn default() -> Self {
        Self {
            cells: 61,
            field: scaled_preset(FieldParams::detection(), 61),
            reward_max: 4.0,
            input_amplitude: 7.0,
            input_sigma_reward: 0.2,
            input_sigma_performance: 0.05,
            reward_threshold: 2.0,
            performance_threshold: 0.75,
            dopamine: 1.0,
            min_distance: 0.25,
            decision_delay_ms: 300.0,
            learning_rate: 0.2,
            discount: 0.5,
            exploration: 0.1,
            seed: 11,
        }
    }
}

impl BasalGangliaParams {
    fn field_params(&self) -> FieldParams {
        square_plane(self.field, self.cells)
    }

    /// Refuses values the model cannot run with, naming the key.
    pub fn validate(&self) -> Result<(), ConfigError> {
        let bad =
            |key: &'static str, why: &'static str| Err(ConfigError::new("basal_ganglia", key, why));
        if !(2..=401).contains(&self.cells) {
            return bad("cells", "must be 2..=401");
        }
        self.field_params()
            .validate()
            .map_err(|e| ConfigError::from_param("basal_ganglia", e))?;
        let check = Checks::new("basal_ganglia");
        check.positive(&[
            ("reward_max", self.reward_max),
            ("input_sigma_reward", self.input_sigma_reward),
            ("input_sigma_performance", self.input_sigma_performance),
            ("min_distance", self.min_distance),
        ])?;
        check.finite(&[
            ("input_amplitude", self.input_amplitude),
            ("reward_threshold", self.reward_threshold),
            ("performance_threshold", self.performance_threshold),
            ("dopamine", self.dopamine),
        ])?;
        check.unit(&[
            ("learning_rate", self.learning_rate),
            ("discount", self.discount),
            ("exploration", self.exploration),
        ])?;
        check.non_negative(&[("decision_delay_ms", self.decision_delay_ms)])
    }
}

/// One committed choice, with its reasons.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Decision {
    /// The state read from the field (eq 4.11).
    pub state: BgState,
    /// The action set (eq 4.13).
    pub set: ActionSet,
    /// The gesture chosen within the set.
    pub gesture: Gesture,
    /// Its learned value.
    pub value: f32,
    /// Whether it was an exploratory choice rather than the best-valued one.
    pub explored: bool,
    /// Where the field's peak was: rew_am and p.
    pub reward_am: f32,
    /// See `reward_am`.
    pub performance: f32,
    /// The reward rew_bg of the event that led here (eq 4.12).
    pub reward_bg: f32,
}

/// The procedural memory: a learned value per state and gesture.
#[derive(Debug, Clone, PartialEq)]
pub struct ProceduralMemory {
    values: [[f32; 7]; 4],
}

impl Default for ProceduralMemory {
    fn default() -> Self {
        Self {
            values: [[0.0; 7]; 4],
        }
    }
}

impl ProceduralMemory {
    /// The value of `gesture` in `state`.
    pub fn value(&self, state: BgState, gesture: Gesture) -> f32 {
        self.values[state.index()][gesture.index()]
    }

    /// The best value within `set` in `state`, and its gesture (the first of equals).
    pub fn best(&self, state: BgState, set: ActionSet) -> (Gesture, f32) {
        let mut best = (set.gestures()[0], f32::NEG_INFINITY);
        for &g in set.gestures() {
            let v = self.value(state, g);
            if v > best.1 {
                best = (g, v);
            }
        }
        best
    }

    /// One TD step for `gesture` taken in `state`, rewarded `reward`, followed by `next` (the
    /// state and set the next choice is made in), or by nothing.
    pub fn learn(
        &mut self,
        (state, gesture): (BgState, Gesture),
        reward: f32,
        next: Option<(BgState, ActionSet)>,
        rate: f32,
        discount: f32,
    ) {
        let future = next.map_or(0.0, |(s, set)| self.best(s, set).1);
        let v = &mut self.values[state.index()][gesture.index()];
        *v += rate * (reward + discount * future - *v);
    }

    /// All values, state-major (4 x 7), for saving.
    pub fn values(&self) -> &[[f32; 7]; 4] {
        &self.values
    }

    /// Values from a saved file; refused unless every one is finite.
    pub fn from_values(values: [[f32; 7]; 4]) -> Result<Self, ConfigError> {
        if values.iter().flatten().any(|v| !v.is_finite()) {
            return Err(ConfigError::new(
                "basal_ganglia",
                "procedural memory",
                "holds a value that is not a finite number",
            ));
        }
        Ok(Self { values })
    }
}

/// The basal ganglia.
#[derive(Debug)]
pub struct BasalGanglia {
    params: BasalGangliaParams,
    /// rew_am along the columns, p along the rows.
    reward_axis: Axis,
    performance_axis: Axis,
    field: Substrate,
    input: Vec<f32>,
    along_reward: Vec<f32>,
    along_performance: Vec<f32>,
    memory: ProceduralMemory,
    rng: Rng,
    /// Time since start (ms) and when the pending choice is due.
    now_ms: f64,
    due_ms: Option<f64>,
    /// rew_bg of the event that set the pending choice.
    pending_reward: f32,
    /// The last choice, to be taught by the next event's reward.
    last: Option<Decision>,
    peak_activity: f32,
}

impl BasalGanglia {
    /// Basal ganglia at rest, with an empty procedural memory.
    pub fn new(params: BasalGangliaParams, model: &ModelParams) -> Result<Self, ConfigError> {
        params.validate()?;
        let n = params.cells;
        let field = Substrate::new(model, params.field_params())
            .map_err(|e| ConfigError::from_param("basal_ganglia", e))?;
        Ok(Self {
            reward_axis: Axis::new(0.0, params.reward_max, n),
            performance_axis: Axis::new(0.0, 1.0, n),
            field,
            input: vec![0.0; n * n],
            along_reward: vec![0.0; n],
            along_performance: vec![0.0; n],
            memory: ProceduralMemory::default(),
            rng: noise::rng(params.seed),
            now_ms: 0.0,
            due_ms: None,
            pending_reward: 0.0,
            last: None,
            peak_activity: params.field.h,
            params,
        })
    }

    /// One perceived event: the amygdala's reward and the hippocampus's performance and
    /// episodic response. Moves the input, and schedules a choice once the field has settled.
    /// Returns rew_bg (eq 4.12), which will teach the previous choice.
    pub fn perceive(&mut self, reward_am: f32, performance: f32, episodic_response: f32) -> f32 {
        let p = &self.params;
        let reward_bg = bg_reward(reward_am, episodic_response, p.dopamine, p.min_distance);
        self.reward_axis
            .gaussian(reward_am, p.input_sigma_reward, &mut self.along_reward);
        self.performance_axis.gaussian(
            performance,
            p.input_sigma_performance,
            &mut self.along_performance,
        );
        let n = p.cells;
        for (row, &gp) in self.input.chunks_exact_mut(n).zip(&self.along_performance) {
            for (i, &gr) in row.iter_mut().zip(&self.along_reward) {
                *i = p.input_amplitude * gp * gr;
            }
        }
        self.due_ms = Some(self.now_ms + f64::from(p.decision_delay_ms));
        self.pending_reward = reward_bg;
        reward_bg
    }

    /// Advances the field by `dt_ms`; returns the choice when one falls due. Never allocates.
    pub fn step(&mut self, dt_ms: f32) -> Option<Decision> {
        self.field.step(dt_ms, &self.input);
        self.now_ms += f64::from(dt_ms);
        let (u, _, _) = peak(self.field.activation(), self.params.cells);
        self.peak_activity = u;
        match self.due_ms {
            Some(due) if self.now_ms >= due => {
                self.due_ms = None;
                Some(self.decide())
            }
            _ => None,
        }
    }

    /// Reads the state off the field, teaches the last choice, picks the next.
    fn decide(&mut self) -> Decision {
        let p = &self.params;
        let n = p.cells;
        // where the peak is; without one (the field below threshold everywhere), where the
        // input is
        let near = centroid_reach(&p.field);
        let at = if self.peak_activity > 0.0 {
            let (_, r, c) = peak(self.field.activation(), n);
            centroid_near(self.field.output(), n, (r, c), near)
        } else {
            let (_, r, c) = peak(&self.input, n);
            centroid_near(&self.input, n, (r, c), near)
        };
        let (row, col) = at.unwrap_or((0.0, 0.0));
        let reward_am = self.reward_axis.at_position(col);
        let performance = self.performance_axis.at_position(row);
        let state = bg_state(
            reward_am,
            performance,
            p.reward_threshold,
            p.performance_threshold,
        );
        let set = action_set(
            state,
            self.reward_axis.centred(reward_am),
            self.performance_axis.centred(performance),
        );
        if let Some(last) = self.last {
            self.memory.learn(
                (last.state, last.gesture),
                self.pending_reward,
                Some((state, set)),
                p.learning_rate,
                p.discount,
            );
        }
        let (best, value) = self.memory.best(state, set);
        let explore = noise::uniform(&mut self.rng) < f64::from(p.exploration);
        let gesture = if explore {
            let g = set.gestures();
            g[(noise::uniform(&mut self.rng) * g.len() as f64) as usize % g.len()]
        } else {
            best
        };
        let decision = Decision {
            state,
            set,
            gesture,
            value: if explore {
                self.memory.value(state, gesture)
            } else {
                value
            },
            explored: explore && gesture != best,
            reward_am,
            performance,
            reward_bg: self.pending_reward,
        };
        self.last = Some(decision);
        decision
    }

    /// The last choice.
    pub fn last(&self) -> Option<Decision> {
        self.last
    }

    /// Peak activation of the field.
    pub fn peak_activity(&self) -> f32 {
        self.peak_activity
    }

    /// The field (for snapshots).
    pub fn field(&self) -> &Substrate {
        &self.field
    }

    /// The procedural memory.
    pub fn memory(&self) -> &ProceduralMemory {
        &self.memory
    }

    /// Replaces the procedural memory (from a saved file).
    pub fn set_memory(&mut self, memory: ProceduralMemory) {
        self.memory = memory;
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::substrate::ModelKind;

    #[test]
    fn td_learning_converges_to_the_better_rewarded_gesture() {
        // a fixed schedule in state 1 (set a1): clapping is rewarded 1, salute 0.2
        let mut m = ProceduralMemory::default();
        let mut rng = noise::rng(3);
        let (rate, discount) = (0.1, 0.5);
        for _ in 0..2000 {
            let g = if noise::uniform(&mut rng) < 0.5 {
                Gesture::Clapping
            } else {
                Gesture::Salute
            };
            let reward = if g == Gesture::Clapping { 1.0 } else { 0.2 };
            m.learn(
                (BgState::S1, g),
                reward,
                Some((BgState::S1, ActionSet::A1)),
                rate,
                discount,
            );
        }
        // the fixed point: Q = r + gamma max Q, max Q = 1 / (1 - 0.5) = 2
        let clap = m.value(BgState::S1, Gesture::Clapping);
        let salute = m.value(BgState::S1, Gesture::Salute);
        assert!((clap - 2.0).abs() < 0.05, "{clap}");
        assert!((salute - 1.2).abs() < 0.05, "{salute}");
        assert_eq!(m.best(BgState::S1, ActionSet::A1).0, Gesture::Clapping);
        // other states are untouched
        assert_eq!(m.value(BgState::S4, Gesture::HideFace), 0.0);
        assert!(
            ProceduralMemory::from_values([[f32::NAN; 7]; 4]).is_err(),
            "a corrupt memory is refused"
        );
    }

    /// Events of (rew_am, p, epi_resp) one per second; the choices that fall due.
    fn session(bg: &mut BasalGanglia, events: &[(f32, f32, f32)]) -> Vec<Decision> {
        let mut out = Vec::new();
        for &(r, p, e) in events {
            bg.perceive(r, p, e);
            for _ in 0..1000 {
                out.extend(bg.step(1.0));
            }
        }
        out
    }

    #[test]
    fn the_state_and_set_come_from_where_the_field_peaks() {
        for kind in ModelKind::ALL {
            let params = BasalGangliaParams {
                exploration: 0.0,
                ..Default::default()
            };
            let mut bg = BasalGanglia::new(params, &ModelParams::of(kind)).unwrap();
            let d = session(&mut bg, &[(3.5, 0.9, 0.9)]);
            assert_eq!(d.len(), 1, "one choice per event");
            assert!(bg.peak_activity() > 0.0);
            let d = d[0];
            assert_eq!((d.state, d.set), (BgState::S1, ActionSet::A1), "{d:?}");
            assert!((d.reward_am - 3.5).abs() < 0.1 && (d.performance - 0.9).abs() < 0.03);
            let d = session(&mut bg, &[(0.5, 0.2, 0.2)]);
            assert_eq!((d[0].state, d[0].set), (BgState::S4, ActionSet::A4));
            // state 3 (rewarding, poor): beyond the anti-diagonal a3, before it a2
            let d = session(&mut bg, &[(3.5, 0.4, 0.5), (2.4, 0.1, 0.5)]);
            assert_eq!((d[0].state, d[0].set), (BgState::S3, ActionSet::A3));
            assert_eq!((d[1].state, d[1].set), (BgState::S3, ActionSet::A2));
            // each event's reward taught the choice before it
            assert!(bg.memory().value(BgState::S1, Gesture::Clapping) > 0.0);
        }
    }

    #[test]
    fn a_choice_waits_for_the_field_to_settle() {
        let mut bg =
            BasalGanglia::new(BasalGangliaParams::default(), &ModelParams::default()).unwrap();
        bg.perceive(3.5, 0.9, 0.9);
        let first = (0..299).filter_map(|_| bg.step(1.0)).count();
        assert_eq!(first, 0);
        assert!(bg.step(1.0).is_some(), "due after 300 ms");
    }

    #[test]
    fn bad_parameters_are_refused_by_name() {
        let bad = BasalGangliaParams {
            discount: 1.5,
            ..Default::default()
        };
        assert!(
            BasalGanglia::new(bad, &ModelParams::default())
                .unwrap_err()
                .to_string()
                .contains("discount")
        );
        let bad = BasalGangliaParams {
            reward_max: f32::NAN,
            ..Default::default()
        };
        assert!(
            BasalGanglia::new(bad, &ModelParams::default())
                .unwrap_err()
                .to_string()
                .contains("reward_max")
        );
    }
}
