//! Recursive (IIR) Gaussian convolution, after Deriche (1993): along a line, a Gaussian is the sum
//! of a causal and an anticausal recursive filter (here each two second-order sections), so each
//! cell costs the same few multiply-adds whatever the width. In 2-D each Gaussian is a pass
//! along x, then along y.
//!
//! It is an approximation: the Gaussian is replaced by two damped cosines, fitted here to within
//! 1.7e-4 of its peak (see [`FIT`]). Everything else is exact: a zero border starts both filters
//! from rest, a circular border starts them from the periodic steady state.
//!
//! The passes run along lines side by side ("lanes"): element `(n, l)` of a pass is at
//! `n * lanes + l`, so one step of the recursion over 8 contiguous lanes is one vector
//! operation. A pass along x therefore works on the transposed field.

use multiversion::multiversion;

use super::{Border, Taps};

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
    /// Causal: y[n] = b0 x[n] + b1 x[n-1] + m1 y[n-1] + m2 y[n-2].
    b: [f32; 2],
    /// Anticausal: y[n] = g1 x[n+1] + g2 x[n+2] + m1 y[n+1] + m2 y[n+2].
    g: [f32; 2],
    /// The feedback, m = -e for the denominator 1 + e1 z^-1 + e2 z^-2.
    m: [f32; 2],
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
    /// The filter of a Gaussian of width `sigma` (normalised to sum 1, or peak 1) along lines
    /// of `len` cells.
    pub(super) fn new(sigma: f32, normalized: bool, len: usize, border: Border) -> Self {
        let sigma = f64::from(sigma);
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
                m: [-e1 as f32, -e2 as f32],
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
    /// The recursions' initial states, causal then anticausal: per section two rows.
    state: Vec<f32>,
}

impl PassBuffers {
    pub(super) fn new(len: usize, lanes: usize) -> Self {
        Self {
            causal: vec![0.0; len * lanes],
            state: vec![0.0; 8 * lanes],
        }
    }
}

/// `dst (+)= weight * (g * src)` along `f.len`-cell lines in `lanes` lanes (`(n, l)` at
/// `n * lanes + l`; `lanes` is 1 or a multiple of 8); `accumulate` adds to `dst` instead of
/// overwriting it.
///
/// The lanes go through in blocks of 8 (one AVX register) with the recursions' states in
/// registers; the code is a macro so that every multiply-add sits in this function, compiled
/// per target (a fused multiply-add only where the CPU has one: elsewhere `mul_add` would be a
/// slow library call).
#[multiversion(targets(
    "x86_64+avx512f+avx512vl+fma",
    "x86_64+avx2+fma",
    "x86_64+avx",
    "aarch64+neon"
))]
pub(super) fn filter_lines(
    f: &LineFilter,
    src: &[f32],
    lanes: usize,
    bufs: &mut PassBuffers,
    dst: &mut [f32],
    weight: f32,
    accumulate: bool,
) {
    const FMA: bool = multiversion::target::target_cfg_f!(target_feature = "fma");
    macro_rules! mad {
        ($a:expr, $x:expr, $acc:expr) => {
            if FMA {
                ($a).mul_add($x, $acc)
            } else {
                $a * $x + $acc
            }
        };
    }
    let len = f.len;
    let cells = len * lanes;
    let (src, dst) = (&src[..cells], &mut dst[..cells]);
    let (causal, state) = (&mut bufs.causal[..cells], &mut bufs.state[..8 * lanes]);
    let (causal_start, anticausal_start) = state.split_at_mut(4 * lanes);
    start(f, src, lanes, causal_start, false);
    start(f, src, lanes, anticausal_start, true);
    let [s0, s1] = &f.sections;
    let circular = s0.periodic.is_some();
    let ([b00, b01], [g00, g01], [m01, m02]) = (s0.b, s0.g, s0.m);
    let ([b10, b11], [g10, g11], [m11, m12]) = (s1.b, s1.g, s1.m);

    macro_rules! block {
        ($w:expr, $o:expr) => {{
            const W: usize = $w;
            let o = $o;
            let at = |v: &[f32], k: usize| -> [f32; W] {
                v[k * lanes + o..][..W].try_into().expect("W lanes")
            };
            let x_edge = |k: usize| {
                if circular { at(src, k % len) } else { [0.0; W] }
            };
            // states y[n-1], y[n-2] of sections 0 (p) and 1 (q): rows 2i+1 and 2i
            let (mut p1, mut p2) = (at(causal_start, 1), at(causal_start, 0));
            let (mut q1, mut q2) = (at(causal_start, 3), at(causal_start, 2));
            let mut x1 = x_edge(len - 1);
            for n in 0..len {
                let x0 = at(src, n);
                let (mut p, mut q, mut sum) = ([0.0f32; W], [0.0f32; W], [0.0f32; W]);
                for l in 0..W {
                    // the term that waits on the previous step goes last
                    p[l] = mad!(m01, p1[l], mad!(m02, p2[l], mad!(b01, x1[l], b00 * x0[l])));
                    q[l] = mad!(m11, q1[l], mad!(m12, q2[l], mad!(b11, x1[l], b10 * x0[l])));
                    sum[l] = p[l] + q[l];
                }
                (p2, p1, q2, q1, x1) = (p1, p, q1, q, x0);
                causal[n * lanes + o..][..W].copy_from_slice(&sum);
            }
            let (mut p1, mut p2) = (at(anticausal_start, 1), at(anticausal_start, 0));
            let (mut q1, mut q2) = (at(anticausal_start, 3), at(anticausal_start, 2));
            let (mut x1, mut x2) = (x_edge(len), x_edge(len + 1));
            for n in (0..len).rev() {
                let yc = at(causal, n);
                let (mut p, mut q, mut v) = ([0.0f32; W], [0.0f32; W], [0.0f32; W]);
                for l in 0..W {
                    p[l] = mad!(m01, p1[l], mad!(m02, p2[l], mad!(g01, x2[l], g00 * x1[l])));
                    q[l] = mad!(m11, q1[l], mad!(m12, q2[l], mad!(g11, x2[l], g10 * x1[l])));
                    v[l] = yc[l] + (p[l] + q[l]);
                }
                (p2, p1, q2, q1, x2, x1) = (p1, p, q1, q, x1, at(src, n));
                let out: &mut [f32; W] = (&mut dst[n * lanes + o..][..W])
                    .try_into()
                    .expect("W lanes");
                if accumulate {
                    for l in 0..W {
                        out[l] = mad!(weight, v[l], out[l]);
                    }
                } else {
                    for l in 0..W {
                        out[l] = weight * v[l];
                    }
                }
            }
        }};
    }
    if lanes.is_multiple_of(8) {
        for o in (0..lanes).step_by(8) {
            block!(8, o);
        }
    } else {
        for o in 0..lanes {
            block!(1, o);
        }
    }
}

/// The initial states: rest, or the periodic steady state y[-1], y[-2] (causal) and y[len],
/// y[len + 1] (anticausal), from the folded responses against the wrapped input.
#[multiversion(targets("x86_64+avx2+fma", "x86_64+avx", "aarch64+neon"))]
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

/// `dst[c * dst_stride + r] = src[r * src_stride + c]` for a `rows` x `cols` block, in 8 x 8
/// tiles read a row at a time and written a column at a time, so both stay in L1.
#[multiversion(targets("x86_64+avx2+fma", "x86_64+avx", "aarch64+neon"))]
pub(super) fn transpose(
    src: &[f32],
    src_stride: usize,
    rows: usize,
    cols: usize,
    dst: &mut [f32],
    dst_stride: usize,
) {
    const T: usize = 8;
    for r0 in (0..rows).step_by(T) {
        let r1 = (r0 + T).min(rows);
        for c0 in (0..cols).step_by(T) {
            let c1 = (c0 + T).min(cols);
            if r1 - r0 == T && c1 - c0 == T {
                let tile: [[f32; T]; T] = std::array::from_fn(|i| {
                    src[(r0 + i) * src_stride + c0..][..T]
                        .try_into()
                        .expect("a tile row")
                });
                // with AVX in registers: unpack, shuffle, swap halves (24 shuffles for 64
                // values); else element by element
                let transposed: [[f32; T]; T] = multiversion::target::match_target! {
                    "x86_64+avx" => {
                    use std::arch::x86_64::{
                        __m256, _mm256_permute2f128_ps, _mm256_shuffle_ps, _mm256_unpackhi_ps,
                        _mm256_unpacklo_ps,
                    };
                    let r: [__m256; 8] = tile.map(bytemuck::cast);
                    // SAFETY: this arm is compiled only into the clone that multiversion
                    // dispatches to after detecting AVX at run time; the intrinsics touch
                    // registers only.
                    let c = unsafe {
                        // pairs of rows interleaved, then pairs of pairs, then halves swapped
                        let t = [
                            _mm256_unpacklo_ps(r[0], r[1]),
                            _mm256_unpackhi_ps(r[0], r[1]),
                            _mm256_unpacklo_ps(r[2], r[3]),
                            _mm256_unpackhi_ps(r[2], r[3]),
                            _mm256_unpacklo_ps(r[4], r[5]),
                            _mm256_unpackhi_ps(r[4], r[5]),
                            _mm256_unpacklo_ps(r[6], r[7]),
                            _mm256_unpackhi_ps(r[6], r[7]),
                        ];
                        let u = [
                            _mm256_shuffle_ps::<0x44>(t[0], t[2]),
                            _mm256_shuffle_ps::<0xEE>(t[0], t[2]),
                            _mm256_shuffle_ps::<0x44>(t[1], t[3]),
                            _mm256_shuffle_ps::<0xEE>(t[1], t[3]),
                            _mm256_shuffle_ps::<0x44>(t[4], t[6]),
                            _mm256_shuffle_ps::<0xEE>(t[4], t[6]),
                            _mm256_shuffle_ps::<0x44>(t[5], t[7]),
                            _mm256_shuffle_ps::<0xEE>(t[5], t[7]),
                        ];
                        [
                            _mm256_permute2f128_ps::<0x20>(u[0], u[4]),
                            _mm256_permute2f128_ps::<0x20>(u[1], u[5]),
                            _mm256_permute2f128_ps::<0x20>(u[2], u[6]),
                            _mm256_permute2f128_ps::<0x20>(u[3], u[7]),
                            _mm256_permute2f128_ps::<0x31>(u[0], u[4]),
                            _mm256_permute2f128_ps::<0x31>(u[1], u[5]),
                            _mm256_permute2f128_ps::<0x31>(u[2], u[6]),
                            _mm256_permute2f128_ps::<0x31>(u[3], u[7]),
                        ]
                    };
                    c.map(bytemuck::cast)
                    }
                    _ => std::array::from_fn(|j| std::array::from_fn(|i| tile[i][j])),
                };
                for (j, col) in transposed.iter().enumerate() {
                    dst[(c0 + j) * dst_stride + r0..][..T].copy_from_slice(col);
                }
            } else {
                for r in r0..r1 {
                    for c in c0..c1 {
                        dst[c * dst_stride + r] = src[r * src_stride + c];
                    }
                }
            }
        }
    }
}

/// `n` rounded up to whole 8-lane vectors.
fn padded(n: usize) -> usize {
    n.div_ceil(8) * 8
}

/// The recursive convolution of one field shape.
#[derive(Debug, Clone)]
pub(super) struct RecursiveConv {
    rows: usize,
    cols: usize,
    /// Per Gaussian: signed weight, filter along x (rows of `cols` cells), along y.
    components: Vec<(f32, LineFilter, Option<LineFilter>)>,
    /// The field transposed (`padded(cols)` lines of `padded(rows)` lanes) and one Gaussian's
    /// x pass.
    transposed: Vec<f32>,
    pass_t: Vec<f32>,
    /// The x pass back in rows (`padded(rows)` lines of `padded(cols)` lanes), and the sum of
    /// the y passes. Lines and lanes beyond the field stay 0: the passes run over the field's
    /// lines only.
    pass: Vec<f32>,
    sum: Vec<f32>,
    bufs: PassBuffers,
}

impl RecursiveConv {
    pub(super) fn new(
        rows: usize,
        cols: usize,
        border: Border,
        normalized: bool,
        components: &[Taps],
    ) -> Self {
        let two_d = rows > 1;
        // both dimensions padded, so the transposes between passes are whole 8 x 8 tiles
        let (t_len, r_len) = if two_d {
            (padded(cols) * padded(rows), padded(rows) * padded(cols))
        } else {
            (0, 0)
        };
        let lanes = if two_d { padded(rows.max(cols)) } else { 1 };
        Self {
            rows,
            cols,
            components: components
                .iter()
                .map(|t| {
                    (
                        t.weight,
                        LineFilter::new(t.sigma, normalized, cols, border),
                        two_d.then(|| LineFilter::new(t.sigma, normalized, rows, border)),
                    )
                })
                .collect(),
            transposed: vec![0.0; t_len],
            pass_t: vec![0.0; t_len],
            pass: vec![0.0; r_len],
            sum: vec![0.0; r_len],
            bufs: PassBuffers::new(rows.max(cols), lanes),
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
        let (rp, cp) = (padded(rows), padded(cols));
        // x runs along rows: pass on the transpose (lines of `cols` cells, rows as lanes)
        transpose(input, cols, rows, cols, &mut self.transposed, rp);
        for (i, (w, fx, fy)) in self.components.iter().enumerate() {
            filter_lines(
                fx,
                &self.transposed,
                rp,
                &mut self.bufs,
                &mut self.pass_t,
                1.0,
                false,
            );
            transpose(&self.pass_t, rp, cp, rp, &mut self.pass, cp);
            let fy = fy.as_ref().expect("2-D fields have a y filter");
            filter_lines(fy, &self.pass, cp, &mut self.bufs, &mut self.sum, *w, i > 0);
        }
        for (o, s) in out.chunks_exact_mut(cols).zip(self.sum.chunks_exact(cp)) {
            o.copy_from_slice(&s[..cols]);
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
            // peak 1: compare with the Gaussian itself
            let y = impulse_response(&LineFilter::new(sigma, false, len, Border::Zero), at);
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
            let y = impulse_response(&LineFilter::new(sigma, true, len, Border::Zero), at);
            let sum: f32 = y.iter().sum();
            // f32 rounding over the recursion grows with the width: 1e-4 at sigma 100
            assert!((sum - 1.0).abs() < 3e-4, "sigma {sigma}: sum {sum}");
        }
    }

    #[test]
    fn a_circular_border_wraps_the_response_around() {
        let (len, sigma) = (40usize, 6.0f32);
        let f = LineFilter::new(sigma, false, len, Border::Circular);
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
        let f = LineFilter::new(4.0, true, 30, Border::Zero);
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
        transpose(&src, cols, rows, cols, &mut t, rows);
        for r in 0..rows {
            for c in 0..cols {
                assert_eq!(t[c * rows + r], src[r * cols + c]);
            }
        }
    }
}
