//! A sheet of neural masses (thesis eq 2.14-2.19): one mass per cell, each a pyramidal
//! population with excitatory and inhibitory synaptic potentials, coupled to the other cells by
//! distance-dependent connection matrices W^exc and W^inh (eq 2.15-2.16), which are the field's
//! two Gaussians (eq 2.22) taken apart:
//!
//! y1 = h^e ⊗ (s + [W^exc * y] + c_glob sum y)   excitatory synaptic potential
//! y2 = h^i ⊗ [W^inh * y]                        inhibitory synaptic potential
//! y  = h^e ⊗ f(y1 - y2 + h)                      the mass's output rate (eq 2.19)
//!
//! with the impulse response h(t) = (t / tau²) exp(-t / tau) of eq 2.14, scaled to a static gain
//! of 1. Then its fixed points are those of the field with the same kernel, resting level and
//! sigmoid (u = h + s + w * f(u)), and only the way there differs: two second-order synapses with
//! Jansen & Rit's time constants (10 ms excitatory, 20 ms inhibitory) instead of one first-order
//! relaxation. That is the comparison the thesis's Table 4.4 makes: the same regions, the same
//! connections, population dynamics instead of field dynamics.
//!
//! Two readings of the text, written down here: eq 2.15-2.16 put a sigmoid around W y as well;
//! y is already a rate in [0, 1] there, and a second sigmoid would drive every cell at half its
//! gain with no activity anywhere, so it is left out. Eq 2.14's `t / tau` factor is taken as
//! `t / tau²` (a static gain of H instead of H tau), so that H = 1 leaves the rates unscaled.
//!
//! Each alpha kernel is two first-order low-passes in cascade, (tau d/dt + 1)² y = s, each
//! stepped exactly for a constant input over the step: stable at any dt.

use multiversion::multiversion;
use serde::{Deserialize, Serialize};

use super::{FieldParams, Lateral, Taps, taps};
use crate::error::{ParamError, check};
use crate::fastmath::sigmoid_with;
use crate::noise::{self, Rng};

/// The synapses' time constants (in the caller's time unit, as the field's tau).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct MassTiming {
    /// Of the excitatory synapses h^e (Jansen & Rit: 1/a = 10 ms).
    pub excitatory: f32,
    /// Of the inhibitory synapses h^i (Jansen & Rit: 1/b = 20 ms).
    pub inhibitory: f32,
}

impl Default for MassTiming {
    fn default() -> Self {
        Self {
            excitatory: 10.0,
            inhibitory: 20.0,
        }
    }
}

impl MassTiming {
    /// Refuses time constants that are not positive numbers.
    pub fn validate(&self) -> Result<(), ParamError> {
        const M: &str = "neural mass sheet";
        for (name, v) in [
            ("excitatory", self.excitatory),
            ("inhibitory", self.inhibitory),
        ] {
            check(M, name, f64::from(v), v > 0.0 && v.is_finite(), "> 0")?;
        }
        Ok(())
    }
}

/// A sheet of coupled neural masses, with the field's shape, kernel, resting level and sigmoid
/// (its `tau` is not used: the synapses have their own).
#[derive(Debug)]
pub struct MassField {
    params: FieldParams,
    timing: MassTiming,
    /// The two stages of each alpha kernel: excitatory, inhibitory and output synapses.
    excitatory: [Vec<f32>; 2],
    inhibitory: [Vec<f32>; 2],
    rate: [Vec<f32>; 2],
    /// y1 - y2 + h, the pyramidal potential (the field's u).
    u: Vec<f32>,
    /// W^exc * y (plus the input, once the step has added it) and W^inh * y.
    exc_lateral: Vec<f32>,
    inh_lateral: Vec<f32>,
    exc_conv: Option<Lateral>,
    inh_conv: Option<Lateral>,
    rng: Rng,
}

impl MassField {
    /// A sheet at rest: no rates, potentials at h.
    pub fn new(params: FieldParams, timing: MassTiming) -> Result<Self, ParamError> {
        params.validate()?;
        timing.validate()?;
        let k = &params.kernel;
        let conv = |t: Option<Taps>| {
            t.map(|t| {
                Lateral::new(
                    params.rows,
                    params.cols,
                    params.border,
                    params.method,
                    k.normalized,
                    vec![t],
                )
            })
        };
        let n = params.rows * params.cols;
        let zeros = || vec![0.0f32; n];
        Ok(Self {
            exc_conv: conv(taps(k.excitation, 1.0, k)),
            inh_conv: conv(taps(k.inhibition, 1.0, k)),
            excitatory: [zeros(), zeros()],
            inhibitory: [zeros(), zeros()],
            rate: [zeros(), zeros()],
            u: vec![params.h; n],
            exc_lateral: zeros(),
            inh_lateral: zeros(),
            rng: noise::rng(params.seed),
            params,
            timing,
        })
    }

    /// The sheet's parameters.
    pub fn params(&self) -> &FieldParams {
        &self.params
    }

    /// The synapses' time constants.
    pub fn timing(&self) -> MassTiming {
        self.timing
    }

    /// The pyramidal potential y1 - y2 + h per cell, row-major (above 0: more than half the
    /// maximum rate, as a field's u).
    pub fn activation(&self) -> &[f32] {
        &self.u
    }

    /// The output rate y per cell (0..1), row-major.
    pub fn output(&self) -> &[f32] {
        &self.rate[1]
    }

    /// Back to rest.
    pub fn reset(&mut self) {
        for v in self
            .excitatory
            .iter_mut()
            .chain(&mut self.inhibitory)
            .chain(&mut self.rate)
        {
            v.fill(0.0);
        }
        self.u.fill(self.params.h);
        self.exc_lateral.fill(0.0);
        self.inh_lateral.fill(0.0);
    }

    /// Advances by `dt` with external input `input` (one value per cell, or empty for none). A
    /// non-finite input value counts as 0. Never allocates.
    pub fn step(&mut self, dt: f32, input: &[f32]) {
        let p = self.params;
        let y = &self.rate[1];
        for (conv, out) in [
            (&mut self.exc_conv, &mut self.exc_lateral),
            (&mut self.inh_conv, &mut self.inh_lateral),
        ] {
            if let Some(c) = conv {
                c.convolve(y, out);
            }
        }
        let global = if p.kernel.global != 0.0 {
            p.kernel.global * y.iter().sum::<f32>()
        } else {
            0.0
        };
        let input = if input.len() == self.u.len() {
            input
        } else {
            &[]
        };
        let gains = Gains {
            excitatory: 1.0 - (-dt / self.timing.excitatory).exp(),
            inhibitory: 1.0 - (-dt / self.timing.inhibitory).exp(),
            h: p.h,
            beta: p.beta,
        };
        add_drive(&mut self.exc_lateral, input, global);
        let [e1, e2] = &mut self.excitatory;
        let [i1, i2] = &mut self.inhibitory;
        synapses(
            &gains,
            &self.exc_lateral,
            &self.inh_lateral,
            [e1, e2],
            [i1, i2],
        );
        if p.noise > 0.0 {
            // into the excitatory potential, scaled as the field's (Euler-Maruyama)
            let scale = p.noise * dt.sqrt() / self.timing.excitatory;
            for e in e2.iter_mut() {
                *e += scale * noise::normal(&mut self.rng) as f32;
            }
        }
        let [r1, r2] = &mut self.rate;
        pyramids(&gains, e2, i2, &mut self.u, [r1, r2]);
    }
}

/// One step's constants: each synapse's stage gain `1 - exp(-dt / tau)`, and the field's.
struct Gains {
    excitatory: f32,
    inhibitory: f32,
    h: f32,
    beta: f32,
}

/// The excitatory and inhibitory synapses' two stages each; `drive` is the excitatory one's
/// whole input.
#[multiversion(targets("x86_64+avx2+fma", "x86_64+avx", "aarch64+neon"))]
fn synapses(
    g: &Gains,
    drive: &[f32],
    inh_lateral: &[f32],
    [e1, e2]: [&mut [f32]; 2],
    [i1, i2]: [&mut [f32]; 2],
) {
    let cells = e1.iter_mut().zip(e2).zip(i1).zip(i2);
    for ((((e1, e2), i1), i2), (&d, &l)) in cells.zip(drive.iter().zip(inh_lateral)) {
        *e1 += g.excitatory * (d - *e1);
        *e2 += g.excitatory * (*e1 - *e2);
        *i1 += g.inhibitory * (l - *i1);
        *i2 += g.inhibitory * (*i1 - *i2);
    }
}

/// `lateral += s + global` per cell (the excitatory synapse's input); `input` empty for none,
/// non-finite values count as 0.
#[multiversion(targets("x86_64+avx2+fma", "x86_64+avx", "aarch64+neon"))]
fn add_drive(lateral: &mut [f32], input: &[f32], global: f32) {
    if input.is_empty() {
        lateral.iter_mut().for_each(|l| *l += global);
    } else {
        for (l, &s) in lateral.iter_mut().zip(input) {
            *l += if s.is_finite() { s } else { 0.0 } + global;
        }
    }
}

/// The pyramidal potential, its rate f(u), and the output synapse's two stages.
#[multiversion(targets(
    "x86_64+avx512f+avx512vl+fma",
    "x86_64+avx2+fma",
    "x86_64+avx",
    "aarch64+neon"
))]
fn pyramids(g: &Gains, e2: &[f32], i2: &[f32], u: &mut [f32], [r1, r2]: [&mut [f32]; 2]) {
    const FUSED: bool = multiversion::target::target_cfg_f!(target_feature = "fma");
    for ((((u, &e), &i), r1), r2) in u.iter_mut().zip(e2).zip(i2).zip(r1).zip(r2) {
        *u = e - i + g.h;
        let f = sigmoid_with::<FUSED>(g.beta, *u);
        *r1 += g.excitatory * (f - *r1);
        *r2 += g.excitatory * (*r1 - *r2);
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::field::{NeuralField, add_gaussian};

    fn stimulus(p: &FieldParams, amplitude: f32) -> Vec<f32> {
        let mut s = vec![0.0; p.rows * p.cols];
        let (r, c) = ((p.rows / 2) as f32, (p.cols / 2) as f32);
        add_gaussian(&mut s, p.rows, p.cols, p.border, r, c, amplitude, 3.0);
        s
    }

    fn max(x: &[f32]) -> f32 {
        x.iter().copied().fold(f32::MIN, f32::max)
    }

    #[test]
    fn without_input_the_sheet_stays_at_rest() {
        let p = FieldParams::detection().in_2d(40, 40);
        let mut m = MassField::new(p, MassTiming::default()).unwrap();
        for _ in 0..500 {
            m.step(1.0, &[]);
        }
        assert!(m.activation().iter().all(|&u| (u - p.h).abs() < 1e-3));
        assert!(max(m.output()) < 1e-3);
    }

    #[test]
    fn its_peaks_settle_where_the_fields_do() {
        // the same kernel, level and sigmoid: the same fixed point, by another way
        for (p, amplitude) in [
            (FieldParams::detection().in_2d(1, 100), 8.0),
            (FieldParams::detection().in_2d(40, 40), 8.0),
            (FieldParams::memory().in_2d(1, 100), 8.0),
        ] {
            let s = stimulus(&p, amplitude);
            let mut f = NeuralField::new(p).unwrap();
            let mut m = MassField::new(p, MassTiming::default()).unwrap();
            for _ in 0..3000 {
                f.step(1.0, &s);
                m.step(1.0, &s);
            }
            assert!(max(f.activation()) > 0.0, "the field forms a peak");
            let worst = f
                .output()
                .iter()
                .zip(m.output())
                .map(|(a, b)| (a - b).abs())
                .fold(0.0, f32::max);
            assert!(
                worst < 1e-3,
                "{}x{}: outputs differ by {worst}",
                p.rows,
                p.cols
            );
        }
    }

    #[test]
    fn the_synapses_are_second_order_the_rise_starts_flat() {
        // an alpha kernel's response starts with zero slope; the field's starts at its steepest
        let p = FieldParams::detection().in_2d(1, 50);
        let s = vec![6.0; 50];
        let mut f = NeuralField::new(p).unwrap();
        let mut m = MassField::new(p, MassTiming::default()).unwrap();
        f.step(1.0, &s);
        m.step(1.0, &s);
        let rise = |u: &[f32]| u[25] - p.h;
        assert!(rise(m.activation()) < 0.2 * rise(f.activation()));
        for _ in 0..200 {
            m.step(1.0, &s);
        }
        assert!(rise(m.activation()) > 5.0, "then it gets there");
    }

    #[test]
    fn a_memory_sheet_keeps_its_peak_and_a_detection_sheet_forgets() {
        for (p, keeps) in [
            (FieldParams::memory().in_2d(1, 100), true),
            (FieldParams::detection().in_2d(1, 100), false),
        ] {
            let s = stimulus(&p, 8.0);
            let mut m = MassField::new(p, MassTiming::default()).unwrap();
            for _ in 0..1000 {
                m.step(1.0, &s);
            }
            assert!(max(m.activation()) > 0.0);
            for _ in 0..2000 {
                m.step(1.0, &[]);
            }
            assert_eq!(max(m.activation()) > 0.0, keeps, "{p:?}");
        }
    }

    #[test]
    fn bad_timing_is_refused_and_bad_input_never_makes_nan() {
        let p = FieldParams::detection().in_2d(1, 20);
        for bad in [0.0, -1.0, f32::NAN, f32::INFINITY] {
            let t = MassTiming {
                inhibitory: bad,
                ..MassTiming::default()
            };
            let e = MassField::new(p, t).unwrap_err().to_string();
            assert!(e.contains("inhibitory"), "{e}");
        }
        let mut m = MassField::new(p, MassTiming::default()).unwrap();
        let mut s = vec![f32::NAN; 20];
        s[3] = f32::INFINITY;
        for _ in 0..50 {
            m.step(1.0, &s);
        }
        assert!(m.activation().iter().all(|u| u.is_finite()));
        assert!(m.output().iter().all(|y| y.is_finite()));
    }
}
