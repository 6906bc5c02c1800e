//! Dynamic neural fields (Amari; thesis eq 2.21-2.23), 1-D and 2-D:
//!
//! tau du/dt = -u + h + s(x, t) + [w * f(u)](x) + c_glob sum f(u) + noise,   f(u) = 1 / (1 + e^(-beta u))
//!
//! with a difference-of-Gaussians lateral kernel w (eq 2.22), a global term, Gaussian input
//! projections (eq 2.23, [`add_gaussian`]) and optional seeded noise. A 1-D field is a field of
//! one row, so both share one implementation.
//!
//! The lateral convolution has three methods: separable 1-D passes per Gaussian (exact; cost grows
//! with the kernel width), FFT (exact; cost independent of the width) and recursive filters
//! (each Gaussian to within 4e-4 of its peak; the cheapest in 2-D by far). [`Method::Auto`]
//! picks at construction; the tests show all three give the same field.

mod fft;
mod mass;
mod recursive;
mod separable;

use multiversion::multiversion;
use serde::{Deserialize, Serialize};

use crate::error::{ParamError, check};
use crate::fastmath::sigmoid_with;
use crate::noise::{self, Rng};
use fft::{FftConv, fft_size};
use recursive::RecursiveConv;
use separable::SeparableConv;

pub use mass::{MassField, MassTiming};

/// A Gaussian component of the lateral kernel.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Gaussian {
    /// Strength (of the normalised Gaussian when `normalized`, else of its peak).
    pub amplitude: f32,
    /// Width in cells.
    pub sigma: f32,
}

/// The lateral interaction kernel w (eq 2.22) and the global term.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct KernelParams {
    /// Local excitation (amplitude >= 0).
    pub excitation: Gaussian,
    /// Surround inhibition, subtracted (amplitude >= 0).
    pub inhibition: Gaussian,
    /// Added times the summed output to every cell (negative = global inhibition).
    pub global: f32,
    /// Gaussians sum to 1 (as COSIVINA's `normalized` kernels), so amplitudes do not depend on
    /// the width.
    pub normalized: bool,
    /// Kernel half-width in sigmas; the tails beyond are dropped.
    pub cutoff: f32,
}

impl Default for KernelParams {
    fn default() -> Self {
        Self {
            excitation: Gaussian {
                amplitude: 17.5,
                sigma: 5.0,
            },
            inhibition: Gaussian {
                amplitude: 15.0,
                sigma: 10.0,
            },
            global: 0.0,
            normalized: true,
            cutoff: 5.0,
        }
    }
}

/// What lies beyond the field's edges.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Border {
    /// The field wraps around (a ring, or a torus in 2-D), as for directions.
    Circular,
    /// Nothing: cells beyond the edge have output 0.
    Zero,
}

/// How the lateral convolution is computed.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Method {
    /// The cheapest by operation count: recursive filters for 2-D fields with wide kernels;
    /// in 1-D only the exact methods compete.
    Auto,
    /// Separable 1-D passes per Gaussian (exact).
    Separable,
    /// FFT of the whole field (exact).
    Fft,
    /// Recursive (IIR) Gaussian filters: cost independent of the width, each Gaussian within
    /// 4e-4 of its peak.
    Recursive,
}

/// A field's parameters.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct FieldParams {
    /// Rows (1 for a 1-D field).
    pub rows: usize,
    /// Cells per row.
    pub cols: usize,
    /// Time constant (in the caller's time unit, the same as `dt` of `step`).
    pub tau: f32,
    /// Resting level h (negative: the field is off without input).
    pub h: f32,
    /// Steepness of the sigmoid.
    pub beta: f32,
    /// Lateral interactions.
    pub kernel: KernelParams,
    /// Edges.
    pub border: Border,
    /// Convolution method.
    pub method: Method,
    /// Standard deviation of the noise (Euler-Maruyama: scaled by sqrt(dt) / tau); 0 = none.
    pub noise: f32,
    /// Seed of the noise.
    pub seed: u64,
}

impl Default for FieldParams {
    fn default() -> Self {
        Self::detection()
    }
}

impl FieldParams {
    /// COSIVINA's one-layer "detection" preset: size 100, tau 20, h -5, beta 4, excitation 17.5
    /// (sigma 5), inhibition 15 (sigma 10). A peak forms above a stimulus threshold and decays
    /// when the stimulus goes.
    pub fn detection() -> Self {
        Self {
            rows: 1,
            cols: 100,
            tau: 20.0,
            h: -5.0,
            beta: 4.0,
            kernel: KernelParams::default(),
            border: Border::Circular,
            method: Method::Auto,
            noise: 0.0,
            seed: 1,
        }
    }

    /// "Working memory": excitation 30, inhibition 27.5. A peak stays after its stimulus goes.
    pub fn memory() -> Self {
        let mut p = Self::detection();
        p.kernel.excitation.amplitude = 30.0;
        p.kernel.inhibition.amplitude = 27.5;
        p
    }

    /// "Selection": excitation 17.5, no local inhibition, global inhibition -0.9. Of two
    /// stimuli, one peak wins.
    pub fn selection() -> Self {
        let mut p = Self::detection();
        p.kernel.inhibition.amplitude = 0.0;
        p.kernel.global = -0.9;
        p
    }

    /// The same preset as a `rows` x `cols` field. Going from 1-D to 2-D, the global term is
    /// divided by sqrt(2 pi) sigma_exc: it multiplies the summed output, and a 2-D peak's output
    /// is about that factor larger than a 1-D peak's, so the selection preset keeps selecting.
    pub fn in_2d(mut self, rows: usize, cols: usize) -> Self {
        if self.rows == 1 && rows > 1 {
            self.kernel.global /=
                (2.0 * std::f32::consts::PI).sqrt() * self.kernel.excitation.sigma;
        }
        self.rows = rows;
        self.cols = cols;
        self
    }

    /// The preset of this name (detection, memory, selection).
    pub fn preset(name: &str) -> Option<Self> {
        match name {
            "detection" => Some(Self::detection()),
            "memory" | "working-memory" => Some(Self::memory()),
            "selection" => Some(Self::selection()),
            _ => None,
        }
    }

    /// Refuses parameters that cannot give a working field.
    pub fn validate(&self) -> Result<(), ParamError> {
        const M: &str = "neural field";
        let cells = self.rows.saturating_mul(self.cols);
        check(
            M,
            "rows x cols",
            cells as f64,
            cells > 0 && cells <= 1 << 22,
            "1..=4194304 cells",
        )?;
        check(M, "tau", f64::from(self.tau), self.tau > 0.0, "> 0")?;
        check(M, "h", f64::from(self.h), true, "finite")?;
        check(M, "beta", f64::from(self.beta), self.beta > 0.0, "> 0")?;
        check(M, "noise", f64::from(self.noise), self.noise >= 0.0, ">= 0")?;
        let k = &self.kernel;
        for (sigma, amplitude, g) in [
            (
                "kernel.excitation.sigma",
                "kernel.excitation.amplitude",
                k.excitation,
            ),
            (
                "kernel.inhibition.sigma",
                "kernel.inhibition.amplitude",
                k.inhibition,
            ),
        ] {
            // wider than any field: the kernels' working memory grows with the width
            check(
                M,
                sigma,
                f64::from(g.sigma),
                g.sigma > 0.0 && g.sigma <= 4096.0,
                "0 < sigma <= 4096 cells",
            )?;
            check(
                M,
                amplitude,
                f64::from(g.amplitude),
                g.amplitude >= 0.0,
                ">= 0",
            )?;
        }
        check(M, "kernel.global", f64::from(k.global), true, "finite")?;
        check(
            M,
            "kernel.cutoff",
            f64::from(k.cutoff),
            k.cutoff > 0.0 && k.cutoff <= 20.0,
            "0 < cutoff <= 20 sigmas",
        )
    }
}

/// One Gaussian of the kernel as 1-D taps (the 2-D Gaussian is the outer product).
#[derive(Debug, Clone)]
struct Taps {
    /// Signed weight of the component (negative for inhibition).
    weight: f32,
    /// Width in cells (the recursive filters work from it, not from the taps).
    sigma: f32,
    radius: usize,
    /// 2 radius + 1 taps; with `normalized` they sum to 1 per axis.
    taps: Vec<f32>,
}

fn taps(g: Gaussian, sign: f32, k: &KernelParams) -> Option<Taps> {
    if g.amplitude == 0.0 {
        return None;
    }
    let radius = (k.cutoff * g.sigma).ceil() as usize;
    let mut taps: Vec<f32> = (0..=2 * radius)
        .map(|i| {
            let d = i as f32 - radius as f32;
            (-d * d / (2.0 * g.sigma * g.sigma)).exp()
        })
        .collect();
    if k.normalized {
        let sum: f32 = taps.iter().sum();
        taps.iter_mut().for_each(|t| *t /= sum);
    }
    Some(Taps {
        weight: sign * g.amplitude,
        sigma: g.sigma,
        radius,
        taps,
    })
}

#[derive(Debug)]
enum Conv {
    Separable(SeparableConv),
    Fft(Box<FftConv>),
    Recursive(Box<RecursiveConv>),
}

/// A lateral convolution with its method resolved: the sum of signed Gaussian components of a
/// `rows` x `cols` sheet's output. Shared by the field and the neural-mass sheet.
#[derive(Debug)]
struct Lateral {
    rows: usize,
    cols: usize,
    border: Border,
    conv: Conv,
}

impl Lateral {
    /// `method` `Auto` picks the cheapest by operation count.
    fn new(
        rows: usize,
        cols: usize,
        border: Border,
        method: Method,
        normalized: bool,
        components: Vec<Taps>,
    ) -> Self {
        let method = match method {
            Method::Auto => {
                // multiply-adds per step: separable passes vs two transforms
                let cells = (rows * cols) as f64;
                let axes = if rows > 1 { 2.0 } else { 1.0 };
                let separable: f64 = components
                    .iter()
                    .map(|t| cells * axes * t.taps.len() as f64)
                    .sum();
                // Transform sizes with a prime factor above 5 (101 is prime) run several times
                // slower in rustfft (Rader / Bluestein): measured about 7x at 101 vs 100.
                let grid = |n: usize| match border {
                    Border::Circular => n,
                    Border::Zero => {
                        fft_size(n + components.iter().map(|t| t.radius).max().unwrap_or(0))
                    }
                };
                let awkward = |n: usize| n > 1 && fft_size(grid(n)) != grid(n);
                let penalty = if awkward(rows) || awkward(cols) {
                    8.0
                } else {
                    1.0
                };
                let fft = penalty * 2.0 * 5.0 * cells * cells.log2().max(1.0);
                // Per cell, axis and Gaussian the passes' vector operations, plus the
                // transposes; in 1-D its single line is latency-bound: not a candidate there.
                let recursive = cells
                    * (6.0
                        + components
                            .iter()
                            .map(|t| {
                                (recursive::ops_per_cell(t, cols, border)
                                    + recursive::ops_per_cell(t, rows, border))
                                    as f64
                            })
                            .sum::<f64>());
                if rows > 1 && cols > 1 && recursive < separable.min(fft) {
                    Method::Recursive
                } else if separable <= fft {
                    Method::Separable
                } else {
                    Method::Fft
                }
            }
            m => m,
        };
        let conv = match method {
            Method::Fft => Conv::Fft(Box::new(FftConv::new(rows, cols, border, &components))),
            Method::Recursive => Conv::Recursive(Box::new(RecursiveConv::new(
                rows,
                cols,
                border,
                normalized,
                &components,
            ))),
            _ => Conv::Separable(SeparableConv::new(rows, cols, components)),
        };
        Self {
            rows,
            cols,
            border,
            conv,
        }
    }

    fn method(&self) -> Method {
        match self.conv {
            Conv::Separable(_) => Method::Separable,
            Conv::Fft(_) => Method::Fft,
            Conv::Recursive(_) => Method::Recursive,
        }
    }

    /// `out = w * input`. Never allocates.
    fn convolve(&mut self, input: &[f32], out: &mut [f32]) {
        let (rows, cols) = (self.rows, self.cols);
        match &mut self.conv {
            Conv::Separable(c) => c.convolve(rows, cols, self.border, input, out),
            Conv::Fft(c) => c.convolve(rows, cols, input, out),
            Conv::Recursive(c) => c.convolve(input, out),
        }
    }
}

/// A dynamic neural field.
#[derive(Debug)]
pub struct NeuralField {
    params: FieldParams,
    u: Vec<f32>,
    output: Vec<f32>,
    lateral: Vec<f32>,
    conv: Lateral,
    rng: Rng,
}

impl NeuralField {
    /// A field at its resting level.
    pub fn new(params: FieldParams) -> Result<Self, ParamError> {
        params.validate()?;
        let k = &params.kernel;
        let components: Vec<Taps> = [taps(k.excitation, 1.0, k), taps(k.inhibition, -1.0, k)]
            .into_iter()
            .flatten()
            .collect();
        let conv = Lateral::new(
            params.rows,
            params.cols,
            params.border,
            params.method,
            k.normalized,
            components,
        );
        let n = params.rows * params.cols;
        Ok(Self {
            u: vec![params.h; n],
            output: vec![0.0; n],
            lateral: vec![0.0; n],
            conv,
            rng: noise::rng(params.seed),
            params,
        })
    }

    /// The parameters.
    pub fn params(&self) -> &FieldParams {
        &self.params
    }

    /// Which convolution method is in use (`Auto` resolved).
    pub fn method(&self) -> Method {
        self.conv.method()
    }

    /// Activation u, row-major.
    pub fn activation(&self) -> &[f32] {
        &self.u
    }

    /// Output f(u) as of the last step, row-major.
    pub fn output(&self) -> &[f32] {
        &self.output
    }

    /// The lateral input [w * f(u)] of the last step (for inspection and tests).
    pub fn lateral(&self) -> &[f32] {
        &self.lateral
    }

    /// Back to the resting level.
    pub fn reset(&mut self) {
        self.u.fill(self.params.h);
        self.output.fill(0.0);
        self.lateral.fill(0.0);
    }

    /// Advances by `dt` (same unit as tau; COSIVINA uses dt = 1 with tau = 20) with external input
    /// `input` (one value per cell, or empty for none). A non-finite input value counts as 0, so
    /// the field never turns NaN. Never allocates.
    pub fn step(&mut self, dt: f32, input: &[f32]) {
        let p = self.params;
        let n = self.u.len();
        sigmoid_all(p.beta, &self.u, &mut self.output);
        self.conv.convolve(&self.output, &mut self.lateral);
        let global = if p.kernel.global != 0.0 {
            p.kernel.global * self.output.iter().sum::<f32>()
        } else {
            0.0
        };
        let rate = dt / p.tau;
        let base = p.h + global;
        let input = if input.len() == n { input } else { &[] };
        relax(&mut self.u, &self.lateral, input, rate, base);
        if p.noise > 0.0 {
            let scale = p.noise * dt.sqrt() / p.tau;
            for u in &mut self.u {
                *u += scale * noise::normal(&mut self.rng) as f32;
            }
        }
    }
}

/// `out = f(u)` for every cell, compiled per SIMD level. With FMA the exp's multiply-adds are
/// fused (fewer operations; this loop is arithmetic-bound), so its bits differ by an ulp or two
/// between CPUs with and without FMA, as the recursive convolution's do. A reciprocal estimate
/// instead of the division was tried: no faster, and its bits differ between CPU makers.
#[multiversion(targets(
    "x86_64+avx512f+avx512vl+fma",
    "x86_64+avx2+fma",
    "x86_64+avx",
    "aarch64+neon"
))]
fn sigmoid_all(beta: f32, u: &[f32], out: &mut [f32]) {
    const FUSED: bool = multiversion::target::target_cfg_f!(target_feature = "fma");
    for (o, &u) in out.iter_mut().zip(u) {
        *o = sigmoid_with::<FUSED>(beta, u);
    }
}

/// One Euler step `u += rate (-u + base + s + l)`; `input` empty for none, non-finite values
/// count as 0.
#[multiversion(targets("x86_64+avx2+fma", "x86_64+avx", "aarch64+neon"))]
fn relax(u: &mut [f32], lateral: &[f32], input: &[f32], rate: f32, base: f32) {
    if input.is_empty() {
        for (u, &l) in u.iter_mut().zip(lateral) {
            *u += rate * (-*u + base + l);
        }
    } else {
        for ((u, &l), &s) in u.iter_mut().zip(lateral).zip(input) {
            let s = if s.is_finite() { s } else { 0.0 };
            *u += rate * (-*u + base + s + l);
        }
    }
}

/// Adds a Gaussian input projection (eq 2.23) `amplitude exp(-d² / 2 sigma²)` centred at
/// (`row`, `col`) to `input` (a `rows` x `cols` field, row-major); distances wrap on a circular
/// border.
#[allow(clippy::too_many_arguments)]
pub fn add_gaussian(
    input: &mut [f32],
    rows: usize,
    cols: usize,
    border: Border,
    row: f32,
    col: f32,
    amplitude: f32,
    sigma: f32,
) {
    let dist = |a: f32, b: f32, n: usize| {
        let d = (a - b).abs();
        if border == Border::Circular {
            d.min(n as f32 - d)
        } else {
            d
        }
    };
    let s2 = 2.0 * sigma * sigma;
    for y in 0..rows {
        let dy = if rows > 1 {
            dist(y as f32, row, rows)
        } else {
            0.0
        };
        for x in 0..cols {
            let dx = dist(x as f32, col, cols);
            input[y * cols + x] += amplitude * (-(dx * dx + dy * dy) / s2).exp();
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const STEPS: usize = 500;

    fn stimulus(p: &FieldParams, centres: &[(f32, f32)], amplitude: f32) -> Vec<f32> {
        let mut s = vec![0.0; p.rows * p.cols];
        for &(r, c) in centres {
            add_gaussian(&mut s, p.rows, p.cols, p.border, r, c, amplitude, 5.0);
        }
        s
    }

    fn max(x: &[f32]) -> f32 {
        x.iter().copied().fold(f32::MIN, f32::max)
    }

    /// Cells above 0 that are local maxima: the number of peaks.
    fn peaks_1d(u: &[f32]) -> usize {
        let n = u.len();
        (0..n)
            .filter(|&i| u[i] > 0.0 && u[i] >= u[(i + n - 1) % n] && u[i] > u[(i + 1) % n])
            .count()
    }

    fn run(p: FieldParams, input: &[f32], on: usize, off: usize) -> (NeuralField, f32) {
        let mut f = NeuralField::new(p).unwrap();
        for _ in 0..on {
            f.step(1.0, input);
        }
        let during = max(f.activation());
        for _ in 0..off {
            f.step(1.0, &[]);
        }
        (f, during)
    }

    #[test]
    fn detection_forms_a_peak_only_above_threshold_and_forgets_it() {
        for shape in [(1, 100), (100, 100)] {
            let p = FieldParams::detection().in_2d(shape.0, shape.1);
            let centre = [((shape.0 / 2) as f32, 50.0)];
            let (_, weak) = run(p, &stimulus(&p, &centre, 3.0), STEPS, 0);
            assert!(
                weak < 0.0,
                "{shape:?}: a weak stimulus must not make a peak ({weak})"
            );
            let (f, strong) = run(p, &stimulus(&p, &centre, 8.0), STEPS, STEPS);
            assert!(
                strong > 3.0,
                "{shape:?}: a strong stimulus makes a peak ({strong})"
            );
            assert!(
                max(f.activation()) < 0.0,
                "{shape:?}: the peak decays without the stimulus"
            );
        }
    }

    #[test]
    fn working_memory_keeps_the_peak_after_the_stimulus_goes() {
        for shape in [(1, 100), (100, 100)] {
            let p = FieldParams::memory().in_2d(shape.0, shape.1);
            let centre = [((shape.0 / 2) as f32, 30.0)];
            let (f, _) = run(p, &stimulus(&p, &centre, 8.0), STEPS, STEPS);
            let u = f.activation();
            assert!(max(u) > 2.0, "{shape:?}: the memory peak must stay");
            let row = shape.0 / 2;
            let at = u[row * shape.1 + 30];
            let far = u[row * shape.1 + 80];
            assert!(
                at > 0.0 && far < 0.0,
                "{shape:?}: the peak stays where the stimulus was ({at}, {far})"
            );
        }
    }

    #[test]
    fn selection_makes_a_single_peak_from_two_equal_stimuli() {
        let p = FieldParams {
            noise: 1.0,
            ..FieldParams::selection()
        };
        let (f, _) = run(p, &stimulus(&p, &[(0.0, 25.0), (0.0, 75.0)], 6.0), STEPS, 0);
        assert_eq!(peaks_1d(f.activation()), 1, "{:?}", f.activation());

        let p2 = FieldParams {
            noise: 1.0,
            ..FieldParams::selection().in_2d(60, 100)
        };
        let (f, _) = run(
            p2,
            &stimulus(&p2, &[(30.0, 25.0), (30.0, 75.0)], 8.0),
            STEPS,
            0,
        );
        let u = f.activation();
        let (left, right) = (u[30 * 100 + 25], u[30 * 100 + 75]);
        assert!(
            (left > 0.0) != (right > 0.0),
            "exactly one of the two sites wins: {left}, {right}"
        );
    }

    /// Largest difference between two slices.
    fn worst(a: &[f32], b: &[f32]) -> f32 {
        a.iter()
            .zip(b)
            .map(|(x, y)| (x - y).abs())
            .fold(0.0, f32::max)
    }

    #[test]
    fn the_vector_sigmoid_follows_the_scalar_one() {
        let u: Vec<f32> = (0..20_003).map(|i| -50.0 + i as f32 * 0.005).collect();
        let mut out = vec![0.0; u.len()];
        sigmoid_all(4.0, &u, &mut out);
        for (&u, &f) in u.iter().zip(&out) {
            let exact = 1.0 / (1.0 + (-4.0 * f64::from(u)).exp());
            let err = (f64::from(f) - exact).abs();
            // relative, down to where f32 (and the clamped exp) ends
            assert!(err <= 1e-6 * exact + 1e-30, "f({u}) = {f}, not {exact}");
        }
    }

    #[test]
    fn the_three_convolutions_give_the_same_field() {
        let mut rng = noise::rng(3);
        for border in [Border::Circular, Border::Zero] {
            for (rows, cols) in [(1, 100), (1, 37), (40, 50), (101, 101), (3, 64)] {
                let base = FieldParams {
                    border,
                    ..FieldParams::memory().in_2d(rows, cols)
                };
                let input: Vec<f32> = (0..rows * cols)
                    .map(|_| 10.0 * noise::uniform(&mut rng) as f32)
                    .collect();
                let field = |method| {
                    let mut f = NeuralField::new(FieldParams { method, ..base }).unwrap();
                    for _ in 0..20 {
                        f.step(1.0, &input);
                    }
                    f
                };
                let exact = field(Method::Separable);
                // The FFT is exact: rounding only.
                let fft = field(Method::Fft);
                let (du, dl) = (
                    worst(exact.activation(), fft.activation()),
                    worst(exact.lateral(), fft.lateral()),
                );
                assert!(
                    du < 1e-4 && dl < 1e-4,
                    "{border:?} {rows}x{cols}: FFT differs by {du} (u), {dl} (lateral)"
                );
                // Recursive: each Gaussian within 4e-4 of its peak; measured, the lateral input
                // stays within 1e-4 of the kernel's total strength (30 + 27.5 here).
                let rec = field(Method::Recursive);
                let bound = 1e-4 * (30.0 + 27.5);
                let (du, dl) = (
                    worst(exact.activation(), rec.activation()),
                    worst(exact.lateral(), rec.lateral()),
                );
                assert!(
                    du < bound && dl < bound,
                    "{border:?} {rows}x{cols}: recursive differs by {du} (u), {dl} (lateral)"
                );
            }
        }
    }

    #[test]
    fn tiny_and_thin_fields_work_with_every_method() {
        for border in [Border::Circular, Border::Zero] {
            for (rows, cols) in [
                (1, 1),
                (1, 2),
                (2, 1),
                (2, 2),
                (3, 1),
                (1, 3),
                (9, 2),
                (2, 17),
            ] {
                let base = FieldParams {
                    border,
                    ..FieldParams::memory().in_2d(rows, cols)
                };
                let input = vec![6.0; rows * cols];
                let fields: Vec<NeuralField> = [Method::Separable, Method::Fft, Method::Recursive]
                    .into_iter()
                    .map(|method| {
                        let mut f = NeuralField::new(FieldParams { method, ..base }).unwrap();
                        for _ in 0..20 {
                            f.step(1.0, &input);
                        }
                        f
                    })
                    .collect();
                for f in &fields[1..] {
                    let d = worst(fields[0].lateral(), f.lateral());
                    assert!(
                        d < 1e-4 * 57.5,
                        "{border:?} {rows}x{cols} {:?}: lateral differs by {d}",
                        f.method()
                    );
                }
            }
        }
    }

    #[test]
    fn auto_picks_recursive_in_2d_and_an_exact_method_in_1d() {
        let method = |p| NeuralField::new(p).unwrap().method();
        assert_eq!(
            method(FieldParams::detection().in_2d(100, 100)),
            Method::Recursive
        );
        assert_eq!(method(FieldParams::detection()), Method::Fft);
        let mut narrow = FieldParams::detection().in_2d(100, 100);
        narrow.kernel.excitation.sigma = 1.0;
        narrow.kernel.inhibition.sigma = 1.5;
        narrow.kernel.cutoff = 3.0;
        assert_eq!(method(narrow), Method::Separable);
    }

    #[test]
    fn the_same_seed_gives_the_same_field_bit_for_bit() {
        let p = FieldParams {
            noise: 2.0,
            seed: 9,
            ..FieldParams::selection()
        };
        let s = stimulus(&p, &[(0.0, 25.0), (0.0, 75.0)], 6.0);
        let (a, _) = run(p, &s, 200, 0);
        let (b, _) = run(p, &s, 200, 0);
        let (c, _) = run(FieldParams { seed: 10, ..p }, &s, 200, 0);
        assert_eq!(a.activation(), b.activation());
        assert_ne!(a.activation(), c.activation());
    }

    #[test]
    fn bad_parameters_are_refused_and_bad_input_never_makes_nan() {
        for bad in [
            FieldParams {
                tau: -1.0,
                ..FieldParams::detection()
            },
            FieldParams {
                cols: 0,
                ..FieldParams::detection()
            },
            FieldParams {
                h: f32::NAN,
                ..FieldParams::detection()
            },
            FieldParams {
                kernel: KernelParams {
                    inhibition: Gaussian {
                        amplitude: 1.0,
                        sigma: 1e7,
                    },
                    ..KernelParams::default()
                },
                ..FieldParams::detection()
            },
            FieldParams {
                kernel: KernelParams {
                    excitation: Gaussian {
                        amplitude: 1.0,
                        sigma: 0.0,
                    },
                    ..KernelParams::default()
                },
                ..FieldParams::detection()
            },
        ] {
            assert!(NeuralField::new(bad).is_err(), "{bad:?}");
        }
        let mut f = NeuralField::new(FieldParams::detection()).unwrap();
        let mut input = vec![1.0; 100];
        input[10] = f32::NAN;
        input[20] = f32::INFINITY;
        for _ in 0..50 {
            f.step(1.0, &input);
        }
        assert!(f.activation().iter().all(|u| u.is_finite()));
    }
}
