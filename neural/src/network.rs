//! Izhikevich's 1000-neuron cortical network (2003): 800 excitatory and 200 inhibitory neurons
//! with the paper's heterogeneity, random weights and thalamic noise, as a reusable population.
//!
//! Per tick: thalamic input (Gaussian, 5 for excitatory, 2 for inhibitory neurons), plus the
//! weights of every neuron that fired in the previous tick, then one [`Population::step`]. The
//! weights are stored by presynaptic neuron, so a spike adds one contiguous row.
//!
//! The all-to-all matrix holds each weight as one of 256 levels of its range (a byte): the
//! paper's uniform weights, drawn to 1/256 of their range, and a matrix of 1 MB instead of 4 MB.
//! The step's cost is reading the rows of the neurons that fired; at a quarter of the size the
//! matrix stays in the CPU's cache between the 1 ms ticks, where the f32 one kept falling out.
//!
//! The network advances in fixed steps of [`STEP_MS`]: the paper's thalamic noise is drawn per
//! step and a spike's weights act for one step, so another step length would be another
//! network. A caller on another tick runs it on its own 1 ms grid (several steps in a longer
//! tick, one every few shorter ones).

use serde::{Deserialize, Serialize};

use crate::error::{ParamError, check};
use crate::izhikevich::{IzhikevichParams, Population, Scheme};
use crate::noise::{self, Rng};

/// The network's step (ms), fixed: the paper's program, whose noise and synaptic input are per
/// step.
pub const STEP_MS: f64 = 1.0;

/// Parameters of the network; the defaults are the paper's.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct NetworkParams {
    /// Excitatory neurons (regular spiking to chattering).
    pub excitatory: usize,
    /// Inhibitory neurons (fast spiking to low-threshold spiking).
    pub inhibitory: usize,
    /// Standard deviation of the thalamic input to excitatory neurons.
    pub thalamic_excitatory: f64,
    /// Standard deviation of the thalamic input to inhibitory neurons.
    pub thalamic_inhibitory: f64,
    /// Excitatory weights are uniform in [0, this) (all-to-all: in 256 levels, the middles of
    /// 256 equal parts of the range).
    pub excitatory_weight: f64,
    /// Inhibitory weights are uniform in (-this, 0] (likewise).
    pub inhibitory_weight: f64,
    /// Connection probability: 1 = all-to-all (the paper, dense storage); below 1 a random
    /// sparse graph stored per presynaptic neuron.
    pub connection_probability: f64,
    /// Seed of the weights, the heterogeneity and the thalamic noise.
    pub seed: u64,
}

impl Default for NetworkParams {
    fn default() -> Self {
        Self {
            excitatory: 800,
            inhibitory: 200,
            thalamic_excitatory: 5.0,
            thalamic_inhibitory: 2.0,
            excitatory_weight: 0.5,
            inhibitory_weight: 1.0,
            connection_probability: 1.0,
            seed: 1,
        }
    }
}

/// Outgoing synapses, by presynaptic neuron.
#[derive(Debug, Clone)]
enum Synapses {
    /// Row `j` (n levels) holds the weights from neuron j to every neuron: level q stands for
    /// `(q + 0.5) scale[j]`. A byte per weight: the matrix is read a row per spike, and the
    /// memory it takes is what the network step costs.
    Dense { levels: Vec<u8>, scale: Vec<f32> },
    /// Row `j` is `targets[start[j]..start[j + 1]]` with the same-index `weights`.
    Sparse {
        start: Vec<usize>,
        targets: Vec<u32>,
        weights: Vec<f32>,
    },
}

/// The running network.
#[derive(Debug, Clone)]
pub struct IzhikevichNetwork {
    params: NetworkParams,
    population: Population,
    synapses: Synapses,
    current: Vec<f64>,
    synaptic: Vec<f32>,
    fired: Vec<u32>,
    rng: Rng,
    /// The thalamic noise of a tick (standard normals) and the random draws behind it.
    thalamic: Vec<f32>,
    draws: Vec<u32>,
    tick: u64,
}

impl IzhikevichNetwork {
    /// Builds the network: neuron parameters, weights and noise all drawn from `params.seed`.
    pub fn new(params: NetworkParams) -> Result<Self, ParamError> {
        const M: &str = "izhikevich network";
        let n = params.excitatory + params.inhibitory;
        check(
            M,
            "excitatory + inhibitory",
            n as f64,
            n > 0 && n <= 1_000_000,
            "1..=1000000 neurons",
        )?;
        check(
            M,
            "thalamic_excitatory",
            params.thalamic_excitatory,
            params.thalamic_excitatory >= 0.0,
            ">= 0",
        )?;
        check(
            M,
            "thalamic_inhibitory",
            params.thalamic_inhibitory,
            params.thalamic_inhibitory >= 0.0,
            ">= 0",
        )?;
        check(
            M,
            "excitatory_weight",
            params.excitatory_weight,
            params.excitatory_weight >= 0.0,
            ">= 0",
        )?;
        check(
            M,
            "inhibitory_weight",
            params.inhibitory_weight,
            params.inhibitory_weight >= 0.0,
            ">= 0",
        )?;
        let p = params.connection_probability;
        check(
            M,
            "connection_probability",
            p,
            p > 0.0 && p <= 1.0,
            "0 < p <= 1",
        )?;
        if p == 1.0 && n > 20_000 {
            return Err(ParamError {
                model: M,
                param: "connection_probability",
                value: "1".into(),
                expected: "< 1 (sparse) above 20000 neurons",
            });
        }

        let mut rng = noise::rng(params.seed);
        let mut cells = Vec::with_capacity(n);
        for _ in 0..params.excitatory {
            let r = noise::uniform(&mut rng);
            cells.push(IzhikevichParams {
                a: 0.02,
                b: 0.2,
                c: -65.0 + 15.0 * r * r,
                d: 8.0 - 6.0 * r * r,
            });
        }
        for _ in 0..params.inhibitory {
            let r = noise::uniform(&mut rng);
            cells.push(IzhikevichParams {
                a: 0.02 + 0.08 * r,
                b: 0.25 - 0.05 * r,
                c: -65.0,
                d: 2.0,
            });
        }
        let population = Population::heterogeneous(&cells, Scheme::Paper)?;

        let weight = |rng: &mut Rng, pre: usize| {
            let r = noise::uniform(rng);
            (if pre < params.excitatory {
                params.excitatory_weight * r
            } else {
                -params.inhibitory_weight * r
            }) as f32
        };
        let synapses = if p == 1.0 {
            // one draw per weight, as for the sparse graph, binned into 256 equal parts
            let mut levels = vec![0u8; n * n];
            for q in &mut levels {
                *q = (noise::uniform(&mut rng) * 256.0).min(255.0) as u8;
            }
            let scale = (0..n)
                .map(|pre| {
                    (if pre < params.excitatory {
                        params.excitatory_weight
                    } else {
                        -params.inhibitory_weight
                    } / 256.0) as f32
                })
                .collect();
            Synapses::Dense { levels, scale }
        } else {
            let (mut start, mut targets, mut weights) =
                (Vec::with_capacity(n + 1), Vec::new(), Vec::new());
            start.push(0);
            for pre in 0..n {
                for post in 0..n {
                    if noise::uniform(&mut rng) < p {
                        targets.push(post as u32);
                        weights.push(weight(&mut rng, pre));
                    }
                }
                start.push(targets.len());
            }
            Synapses::Sparse {
                start,
                targets,
                weights,
            }
        };
        Ok(Self {
            params,
            population,
            synapses,
            current: vec![0.0; n],
            synaptic: vec![0.0; n],
            fired: Vec::with_capacity(n),
            rng,
            thalamic: vec![0.0; n],
            draws: vec![0; n + 1],
            tick: 0,
        })
    }

    /// Neurons in the network.
    pub fn len(&self) -> usize {
        self.current.len()
    }

    /// Never true: construction refuses an empty network.
    pub fn is_empty(&self) -> bool {
        self.current.is_empty()
    }

    /// Excitatory neurons are indices `0..excitatory()`.
    pub fn excitatory(&self) -> usize {
        self.params.excitatory
    }

    /// The membrane potentials.
    pub fn potentials(&self) -> &[f64] {
        &self.population.v
    }

    /// Steps run so far.
    pub fn tick(&self) -> u64 {
        self.tick
    }

    /// Advances one step of [`STEP_MS`], adding `external[i]` to neuron i's input (an empty
    /// slice adds nothing). Returns the neurons that fired in this step. Never allocates.
    pub fn step(&mut self, external: &[f64]) -> &[u32] {
        let (ne, n) = (self.params.excitatory, self.len());
        self.synaptic.fill(0.0);
        match &self.synapses {
            Synapses::Dense { levels, scale } => {
                for &pre in &self.fired {
                    let pre = pre as usize;
                    add_row(
                        &mut self.synaptic,
                        &levels[pre * n..(pre + 1) * n],
                        scale[pre],
                    );
                }
            }
            Synapses::Sparse {
                start,
                targets,
                weights,
            } => {
                for &pre in &self.fired {
                    let (s, e) = (start[pre as usize], start[pre as usize + 1]);
                    for (&post, &wij) in targets[s..e].iter().zip(&weights[s..e]) {
                        self.synaptic[post as usize] += wij;
                    }
                }
            }
        }
        let (sd_e, sd_i) = (
            self.params.thalamic_excitatory,
            self.params.thalamic_inhibitory,
        );
        noise::fill_normal(&mut self.rng, &mut self.draws, &mut self.thalamic);
        let (cur, syn, z) = (&mut self.current, &self.synaptic, &self.thalamic);
        mix(&mut cur[..ne], &syn[..ne], &z[..ne], sd_e);
        mix(&mut cur[ne..], &syn[ne..], &z[ne..], sd_i);
        for (c, &e) in self.current.iter_mut().zip(external) {
            *c += e;
        }
        self.population
            .step(STEP_MS, &self.current, &mut self.fired);
        self.tick += 1;
        &self.fired
    }
}

/// `current = sd z + synaptic`, compiled per SIMD level (the same bits on each).
#[multiversion::multiversion(targets("x86_64+avx2+fma", "x86_64+avx", "aarch64+neon"))]
fn mix(current: &mut [f64], synaptic: &[f32], z: &[f32], sd: f64) {
    for ((c, &s), &z) in current.iter_mut().zip(synaptic).zip(z) {
        *c = sd * f64::from(z) + f64::from(s);
    }
}

/// `acc += (row + 0.5) scale`, compiled per SIMD level (the same bits on each: the sum is
/// exact, then one rounded product, one rounded sum).
#[multiversion::multiversion(targets("x86_64+avx2+fma", "x86_64+avx", "aarch64+neon"))]
fn add_row(acc: &mut [f32], row: &[u8], scale: f32) {
    for (c, &q) in acc.iter_mut().zip(row) {
        *c += (f32::from(q) + 0.5) * scale;
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::analysis::{band_power, power_spectrum};

    /// 10 s of the paper's network: per-ms excitatory spike counts and the mean excitatory rate.
    fn run(params: NetworkParams) -> (Vec<f64>, f64) {
        let mut net = IzhikevichNetwork::new(params).unwrap();
        let ne = net.excitatory();
        let counts: Vec<f64> = (0..10_000)
            .map(|_| net.step(&[]).iter().filter(|&&i| (i as usize) < ne).count() as f64)
            .collect();
        let rate = counts.iter().sum::<f64>() / ne as f64 / 10.0;
        (counts, rate)
    }

    #[test]
    fn the_paper_network_fires_at_5_to_10_hz_with_alpha_and_gamma_rhythms() {
        let (counts, rate) = run(NetworkParams::default());
        assert!(
            (5.0..=10.0).contains(&rate),
            "mean excitatory rate {rate} Hz"
        );
        let s = power_spectrum(&counts, 1000);
        let band = |lo, hi| band_power(&s, 1000.0, 1000, lo, hi);
        let floor = band(100.0, 200.0);
        let (alpha, beta, gamma) = (band(8.0, 12.0), band(15.0, 20.0), band(25.0, 40.0));
        assert!(alpha > 5.0 * floor, "alpha {alpha} vs floor {floor}");
        assert!(gamma > 5.0 * floor, "gamma {gamma} vs floor {floor}");
        assert!(
            alpha > beta,
            "alpha must stand out as a rhythm: alpha {alpha}, beta {beta}"
        );
    }

    #[test]
    fn the_same_seed_gives_the_same_spikes_and_another_seed_does_not() {
        let spikes = |seed| {
            let mut net = IzhikevichNetwork::new(NetworkParams {
                seed,
                ..Default::default()
            })
            .unwrap();
            (0..300)
                .flat_map(|t| {
                    net.step(&[])
                        .iter()
                        .map(move |&i| (t, i))
                        .collect::<Vec<_>>()
                })
                .collect::<Vec<_>>()
        };
        assert_eq!(spikes(7), spikes(7));
        assert_ne!(spikes(7), spikes(8));
    }

    #[test]
    fn a_sparse_network_runs_and_responds_to_external_input() {
        let params = NetworkParams {
            connection_probability: 0.1,
            excitatory_weight: 5.0,
            inhibitory_weight: 10.0,
            ..Default::default()
        };
        let (_, rate) = run(params);
        assert!(rate > 0.5, "rate {rate}");
        let mut quiet = IzhikevichNetwork::new(NetworkParams {
            thalamic_excitatory: 0.0,
            thalamic_inhibitory: 0.0,
            ..params
        })
        .unwrap();
        let silent: usize = (0..200).map(|_| quiet.step(&[]).len()).sum();
        assert_eq!(silent, 0, "no input, no spikes");
        let drive = vec![10.0; quiet.len()];
        let driven: usize = (0..200).map(|_| quiet.step(&drive).len()).sum();
        assert!(driven > 0);
    }

    #[test]
    fn bad_parameters_are_refused() {
        assert!(
            IzhikevichNetwork::new(NetworkParams {
                excitatory: 0,
                inhibitory: 0,
                ..Default::default()
            })
            .is_err()
        );
        assert!(
            IzhikevichNetwork::new(NetworkParams {
                connection_probability: 0.0,
                ..Default::default()
            })
            .is_err()
        );
        assert!(
            IzhikevichNetwork::new(NetworkParams {
                thalamic_excitatory: f64::NAN,
                ..Default::default()
            })
            .is_err()
        );
    }
}
