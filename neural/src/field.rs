//! Dynamic neural fields (Amari; thesis eq 2.21-2.23), 1-D and 2-D:
//!
//! tau du/dt = -u + h + s(x, t) + [w * f(u)](x) + c_glob sum f(u) + noise,   f(u) = 1 / (1 + e^(-beta u))
//!
//! with a difference-of-Gaussians lateral kernel w (eq 2.22), a global term, Gaussian input
//! projections (eq 2.23, [`add_gaussian`]) and optional seeded noise. A 1-D field is a field of
//! one row, so both share one implementation.
//!
//! The lateral convolution has two exact methods: separable 1-D passes per Gaussian (cost grows
//! with the kernel width) and FFT (cost independent of it). [`Method::Auto`] picks by an operation
//! count at construction; the tests show both give the same field.

use std::sync::Arc;

use realfft::{ComplexToReal, RealFftPlanner, RealToComplex};
use rustfft::num_complex::Complex;
use rustfft::{Fft, FftPlanner};
use serde::{Deserialize, Serialize};

use crate::error::{ParamError, check};
use crate::fastmath::sigmoid;
use crate::noise::{self, Rng};

/// A Gaussian component of the lateral kernel.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Gaussian {
    /// Strength (of the normalised Gaussian when `normalized`, else of its peak).
    pub amplitude: f32,
    /// Width in cells.
    pub sigma: f32,
}

/// The lateral interaction kernel w (eq 2.22) and the global term.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(default)]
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
    /// Pick the cheaper of the two by operation count.
    Auto,
    /// Separable 1-D passes per Gaussian.
    Separable,
    /// FFT of the whole field.
    Fft,
}

/// A field's parameters.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(default)]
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
            check(M, sigma, f64::from(g.sigma), g.sigma > 0.0, "> 0 cells")?;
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
        radius,
        taps,
    })
}

/// The FFT machinery of one field shape.
struct FftConv {
    grid_rows: usize,
    grid_cols: usize,
    spec_cols: usize,
    /// Columns of the kernel spectrum that are not negligible (a prefix: Gaussians are smooth).
    active_cols: usize,
    r2c: Arc<dyn RealToComplex<f32>>,
    c2r: Arc<dyn ComplexToReal<f32>>,
    col_fwd: Option<Arc<dyn Fft<f32>>>,
    col_inv: Option<Arc<dyn Fft<f32>>>,
    /// Kernel spectrum, column-major: `kernel[c * grid_rows + r]`, already divided by the
    /// inverse transforms' scale.
    kernel: Vec<Complex<f32>>,
    row_in: Vec<f32>,
    spectrum: Vec<Complex<f32>>,
    columns: Vec<Complex<f32>>,
    scratch_r: Vec<Complex<f32>>,
    scratch_c: Vec<Complex<f32>>,
}

impl std::fmt::Debug for FftConv {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(
            f,
            "FftConv({}x{}, {} active columns)",
            self.grid_rows, self.grid_cols, self.active_cols
        )
    }
}

/// A size at or above `n` with only the prime factors 2, 3 and 5 (fast FFT sizes).
fn fft_size(n: usize) -> usize {
    (n..)
        .find(|&m| {
            let mut m = m;
            for p in [2, 3, 5] {
                while m % p == 0 {
                    m /= p;
                }
            }
            m == 1
        })
        .unwrap_or(n)
}

impl FftConv {
    fn new(rows: usize, cols: usize, border: Border, components: &[Taps]) -> Self {
        let rmax = components.iter().map(|t| t.radius).max().unwrap_or(0);
        let (grid_rows, grid_cols) = match border {
            Border::Circular => (rows, cols),
            // linear convolution: room for the kernel's reach beyond each edge
            Border::Zero => (
                if rows > 1 { fft_size(rows + rmax) } else { 1 },
                fft_size(cols + rmax),
            ),
        };
        // The kernel on the grid, centred at (0, 0), wrapped.
        let mut grid = vec![0.0f32; grid_rows * grid_cols];
        for t in components {
            let r = t.radius as isize;
            for (dy, wy) in t.taps.iter().enumerate() {
                if rows == 1 && dy as isize != r {
                    continue;
                }
                let wy = if rows == 1 { 1.0 } else { *wy };
                for (dx, wx) in t.taps.iter().enumerate() {
                    let y = (dy as isize - r).rem_euclid(grid_rows as isize) as usize;
                    let x = (dx as isize - r).rem_euclid(grid_cols as isize) as usize;
                    grid[y * grid_cols + x] += t.weight * wy * wx;
                }
            }
        }
        let mut planner = RealFftPlanner::<f32>::new();
        let r2c = planner.plan_fft_forward(grid_cols);
        let c2r = planner.plan_fft_inverse(grid_cols);
        let spec_cols = grid_cols / 2 + 1;
        let mut cplanner = FftPlanner::<f32>::new();
        let (col_fwd, col_inv) = if grid_rows > 1 {
            (
                Some(cplanner.plan_fft_forward(grid_rows)),
                Some(cplanner.plan_fft_inverse(grid_rows)),
            )
        } else {
            (None, None)
        };
        let mut scratch_r = r2c.make_scratch_vec();
        scratch_r.resize(
            scratch_r.len().max(c2r.get_scratch_len()),
            Complex::new(0.0, 0.0),
        );
        let scratch_len = col_fwd.as_ref().map_or(0, |f| {
            f.get_inplace_scratch_len()
                .max(col_inv.as_ref().unwrap().get_inplace_scratch_len())
        });
        let mut me = Self {
            grid_rows,
            grid_cols,
            spec_cols,
            active_cols: spec_cols,
            r2c,
            c2r,
            col_fwd,
            col_inv,
            kernel: vec![Complex::new(0.0, 0.0); spec_cols * grid_rows],
            row_in: vec![0.0; grid_cols],
            spectrum: vec![Complex::new(0.0, 0.0); grid_rows * spec_cols],
            columns: vec![Complex::new(0.0, 0.0); spec_cols * grid_rows],
            scratch_r,
            scratch_c: vec![Complex::new(0.0, 0.0); scratch_len],
        };
        // Kernel spectrum: rows, then columns; stored column-major.
        for y in 0..grid_rows {
            me.row_in
                .copy_from_slice(&grid[y * grid_cols..(y + 1) * grid_cols]);
            let out = &mut me.spectrum[y * spec_cols..(y + 1) * spec_cols];
            me.r2c
                .process_with_scratch(&mut me.row_in, out, &mut me.scratch_r)
                .expect("sizes match the plan");
        }
        for c in 0..spec_cols {
            for y in 0..grid_rows {
                me.kernel[c * grid_rows + y] = me.spectrum[y * spec_cols + c];
            }
            if let Some(f) = &me.col_fwd {
                f.process_with_scratch(
                    &mut me.kernel[c * grid_rows..(c + 1) * grid_rows],
                    &mut me.scratch_c,
                );
            }
        }
        let scale = 1.0 / (grid_rows * grid_cols) as f32;
        me.kernel.iter_mut().for_each(|k| *k *= scale);
        // Columns whose whole spectrum is negligible contribute nothing: skip their transforms.
        let peak = me.kernel.iter().map(|k| k.norm()).fold(0.0f32, f32::max);
        let column_peak = |c: usize| {
            me.kernel[c * grid_rows..(c + 1) * grid_rows]
                .iter()
                .map(|k| k.norm())
                .fold(0.0f32, f32::max)
        };
        me.active_cols = (0..spec_cols)
            .rev()
            .find(|&c| column_peak(c) > peak * 1e-8)
            .map_or(1, |c| c + 1);
        me
    }

    /// out = kernel * input for a `rows` x `cols` input (row-major), zero-padded or wrapped.
    fn convolve(&mut self, rows: usize, cols: usize, input: &[f32], out: &mut [f32]) {
        let (gr, gc, sc, ac) = (
            self.grid_rows,
            self.grid_cols,
            self.spec_cols,
            self.active_cols,
        );
        for y in 0..rows {
            self.row_in[..cols].copy_from_slice(&input[y * cols..(y + 1) * cols]);
            self.row_in[cols..].fill(0.0);
            let spec = &mut self.spectrum[y * sc..(y + 1) * sc];
            self.r2c
                .process_with_scratch(&mut self.row_in, spec, &mut self.scratch_r)
                .expect("sizes match the plan");
        }
        if let (Some(fwd), Some(inv)) = (&self.col_fwd, &self.col_inv) {
            for c in 0..ac {
                let col = &mut self.columns[c * gr..(c + 1) * gr];
                for (y, v) in col[..rows].iter_mut().enumerate() {
                    *v = self.spectrum[y * sc + c];
                }
                col[rows..].fill(Complex::new(0.0, 0.0));
                fwd.process_with_scratch(col, &mut self.scratch_c);
                for (v, k) in col.iter_mut().zip(&self.kernel[c * gr..(c + 1) * gr]) {
                    *v *= k;
                }
                inv.process_with_scratch(col, &mut self.scratch_c);
                for (y, v) in col[..rows].iter().enumerate() {
                    self.spectrum[y * sc + c] = *v;
                }
            }
        } else {
            for (v, k) in self.spectrum[..ac].iter_mut().zip(&self.kernel[..ac]) {
                *v *= k;
            }
        }
        for y in 0..rows {
            let spec = &mut self.spectrum[y * sc..(y + 1) * sc];
            spec[ac..].fill(Complex::new(0.0, 0.0));
            // a real signal's DC and Nyquist bins are real; rounding may leave a trace
            spec[0].im = 0.0;
            if gc % 2 == 0 {
                spec[sc - 1].im = 0.0;
            }
            self.c2r
                .process_with_scratch(spec, &mut self.row_in, &mut self.scratch_r)
                .expect("sizes match the plan");
            out[y * cols..(y + 1) * cols].copy_from_slice(&self.row_in[..cols]);
        }
    }
}

/// Separable convolution buffers.
#[derive(Debug, Clone)]
struct SeparableConv {
    components: Vec<Taps>,
    padded: Vec<f32>,
    pass: Vec<f32>,
    acc: Vec<f32>,
}

impl SeparableConv {
    fn new(rows: usize, cols: usize, components: Vec<Taps>) -> Self {
        let rmax = components.iter().map(|t| t.radius).max().unwrap_or(0);
        Self {
            components,
            padded: vec![0.0; rows.max(cols) + 2 * rmax],
            pass: vec![0.0; rows * cols],
            acc: vec![0.0; cols],
        }
    }

    /// Fills `padded[..n + 2r]` with `src(i)` for i in -r..n+r, wrapped or zero.
    fn pad(padded: &mut [f32], n: usize, r: usize, border: Border, src: impl Fn(usize) -> f32) {
        for (j, p) in padded[..n + 2 * r].iter_mut().enumerate() {
            let i = j as isize - r as isize;
            *p = match border {
                Border::Circular => src(i.rem_euclid(n as isize) as usize),
                Border::Zero if i >= 0 && (i as usize) < n => src(i as usize),
                Border::Zero => 0.0,
            };
        }
    }

    fn convolve(
        &mut self,
        rows: usize,
        cols: usize,
        border: Border,
        input: &[f32],
        out: &mut [f32],
    ) {
        out.fill(0.0);
        for t in &self.components {
            let (r, k) = (t.radius, t.taps.as_slice());
            // rows: pass[y][x] = sum_k k[i] in[y][x + i - r]
            for y in 0..rows {
                let row = &input[y * cols..(y + 1) * cols];
                Self::pad(&mut self.padded, cols, r, border, |x| row[x]);
                let dst = &mut self.pass[y * cols..(y + 1) * cols];
                dst.fill(0.0);
                for (i, &w) in k.iter().enumerate() {
                    for (d, &s) in dst.iter_mut().zip(&self.padded[i..i + cols]) {
                        *d += w * s;
                    }
                }
            }
            if rows == 1 {
                for (o, &p) in out.iter_mut().zip(&self.pass) {
                    *o += t.weight * p;
                }
                continue;
            }
            // columns: out[y][x] += weight * sum_k k[i] pass[y + i - r][x], a whole row at a time
            for y in 0..rows {
                self.acc.fill(0.0);
                for (i, &w) in k.iter().enumerate() {
                    let src = y as isize + i as isize - r as isize;
                    let src = match border {
                        Border::Circular => src.rem_euclid(rows as isize) as usize,
                        Border::Zero if src >= 0 && (src as usize) < rows => src as usize,
                        Border::Zero => continue,
                    };
                    for (a, &p) in self
                        .acc
                        .iter_mut()
                        .zip(&self.pass[src * cols..(src + 1) * cols])
                    {
                        *a += w * p;
                    }
                }
                for (o, &a) in out[y * cols..(y + 1) * cols].iter_mut().zip(&self.acc) {
                    *o += t.weight * a;
                }
            }
        }
    }
}

#[derive(Debug)]
enum Conv {
    Separable(SeparableConv),
    Fft(Box<FftConv>),
}

/// A dynamic neural field.
#[derive(Debug)]
pub struct NeuralField {
    params: FieldParams,
    u: Vec<f32>,
    output: Vec<f32>,
    lateral: Vec<f32>,
    conv: Conv,
    rng: Rng,
}

impl NeuralField {
    /// A field at its resting level.
    pub fn new(params: FieldParams) -> Result<Self, ParamError> {
        params.validate()?;
        let (rows, cols) = (params.rows, params.cols);
        let k = &params.kernel;
        let components: Vec<Taps> = [taps(k.excitation, 1.0, k), taps(k.inhibition, -1.0, k)]
            .into_iter()
            .flatten()
            .collect();
        let method = match params.method {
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
                let grid = |n: usize| match params.border {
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
                if separable <= fft {
                    Method::Separable
                } else {
                    Method::Fft
                }
            }
            m => m,
        };
        let conv = match method {
            Method::Fft => Conv::Fft(Box::new(FftConv::new(
                rows,
                cols,
                params.border,
                &components,
            ))),
            _ => Conv::Separable(SeparableConv::new(rows, cols, components)),
        };
        let n = rows * cols;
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
        match self.conv {
            Conv::Separable(_) => Method::Separable,
            Conv::Fft(_) => Method::Fft,
        }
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
        for (o, &u) in self.output.iter_mut().zip(&self.u) {
            *o = sigmoid(p.beta, u);
        }
        match &mut self.conv {
            Conv::Separable(c) => {
                c.convolve(p.rows, p.cols, p.border, &self.output, &mut self.lateral)
            }
            Conv::Fft(c) => c.convolve(p.rows, p.cols, &self.output, &mut self.lateral),
        }
        let global = if p.kernel.global != 0.0 {
            p.kernel.global * self.output.iter().sum::<f32>()
        } else {
            0.0
        };
        let rate = dt / p.tau;
        let base = p.h + global;
        if input.len() == n {
            for ((u, &l), &s) in self.u.iter_mut().zip(&self.lateral).zip(input) {
                let s = if s.is_finite() { s } else { 0.0 };
                *u += rate * (-*u + base + s + l);
            }
        } else {
            for (u, &l) in self.u.iter_mut().zip(&self.lateral) {
                *u += rate * (-*u + base + l);
            }
        }
        if p.noise > 0.0 {
            let scale = p.noise * dt.sqrt() / p.tau;
            for u in &mut self.u {
                *u += scale * noise::normal(&mut self.rng) as f32;
            }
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

    #[test]
    fn separable_and_fft_convolutions_give_the_same_field() {
        let mut rng = noise::rng(3);
        for border in [Border::Circular, Border::Zero] {
            for (rows, cols) in [(1, 100), (1, 37), (40, 50), (101, 101)] {
                let base = FieldParams {
                    border,
                    ..FieldParams::detection().in_2d(rows, cols)
                };
                let input: Vec<f32> = (0..rows * cols)
                    .map(|_| 10.0 * noise::uniform(&mut rng) as f32)
                    .collect();
                let mut a = NeuralField::new(FieldParams {
                    method: Method::Separable,
                    ..base
                })
                .unwrap();
                let mut b = NeuralField::new(FieldParams {
                    method: Method::Fft,
                    ..base
                })
                .unwrap();
                for _ in 0..20 {
                    a.step(1.0, &input);
                    b.step(1.0, &input);
                }
                let worst = a
                    .activation()
                    .iter()
                    .zip(b.activation())
                    .map(|(x, y)| (x - y).abs())
                    .fold(0.0, f32::max);
                assert!(
                    worst < 1e-4,
                    "{border:?} {rows}x{cols}: fields differ by {worst}"
                );
                let lat = a
                    .lateral()
                    .iter()
                    .zip(b.lateral())
                    .map(|(x, y)| (x - y).abs())
                    .fold(0.0, f32::max);
                assert!(
                    lat < 1e-4,
                    "{border:?} {rows}x{cols}: lateral inputs differ by {lat}"
                );
            }
        }
    }

    #[test]
    fn auto_picks_fft_for_wide_kernels_and_separable_for_narrow_ones() {
        assert_eq!(
            NeuralField::new(FieldParams::detection().in_2d(100, 100))
                .unwrap()
                .method(),
            Method::Fft
        );
        let mut narrow = FieldParams::detection().in_2d(100, 100);
        narrow.kernel.excitation.sigma = 1.0;
        narrow.kernel.inhibition.sigma = 1.5;
        narrow.kernel.cutoff = 3.0;
        assert_eq!(
            NeuralField::new(narrow).unwrap().method(),
            Method::Separable
        );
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
