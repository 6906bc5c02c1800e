//! Izhikevich's simple spiking neuron (2003; thesis eq 2.7-2.8):
//!
//! dv/dt = 0.04 v² + 5 v + 140 - u + I,   du/dt = a (b v - u),   if v >= 30 mV: v = c, u += d.
//!
//! Populations are stored as structure-of-arrays. Two explicit schemes:
//! - [`Scheme::Paper`]: the paper's own program at dt = 1 ms: v in two 0.5 ms half-steps, then u
//!   one full step. Cheap and what the thesis's MATLAB used; the limbic tissue's network uses
//!   it, at 1 ms whatever the limbic tick.
//! - [`Scheme::Euler`]: forward Euler at `dt / substeps`, with the reset applied in the sub-step
//!   where v crosses 30 mV: the accurate reference (e.g. 100 sub-steps = 0.01 ms).

use serde::{Deserialize, Serialize};

use crate::error::{ParamError, check, check_finite};

/// Spike peak: v at or above this resets.
pub const V_PEAK: f64 = 30.0;

/// a, b, c, d of one neuron.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct IzhikevichParams {
    /// Time scale of the recovery variable u (1/ms).
    pub a: f64,
    /// Sensitivity of u to the sub-threshold fluctuations of v.
    pub b: f64,
    /// After-spike reset value of v (mV).
    pub c: f64,
    /// After-spike increment of u.
    pub d: f64,
}

impl IzhikevichParams {
    /// Refuses parameters that cannot give a meaningful neuron.
    pub fn validate(&self) -> Result<(), ParamError> {
        const M: &str = "izhikevich";
        check(M, "a", self.a, self.a > 0.0 && self.a <= 1.0, "0 < a <= 1")?;
        check(M, "b", self.b, self.b.abs() <= 1.0, "|b| <= 1")?;
        check(
            M,
            "c",
            self.c,
            self.c < V_PEAK && self.c > -120.0,
            "-120 < c < 30 mV",
        )?;
        check(M, "d", self.d, self.d.abs() <= 100.0, "|d| <= 100")
    }
}

/// The cortical cell classes of Izhikevich (2003), with that paper's parameters.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum CellType {
    /// RS: tonic spiking with spike-frequency adaptation.
    RegularSpiking,
    /// IB: an initial burst, then tonic spikes.
    IntrinsicallyBursting,
    /// CH: repetitive bursts of closely spaced spikes.
    Chattering,
    /// FS: fast spiking without adaptation.
    FastSpiking,
    /// LTS: low-threshold spiking, high frequency with adaptation.
    LowThresholdSpiking,
    /// TC: thalamo-cortical, tonic spiking when depolarised.
    ThalamoCortical,
    /// RZ: resonator.
    Resonator,
}

impl CellType {
    /// All seven, in the paper's order.
    pub const ALL: [CellType; 7] = [
        CellType::RegularSpiking,
        CellType::IntrinsicallyBursting,
        CellType::Chattering,
        CellType::FastSpiking,
        CellType::LowThresholdSpiking,
        CellType::ThalamoCortical,
        CellType::Resonator,
    ];

    /// The paper's a, b, c, d.
    pub fn params(self) -> IzhikevichParams {
        let (a, b, c, d) = match self {
            CellType::RegularSpiking => (0.02, 0.2, -65.0, 8.0),
            CellType::IntrinsicallyBursting => (0.02, 0.2, -55.0, 4.0),
            CellType::Chattering => (0.02, 0.2, -50.0, 2.0),
            CellType::FastSpiking => (0.1, 0.2, -65.0, 2.0),
            CellType::LowThresholdSpiking => (0.02, 0.25, -65.0, 2.0),
            CellType::ThalamoCortical => (0.02, 0.25, -65.0, 0.05),
            CellType::Resonator => (0.1, 0.26, -65.0, 2.0),
        };
        IzhikevichParams { a, b, c, d }
    }

    /// Kebab-case name, as on the command line.
    pub fn name(self) -> &'static str {
        match self {
            CellType::RegularSpiking => "regular-spiking",
            CellType::IntrinsicallyBursting => "intrinsically-bursting",
            CellType::Chattering => "chattering",
            CellType::FastSpiking => "fast-spiking",
            CellType::LowThresholdSpiking => "low-threshold-spiking",
            CellType::ThalamoCortical => "thalamo-cortical",
            CellType::Resonator => "resonator",
        }
    }

    /// The type with this kebab-case name or abbreviation (rs, ib, ch, fs, lts, tc, rz).
    pub fn from_name(name: &str) -> Option<CellType> {
        let lower = name.to_ascii_lowercase();
        CellType::ALL.into_iter().find(|t| {
            t.name() == lower
                || matches!(
                    (t, lower.as_str()),
                    (CellType::RegularSpiking, "rs")
                        | (CellType::IntrinsicallyBursting, "ib")
                        | (CellType::Chattering, "ch")
                        | (CellType::FastSpiking, "fs")
                        | (CellType::LowThresholdSpiking, "lts")
                        | (CellType::ThalamoCortical, "tc")
                        | (CellType::Resonator, "rz")
                )
        })
    }
}

/// How a population integrates one tick.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Scheme {
    /// The paper's: two half-steps for v, then one step for u (meant for dt = 1 ms).
    Paper,
    /// Forward Euler with this many sub-steps per tick.
    Euler {
        /// Sub-steps per tick (>= 1).
        substeps: u32,
    },
}

/// A population of Izhikevich neurons, structure-of-arrays.
#[derive(Debug, Clone)]
pub struct Population {
    /// Membrane potentials (mV).
    pub v: Vec<f64>,
    /// Recovery variables.
    pub u: Vec<f64>,
    a: Vec<f64>,
    b: Vec<f64>,
    c: Vec<f64>,
    d: Vec<f64>,
    scheme: Scheme,
}

impl Population {
    /// `n` identical neurons, starting as the paper's program does: v = -65 mV, u = b v.
    pub fn uniform(n: usize, params: IzhikevichParams, scheme: Scheme) -> Result<Self, ParamError> {
        Self::heterogeneous(&vec![params; n], scheme)
    }

    /// One neuron per entry of `params`.
    pub fn heterogeneous(params: &[IzhikevichParams], scheme: Scheme) -> Result<Self, ParamError> {
        if params.is_empty() {
            return Err(ParamError {
                model: "izhikevich",
                param: "n",
                value: "0".into(),
                expected: "at least one neuron",
            });
        }
        for p in params {
            p.validate()?;
        }
        if let Scheme::Euler { substeps } = scheme {
            check(
                "izhikevich",
                "substeps",
                f64::from(substeps),
                substeps >= 1,
                ">= 1",
            )?;
        }
        let v = vec![-65.0; params.len()];
        let u = params.iter().map(|p| p.b * -65.0).collect();
        Ok(Self {
            v,
            u,
            a: params.iter().map(|p| p.a).collect(),
            b: params.iter().map(|p| p.b).collect(),
            c: params.iter().map(|p| p.c).collect(),
            d: params.iter().map(|p| p.d).collect(),
            scheme,
        })
    }

    /// Neurons in the population.
    pub fn len(&self) -> usize {
        self.v.len()
    }

    /// Never true: construction refuses an empty population.
    pub fn is_empty(&self) -> bool {
        self.v.is_empty()
    }

    /// Advances every neuron by `dt_ms` with input current `current[i]`, and writes the indices of
    /// the neurons that fired in this tick into `fired` (cleared first). `fired` keeps its
    /// capacity, so with `Vec::with_capacity(len)` the step never allocates.
    // Indexing seven parallel arrays by neuron reads clearer than zipping them.
    #[allow(clippy::needless_range_loop)]
    pub fn step(&mut self, dt_ms: f64, current: &[f64], fired: &mut Vec<u32>) {
        debug_assert_eq!(current.len(), self.len());
        fired.clear();
        let n = self.len();
        match self.scheme {
            Scheme::Paper => {
                // Integrate everything first (a loop the compiler vectorises), then reset.
                paper_half_steps(dt_ms, &mut self.v, &mut self.u, &self.a, &self.b, current);
                for i in 0..n {
                    if self.v[i] >= V_PEAK {
                        self.v[i] = self.c[i];
                        self.u[i] += self.d[i];
                        fired.push(i as u32);
                    }
                }
            }
            Scheme::Euler { substeps } => {
                let h = dt_ms / f64::from(substeps);
                for i in 0..n {
                    let (mut v, mut u, cur) = (self.v[i], self.u[i], current[i]);
                    let mut spiked = false;
                    for _ in 0..substeps {
                        let dv = 0.04 * v * v + 5.0 * v + 140.0 - u + cur;
                        let du = self.a[i] * (self.b[i] * v - u);
                        v += h * dv;
                        u += h * du;
                        if v >= V_PEAK {
                            v = self.c[i];
                            u += self.d[i];
                            spiked = true;
                        }
                    }
                    if spiked {
                        fired.push(i as u32);
                    }
                    self.v[i] = v;
                    self.u[i] = u;
                }
            }
        }
    }

    /// Checks an input vector before it is used (for inputs from outside the process).
    pub fn check_input(&self, current: &[f64]) -> Result<(), ParamError> {
        if current.len() != self.len() {
            return Err(ParamError {
                model: "izhikevich",
                param: "current",
                value: format!("{} values", current.len()),
                expected: "one value per neuron",
            });
        }
        check_finite("izhikevich", "current", current)
    }
}

/// Spike times (ms) of one neuron of `cell` driven by a constant current for `ms` milliseconds.
pub fn spike_times(cell: CellType, current: f64, ms: u32, scheme: Scheme) -> Vec<f64> {
    let mut p =
        Population::uniform(1, cell.params(), scheme).expect("the paper's parameters are valid");
    let mut fired = Vec::with_capacity(1);
    let mut times = Vec::new();
    for t in 0..ms {
        p.step(1.0, &[current], &mut fired);
        if !fired.is_empty() {
            times.push(f64::from(t));
        }
    }
    times
}

/// The paper's scheme for every neuron: v twice by dt/2, then u by dt (compiled per SIMD level;
/// the same bits on each).
#[multiversion::multiversion(targets("x86_64+avx2+fma", "x86_64+avx", "aarch64+neon"))]
fn paper_half_steps(dt_ms: f64, v: &mut [f64], u: &mut [f64], a: &[f64], b: &[f64], cur: &[f64]) {
    let half = 0.5 * dt_ms;
    let n = v.len();
    let (u, a, b, cur) = (&mut u[..n], &a[..n], &b[..n], &cur[..n]);
    for i in 0..n {
        let (mut vi, ui, ci) = (v[i], u[i], cur[i]);
        vi += half * (0.04 * vi * vi + 5.0 * vi + 140.0 - ui + ci);
        vi += half * (0.04 * vi * vi + 5.0 * vi + 140.0 - ui + ci);
        u[i] = ui + dt_ms * a[i] * (b[i] * vi - ui);
        v[i] = vi;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const REFERENCE: Scheme = Scheme::Euler { substeps: 100 }; // 0.01 ms

    fn isis(cell: CellType, scheme: Scheme) -> Vec<f64> {
        spike_times(cell, 10.0, 1000, scheme)
            .windows(2)
            .map(|w| w[1] - w[0])
            .collect()
    }

    fn mean(x: &[f64]) -> f64 {
        x.iter().sum::<f64>() / x.len() as f64
    }

    /// The ISIs of the second half of the run: the steady state.
    fn steady(isi: &[f64]) -> &[f64] {
        &isi[isi.len() / 2..]
    }

    #[test]
    fn regular_spiking_adapts_and_settles_near_45_ms() {
        let isi = isis(CellType::RegularSpiking, REFERENCE);
        let settled = mean(steady(&isi));
        assert!(
            (40.0..=50.0).contains(&settled),
            "steady ISI {settled} ms: {isi:?}"
        );
        assert!(isi[0] < 0.7 * settled, "no adaptation: {isi:?}");
        assert!(isi.iter().all(|&i| i > 15.0), "RS must not burst: {isi:?}");
    }

    #[test]
    fn intrinsically_bursting_bursts_first_then_spikes_tonically() {
        let isi = isis(CellType::IntrinsicallyBursting, REFERENCE);
        assert!(
            isi[..2].iter().all(|&i| i < 10.0),
            "no initial burst: {isi:?}"
        );
        assert!(
            isi[3..].iter().all(|&i| i > 20.0),
            "not tonic after the burst: {isi:?}"
        );
    }

    #[test]
    fn chattering_fires_repeated_bursts() {
        let isi = isis(CellType::Chattering, REFERENCE);
        let short = isi.iter().filter(|&&i| i < 10.0).count();
        let long = isi.iter().filter(|&&i| i > 30.0).count();
        assert!(long >= 10, "bursts must recur: {isi:?}");
        assert!(short >= 2 * long, "each burst has several spikes: {isi:?}");
        assert_eq!(short + long, isi.len(), "ISIs are bimodal: {isi:?}");
    }

    #[test]
    fn fast_spiking_fires_fast_without_adaptation() {
        let isi = isis(CellType::FastSpiking, REFERENCE);
        let rs = isis(CellType::RegularSpiking, REFERENCE);
        let settled = mean(steady(&isi));
        assert!(
            settled < 10.0 && settled * 3.0 < mean(steady(&rs)),
            "not fast: {isi:?}"
        );
        let early = mean(&isi[1..5]);
        assert!(
            settled / early < 1.3,
            "adapts: early {early}, settled {settled}"
        );
    }

    #[test]
    fn low_threshold_spiking_fires_at_high_frequency_with_adaptation() {
        let isi = isis(CellType::LowThresholdSpiking, REFERENCE);
        let settled = mean(steady(&isi));
        assert!(settled < 20.0, "not high-frequency: {isi:?}");
        assert!(settled > 2.0 * isi[0], "no adaptation: {isi:?}");
    }

    #[test]
    fn thalamo_cortical_spikes_tonically_when_depolarised() {
        let isi = isis(CellType::ThalamoCortical, REFERENCE);
        let s = steady(&isi);
        let m = mean(s);
        let sd = (s.iter().map(|i| (i - m).powi(2)).sum::<f64>() / s.len() as f64).sqrt();
        assert!(
            isi.len() > 100 && sd / m < 0.25,
            "not regular tonic firing: mean {m}, sd {sd}"
        );
    }

    #[test]
    fn the_resonator_rings_after_a_small_pulse_where_regular_spiking_does_not() {
        fn crossings(cell: CellType) -> usize {
            let mut p = Population::uniform(1, cell.params(), REFERENCE).unwrap();
            let mut fired = Vec::new();
            for _ in 0..500 {
                p.step(1.0, &[0.0], &mut fired);
            }
            let rest = p.v[0];
            let mut trace = Vec::new();
            for t in 0..300 {
                p.step(1.0, &[if t == 0 { 1.0 } else { 0.0 }], &mut fired);
                assert!(fired.is_empty(), "the pulse must stay sub-threshold");
                trace.push(p.v[0] - rest);
            }
            trace
                .windows(2)
                .filter(|w| w[0].signum() != w[1].signum())
                .count()
        }
        assert!(
            crossings(CellType::Resonator) >= 4,
            "resonator does not oscillate"
        );
        assert!(
            crossings(CellType::RegularSpiking) <= 2,
            "RS should not ring"
        );
    }

    #[test]
    fn the_paper_scheme_keeps_the_patterns_at_1_ms() {
        let rs = isis(CellType::RegularSpiking, Scheme::Paper);
        assert!(rs[0] < 0.7 * mean(steady(&rs)), "RS adapts: {rs:?}");
        let ib = isis(CellType::IntrinsicallyBursting, Scheme::Paper);
        assert!(
            ib[0] < 10.0 && ib[2..].iter().all(|&i| i > 20.0),
            "IB: {ib:?}"
        );
        let ch = isis(CellType::Chattering, Scheme::Paper);
        assert!(
            ch.iter().filter(|&&i| i > 30.0).count() >= 10
                && ch.iter().filter(|&&i| i < 10.0).count() >= 10,
            "CH: {ch:?}"
        );
        let fs = isis(CellType::FastSpiking, Scheme::Paper);
        assert!(mean(&fs) * 2.5 < mean(&rs), "FS faster than RS");
    }

    #[test]
    fn bad_parameters_are_refused_at_construction() {
        let bad = IzhikevichParams {
            a: f64::NAN,
            ..CellType::RegularSpiking.params()
        };
        let e = Population::uniform(3, bad, Scheme::Paper).unwrap_err();
        assert_eq!(e.param, "a");
        assert!(Population::heterogeneous(&[], Scheme::Paper).is_err());
        assert!(
            Population::uniform(
                1,
                CellType::Chattering.params(),
                Scheme::Euler { substeps: 0 }
            )
            .is_err()
        );
        let p = Population::uniform(2, CellType::Chattering.params(), Scheme::Paper).unwrap();
        assert!(p.check_input(&[1.0, f64::INFINITY]).is_err());
        assert!(p.check_input(&[1.0]).is_err());
    }

    #[test]
    fn cell_types_are_found_by_name_and_abbreviation() {
        for t in CellType::ALL {
            assert_eq!(CellType::from_name(t.name()), Some(t));
        }
        assert_eq!(CellType::from_name("CH"), Some(CellType::Chattering));
        assert_eq!(CellType::from_name("nope"), None);
    }
}
