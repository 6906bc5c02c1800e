//! Recursive (IIR) Gaussian convolution, after Deriche (1993): along a line, a Gaussian is the sum
//! of a causal and an anticausal recursive filter (here each two second-order sections), so each
//! cell costs the same few multiply-adds whatever the width. In 2-D each Gaussian is a pass along x, then along y.
//!
//! It is an approximation: the Gaussian is replaced by two damped cosines, fitted here to within
//! 1.7e-4 of its peak (see [`FIT`]). Everything else is exact: a zero border starts both filters
//! from rest, a circular border starts them from the periodic steady state.
//!
//! The passes run along lines side by side ("lanes"): element `(n, l)` of a pass is at
//! `n * lanes + l`, so one step of the recursion is a loop over contiguous lanes that the
//! compiler vectorises. A pass along x therefore works on the transposed field.

use multiversion::multiversion;

use super::{Border, Gaussian};

/// exp(-x²/2) ≈ Σ_j e^(-b_j x) (a_j cos(w_j x) + c_j sin(w_j x)) for x >= 0, as (a, c, w, b).
///
/// Deriche's form; the numbers are our minimax fit over [0, 12] (max error 1.66e-4 of the peak;
/// Deriche's published set gives 5.2e-4).
const FIT: [(f64, f64, f64, f64); 2] = [
    (
        1.655_355_436_499_088,
        3.408_062_633_213_450_7,
        0.628_684_705_739_680_4,
        1.740_457_033_152_089,
    ),
    (
        -0.655_520_997_974_288_9,
        -0.175_515_770_613_518_45,
        1.990_577_026_335_84,
        1.673_475_246_227_242_2,
    ),
];

/// `h[first..]` wrapped onto a ring of `len` cells (index 0 = distance `first`), without the
/// tail below f32 resolution.
fn fold(h: &[f64], first: usize, len: usize) -> Vec<f32> {
    let mut ring = vec![0.0f64; len];
    for (k, v) in h.iter().enumerate().skip(first) {
        ring[(k - first) % len] += v;
    }
    let peak = ring.iter().fold(0.0f64, |m, v| m.max(v.abs()));
    let keep = ring
        .iter()
        .rposition(|v| v.abs() > peak * 1e-9)
        .map_or(0, |i| i + 1);
    ring[..keep].iter().map(|&v| v as f32).collect()
}

/// One damped cosine of the fit as a second-order recursion, causal and anticausal.
///
/// Two second-order sections rather than one fourth-order recursion: with poles near 1 (wide
/// Gaussians) the fourth-order coefficients lose the response to f32 rounding (0.05 of the peak at
/// sigma 50), the sections keep it (1e-5).
#[derive(Debug, Clone)]
struct Section {
    /// Causal: y[n] = b0 x[n] + b1 x[n-1] - e1 y[n-1] - e2 y[n-2].
    b: [f32; 2],
    /// Anticausal: y[n] = g1 x[n+1] + g2 x[n+2] - e1 y[n+1] - e2 y[n+2].
    g: [f32; 2],
    e: [f32; 2],
    /// Circular border: the causal and anticausal responses folded onto the ring, to start
    /// the recursions in the periodic steady state.
    periodic: Option<(Vec<f32>, Vec<f32>)>,
}

/// One Gaussian along lines of one length.
#[derive(Debug, Clone)]
pub(super) struct LineFilter {
    len: usize,
    sections: [Section; 2],
}

impl LineFilter {
    /// The filter of Gaussian `g` (normalised to sum 1, or peak 1) along lines of `len` cells.
    pub(super) fn new(g: Gaussian, normalized: bool, len: usize, border: Border) -> Self {
        let sigma = f64::from(g.sigma);
        // The responses decay as e^(-1.67 k / sigma): 40 sigma is far below f32.
        let reach = (40.0 * sigma).ceil() as usize + 8;
        let terms: Vec<Vec<f64>> = FIT
            .iter()
            .map(|&(a, c, w, b)| {
                (0..reach)
                    .map(|k| {
                        let x = k as f64 / sigma;
                        (-b * x).exp() * (a * (w * x).cos() + c * (w * x).sin())
                    })
                    .collect()
            })
            .collect();
        let at = |k: usize| terms[0][k] + terms[1][k];
        let scale = if normalized {
            1.0 / (at(0) + 2.0 * (1..reach).map(at).sum::<f64>())
        } else {
            1.0 / at(0)
        };
        let section = |j: usize| {
            let (_, _, w, b) = FIT[j];
            let r = (-b / sigma).exp();
            let (e1, e2) = (-2.0 * r * (w / sigma).cos(), r * r);
            let h: Vec<f64> = terms[j].iter().map(|v| v * scale).collect();
            Section {
                b: [h[0] as f32, (h[1] + e1 * h[0]) as f32],
                g: [h[1] as f32, (h[2] + e1 * h[1]) as f32],
                e: [e1 as f32, e2 as f32],
                periodic: (border == Border::Circular)
                    .then(|| (fold(&h, 0, len), fold(&h, 1, len))),
            }
        };
        Self {
            len,
            sections: [section(0), section(1)],
        }
    }
}

/// Working memory of the passes, sized for the largest line set of a field.
#[derive(Debug, Clone)]
pub(super) struct PassBuffers {
    /// The causal output (both sections summed).
    causal: Vec<f32>,
    /// Each section's last two outputs, two rows each: y[n-2] in row n % 2.
    state: Vec<f32>,
    /// One row of the anticausal output.
    anticausal: Vec<f32>,
    /// The input's row before the start and two rows after the end.
    edges: Vec<f32>,
}

impl PassBuffers {
    pub(super) fn new(len: usize, lanes: usize) -> Self {
        Self {
            causal: vec![0.0; len * lanes],
            state: vec![0.0; 4 * lanes],
            anticausal: vec![0.0; lanes],
            edges: vec![0.0; 3 * lanes],
        }
    }
}

/// `dst (+)= weight * (g * src)` along `f.len`-cell lines in `lanes` lanes (`(n, l)` at
/// `n * lanes + l`); `accumulate` adds to `dst` instead of overwriting it.
#[multiversion(targets("x86_64+avx512f+avx512vl", "x86_64+avx2", "aarch64+neon"))]
pub(super) fn filter_lines(
    f: &LineFilter,
    src: &[f32],
    lanes: usize,
    bufs: &mut PassBuffers,
    dst: &mut [f32],
    weight: f32,
    accumulate: bool,
) {
    let len = f.len;
    let cells = len * lanes;
    let (src, dst) = (&src[..cells], &mut dst[..cells]);
    let causal = &mut bufs.causal[..cells];
    let state = &mut bufs.state[..4 * lanes];
    let anticausal = &mut bufs.anticausal[..lanes];
    let edges = &mut bufs.edges[..3 * lanes];
    let line = |k: usize| k * lanes..(k + 1) * lanes;
    let wrap = |k: isize| k.rem_euclid(len as isize) as usize;
    let [s0, s1] = &f.sections;

    // x[-1], x[len], x[len + 1]: zero, or wrapped around
    let circular = s0.periodic.is_some();
    for (j, k) in [-1, len as isize, len as isize + 1].into_iter().enumerate() {
        if circular {
            edges[line(j)].copy_from_slice(&src[line(wrap(k))]);
        } else {
            edges[line(j)].fill(0.0);
        }
    }
    let x_at = |k: isize| -> &[f32] {
        match k {
            -1 => &edges[line(0)],
            k if (k as usize) < len => &src[line(k as usize)],
            k => &edges[line(1 + k as usize - len)],
        }
    };
    let ([b00, b01], [e01, e02]) = (s0.b, s0.e);
    let ([b10, b11], [e11, e12]) = (s1.b, s1.e);
    start(f, src, lanes, state, false);
    for n in 0..len {
        let (x0, x1) = (&x_at(n as isize)[..lanes], &x_at(n as isize - 1)[..lanes]);
        let [(p1, p2), (q1, q2)] = rows(state, lanes, n);
        let (p1, p2, q1, q2) = (
            &p1[..lanes],
            &mut p2[..lanes],
            &q1[..lanes],
            &mut q2[..lanes],
        );
        let out = &mut causal[line(n)][..lanes];
        for l in 0..lanes {
            let p = (b00 * x0[l] + b01 * x1[l]) - (e01 * p1[l] + e02 * p2[l]);
            let q = (b10 * x0[l] + b11 * x1[l]) - (e11 * q1[l] + e12 * q2[l]);
            p2[l] = p;
            q2[l] = q;
            out[l] = p + q;
        }
    }
    let ([g00, g01], [g10, g11]) = (s0.g, s1.g);
    start(f, src, lanes, state, true);
    for (t, n) in (0..len).rev().enumerate() {
        let i = n as isize;
        let (x1, x2) = (&x_at(i + 1)[..lanes], &x_at(i + 2)[..lanes]);
        let [(p1, p2), (q1, q2)] = rows(state, lanes, t);
        let (p1, p2, q1, q2) = (
            &p1[..lanes],
            &mut p2[..lanes],
            &q1[..lanes],
            &mut q2[..lanes],
        );
        let row = &mut anticausal[..lanes];
        for l in 0..lanes {
            let p = (g00 * x1[l] + g01 * x2[l]) - (e01 * p1[l] + e02 * p2[l]);
            let q = (g10 * x1[l] + g11 * x2[l]) - (e11 * q1[l] + e12 * q2[l]);
            p2[l] = p;
            q2[l] = q;
            row[l] = p + q;
        }
        let (yc, dst) = (&causal[line(n)][..lanes], &mut dst[line(n)][..lanes]);
        if accumulate {
            for l in 0..lanes {
                dst[l] += weight * (yc[l] + row[l]);
            }
        } else {
            for l in 0..lanes {
                dst[l] = weight * (yc[l] + row[l]);
            }
        }
    }
}

/// The state rows of step t: (y[t-1], y[t-2]) of each section; y[t] overwrites y[t-2].
#[inline(always)]
fn rows(state: &mut [f32], lanes: usize, t: usize) -> [(&[f32], &mut [f32]); 2] {
    fn split(s: &mut [f32], lanes: usize, t: usize) -> (&[f32], &mut [f32]) {
        let (r0, r1) = s.split_at_mut(lanes);
        if t.is_multiple_of(2) {
            (r1, r0)
        } else {
            (r0, r1)
        }
    }
    let (first, second) = state.split_at_mut(2 * lanes);
    [split(first, lanes, t), split(second, lanes, t)]
}

/// The initial states: rest, or the periodic steady state y[-1], y[-2] (causal) and y[len],
/// y[len + 1] (anticausal), from the folded responses against the wrapped input.
#[multiversion(targets("x86_64+avx512f+avx512vl", "x86_64+avx2", "aarch64+neon"))]
fn start(f: &LineFilter, src: &[f32], lanes: usize, state: &mut [f32], anticausal: bool) {
    let len = f.len;
    let line = |k: usize| k * lanes..(k + 1) * lanes;
    let wrap = |k: isize| k.rem_euclid(len as isize) as usize;
    state.fill(0.0);
    for (i, s) in f.sections.iter().enumerate() {
        let Some((causal_ring, anticausal_ring)) = &s.periodic else {
            continue;
        };
        for back in 0..2 {
            // y[n-1] sits in row 1 at the first step, y[n-2] in row 0
            let dst = &mut state[line(2 * i + 1 - back)][..lanes];
            let ring = if anticausal {
                anticausal_ring
            } else {
                causal_ring
            };
            for (m, &w) in ring.iter().enumerate() {
                let k = if anticausal {
                    wrap((len + back + 1 + m) as isize)
                } else {
                    wrap(-1 - back as isize - m as isize)
                };
                let x = &src[line(k)][..lanes];
                for l in 0..lanes {
                    dst[l] += w * x[l];
                }
            }
        }
    }
}

/// `dst[c * rows + r] = src[r * cols + c]`, in tiles that stay in cache.
#[multiversion(targets("x86_64+avx512f+avx512vl", "x86_64+avx2", "aarch64+neon"))]
pub(super) fn transpose(src: &[f32], rows: usize, cols: usize, dst: &mut [f32]) {
    const TILE: usize = 16;
    let (src, dst) = (&src[..rows * cols], &mut dst[..rows * cols]);
    for r0 in (0..rows).step_by(TILE) {
        for c0 in (0..cols).step_by(TILE) {
            for r in r0..(r0 + TILE).min(rows) {
                for c in c0..(c0 + TILE).min(cols) {
                    dst[c * rows + r] = src[r * cols + c];
                }
            }
        }
    }
}

/// The recursive convolution of one field shape.
#[derive(Debug, Clone)]
pub(super) struct RecursiveConv {
    rows: usize,
    cols: usize,
    /// Per Gaussian: signed weight, filter along x (rows of `cols` cells), along y.
    components: Vec<(f32, LineFilter, Option<LineFilter>)>,
    /// The field transposed, and one Gaussian's x pass (transposed, then back).
    transposed: Vec<f32>,
    pass_t: Vec<f32>,
    pass: Vec<f32>,
    bufs: PassBuffers,
}

impl RecursiveConv {
    pub(super) fn new(
        rows: usize,
        cols: usize,
        border: Border,
        normalized: bool,
        components: &[(f32, Gaussian)],
    ) -> Self {
        let n = rows * cols;
        let big = rows.max(cols);
        Self {
            rows,
            cols,
            components: components
                .iter()
                .map(|&(w, g)| {
                    (
                        w,
                        LineFilter::new(g, normalized, cols, border),
                        (rows > 1).then(|| LineFilter::new(g, normalized, rows, border)),
                    )
                })
                .collect(),
            transposed: vec![0.0; if rows > 1 { n } else { 0 }],
            pass_t: vec![0.0; if rows > 1 { n } else { 0 }],
            pass: vec![0.0; if rows > 1 { n } else { 0 }],
            bufs: PassBuffers::new(big, big),
        }
    }

    /// out = kernel * input, both `rows` x `cols` row-major.
    pub(super) fn convolve(&mut self, input: &[f32], out: &mut [f32]) {
        let (rows, cols) = (self.rows, self.cols);
        if self.components.is_empty() {
            out.fill(0.0);
            return;
        }
        if rows == 1 {
            for (i, (w, fx, _)) in self.components.iter().enumerate() {
                filter_lines(fx, input, 1, &mut self.bufs, out, *w, i > 0);
            }
            return;
        }
        // x runs along rows: pass on the transpose (lines of `cols` cells, `rows` lanes)
        transpose(input, rows, cols, &mut self.transposed);
        for (i, (w, fx, fy)) in self.components.iter().enumerate() {
            filter_lines(
                fx,
                &self.transposed,
                rows,
                &mut self.bufs,
                &mut self.pass_t,
                1.0,
                false,
            );
            transpose(&self.pass_t, cols, rows, &mut self.pass);
            let fy = fy.as_ref().expect("2-D fields have a y filter");
            filter_lines(fy, &self.pass, cols, &mut self.bufs, out, *w, i > 0);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The filter's response to a unit impulse at `at` on a line of `len` cells.
    fn impulse_response(f: &LineFilter, at: usize) -> Vec<f32> {
        let mut x = vec![0.0; f.len];
        x[at] = 1.0;
        let mut y = vec![0.0; f.len];
        let mut bufs = PassBuffers::new(f.len, 1);
        filter_lines(f, &x, 1, &mut bufs, &mut y, 1.0, false);
        y
    }

    fn gaussian(d: f64, sigma: f64) -> f64 {
        (-d * d / (2.0 * sigma * sigma)).exp()
    }

    #[test]
    fn the_recursion_follows_the_sampled_gaussian() {
        for sigma in [0.7f32, 2.0, 5.0, 10.0, 20.0, 50.0, 100.0] {
            let len = (12.0 * sigma) as usize + 20;
            let at = len / 2;
            let g = Gaussian {
                amplitude: 1.0,
                sigma,
            };
            // peak 1: compare with the Gaussian itself
            let y = impulse_response(&LineFilter::new(g, false, len, Border::Zero), at);
            let worst = y
                .iter()
                .enumerate()
                .map(|(n, &v)| (f64::from(v) - gaussian(n as f64 - at as f64, sigma.into())).abs())
                .fold(0.0, f64::max);
            // the fit's 1.7e-4, doubled where the peak is scaled to exactly 1
            assert!(
                worst < 4e-4,
                "sigma {sigma}: worst error {worst} of the peak"
            );
            // normalised: sums to 1
            let y = impulse_response(&LineFilter::new(g, true, len, Border::Zero), at);
            let sum: f32 = y.iter().sum();
            // f32 rounding over the recursion grows with the width: 1e-4 at sigma 100
            assert!((sum - 1.0).abs() < 3e-4, "sigma {sigma}: sum {sum}");
        }
    }

    #[test]
    fn a_circular_border_wraps_the_response_around() {
        let (len, sigma) = (40usize, 6.0f32);
        let g = Gaussian {
            amplitude: 1.0,
            sigma,
        };
        let f = LineFilter::new(g, false, len, Border::Circular);
        for at in [0, 3, 20, 39] {
            let y = impulse_response(&f, at);
            for (n, &v) in y.iter().enumerate() {
                // every image of the impulse on the ring contributes
                let expected: f64 = (-5..=5)
                    .map(|q| gaussian(n as f64 - at as f64 + (q * len as i64) as f64, 6.0))
                    .sum();
                assert!(
                    (f64::from(v) - expected).abs() < 5e-4,
                    "impulse at {at}, cell {n}: {v} vs {expected}"
                );
            }
        }
    }

    #[test]
    fn a_zero_border_loses_what_falls_off_the_edge() {
        let g = Gaussian {
            amplitude: 1.0,
            sigma: 4.0,
        };
        let f = LineFilter::new(g, true, 30, Border::Zero);
        let y = impulse_response(&f, 0);
        let sum: f32 = y.iter().sum();
        // half the Gaussian and the centre cell stay on the line
        let kept = 0.5 + 0.5 / (4.0 * (2.0 * std::f32::consts::PI).sqrt());
        assert!((sum - kept).abs() < 2e-3, "{sum} vs {kept}");
    }

    #[test]
    fn transpose_swaps_rows_and_columns() {
        let (rows, cols) = (19, 37);
        let src: Vec<f32> = (0..rows * cols).map(|i| i as f32).collect();
        let mut t = vec![0.0; rows * cols];
        transpose(&src, rows, cols, &mut t);
        for r in 0..rows {
            for c in 0..cols {
                assert_eq!(t[c * rows + r], src[r * cols + c]);
            }
        }
    }
}
