//! The Jansen-Rit neural mass (thesis eq 2.14-2.20): a cortical column of pyramidal cells with
//! excitatory and inhibitory interneurons, in the standard six-equation form (the thesis's
//! eq 2.20 is garbled; this is the form of Jansen & Rit 1995 / Grimbert & Faugeras 2006):
//!
//! y0'' = A a S(y1 - y2)              - 2a y0' - a² y0
//! y1'' = A a (p + C2 S(C1 y0))       - 2a y1' - a² y1
//! y2'' = B b C4 S(C3 y0)             - 2b y2' - b² y2
//! S(v) = 2 e0 / (1 + exp(r (v0 - v)))
//!
//! The output (the EEG-like signal) is y1 - y2. Integrated with classical RK4, accurate at the
//! 1 ms tick (the fastest time constant, 1/a, is 10 ms).

use serde::{Deserialize, Serialize};

use crate::error::{ParamError, check};
use crate::integrate::rk4;

/// Parameters; the defaults are Jansen & Rit's.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct JansenRitParams {
    /// Excitatory synaptic gain A (mV).
    pub a_gain: f64,
    /// Inhibitory synaptic gain B (mV).
    pub b_gain: f64,
    /// Excitatory rate constant a (1/s).
    pub a_rate: f64,
    /// Inhibitory rate constant b (1/s).
    pub b_rate: f64,
    /// Connectivity constant C; C1..C4 = C x (1, 0.8, 0.25, 0.25).
    pub c: f64,
    /// Half the maximum firing rate of the sigmoid, e0 (1/s).
    pub e0: f64,
    /// Potential at half the maximum firing rate, v0 (mV).
    pub v0: f64,
    /// Steepness of the sigmoid, r (1/mV).
    pub r: f64,
    /// External input p (pulses/s), about 120-320 in the original.
    pub p: f64,
}

impl Default for JansenRitParams {
    fn default() -> Self {
        Self {
            a_gain: 3.25,
            b_gain: 22.0,
            a_rate: 100.0,
            b_rate: 50.0,
            c: 135.0,
            e0: 2.5,
            v0: 6.0,
            r: 0.56,
            p: 220.0,
        }
    }
}

impl JansenRitParams {
    /// Refuses parameters without a meaningful mass.
    pub fn validate(&self) -> Result<(), ParamError> {
        const M: &str = "jansen-rit";
        for (name, v) in [
            ("a_gain", self.a_gain),
            ("b_gain", self.b_gain),
            ("a_rate", self.a_rate),
            ("b_rate", self.b_rate),
            ("c", self.c),
            ("e0", self.e0),
            ("r", self.r),
        ] {
            check(M, name, v, v > 0.0, "> 0")?;
        }
        check(M, "v0", self.v0, true, "a finite potential")?;
        check(M, "p", self.p, self.p >= 0.0, ">= 0")
    }
}

/// One neural mass.
#[derive(Debug, Clone)]
pub struct JansenRit {
    params: JansenRitParams,
    /// y0, y1, y2 and their derivatives y3, y4, y5.
    y: [f64; 6],
}

impl JansenRit {
    /// A mass at rest.
    pub fn new(params: JansenRitParams) -> Result<Self, ParamError> {
        params.validate()?;
        Ok(Self {
            params,
            y: [0.0; 6],
        })
    }

    /// The state y0..y5.
    pub fn state(&self) -> [f64; 6] {
        self.y
    }

    /// The output y1 - y2 (mV).
    pub fn output(&self) -> f64 {
        self.y[1] - self.y[2]
    }

    /// Changes the external input p (clamped at 0; a non-finite value is ignored).
    pub fn set_input(&mut self, p: f64) {
        if p.is_finite() {
            self.params.p = p.max(0.0);
        }
    }

    fn sigmoid(&self, v: f64) -> f64 {
        2.0 * self.params.e0 / (1.0 + (self.params.r * (self.params.v0 - v)).exp())
    }

    fn derivative(&self, y: &[f64; 6], extra: f64) -> [f64; 6] {
        let p = &self.params;
        let (aa, bb) = (p.a_rate, p.b_rate);
        let (c1, c2, c3, c4) = (p.c, 0.8 * p.c, 0.25 * p.c, 0.25 * p.c);
        [
            y[3],
            y[4],
            y[5],
            p.a_gain * aa * self.sigmoid(y[1] - y[2]) - 2.0 * aa * y[3] - aa * aa * y[0],
            p.a_gain * aa * (p.p + extra + c2 * self.sigmoid(c1 * y[0]))
                - 2.0 * aa * y[4]
                - aa * aa * y[1],
            p.b_gain * bb * c4 * self.sigmoid(c3 * y[0]) - 2.0 * bb * y[5] - bb * bb * y[2],
        ]
    }

    /// Advances by `dt_s` seconds with one RK4 step; `extra` is added to p during the step (e.g.
    /// noise or input from other regions). Returns the output.
    pub fn step(&mut self, dt_s: f64, extra: f64) -> f64 {
        self.y = rk4(self.y, dt_s, |y| self.derivative(y, extra));
        self.output()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::analysis::{peak_frequency, power_spectrum};

    /// 6 s at 1 ms; the first second is the transient and is dropped.
    fn trace(p: f64) -> Vec<f64> {
        let mut m = JansenRit::new(JansenRitParams {
            p,
            ..Default::default()
        })
        .unwrap();
        let out: Vec<f64> = (0..6000).map(|_| m.step(0.001, 0.0)).collect();
        out[1000..].to_vec()
    }

    #[test]
    fn at_p_220_the_mass_oscillates_in_the_alpha_band() {
        let t = trace(220.0);
        let f = peak_frequency(&power_spectrum(&t, 5000), 1000.0, 5000, 2.0);
        assert!((9.0..=12.0).contains(&f), "peak at {f} Hz");
        let (min, max) = t
            .iter()
            .fold((f64::MAX, f64::MIN), |(lo, hi), &v| (lo.min(v), hi.max(v)));
        assert!(
            max - min > 1.0,
            "amplitude {} mV is not an oscillation",
            max - min
        );
    }

    #[test]
    fn below_the_hopf_range_it_settles_to_a_fixed_point() {
        let t = trace(50.0);
        let last = &t[t.len() - 1000..];
        let (min, max) = last
            .iter()
            .fold((f64::MAX, f64::MIN), |(lo, hi), &v| (lo.min(v), hi.max(v)));
        assert!(max - min < 1e-3, "still moving by {} mV", max - min);
    }

    #[test]
    fn rk4_at_1_ms_agrees_with_a_fine_step() {
        let mut coarse = JansenRit::new(JansenRitParams::default()).unwrap();
        let mut fine = coarse.clone();
        for _ in 0..300 {
            coarse.step(0.001, 0.0);
            for _ in 0..10 {
                fine.step(0.0001, 0.0);
            }
        }
        assert!(
            (coarse.output() - fine.output()).abs() < 0.05,
            "{} vs {}",
            coarse.output(),
            fine.output()
        );
    }

    #[test]
    fn bad_parameters_are_refused() {
        assert!(
            JansenRit::new(JansenRitParams {
                a_rate: 0.0,
                ..Default::default()
            })
            .is_err()
        );
        assert!(
            JansenRit::new(JansenRitParams {
                v0: f64::NAN,
                ..Default::default()
            })
            .is_err()
        );
        let mut m = JansenRit::new(JansenRitParams::default()).unwrap();
        m.set_input(f64::NAN);
        assert!(m.step(0.001, 0.0).is_finite());
    }
}
