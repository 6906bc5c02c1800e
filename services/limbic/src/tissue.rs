//! The neural tissue under the three regions (thesis Fig. 4.12 and 2.5): one Izhikevich network
//! whose excitatory neurons are split into three groups, one per region, each driven by its
//! region's activity; and one Jansen-Rit mass per region, its input p raised by the same
//! activity. Integrated on the same 1 ms tick; exported as firing rates and mean potentials.

use bica_neural::jansen_rit::{JansenRit, JansenRitParams};
use bica_neural::network::{IzhikevichNetwork, NetworkParams};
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
    state: TissueState,
}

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
            state: TissueState::default(),
            params,
        })
    }

    /// One 1 ms tick, each region at `activity` (0..1, its field's output at the peak). Never
    /// allocates.
    pub fn step(&mut self, activity: [f32; 3]) -> TissueState {
        let p = &self.params;
        for (x, &g) in self.external.iter_mut().zip(&self.group) {
            *x = if g < 3 {
                p.drive_current * f64::from(activity[g as usize])
            } else {
                0.0
            };
        }
        let fired = self.network.step(&self.external);
        let mut spikes = [0usize; 3];
        for &i in fired {
            let g = self.group[i as usize];
            if g < 3 {
                spikes[g as usize] += 1;
            }
        }
        let k = 1.0 / p.rate_tau_ms;
        for r in 0..3 {
            // spikes per neuron in 1 ms, as Hz
            let now = spikes[r] as f64 * 1000.0 / self.group_size[r] as f64;
            let rate = f64::from(self.state.rates_hz[r]);
            self.state.rates_hz[r] = (rate + k * (now - rate)) as f32;
            let mass = &mut self.masses[r];
            mass.set_input(p.mass.p + p.drive_rate * f64::from(activity[r]));
            self.state.mass_mv[r] = mass.step(0.001, 0.0) as f32;
        }
        self.state
    }

    /// The outputs of the last tick.
    pub fn state(&self) -> TissueState {
        self.state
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
            let s = t.step([1.0, 0.0, 0.0]);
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
