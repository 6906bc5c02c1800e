//! The learning rules of the tissue (thesis section 2.4):
//! - [`gradient_step`]: the generalised rule Δw = -alpha dE/dw (eq 2.24);
//! - [`hebbian_step`]: Hebbian plasticity Δw_ij = eta post_i pre_j, with an optional decay;
//! - [`TdLearner`]: TD(0) reinforcement learning of state values with linear weights (the
//!   basal ganglia's procedural memory; the thesis's algorithm box);
//! - [`Som`]: Kohonen's self-organising map (the hippocampus's clustering; the second box).

use serde::{Deserialize, Serialize};

use crate::error::{ParamError, check, check_finite};
use crate::noise::{self, Rng};

/// Δw = -alpha dE/dw for every weight (eq 2.24).
pub fn gradient_step(weights: &mut [f64], gradient: &[f64], alpha: f64) {
    for (w, g) in weights.iter_mut().zip(gradient) {
        *w -= alpha * g;
    }
}

/// Hebbian update of w[post][pre]: Δw = eta post pre - decay w (decay 0 = plain Hebb).
pub fn hebbian_step(weights: &mut [f64], pre: &[f64], post: &[f64], eta: f64, decay: f64) {
    let n = pre.len();
    for (i, &y) in post.iter().enumerate() {
        for (w, &x) in weights[i * n..(i + 1) * n].iter_mut().zip(pre) {
            *w += eta * y * x - decay * *w;
        }
    }
}

/// TD(0) parameters.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct TdParams {
    /// Learning rate alpha.
    pub alpha: f64,
    /// Discount gamma, 0..=1.
    pub gamma: f64,
}

/// TD(0) with a linear value function V(s) = w · phi(s).
#[derive(Debug, Clone)]
pub struct TdLearner {
    params: TdParams,
    weights: Vec<f64>,
}

impl TdLearner {
    /// `features` weights, all 0.
    pub fn new(features: usize, params: TdParams) -> Result<Self, ParamError> {
        const M: &str = "td(0)";
        check(M, "features", features as f64, features > 0, ">= 1")?;
        check(
            M,
            "alpha",
            params.alpha,
            params.alpha > 0.0 && params.alpha <= 1.0,
            "0 < alpha <= 1",
        )?;
        check(
            M,
            "gamma",
            params.gamma,
            (0.0..=1.0).contains(&params.gamma),
            "0..=1",
        )?;
        Ok(Self {
            params,
            weights: vec![0.0; features],
        })
    }

    /// V(phi).
    pub fn value(&self, phi: &[f64]) -> f64 {
        self.weights.iter().zip(phi).map(|(w, x)| w * x).sum()
    }

    /// One transition phi -> phi_next with `reward`; `phi_next = None` at a terminal state.
    /// Returns the TD error: reward + gamma V(next) - V(now); the weights move by alpha δ phi.
    pub fn update(&mut self, phi: &[f64], reward: f64, phi_next: Option<&[f64]>) -> f64 {
        let next = phi_next.map_or(0.0, |p| self.value(p));
        let delta = reward + self.params.gamma * next - self.value(phi);
        for (w, x) in self.weights.iter_mut().zip(phi) {
            *w += self.params.alpha * delta * x;
        }
        delta
    }

    /// The weights (for a tabular learner: the state values).
    pub fn weights(&self) -> &[f64] {
        &self.weights
    }
}

/// Self-organising map parameters.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct SomParams {
    /// Grid rows.
    pub rows: usize,
    /// Grid columns.
    pub cols: usize,
    /// Input dimension.
    pub dim: usize,
    /// Initial learning rate (decays exponentially to 1% over training).
    pub rate: f64,
    /// Initial neighbourhood radius in grid cells (shrinks exponentially to 0.5).
    pub radius: f64,
    /// Seed of the initial weights and the sample order.
    pub seed: u64,
}

/// Kohonen's self-organising map.
#[derive(Debug, Clone)]
pub struct Som {
    params: SomParams,
    /// units x dim, row-major by unit.
    weights: Vec<f64>,
    rng: Rng,
}

impl Som {
    /// A map with weights uniform in [0, 1).
    pub fn new(params: SomParams) -> Result<Self, ParamError> {
        const M: &str = "som";
        let units = params.rows * params.cols;
        check(M, "rows x cols", units as f64, units > 0, ">= 1 unit")?;
        check(M, "dim", params.dim as f64, params.dim > 0, ">= 1")?;
        check(
            M,
            "rate",
            params.rate,
            params.rate > 0.0 && params.rate <= 1.0,
            "0 < rate <= 1",
        )?;
        check(M, "radius", params.radius, params.radius > 0.0, "> 0")?;
        let mut rng = noise::rng(params.seed);
        let weights = (0..units * params.dim)
            .map(|_| noise::uniform(&mut rng))
            .collect();
        Ok(Self {
            params,
            weights,
            rng,
        })
    }

    fn unit(&self, i: usize) -> &[f64] {
        &self.weights[i * self.params.dim..(i + 1) * self.params.dim]
    }

    /// The weight vector (prototype) of unit `i`; panics if `i` is not a unit.
    pub fn prototype(&self, i: usize) -> &[f64] {
        self.unit(i)
    }

    /// All prototypes, unit after unit (for saving the map).
    pub fn prototypes(&self) -> &[f64] {
        &self.weights
    }

    /// Replaces all prototypes (a saved map); refused unless there are units x dim finite
    /// values.
    pub fn set_prototypes(&mut self, weights: &[f64]) -> Result<(), ParamError> {
        let n = self.weights.len();
        check(
            "som",
            "prototypes",
            weights.len() as f64,
            weights.len() == n,
            "units x dim values",
        )?;
        check_finite("som", "prototypes", weights)?;
        self.weights.copy_from_slice(weights);
        Ok(())
    }

    /// Index of the best-matching unit (nearest weight vector) for `x`.
    pub fn bmu(&self, x: &[f64]) -> usize {
        let d2 = |i: usize| {
            self.unit(i)
                .iter()
                .zip(x)
                .map(|(w, v)| (w - v) * (w - v))
                .sum::<f64>()
        };
        (0..self.params.rows * self.params.cols)
            .min_by(|&a, &b| d2(a).total_cmp(&d2(b)))
            .unwrap_or(0)
    }

    /// Mean distance from each sample to its best-matching unit.
    pub fn quantization_error(&self, data: &[Vec<f64>]) -> f64 {
        let e: f64 = data
            .iter()
            .map(|x| {
                let b = self.bmu(x);
                self.unit(b)
                    .iter()
                    .zip(x)
                    .map(|(w, v)| (w - v) * (w - v))
                    .sum::<f64>()
                    .sqrt()
            })
            .sum();
        e / data.len().max(1) as f64
    }

    /// Trains for `iterations` samples drawn from `data`: the BMU and its grid neighbours within
    /// the shrinking radius move towards the sample, weighted by a Gaussian of grid distance.
    pub fn train(&mut self, data: &[Vec<f64>], iterations: usize) {
        if data.is_empty() {
            return;
        }
        let (rows, cols, dim) = (self.params.rows, self.params.cols, self.params.dim);
        let radius_decay = (0.5 / self.params.radius).ln() / iterations.max(1) as f64;
        let rate_decay = (0.01f64).ln() / iterations.max(1) as f64;
        for t in 0..iterations {
            let x =
                &data[(noise::uniform(&mut self.rng) * data.len() as f64) as usize % data.len()];
            let b = self.bmu(x);
            let (br, bc) = ((b / cols) as f64, (b % cols) as f64);
            let radius = self.params.radius * (radius_decay * t as f64).exp();
            let rate = self.params.rate * (rate_decay * t as f64).exp();
            for i in 0..rows * cols {
                let (r, c) = ((i / cols) as f64, (i % cols) as f64);
                let d2 = (r - br).powi(2) + (c - bc).powi(2);
                if d2 > radius * radius {
                    continue;
                }
                let h = rate * (-d2 / (2.0 * radius * radius)).exp();
                for (w, &v) in self.weights[i * dim..(i + 1) * dim].iter_mut().zip(x) {
                    *w += h * (v - *w);
                }
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn gradient_descent_finds_the_minimum_of_a_quadratic() {
        // E = (w0 - 3)^2 + 2 (w1 + 1)^2
        let mut w = [0.0, 0.0];
        for _ in 0..200 {
            let grad = [2.0 * (w[0] - 3.0), 4.0 * (w[1] + 1.0)];
            gradient_step(&mut w, &grad, 0.1);
        }
        assert!(
            (w[0] - 3.0).abs() < 1e-6 && (w[1] + 1.0).abs() < 1e-6,
            "{w:?}"
        );
    }

    #[test]
    fn hebbian_learning_strengthens_correlated_pairs_only() {
        let mut w = vec![0.0; 4]; // 2 post x 2 pre
        for _ in 0..100 {
            hebbian_step(&mut w, &[1.0, 0.0], &[1.0, 0.0], 0.01, 0.0);
        }
        assert!((w[0] - 1.0).abs() < 1e-9, "{w:?}");
        assert_eq!(&w[1..], &[0.0, 0.0, 0.0]);
        // with decay the weight settles at eta / decay
        let mut w = vec![0.0];
        for _ in 0..10_000 {
            hebbian_step(&mut w, &[1.0], &[1.0], 0.01, 0.01);
        }
        assert!((w[0] - 1.0).abs() < 1e-3, "{w:?}");
    }

    #[test]
    fn td0_learns_the_values_of_a_chain_within_one_percent() {
        // States 0..5 in a row; every step moves right, reward 1 on leaving the last state.
        // Closed form: V(s) = gamma^(4 - s).
        let (n, gamma) = (5, 0.9);
        let mut td = TdLearner::new(n, TdParams { alpha: 0.1, gamma }).unwrap();
        let one_hot = |s: usize| {
            (0..n)
                .map(|i| if i == s { 1.0 } else { 0.0 })
                .collect::<Vec<_>>()
        };
        for _ in 0..500 {
            for s in 0..n {
                let reward = if s == n - 1 { 1.0 } else { 0.0 };
                let next = (s + 1 < n).then(|| one_hot(s + 1));
                td.update(&one_hot(s), reward, next.as_deref());
            }
        }
        for s in 0..n {
            let exact = gamma.powi((n - 1 - s) as i32);
            let got = td.weights()[s];
            assert!(
                (got - exact).abs() / exact < 0.01,
                "V({s}) = {got}, closed form {exact}"
            );
        }
        assert!(
            TdLearner::new(
                3,
                TdParams {
                    alpha: 0.1,
                    gamma: 1.5
                }
            )
            .is_err()
        );
    }

    #[test]
    fn the_som_converges_on_clustered_data() {
        let mut rng = noise::rng(4);
        let centres = [[0.1, 0.1], [0.9, 0.2], [0.5, 0.9]];
        let data: Vec<Vec<f64>> = (0..300)
            .map(|i| {
                let c = centres[i % 3];
                vec![
                    c[0] + 0.03 * noise::normal(&mut rng),
                    c[1] + 0.03 * noise::normal(&mut rng),
                ]
            })
            .collect();
        let mut som = Som::new(SomParams {
            rows: 4,
            cols: 4,
            dim: 2,
            rate: 0.5,
            radius: 2.0,
            seed: 1,
        })
        .unwrap();
        let before = som.quantization_error(&data);
        som.train(&data, 3000);
        let after = som.quantization_error(&data);
        assert!(
            after < before / 3.0 && after < 0.08,
            "quantisation error {before} -> {after}"
        );
        // samples of different clusters map to different units
        let units: std::collections::HashSet<_> = centres.iter().map(|c| som.bmu(c)).collect();
        assert_eq!(units.len(), 3);
    }
}
