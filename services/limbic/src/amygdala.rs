//! The amygdala (thesis 4.2.2, eq 4.1-4.3): each perceived event is appraised into arousal and
//! valence, a Gaussian input at that point of the arousal-valence plane drives a 2-D field, and
//! the field's peak is the emotional state. The reward rew_am goes to the basal ganglia; the
//! emotional memory is a learned gain on the input, raised where rewarded states were felt.
//!
//! The input point does not jump to a new appraisal: it slides there with the appraisal time
//! constant, so the field's activity travels across the plane as a wave packet (Fig. 4.20)
//! instead of dying in one place and forming in another.

use bica_neural::field::FieldParams;
use serde::{Deserialize, Serialize};

use crate::emotion::{Emotion, EmotionRegions};
use crate::equations::{amygdala_reward, arousal, valence};
use crate::error::{Checks, ConfigError};
use crate::plane::{Axis, centroid_near, centroid_reach, peak, scaled_preset, square_plane};
use crate::substrate::{ModelParams, Substrate};

/// The amygdala's parameters.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct AmygdalaParams {
    /// Cells along each axis of the plane [-1, 1]^2 (arousal up the rows, valence along the
    /// columns). The field's kernel widths are in cells: scale them with it.
    pub cells: usize,
    /// The field's dynamics (time in ms); its rows, columns and border are set here: `cells`
    /// each way, zero borders (the plane is bounded).
    pub field: FieldParams,
    /// Peak of the Gaussian input.
    pub input_amplitude: f32,
    /// Width of the Gaussian input, in arousal/valence units.
    pub input_sigma: f32,
    /// Time constant (ms) of the input point's slide to a new appraisal.
    pub appraisal_tau_ms: f32,
    /// The adrenaline gain `ad` of eq 4.3.
    pub adrenaline: f32,
    /// The least distance to (1, 1) in eq 4.3 (keeps the reward finite).
    pub min_distance: f32,
    /// The emotion labels' regions.
    pub regions: EmotionRegions,
    /// Emotional memory: per event, the input gain grows by this times rew_am times the field's
    /// output there...
    pub memory_rate: f32,
    /// ... and shrinks by this fraction of itself...
    pub memory_decay: f32,
    /// ... and stays within [0, this].
    pub memory_limit: f32,
}

impl Default for AmygdalaParams {
    fn default() -> Self {
        Self {
            // 61 x 61: the plane in steps of 1/30; a 101-cell plane costs 2.7 times as much
            // and misses the 1 ms loop's deadline on a 2-core machine (see the README)
            cells: 61,
            field: scaled_preset(FieldParams::detection(), 61),
            input_amplitude: 7.0,
            input_sigma: 0.1,
            appraisal_tau_ms: 600.0,
            adrenaline: 1.0,
            min_distance: 0.25,
            regions: EmotionRegions::default(),
            memory_rate: 0.05,
            memory_decay: 0.01,
            memory_limit: 1.0,
        }
    }
}

impl AmygdalaParams {
    /// The field's parameters with the plane's shape.
    fn field_params(&self) -> FieldParams {
        square_plane(self.field, self.cells)
    }

    /// Refuses values the model cannot run with, naming the key.
    pub fn validate(&self) -> Result<(), ConfigError> {
        let bad =
            |key: &'static str, why: &'static str| Err(ConfigError::new("amygdala", key, why));
        if !(2..=401).contains(&self.cells) {
            return bad("cells", "must be 2..=401");
        }
        self.field_params()
            .validate()
            .map_err(|e| ConfigError::from_param("amygdala", e))?;
        let check = Checks::new("amygdala");
        check.positive(&[
            ("input_sigma", self.input_sigma),
            ("appraisal_tau_ms", self.appraisal_tau_ms),
            ("min_distance", self.min_distance),
        ])?;
        check.finite(&[
            ("input_amplitude", self.input_amplitude),
            ("adrenaline", self.adrenaline),
            ("memory_rate", self.memory_rate),
        ])?;
        check.unit(&[("memory_decay", self.memory_decay)])?;
        check.non_negative(&[("memory_limit", self.memory_limit)])?;
        self.regions
            .validate()
            .map_err(|e| ConfigError::new("amygdala", "regions", e.to_string()))
    }
}

/// What the amygdala reports after a step.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct AmygdalaState {
    /// The last event's appraisal (eq 4.1, 4.2); 0 before any event.
    pub arousal: f32,
    /// See `arousal`.
    pub valence: f32,
    /// The last event's reward rew_am (eq 4.3); 0 before any event.
    pub reward: f32,
    /// The field's peak: where (arousal, valence)...
    pub peak_arousal: f32,
    /// ...
    pub peak_valence: f32,
    /// ... and how active (a peak exists when this is above 0).
    pub peak_activity: f32,
    /// The label of the peak's region; neutral while there is no peak.
    pub emotion: Emotion,
}

/// The amygdala.
#[derive(Debug)]
pub struct Amygdala {
    params: AmygdalaParams,
    axis: Axis,
    field: Substrate,
    input: Vec<f32>,
    /// Input profiles along arousal (rows) and valence (columns).
    along_a: Vec<f32>,
    along_v: Vec<f32>,
    /// The emotional memory: input gain per cell.
    memory: Vec<f32>,
    /// The appraisal the input slides to, and where it is now.
    target: Option<(f32, f32)>,
    point: (f32, f32),
    /// The point the input was last drawn at, and whether it must be drawn anyway.
    drawn: (f32, f32),
    redraw: bool,
    state: AmygdalaState,
}

impl Amygdala {
    /// An amygdala at rest on `model`, with an empty emotional memory.
    pub fn new(params: AmygdalaParams, model: &ModelParams) -> Result<Self, ConfigError> {
        params.validate()?;
        let n = params.cells;
        let field = Substrate::new(model, params.field_params())
            .map_err(|e| ConfigError::from_param("amygdala", e))?;
        Ok(Self {
            axis: Axis::new(-1.0, 1.0, n),
            field,
            input: vec![0.0; n * n],
            along_a: vec![0.0; n],
            along_v: vec![0.0; n],
            memory: vec![0.0; n * n],
            target: None,
            point: (0.0, 0.0),
            drawn: (0.0, 0.0),
            redraw: true,
            state: AmygdalaState {
                arousal: 0.0,
                valence: 0.0,
                reward: 0.0,
                peak_arousal: 0.0,
                peak_valence: 0.0,
                peak_activity: params.field.h,
                emotion: Emotion::Neutral,
            },
            params,
        })
    }

    /// Appraises one perceived event (eq 4.1-4.3) and learns from it; returns rew_am, or `None`
    /// (and changes nothing) when the response time or the error is not a valid number.
    pub fn perceive(&mut self, response_time_s: f32, gesture_error: f32) -> Option<f32> {
        let (a, v) = (arousal(response_time_s)?, valence(gesture_error)?);
        let p = &self.params;
        let reward = amygdala_reward(a, v, p.adrenaline, p.min_distance);
        // emotional memory: where the field is active now, the input will count more
        let (rate, keep, limit) = (p.memory_rate * reward, 1.0 - p.memory_decay, p.memory_limit);
        for (m, &f) in self.memory.iter_mut().zip(self.field.output()) {
            *m = (*m * keep + rate * f).clamp(0.0, limit);
        }
        if self.target.is_none() {
            // the first event: the input starts where it is felt
            self.point = (a, v);
        }
        self.target = Some((a, v));
        self.redraw = true;
        self.state.arousal = a;
        self.state.valence = v;
        self.state.reward = reward;
        Some(reward)
    }

    /// Advances the field by `dt_ms`. Never allocates.
    pub fn step(&mut self, dt_ms: f32) {
        let p = &self.params;
        if let Some((a, v)) = self.target {
            let k = (dt_ms / p.appraisal_tau_ms).min(1.0);
            self.point.0 += k * (a - self.point.0);
            self.point.1 += k * (v - self.point.1);
        }
        // the input is redrawn only when its point has moved (by a thousandth of a cell or
        // more) or the memory changed
        let moved = (self.point.0 - self.drawn.0).hypot(self.point.1 - self.drawn.1);
        if self.target.is_some() && (self.redraw || moved >= 2e-5) {
            self.drawn = self.point;
            self.redraw = false;
            self.axis
                .gaussian(self.point.0, p.input_sigma, &mut self.along_a);
            self.axis
                .gaussian(self.point.1, p.input_sigma, &mut self.along_v);
            let n = p.cells;
            for (r, &ga) in self.along_a.iter().enumerate() {
                let row = r * n..(r + 1) * n;
                let (input, memory) = (&mut self.input[row.clone()], &self.memory[row]);
                for ((i, &gv), &m) in input.iter_mut().zip(&self.along_v).zip(memory) {
                    *i = p.input_amplitude * (1.0 + m) * ga * gv;
                }
            }
        }
        self.field.step(dt_ms, &self.input);
        // the peak's place: the centre of the active region's output (the top of a broad peak
        // is flat, and its maximum wanders over it), or the maximum when nothing is active
        let (u, r, c) = peak(self.field.activation(), p.cells);
        let near = centroid_reach(&p.field);
        let peak_place =
            (u > 0.0).then(|| centroid_near(self.field.output(), p.cells, (r, c), near));
        let (r, c) = match peak_place {
            Some(Some(at)) => at,
            _ => (r as f32, c as f32),
        };
        let s = &mut self.state;
        s.peak_activity = u;
        s.peak_arousal = self.axis.at_position(r);
        s.peak_valence = self.axis.at_position(c);
        s.emotion = if u > 0.0 {
            p.regions.classify(s.peak_arousal, s.peak_valence)
        } else {
            Emotion::Neutral
        };
    }

    /// The state after the last step.
    pub fn state(&self) -> AmygdalaState {
        self.state
    }

    /// The field (for snapshots).
    pub fn field(&self) -> &Substrate {
        &self.field
    }

    /// Cells along each axis of the plane.
    pub fn cells(&self) -> usize {
        self.params.cells
    }

    /// The emotional memory, one gain per cell (row-major, arousal rows).
    pub fn memory(&self) -> &[f32] {
        &self.memory
    }

    /// Replaces the emotional memory (from a saved file); refused unless it has one finite gain
    /// in [0, limit] per cell.
    pub fn set_memory(&mut self, memory: &[f32]) -> Result<(), ConfigError> {
        let limit = self.params.memory_limit;
        if memory.len() != self.memory.len() {
            return Err(ConfigError::new(
                "amygdala",
                "memory",
                format!(
                    "holds {} cells, the plane {}",
                    memory.len(),
                    self.memory.len()
                ),
            ));
        }
        if let Some(bad) = memory.iter().find(|m| !(0.0..=limit).contains(*m)) {
            return Err(ConfigError::new(
                "amygdala",
                "memory",
                format!("a gain of {bad} is outside 0..={limit}"),
            ));
        }
        self.memory.copy_from_slice(memory);
        self.redraw = true;
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::substrate::ModelKind;

    fn run(a: &mut Amygdala, ms: usize, mut each: impl FnMut(&AmygdalaState)) {
        for _ in 0..ms {
            a.step(1.0);
            each(&a.state());
        }
    }

    /// One event every `period` ms for `events` events.
    fn session(a: &mut Amygdala, events: usize, period: usize, t: f32, e: f32) {
        for _ in 0..events {
            a.perceive(t, e).expect("a valid event");
            run(a, period, |_| {});
        }
    }

    /// An amygdala at defaults on each model in turn.
    fn on_each_model(mut test: impl FnMut(Amygdala)) {
        for kind in ModelKind::ALL {
            test(Amygdala::new(AmygdalaParams::default(), &ModelParams::of(kind)).unwrap());
        }
    }

    #[test]
    fn fast_accurate_answers_make_an_excited_peak_and_a_high_reward() {
        on_each_model(|mut a| {
            run(&mut a, 200, |_| {});
            assert_eq!(a.state().emotion, Emotion::Neutral, "no events, no peak");
            session(&mut a, 5, 400, 0.5, 2.0);
            let s = a.state();
            assert!(s.peak_activity > 0.0, "a peak formed: {s:?}");
            assert!(s.peak_arousal > 0.5 && s.peak_valence > 0.5, "{s:?}");
            assert!(
                matches!(s.emotion, Emotion::Excited | Emotion::Happy),
                "{s:?}"
            );
            // 1 / distance to (1, 1): A = 0.93, V = 1.0
            assert!(s.reward > 3.0, "{s:?}");
        });
    }

    #[test]
    fn slow_wrong_answers_move_the_peak_to_sadness_as_a_travelling_packet() {
        on_each_model(|mut a| {
            session(&mut a, 5, 400, 0.5, 2.0);
            let happy = a.state();
            let mut path = vec![(happy.peak_arousal, happy.peak_valence, happy.peak_activity)];
            for _ in 0..6 {
                a.perceive(5.0, 50.0).unwrap();
                run(&mut a, 400, |s| {
                    path.push((s.peak_arousal, s.peak_valence, s.peak_activity))
                });
            }
            let s = a.state();
            assert!(
                matches!(s.emotion, Emotion::Sad | Emotion::Depressed),
                "{s:?}"
            );
            assert!(s.reward < 0.5, "{s:?}");
            // a travelling packet: the peak never leaps more than a few cells in one ms, it stays
            // a peak on the way, and it passes through the middle of the plane
            let step = 2.0 / (a.cells() - 1) as f32;
            let leap = path
                .windows(2)
                .map(|w| (w[1].0 - w[0].0).hypot(w[1].1 - w[0].1))
                .fold(0.0f32, f32::max);
            assert!(leap <= step, "largest move in 1 ms: {leap}");
            assert!(path.iter().all(|p| p.2 > 0.0), "the peak died on the way");
            assert!(
                path.iter().any(|p| p.0.hypot(p.1) < 0.3),
                "the path skipped the middle"
            );
        });
    }

    #[test]
    fn rewarded_states_raise_the_emotional_memory_there() {
        let mut a = Amygdala::new(AmygdalaParams::default(), &ModelParams::default()).unwrap();
        session(&mut a, 6, 400, 0.5, 2.0);
        let n = a.cells();
        let at = |a: &Amygdala, arousal: f32, valence: f32| {
            let cell = |x: f32| ((x + 1.0) / 2.0 * (n - 1) as f32).round() as usize;
            a.memory()[cell(arousal) * n + cell(valence)]
        };
        let s = a.state();
        assert!(at(&a, s.peak_arousal, s.peak_valence) > 0.1);
        assert!(at(&a, -0.8, -0.8) < 1e-6);
        // a saved memory of the wrong size, or with bad values, is refused
        assert!(a.set_memory(&[0.0; 3]).is_err());
        let mut bad = a.memory().to_vec();
        bad[5] = f32::NAN;
        assert!(a.set_memory(&bad).is_err());
    }

    #[test]
    fn invalid_events_and_parameters_are_refused() {
        let mut a = Amygdala::new(AmygdalaParams::default(), &ModelParams::default()).unwrap();
        assert_eq!(a.perceive(-1.0, 2.0), None);
        assert_eq!(a.perceive(0.5, f32::NAN), None);
        assert_eq!(a.state().reward, 0.0);
        let bad = AmygdalaParams {
            appraisal_tau_ms: 0.0,
            ..Default::default()
        };
        let e = Amygdala::new(bad, &ModelParams::default())
            .unwrap_err()
            .to_string();
        assert!(e.contains("appraisal_tau_ms"), "{e}");
        let bad = AmygdalaParams {
            cells: 1,
            ..Default::default()
        };
        assert!(
            Amygdala::new(bad, &ModelParams::default())
                .unwrap_err()
                .to_string()
                .contains("cells")
        );
    }
}
