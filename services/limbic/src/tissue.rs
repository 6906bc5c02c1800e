//! The neural tissue under the three regions (thesis Fig. 4.12 and 2.5): one Izhikevich network
//! whose excitatory neurons are split into three groups, one per region, each driven by its
//! region's activity; and one Jansen-Rit mass per region, its input p raised by the same
//! activity. Exported as firing rates and mean potentials.
//!
//! A tick of any length: the network keeps its own 1 ms grid (its noise and synaptic input are
//! per 1 ms step), taking as many steps as whole milliseconds have passed, two in a 2 ms tick,
//! one every other 0.5 ms tick; the masses take sub-steps of at most 1 ms, where their RK4 is
//! tested.

use bica_neural::jansen_rit::{JansenRit, JansenRitParams};
use bica_neural::network::{self, IzhikevichNetwork, NetworkParams};
use serde::{Deserialize, Serialize};

use crate::error::{Checks, ConfigError};

/// The regions, in the order the tissue's outputs use.
pub const REGIONS: [&str; 3] = ["amygdala", "hippocampus", "basal_ganglia"];

/// The tissue's parameters.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct TissueParams {
    /// The spiking network (Izhikevich's 2003 program by default).
    pub network: NetworkParams,
    /// Extra input current to a region's neurons at full activity.
    pub drive_current: f64,
    /// The neural masses.
    pub mass: JansenRitParams,
    /// Extra input p (pulses/s) to a region's mass at full activity.
    pub drive_rate: f64,
    /// Time constant (ms) of the firing-rate estimate.
    pub rate_tau_ms: f64,
}

impl Default for TissueParams {
    fn default() -> Self {
        Self {
            network: NetworkParams::default(),
            drive_current: 4.0,
            // at rest below the oscillatory range (a fixed point), fully active at p = 220, in
            // the middle of the alpha rhythm's range
            mass: JansenRitParams {
                p: 60.0,
                ..JansenRitParams::default()
            },
            drive_rate: 160.0,
            rate_tau_ms: 100.0,
        }
    }
}

/// The tissue's outputs after a tick.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct TissueState {
    /// Per region, the firing rate of its neurons (Hz, smoothed).
    pub rates_hz: [f32; 3],
    /// Per region, its mass's mean potential y1 - y2 (mV).
    pub mass_mv: [f32; 3],
}

/// The tissue.
#[derive(Debug)]
pub struct Tissue {
    params: TissueParams,
    network: IzhikevichNetwork,
    /// Per neuron, its region (3 = inhibitory, no region).
    group: Vec<u8>,
    group_size: [usize; 3],
    external: Vec<f64>,
    masses: [JansenRit; 3],
    /// Time (us) passed since the network's last step.
    network_lag_us: u64,
    state: TissueState,
}

/// The network's step and the masses' longest sub-step, in microseconds.
const NETWORK_STEP_US: u64 = (network::STEP_MS * 1000.0) as u64;
const MASS_STEP_US: u64 = 1000;

impl Tissue {
    /// The tissue at rest.
    pub fn new(params: TissueParams) -> Result<Self, ConfigError> {
        let network = IzhikevichNetwork::new(params.network)
            .map_err(|e| ConfigError::new("tissue", "network", e.to_string()))?;
        let mass = || {
            JansenRit::new(params.mass)
                .map_err(|e| ConfigError::new("tissue", "mass", e.to_string()))
        };
        let masses = [mass()?, mass()?, mass()?];
        let check = Checks::new("tissue");
        check.finite(&[
            ("drive_current", params.drive_current),
            ("drive_rate", params.drive_rate),
        ])?;
        check.positive(&[("rate_tau_ms", params.rate_tau_ms)])?;
        let (n, ne) = (network.len(), network.excitatory());
        if ne < 3 {
            return Err(ConfigError::new(
                "tissue",
                "network.excitatory",
                "needs at least 3 neurons, one group per region",
            ));
        }
        // the excitatory neurons in three contiguous groups; the inhibitory ones serve all
        let group: Vec<u8> = (0..n)
            .map(|i| if i < ne { (i * 3 / ne) as u8 } else { 3 })
            .collect();
        let mut group_size = [0; 3];
        for &g in &group {
            if g < 3 {
                group_size[g as usize] += 1;
            }
        }
        Ok(Self {
            external: vec![0.0; n],
            network,
            group,
            group_size,
            masses,
            network_lag_us: 0,
            state: TissueState::default(),
            params,
        })
    }

    /// Advances `dt_ms`, each region at `activity` (0..1, its field's output at the peak). A
    /// non-finite or negative `dt_ms` advances nothing. Never allocates.
    pub fn step(&mut self, dt_ms: f32, activity: [f32; 3]) -> TissueState {
        // whole microseconds: the configured periods are, and the network's grid adds up exactly
        let dt_us = (f64::from(dt_ms) * 1000.0).round().max(0.0) as u64;
        let p = &self.params;
        let substeps = dt_us.div_ceil(MASS_STEP_US).max(1);
        let h_s = dt_us as f64 / substeps as f64 / 1e6;
        let outputs = self.masses.iter_mut().zip(&mut self.state.mass_mv);
        for ((mass, out), &a) in outputs.zip(&activity) {
            mass.set_input(p.mass.p + p.drive_rate * f64::from(a));
            for _ in 0..substeps {
                mass.step(h_s, 0.0);
            }
            *out = mass.output() as f32;
        }
        self.network_lag_us += dt_us;
        if self.network_lag_us >= NETWORK_STEP_US {
            for (x, &g) in self.external.iter_mut().zip(&self.group) {
                *x = if g < 3 {
                    p.drive_current * f64::from(activity[g as usize])
                } else {
                    0.0
                };
            }
        }
        while self.network_lag_us >= NETWORK_STEP_US {
            self.network_lag_us -= NETWORK_STEP_US;
            self.network_step();
        }
        self.state
    }

    /// One step of the network, and the rates it updates.
    fn network_step(&mut self) {
        let fired = self.network.step(&self.external);
        let mut spikes = [0usize; 3];
        for &i in fired {
            let g = self.group[i as usize];
            if g < 3 {
                spikes[g as usize] += 1;
            }
        }
        let k = network::STEP_MS / self.params.rate_tau_ms;
        let groups = spikes.iter().zip(&self.group_size);
        for (rate, (&n, &size)) in self.state.rates_hz.iter_mut().zip(groups) {
            // spikes per neuron in the step, as Hz
            let now = n as f64 * 1000.0 / network::STEP_MS / size as f64;
            let old = f64::from(*rate);
            *rate = (old + k * (now - old)) as f32;
        }
    }

    /// The outputs of the last tick.
    pub fn state(&self) -> TissueState {
        self.state
    }

    /// Steps the network has taken (one per 1 ms).
    pub fn network_steps(&self) -> u64 {
        self.network.tick()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn an_active_region_fires_faster_and_drives_its_mass() {
        let mut t = Tissue::new(TissueParams::default()).unwrap();
        let mut sum = [0.0f32; 3];
        let mut mass = [(f32::MAX, f32::MIN); 3];
        for tick in 0..2000 {
            let s = t.step(1.0, [1.0, 0.0, 0.0]);
            if tick >= 1000 {
                for r in 0..3 {
                    sum[r] += s.rates_hz[r];
                    mass[r] = (mass[r].0.min(s.mass_mv[r]), mass[r].1.max(s.mass_mv[r]));
                }
            }
        }
        let mean = sum.map(|s| s / 1000.0);
        assert!(
            mean[0] > 1.5 * mean[1] && mean[0] > 1.5 * mean[2],
            "rates {mean:?}"
        );
        assert!(mean[1] > 0.0, "the quiet regions still fire: {mean:?}");
        // active (p = 220) oscillates in the alpha band; at rest (p = 60) the mass is still
        let swing = mass.map(|(lo, hi)| hi - lo);
        assert!(swing[0] > 2.0 * swing[1], "mass swings {swing:?}");
    }

    #[test]
    fn the_network_keeps_its_1_ms_grid_at_every_period() {
        for period_us in [100u32, 125, 200, 250, 500, 1000, 2000, 3000] {
            let mut t = Tissue::new(TissueParams::default()).unwrap();
            let dt = period_us as f32 / 1000.0;
            for _ in 0..60_000 / period_us {
                t.step(dt, [0.5; 3]);
            }
            assert_eq!(t.network_steps(), 60, "{period_us} us");
        }
        // nothing that is not a length of time moves it
        let mut t = Tissue::new(TissueParams::default()).unwrap();
        for dt in [0.0, -1.0, f32::NAN] {
            t.step(dt, [0.5; 3]);
        }
        assert_eq!(t.network_steps(), 0);
        assert_eq!(t.state(), TissueState::default());
    }

    #[test]
    fn a_2_ms_tick_is_two_1_ms_ticks_and_half_ms_ticks_follow_them() {
        // with a held activity, the 2 ms tissue is the 1 ms one at every other tick, exactly
        let activity = [1.0, 0.0, 0.5];
        let mut fine = Tissue::new(TissueParams::default()).unwrap();
        let mut coarse = Tissue::new(TissueParams::default()).unwrap();
        let mut half = Tissue::new(TissueParams::default()).unwrap();
        let mut worst_mv = 0.0f32;
        for ms in 1..=1000 {
            let f = fine.step(1.0, activity);
            let h = {
                half.step(0.5, activity);
                half.step(0.5, activity)
            };
            // the network steps at the same times with the same input; the masses take finer
            // RK4 steps
            assert_eq!(h.rates_hz, f.rates_hz, "{ms} ms");
            for r in 0..3 {
                worst_mv = worst_mv.max((h.mass_mv[r] - f.mass_mv[r]).abs());
            }
            if ms % 2 == 0 {
                assert_eq!(coarse.step(2.0, activity), f, "{ms} ms");
            }
        }
        assert!(worst_mv < 0.005, "0.5 ms masses off by {worst_mv} mV");
    }

    #[test]
    fn bad_parameters_are_refused_by_name() {
        let bad = TissueParams {
            rate_tau_ms: 0.0,
            ..Default::default()
        };
        assert!(
            Tissue::new(bad)
                .unwrap_err()
                .to_string()
                .contains("rate_tau_ms")
        );
    }
}
