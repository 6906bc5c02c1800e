//! Conductance synapses and noise (thesis eq 2.9-2.13): I_ext = I_syn + I_app + I_stoc.
//!
//! - I_syn / I_app (eq 2.10-2.11): sum_k w_kj g_k (E_k - V_j) over presynaptic neurons or input
//!   lines k. The thesis prints a leading minus; with it an excitatory synapse (E = 0 mV above a
//!   resting V) would hyperpolarise, so the standard sign is used: current flows towards E.
//! - Gating (eq 2.12-2.13): each tick g <- (1 - dt / tau) g with tau = 10 ms, and g <- g + 1 when
//!   the line spikes (for Poisson input lines: when a uniform r_k < rate dt).
//! - I_stoc: a Wiener-process current, sigma dW/dt, i.e. sigma N(0, 1) / sqrt(dt) per tick, from a
//!   seeded generator.

use serde::{Deserialize, Serialize};

use crate::error::{ParamError, check};
use crate::noise::{self, Rng};

/// Time constant of the gating variables, ms (thesis: 10 ms).
pub const TAU_MS: f64 = 10.0;

/// Parameters of a bank of synapses from `pre` lines onto `post` neurons.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct SynapseParams {
    /// Presynaptic lines.
    pub pre: usize,
    /// Postsynaptic neurons.
    pub post: usize,
    /// Gating time constant, ms.
    pub tau_ms: f64,
}

/// Conductance synapses: weights w[post][pre], one gating variable and reversal potential per
/// presynaptic line.
#[derive(Debug, Clone)]
pub struct Synapses {
    params: SynapseParams,
    weights: Vec<f64>,
    reversal: Vec<f64>,
    gating: Vec<f64>,
}

impl Synapses {
    /// All weights 0, all reversal potentials `reversal_mv`.
    pub fn new(params: SynapseParams, reversal_mv: f64) -> Result<Self, ParamError> {
        const M: &str = "synapses";
        check(M, "pre", params.pre as f64, params.pre > 0, ">= 1")?;
        check(M, "post", params.post as f64, params.post > 0, ">= 1")?;
        check(M, "tau_ms", params.tau_ms, params.tau_ms > 0.0, "> 0")?;
        check(M, "reversal_mv", reversal_mv, true, "finite")?;
        Ok(Self {
            weights: vec![0.0; params.pre * params.post],
            reversal: vec![reversal_mv; params.pre],
            gating: vec![0.0; params.pre],
            params,
        })
    }

    /// Sets w[post][pre].
    pub fn set_weight(&mut self, post: usize, pre: usize, w: f64) {
        if w.is_finite() {
            self.weights[post * self.params.pre + pre] = w;
        }
    }

    /// Sets the reversal potential of one presynaptic line (0 mV excitatory, -80 mV inhibitory).
    pub fn set_reversal(&mut self, pre: usize, mv: f64) {
        if mv.is_finite() {
            self.reversal[pre] = mv;
        }
    }

    /// The gating variables.
    pub fn gating(&self) -> &[f64] {
        &self.gating
    }

    /// Decays every gating variable by one tick (eq 2.12).
    pub fn decay(&mut self, dt_ms: f64) {
        let k = (1.0 - dt_ms / self.params.tau_ms).max(0.0);
        self.gating.iter_mut().for_each(|g| *g *= k);
    }

    /// Presynaptic line `pre` spiked (eq 2.13).
    pub fn spike(&mut self, pre: usize) {
        self.gating[pre] += 1.0;
    }

    /// Every line spikes with probability `rate_hz[k] dt` (eq 2.13 with r_k uniform in [0, 1)).
    pub fn poisson(&mut self, rate_hz: &[f64], dt_ms: f64, rng: &mut Rng) {
        for (g, &rate) in self.gating.iter_mut().zip(rate_hz) {
            if noise::uniform(rng) < rate * dt_ms / 1000.0 {
                *g += 1.0;
            }
        }
    }

    /// Adds each neuron's synaptic current sum_k w g_k (E_k - V) to `current`.
    pub fn add_current(&self, v: &[f64], current: &mut [f64]) {
        let pre = self.params.pre;
        for (j, (c, &vj)) in current.iter_mut().zip(v).enumerate() {
            let row = &self.weights[j * pre..(j + 1) * pre];
            let mut sum = 0.0;
            for ((&w, &g), &e) in row.iter().zip(&self.gating).zip(&self.reversal) {
                sum += w * g * (e - vj);
            }
            *c += sum;
        }
    }
}

/// I_stoc: a seeded Wiener-process current.
#[derive(Debug, Clone)]
pub struct WienerNoise {
    sigma: f64,
    rng: Rng,
}

impl WienerNoise {
    /// Noise of intensity `sigma` (current x sqrt(ms)).
    pub fn new(sigma: f64, seed: u64) -> Result<Self, ParamError> {
        check("wiener noise", "sigma", sigma, sigma >= 0.0, ">= 0")?;
        Ok(Self {
            sigma,
            rng: noise::rng(seed),
        })
    }

    /// Adds one tick of noise current, sigma N(0, 1) / sqrt(dt), to every entry.
    pub fn add(&mut self, dt_ms: f64, current: &mut [f64]) {
        let scale = self.sigma / dt_ms.sqrt();
        for c in current {
            *c += scale * noise::normal(&mut self.rng);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::izhikevich::{CellType, Population, Scheme};

    #[test]
    fn gating_decays_with_a_10_ms_time_constant() {
        let mut s = Synapses::new(
            SynapseParams {
                pre: 1,
                post: 1,
                tau_ms: TAU_MS,
            },
            0.0,
        )
        .unwrap();
        s.spike(0);
        for _ in 0..100 {
            s.decay(0.1);
        }
        let g = s.gating()[0];
        assert!((g - (-1.0f64).exp()).abs() < 0.01, "g after one tau: {g}");
    }

    /// Spikes of one RS neuron driven by 100 Poisson lines at `rate` Hz through synapses of
    /// reversal `reversal` mV, plus a constant bias current.
    fn drive(rate: f64, reversal: f64, bias: f64) -> usize {
        let mut s = Synapses::new(
            SynapseParams {
                pre: 100,
                post: 1,
                tau_ms: TAU_MS,
            },
            reversal,
        )
        .unwrap();
        for k in 0..100 {
            s.set_weight(0, k, 0.01);
        }
        let mut n =
            Population::uniform(1, CellType::RegularSpiking.params(), Scheme::Paper).unwrap();
        let (mut rng, mut fired, mut spikes) = (noise::rng(5), Vec::new(), 0);
        let rates = vec![rate; 100];
        for _ in 0..2000 {
            s.decay(1.0);
            s.poisson(&rates, 1.0, &mut rng);
            let mut current = [bias];
            s.add_current(&n.v, &mut current);
            n.step(1.0, &current, &mut fired);
            spikes += fired.len();
        }
        spikes
    }

    #[test]
    fn excitatory_input_drives_firing_that_grows_with_rate_and_inhibition_suppresses_it() {
        let (slow, fast) = (drive(5.0, 0.0, 0.0), drive(40.0, 0.0, 0.0));
        assert!(
            fast > slow && fast > 10,
            "5 Hz: {slow} spikes, 40 Hz: {fast}"
        );
        let (bias_only, inhibited) = (drive(0.0, -80.0, 8.0), drive(40.0, -80.0, 8.0));
        assert!(
            inhibited < bias_only,
            "inhibition must reduce firing: {bias_only} -> {inhibited}"
        );
    }

    #[test]
    fn wiener_noise_is_seeded_and_scales_with_one_over_sqrt_dt() {
        let sample = |seed, dt| {
            let mut w = WienerNoise::new(2.0, seed).unwrap();
            let mut x = vec![0.0; 20_000];
            w.add(dt, &mut x);
            x
        };
        assert_eq!(sample(1, 1.0), sample(1, 1.0));
        let sd = |x: &[f64]| (x.iter().map(|v| v * v).sum::<f64>() / x.len() as f64).sqrt();
        let (a, b) = (sd(&sample(1, 1.0)), sd(&sample(1, 0.25)));
        assert!(
            (a - 2.0).abs() < 0.05 && (b - 4.0).abs() < 0.1,
            "sd {a} at dt 1, {b} at dt 0.25"
        );
        assert!(WienerNoise::new(-1.0, 1).is_err());
    }
}
