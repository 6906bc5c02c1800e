//! Separable convolution: each Gaussian of the kernel as a row pass and a column pass of its 1-D
//! taps. Exact; the cost grows with the kernel's width.

use super::{Border, Taps};

/// Separable convolution buffers.
#[derive(Debug, Clone)]
pub(super) struct SeparableConv {
    components: Vec<Taps>,
    padded: Vec<f32>,
    pass: Vec<f32>,
    acc: Vec<f32>,
}

impl SeparableConv {
    pub(super) fn new(rows: usize, cols: usize, components: Vec<Taps>) -> Self {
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

    pub(super) fn convolve(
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
