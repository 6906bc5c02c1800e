//! The Hodgkin-Huxley conductance neuron (thesis eq 2.1-2.6) with the 1952 squid-axon rate
//! functions (modern convention: rest near -65 mV). Eq 2.6 as printed has a sign typo; the gate
//! equation is dp/dt = alpha_p(V) (1 - p) - beta_p(V) p. A reference model for validation, not
//! for the 1 ms loop: it needs steps of about 0.01 ms.

use serde::{Deserialize, Serialize};

use crate::error::{ParamError, check};
use crate::integrate::rk4;

/// Membrane parameters (per cm²); the defaults are the 1952 ones.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(default)]
pub struct HodgkinHuxleyParams {
    /// Capacitance, uF/cm².
    pub c_m: f64,
    /// Maximal sodium conductance, mS/cm².
    pub g_na: f64,
    /// Maximal potassium conductance, mS/cm².
    pub g_k: f64,
    /// Leak conductance, mS/cm².
    pub g_l: f64,
    /// Sodium reversal potential, mV.
    pub e_na: f64,
    /// Potassium reversal potential, mV.
    pub e_k: f64,
    /// Leak reversal potential, mV.
    pub e_l: f64,
}

impl Default for HodgkinHuxleyParams {
    fn default() -> Self {
        Self {
            c_m: 1.0,
            g_na: 120.0,
            g_k: 36.0,
            g_l: 0.3,
            e_na: 50.0,
            e_k: -77.0,
            e_l: -54.387,
        }
    }
}

/// x / (1 - e^(-x / k)) with its limit k at x = 0 (the rate functions' removable singularity).
fn x_over_one_minus_exp(x: f64, k: f64) -> f64 {
    if x.abs() < 1e-7 {
        k
    } else {
        x / (1.0 - (-x / k).exp())
    }
}

/// (alpha, beta) of the gates n, m, h at potential v (mV), per ms.
fn rates(v: f64) -> [(f64, f64); 3] {
    [
        (
            0.01 * x_over_one_minus_exp(v + 55.0, 10.0),
            0.125 * (-(v + 65.0) / 80.0).exp(),
        ),
        (
            0.1 * x_over_one_minus_exp(v + 40.0, 10.0),
            4.0 * (-(v + 65.0) / 18.0).exp(),
        ),
        (
            0.07 * (-(v + 65.0) / 20.0).exp(),
            1.0 / (1.0 + (-(v + 35.0) / 10.0).exp()),
        ),
    ]
}

/// One Hodgkin-Huxley neuron.
#[derive(Debug, Clone)]
pub struct HodgkinHuxley {
    params: HodgkinHuxleyParams,
    /// V (mV), n, m, h.
    state: [f64; 4],
}

impl HodgkinHuxley {
    /// A neuron at rest (-65 mV, gates at their steady states).
    pub fn new(params: HodgkinHuxleyParams) -> Result<Self, ParamError> {
        const M: &str = "hodgkin-huxley";
        check(M, "c_m", params.c_m, params.c_m > 0.0, "> 0")?;
        for (name, g) in [
            ("g_na", params.g_na),
            ("g_k", params.g_k),
            ("g_l", params.g_l),
        ] {
            check(M, name, g, g >= 0.0, ">= 0")?;
        }
        for (name, e) in [
            ("e_na", params.e_na),
            ("e_k", params.e_k),
            ("e_l", params.e_l),
        ] {
            check(M, name, e, true, "finite")?;
        }
        let v = -65.0;
        let r = rates(v);
        let gate = |i: usize| r[i].0 / (r[i].0 + r[i].1);
        Ok(Self {
            params,
            state: [v, gate(0), gate(1), gate(2)],
        })
    }

    /// Membrane potential, mV.
    pub fn v(&self) -> f64 {
        self.state[0]
    }

    fn derivative(&self, s: &[f64; 4], current: f64) -> [f64; 4] {
        let p = &self.params;
        let [v, n, m, h] = *s;
        let ionic = p.g_na * m * m * m * h * (v - p.e_na)
            + p.g_k * n * n * n * n * (v - p.e_k)
            + p.g_l * (v - p.e_l);
        let r = rates(v);
        [
            (current - ionic) / p.c_m,
            r[0].0 * (1.0 - n) - r[0].1 * n,
            r[1].0 * (1.0 - m) - r[1].1 * m,
            r[2].0 * (1.0 - h) - r[2].1 * h,
        ]
    }

    /// Advances `dt_ms` (RK4) with injected current `current` (uA/cm²). Returns V.
    pub fn step(&mut self, dt_ms: f64, current: f64) -> f64 {
        self.state = rk4(self.state, dt_ms, |s| self.derivative(s, current));
        self.state[0]
    }
}

/// Upward crossings of 0 mV (spike times, ms) of a neuron driven by `current` for `ms`.
pub fn spike_times(current: f64, ms: f64) -> Vec<f64> {
    let mut n =
        HodgkinHuxley::new(HodgkinHuxleyParams::default()).expect("default parameters are valid");
    let dt = 0.01;
    let mut times = Vec::new();
    let mut prev = n.v();
    for k in 0..(ms / dt) as usize {
        let v = n.step(dt, current);
        if prev < 0.0 && v >= 0.0 {
            times.push(k as f64 * dt);
        }
        prev = v;
    }
    times
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn fires_repetitively_above_rheobase() {
        let t = spike_times(10.0, 200.0);
        assert!(t.len() >= 10, "{t:?}");
        assert!(
            t.iter().filter(|&&x| x > 100.0).count() >= 5,
            "firing must persist: {t:?}"
        );
        assert!(
            t.windows(2).all(|w| w[1] - w[0] > 5.0),
            "spikes are separate events: {t:?}"
        );
    }

    #[test]
    fn does_not_fire_repetitively_below_rheobase() {
        let t = spike_times(3.0, 200.0);
        assert!(t.len() <= 1, "{t:?}");
        assert!(t.iter().all(|&x| x < 50.0), "at most an onset spike: {t:?}");
        let at_rest = spike_times(0.0, 100.0);
        assert!(at_rest.is_empty());
    }

    #[test]
    fn the_gate_equations_have_no_singularity() {
        for v in [-55.0, -40.0, -54.999_999_99, -40.000_000_01] {
            for (a, b) in rates(v) {
                assert!(
                    a.is_finite() && b.is_finite() && a > 0.0 && b > 0.0,
                    "at {v}: {a} {b}"
                );
            }
        }
        assert!(
            HodgkinHuxley::new(HodgkinHuxleyParams {
                c_m: 0.0,
                ..Default::default()
            })
            .is_err()
        );
    }
}
