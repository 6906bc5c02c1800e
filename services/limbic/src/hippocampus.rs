//! The hippocampus (thesis 4.2.3, eq 4.4-4.10): the working memory's performance p and the
//! latest appraisal (A, V) make a Gaussian input (eq 4.5) on a 1-D performance axis [0, 1]; a
//! short-term field U_stm holds it; a self-organising map clusters the short-term patterns seen
//! at each event; the prototype of the current pattern is passed to the long-term field U_ltm
//! (its recall: excitation), against a constant inhibition (forgetting). The cost J compares
//! the input with the long-term memory; the episodic response is where the recalled field has
//! been highest lately.
//!
//! Readings of the thesis: J (eq 4.8) is reported as the RMS over the axis of I_HC - f(U_ltm)
//! (the field's output, on the input's scale: J is small when the memory matches the event); the
//! "max over t" of eq 4.9 is a leaky maximum (each cell's maximum falls by `recall_decay_per_s`),
//! so that epi_resp follows the memory as it is consolidated instead of staying where the first
//! transient was highest.

use bica_neural::field::{Border, FieldParams};
use bica_neural::learning::{Som, SomParams};
use serde::{Deserialize, Serialize};

use crate::equations::{WorkingMemory, hippocampal_input};
use crate::error::{Checks, ConfigError};
use crate::plane::Axis;
use crate::substrate::{ModelParams, Substrate};

/// The hippocampus's parameters.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct HippocampusParams {
    /// Events in the working memory's window (Δt of eq 4.4).
    pub window: usize,
    /// Cells along the performance axis [0, 1].
    pub cells: usize,
    /// The short-term field (time in ms; its size and border are set here: `cells`, zero).
    pub short_term: FieldParams,
    /// The long-term field (as `short_term`).
    pub long_term: FieldParams,
    /// Gain from I_HC (eq 4.5, amplitude the arousal) to the short-term field's input.
    pub input_gain: f32,
    /// Least width of I_HC, in performance units (guards V near 0).
    pub min_width: f32,
    /// Units of the self-organising map.
    pub som_units: usize,
    /// Short-term patterns kept for the map's training (the newest, one per event).
    pub som_patterns: usize,
    /// Training samples per event.
    pub som_iterations: usize,
    /// The map's initial learning rate and neighbourhood radius.
    pub som_rate: f64,
    /// See `som_rate`.
    pub som_radius: f64,
    /// Gain of the recalled prototype into the long-term field (excitation).
    pub recall_gain: f32,
    /// Constant inhibition of the long-term field (forgetting).
    pub forgetting: f32,
    /// How fast (per second) the recalled maximum U_resp falls.
    pub recall_decay_per_s: f32,
    /// Seed of the map.
    pub seed: u64,
}

impl Default for HippocampusParams {
    fn default() -> Self {
        Self {
            window: 10,
            cells: 101,
            short_term: FieldParams::detection(),
            long_term: FieldParams::memory(),
            input_gain: 8.0,
            min_width: 0.05,
            som_units: 6,
            som_patterns: 32,
            som_iterations: 40,
            som_rate: 0.5,
            som_radius: 1.5,
            recall_gain: 7.0,
            forgetting: 0.5,
            recall_decay_per_s: 2.0,
            seed: 7,
        }
    }
}

impl HippocampusParams {
    fn field(&self, f: FieldParams) -> FieldParams {
        FieldParams {
            rows: 1,
            cols: self.cells,
            border: Border::Zero,
            ..f
        }
    }

    /// Refuses values the model cannot run with, naming the key.
    pub fn validate(&self) -> Result<(), ConfigError> {
        let bad =
            |key: &'static str, why: &'static str| Err(ConfigError::new("hippocampus", key, why));
        if !(1..=10_000).contains(&self.window) {
            return bad("window", "must be 1..=10000 events");
        }
        if !(2..=4096).contains(&self.cells) {
            return bad("cells", "must be 2..=4096");
        }
        for (key, f) in [
            ("short_term", self.short_term),
            ("long_term", self.long_term),
        ] {
            self.field(f)
                .validate()
                .map_err(|e| ConfigError::new("hippocampus", key, e.to_string()))?;
        }
        if !(1..=64).contains(&self.som_units) {
            return bad("som_units", "must be 1..=64");
        }
        if !(1..=1024).contains(&self.som_patterns) {
            return bad("som_patterns", "must be 1..=1024");
        }
        if self.som_iterations > 10_000 {
            return bad("som_iterations", "must be at most 10000 per event");
        }
        let check = Checks::new("hippocampus");
        check.finite(&[
            ("input_gain", self.input_gain),
            ("recall_gain", self.recall_gain),
            ("forgetting", self.forgetting),
        ])?;
        check.positive(&[("min_width", self.min_width)])?;
        check.non_negative(&[("recall_decay_per_s", self.recall_decay_per_s)])
    }
}

/// What the hippocampus reports after a step.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct HippocampusState {
    /// p(t), eq 4.4.
    pub performance: f32,
    /// The cost J, eq 4.8.
    pub cost: f32,
    /// max_x U_resp, eq 4.9.
    pub recall: f32,
    /// argmax_x U_resp in performance units, eq 4.10.
    pub episodic_response: f32,
    /// Peak activation of the long-term field.
    pub peak_activity: f32,
    /// The map's unit for the newest short-term pattern.
    pub cluster: usize,
}

/// The hippocampus.
#[derive(Debug)]
pub struct Hippocampus {
    params: HippocampusParams,
    axis: Axis,
    memory: WorkingMemory,
    short_term: Substrate,
    long_term: Substrate,
    som: Som,
    /// The newest short-term patterns (one per event; the first `filled` hold some), a ring.
    patterns: Vec<Vec<f64>>,
    filled: usize,
    next_pattern: usize,
    /// The working buffer of one pattern.
    pattern: Vec<f64>,
    /// The current I_HC and the inputs of both fields.
    i_hc: Vec<f32>,
    stm_input: Vec<f32>,
    ltm_input: Vec<f32>,
    /// U_resp, eq 4.9.
    recalled: Vec<f32>,
    state: HippocampusState,
}

impl Hippocampus {
    /// An empty hippocampus.
    pub fn new(params: HippocampusParams, model: &ModelParams) -> Result<Self, ConfigError> {
        params.validate()?;
        let n = params.cells;
        let field = |f| {
            Substrate::new(model, params.field(f))
                .map_err(|e| ConfigError::from_param("hippocampus", e))
        };
        let som = Som::new(SomParams {
            rows: 1,
            cols: params.som_units,
            dim: n,
            rate: params.som_rate,
            radius: params.som_radius,
            seed: params.seed,
        })
        .map_err(|e| ConfigError::new("hippocampus", "som", e.to_string()))?;
        Ok(Self {
            axis: Axis::new(0.0, 1.0, n),
            memory: WorkingMemory::new(params.window),
            short_term: field(params.short_term)?,
            long_term: field(params.long_term)?,
            som,
            patterns: vec![vec![0.0; n]; params.som_patterns],
            filled: 0,
            next_pattern: 0,
            pattern: vec![0.0; n],
            i_hc: vec![0.0; n],
            stm_input: vec![0.0; n],
            ltm_input: vec![-params.forgetting; n],
            recalled: vec![params.long_term.h; n],
            state: HippocampusState {
                performance: 0.0,
                cost: 0.0,
                recall: params.long_term.h,
                episodic_response: 0.0,
                peak_activity: params.long_term.h,
                cluster: 0,
            },
            params,
        })
    }

    /// One perceived event: its TF bit enters the working memory; the new performance and the
    /// event's appraisal (A, V) set the input (eq 4.5); the short-term pattern as it stands is
    /// learned by the map and its prototype recalled into the long-term field. Never allocates.
    pub fn perceive(&mut self, correct: bool, arousal: f32, valence: f32) {
        let p = &self.params;
        self.memory.push(correct);
        let performance = self.memory.performance();
        for (i, x) in self.i_hc.iter_mut().enumerate() {
            *x = hippocampal_input(self.axis.at(i), performance, arousal, valence, p.min_width);
        }
        for (s, &x) in self.stm_input.iter_mut().zip(&self.i_hc) {
            *s = p.input_gain * x;
        }
        // the short-term pattern into the map's store, then training and recall
        for (v, &f) in self.pattern.iter_mut().zip(self.short_term.output()) {
            *v = f64::from(f);
        }
        self.patterns[self.next_pattern].copy_from_slice(&self.pattern);
        self.next_pattern = (self.next_pattern + 1) % p.som_patterns;
        self.filled = (self.filled + 1).min(p.som_patterns);
        self.som
            .train(&self.patterns[..self.filled], p.som_iterations);
        let unit = self.som.bmu(&self.pattern);
        let prototype = self.som.prototype(unit);
        for (l, &w) in self.ltm_input.iter_mut().zip(prototype) {
            *l = p.recall_gain * w as f32 - p.forgetting;
        }
        self.state.performance = performance;
        self.state.cluster = unit;
    }

    /// Advances both fields by `dt_ms`. Never allocates.
    pub fn step(&mut self, dt_ms: f32) {
        self.short_term.step(dt_ms, &self.stm_input);
        self.long_term.step(dt_ms, &self.ltm_input);
        let fall = self.params.recall_decay_per_s * dt_ms / 1000.0;
        let (mut best, mut at, mut top, mut cost) = (f32::NEG_INFINITY, 0, f32::NEG_INFINITY, 0.0);
        let (u, f) = (self.long_term.activation(), self.long_term.output());
        for (i, (((r, &u), &f), &x)) in self
            .recalled
            .iter_mut()
            .zip(u)
            .zip(f)
            .zip(&self.i_hc)
            .enumerate()
        {
            *r = (*r - fall).max(u);
            if *r > best {
                (best, at) = (*r, i);
            }
            top = top.max(u);
            cost += (x - f) * (x - f);
        }
        let s = &mut self.state;
        s.recall = best;
        s.episodic_response = self.axis.at(at);
        s.peak_activity = top;
        s.cost = (cost / self.params.cells as f32).sqrt();
    }

    /// The state after the last step.
    pub fn state(&self) -> HippocampusState {
        self.state
    }

    /// The map's prototypes, unit after unit (the episodic memory).
    pub fn prototypes(&self) -> &[f64] {
        self.som.prototypes()
    }

    /// Replaces the map's prototypes (from a saved file).
    pub fn set_prototypes(&mut self, weights: &[f64]) -> Result<(), ConfigError> {
        self.som
            .set_prototypes(weights)
            .map_err(|e| ConfigError::new("hippocampus", "som", e.to_string()))
    }

    /// The map's shape: units, and the dimension of each prototype.
    pub fn map_shape(&self) -> (usize, usize) {
        (self.params.som_units, self.params.cells)
    }

    /// The short-term and long-term fields (for snapshots).
    pub fn fields(&self) -> (&Substrate, &Substrate) {
        (&self.short_term, &self.long_term)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::substrate::ModelKind;

    /// `events` events of which the fraction `rate` is correct (spread evenly), one per
    /// `period` ms, each appraised as (A, V).
    fn session(h: &mut Hippocampus, events: usize, rate: f32, period: usize) {
        let mut credit = 0.0;
        for _ in 0..events {
            credit += rate;
            let correct = credit >= 1.0;
            if correct {
                credit -= 1.0;
            }
            h.perceive(correct, 0.8, 0.15);
            for _ in 0..period {
                h.step(1.0);
            }
        }
    }

    #[test]
    fn rising_success_raises_the_performance_and_then_the_episodic_response() {
        for kind in ModelKind::ALL {
            let mut h =
                Hippocampus::new(HippocampusParams::default(), &ModelParams::of(kind)).unwrap();
            session(&mut h, 20, 0.3, 300);
            let poor = h.state();
            assert!((poor.performance - 0.3).abs() < 0.11, "{poor:?}");
            assert!(poor.episodic_response < 0.5, "{poor:?}");
            // the first good events: the input moves on, the memory not yet
            session(&mut h, 6, 0.9, 300);
            let switched = h.state();
            session(&mut h, 24, 0.9, 300);
            let good = h.state();
            assert!(switched.performance > poor.performance, "{switched:?}");
            assert!(
                switched.episodic_response < 0.5,
                "recall lags: {switched:?}"
            );
            assert!(good.performance >= 0.8, "{good:?}");
            assert!(good.episodic_response > 0.65, "{good:?}");
            assert!(good.recall > 0.0, "a recalled memory: {good:?}");
            // consolidated, the memory sits where the events are again: J falls
            assert!(good.cost < switched.cost, "{switched:?} -> {good:?}");
        }
    }

    #[test]
    fn the_long_term_memory_holds_after_the_events_stop() {
        for kind in ModelKind::ALL {
            let mut h =
                Hippocampus::new(HippocampusParams::default(), &ModelParams::of(kind)).unwrap();
            session(&mut h, 30, 0.9, 300);
            let before = h.state();
            for _ in 0..3000 {
                h.step(1.0);
            }
            let after = h.state();
            assert!(after.peak_activity > 0.0, "{after:?}");
            assert!(
                (after.episodic_response - before.episodic_response).abs() < 0.1,
                "{before:?} -> {after:?}"
            );
        }
    }

    #[test]
    fn bad_parameters_are_refused_by_name() {
        let bad = HippocampusParams {
            window: 0,
            ..Default::default()
        };
        assert!(
            Hippocampus::new(bad, &ModelParams::default())
                .unwrap_err()
                .to_string()
                .contains("window")
        );
        let bad = HippocampusParams {
            min_width: 0.0,
            ..Default::default()
        };
        assert!(
            Hippocampus::new(bad, &ModelParams::default())
                .unwrap_err()
                .to_string()
                .contains("min_width")
        );
        let mut bad = HippocampusParams::default();
        bad.long_term.tau = -1.0;
        assert!(
            Hippocampus::new(bad, &ModelParams::default())
                .unwrap_err()
                .to_string()
                .contains("long_term")
        );
    }
}
