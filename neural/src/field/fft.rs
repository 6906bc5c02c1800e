//! FFT convolution: the whole field's spectrum times the kernel's, with a cost independent of the
//! kernel's width. Exact (to rounding) for circular borders, and for zero borders on a grid padded
//! by the kernel's reach.

use std::sync::Arc;

use realfft::{ComplexToReal, RealFftPlanner, RealToComplex};
use rustfft::num_complex::Complex;
use rustfft::{Fft, FftPlanner};

use super::{Border, Taps};

/// The FFT machinery of one field shape.
pub(super) struct FftConv {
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
pub(super) fn fft_size(n: usize) -> usize {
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
    pub(super) fn new(rows: usize, cols: usize, border: Border, components: &[Taps]) -> Self {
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
    pub(super) fn convolve(&mut self, rows: usize, cols: usize, input: &[f32], out: &mut [f32]) {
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
