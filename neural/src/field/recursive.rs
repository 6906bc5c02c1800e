//! Recursive (IIR) Gaussian convolution: along a line, a Gaussian is approximated by a causal
//! all-pole filter of six poles run forward, then the same filter run backward (the kernel is the
//! filter's impulse response correlated with itself, symmetric by construction). Realised as three
//! second-order sections each way, a cell costs 13 vector operations per Gaussian and axis,
//! whatever the width. In 2-D each Gaussian is a pass along x, then along y.
//!
//! The poles are fitted per width (see [`POLES`] and `neural/tools/fit_recursive_gaussian.py`):
//! within 2.6e-4 of the peak for widths of 5 to 100 cells, 3.4e-4 from 3 to 5 (measured in f32,
//! every 2%). Narrower and wider Gaussians go through their sampled taps instead (exact): below 3
//! cells the all-pole fit is poor, beyond 100 the f32 coefficients hold poles that close to 1
//! too coarsely (errors of 1e-3 at 240).
//!
//! The borders are exact for the fitted kernel: with a zero border the forward filter starts
//! from rest and the backward one from the forward filter's ringing beyond the edge (a fixed
//! linear map of its last state); with a circular border both start in the periodic steady
//! state (the state responses folded onto the ring, against the wrapped input).
//!
//! The passes run along lines side by side ("lanes"): element `(n, l)` of a pass is at
//! `n * lanes + l`, so one step of the recursion over 8 contiguous lanes is one vector
//! operation. A pass along x therefore works on the transposed field, a block of 16 rows at a
//! time (transposed into 16 lanes, filtered and transposed back while it sits in L1); the
//! passes along y run on the rows as they are.

use multiversion::multiversion;

use super::{Border, Taps};

/// Narrowest and widest Gaussian (sigma, cells) done by recursion.
const RECURSIVE_SIGMAS: (f32, f32) = (3.0, 100.0);

/// Grid of the pole table: sigma_k = 3 * 2^(k / 8).
const POLES_PER_OCTAVE: f64 = 8.0;

/// The fitted poles exp((-b_j ± i w_j) / sigma) as `[b_0, w_0, b_1, w_1, b_2, w_2]` per grid
/// width, interpolated linearly in log sigma between them (the last row serves all wider ones:
/// the fit has converged to its continuous limit there). Output of
/// `neural/tools/fit_recursive_gaussian.py`, which also checks the interpolation half-way between
/// grid points.
#[rustfmt::skip]
const POLES: [[f64; 6]; 41] = [
    [1.28213589636, 0.469063912374, 1.22599609551, 1.43970863477, 1.08557948215, 2.55042648566], // sigma 3.0
    [1.30271623762, 0.471726592039, 1.24540315265, 1.4488894438, 1.10418397779, 2.56624337755], // sigma 3.272
    [1.31670984618, 0.475011030919, 1.25966120152, 1.45837277426, 1.11821447647, 2.58243166871], // sigma 3.568
    [1.3350662258, 0.476841956361, 1.27743868767, 1.46394244338, 1.13456111794, 2.59181904752], // sigma 3.891
    [1.34651691001, 0.478509649805, 1.28798672504, 1.46930856147, 1.14312647884, 2.6020268811], // sigma 4.243
    [1.35656891658, 0.480157161353, 1.29775113361, 1.4742972697, 1.15198314758, 2.6104985684], // sigma 4.627
    [1.36380751557, 0.481710832901, 1.30474521932, 1.4790782171, 1.15866596176, 2.61896037896], // sigma 5.045
    [1.37249065356, 0.482767348863, 1.31322062918, 1.48220577157, 1.16621816038, 2.62425553828], // sigma 5.502
    [1.37861385136, 0.483723354693, 1.31903737531, 1.48515976281, 1.17141601017, 2.62949038469], // sigma 6.0
    [1.38339949556, 0.484545832888, 1.32357833196, 1.48769010805, 1.1752166235, 2.63410849537], // sigma 6.543
    [1.38812743519, 0.485237434811, 1.3281507684, 1.48976331003, 1.17938962586, 2.63774304902], // sigma 7.135
    [1.39177343064, 0.485816788579, 1.33163610165, 1.49154534007, 1.18240192091, 2.64083266098], // sigma 7.781
    [1.39497495754, 0.486309717581, 1.33470780427, 1.49305746494, 1.18518413546, 2.6434964835], // sigma 8.485
    [1.39771033695, 0.486717431719, 1.33733198961, 1.49430067066, 1.18750443992, 2.6456591281], // sigma 9.253
    [1.4000370267, 0.487059931715, 1.33956739726, 1.49534579166, 1.18948497439, 2.64747408639], // sigma 10.09
    [1.40193586838, 0.487352275055, 1.34138605615, 1.4962400331, 1.19108689544, 2.64904022794], // sigma 11.0
    [1.40355391189, 0.487598424199, 1.342938257, 1.49699254203, 1.19246388357, 2.65035413724], // sigma 12.0
    [1.40491594942, 0.487805106746, 1.34424406869, 1.49762418752, 1.19361756026, 2.6514565692], // sigma 13.09
    [1.40606082454, 0.487979303122, 1.34534150079, 1.49815661066, 1.19458721905, 2.65238656164], // sigma 14.27
    [1.4070247903, 0.488125891366, 1.3462654496, 1.49860462411, 1.19540334753, 2.65316895781], // sigma 15.56
    [1.40783592482, 0.488249269126, 1.34704285562, 1.49898168811, 1.19608989262, 2.6538274193], // sigma 16.97
    [1.40851838943, 0.488353085646, 1.34769688329, 1.49929897111, 1.19666734369, 2.65438150233], // sigma 18.51
    [1.40909253181, 0.488440448416, 1.3482470847, 1.49956595897, 1.19715307971, 2.65484771467], // sigma 20.18
    [1.40957551958, 0.488513948749, 1.3487099095, 1.49979057954, 1.19756161572, 2.65523994272], // sigma 22.01
    [1.40998179512, 0.488575779756, 1.34909920383, 1.49997953732, 1.19790519589, 2.65556990134], // sigma 24.0
    [1.41032353816, 0.488627790202, 1.34942664871, 1.50013848082, 1.19819415616, 2.65584745275], // sigma 26.17
    [1.41061098283, 0.488671536125, 1.34970205464, 1.50027217315, 1.19843717421, 2.65608091108], // sigma 28.54
    [1.41085272359, 0.488708342812, 1.34993368478, 1.50038464387, 1.19864156547, 2.65627728197], // sigma 31.12
    [1.41105605308, 0.488739291911, 1.35012849072, 1.50047922171, 1.19881343909, 2.65644243768], // sigma 33.94
    [1.41122703424, 0.488765327453, 1.3502923099, 1.50055878202, 1.19895797713, 2.65658135222], // sigma 37.01
    [1.41137086759, 0.488787212699, 1.35043010145, 1.50062566872, 1.19907953084, 2.65669816157], // sigma 40.36
    [1.41149179942, 0.488805627546, 1.35054596434, 1.5006819397, 1.19918174741, 2.65679641321], // sigma 44.02
    [1.41159350607, 0.488821114103, 1.35064340808, 1.50072926109, 1.19926771151, 2.65687903573], // sigma 48.0
    [1.41167904353, 0.488834133822, 1.35072535294, 1.50076905017, 1.19933999635, 2.6569485165], // sigma 52.34
    [1.41175096341, 0.488845086246, 1.3507942553, 1.50080252022, 1.19940078297, 2.65700695669], // sigma 57.08
    [1.41181144482, 0.488854295869, 1.35085219964, 1.50083066536, 1.19945189586, 2.65705609645], // sigma 62.25
    [1.41186232107, 0.488862039572, 1.35090093946, 1.50085432282, 1.19949488154, 2.65709741031], // sigma 67.88
    [1.41190507455, 0.488868556732, 1.35094190272, 1.5008742391, 1.19953102872, 2.65713217842], // sigma 74.03
    [1.41194106725, 0.488874020347, 1.35097636217, 1.5008909519, 1.1995614101, 2.65716139267], // sigma 80.73
    [1.41197125984, 0.488878639777, 1.35100530382, 1.50090505254, 1.19958694548, 2.65718599216], // sigma 88.03
    [1.41199673822, 0.488882507057, 1.35102971172, 1.50091687268, 1.19960847264, 2.65720662914], // sigma 96.0
];

/// The three sections' feedback, `s[n] = in[n] + a[0] s[n-1] + a[1] s[n-2]`, for width `sigma`
/// (within [`RECURSIVE_SIGMAS`]).
fn sections(sigma: f64) -> [[f32; 2]; 3] {
    let t = ((sigma / f64::from(RECURSIVE_SIGMAS.0)).log2() * POLES_PER_OCTAVE)
        .clamp(0.0, (POLES.len() - 1) as f64);
    let i = (t.floor() as usize).min(POLES.len() - 2);
    let f = t - i as f64;
    std::array::from_fn(|j| {
        let at = |k: usize| (1.0 - f) * POLES[i][k] + f * POLES[i + 1][k];
        let (b, w) = (at(2 * j), at(2 * j + 1));
        let r = (-b / sigma).exp();
        [(2.0 * r * (w / sigma).cos()) as f32, (-r * r) as f32]
    })
}

/// Runs the three sections (f64, from the f32 coefficients actually used) over `input`, from the
/// states `state` (`[s_j[n-1], s_j[n-2]]` per section), giving every section's output.
fn run_sections(
    a: &[[f32; 2]; 3],
    state: &mut [[f64; 2]; 3],
    input: impl Iterator<Item = f64>,
) -> Vec<[f64; 3]> {
    input
        .map(|x| {
            let mut v = x;
            let mut out = [0.0; 3];
            for (j, s) in state.iter_mut().enumerate() {
                v += f64::from(a[j][0]) * s[0] + f64::from(a[j][1]) * s[1];
                *s = [v, s[0]];
                out[j] = v;
            }
            out
        })
        .collect()
}

/// `h[..]` wrapped onto a ring of `len` cells, without the tail below f32 resolution.
fn fold(h: impl Iterator<Item = f64>, len: usize) -> Vec<f32> {
    let mut ring = vec![0.0f64; len];
    for (k, v) in h.enumerate() {
        ring[k % len] += v;
    }
    let peak = ring.iter().fold(0.0f64, |m, v| m.max(v.abs()));
    let keep = ring
        .iter()
        .rposition(|v| v.abs() > peak * 1e-7)
        .map_or(0, |i| i + 1);
    ring[..keep].iter().map(|&v| v as f32).collect()
}

/// A Gaussian by the all-pole cascade.
#[derive(Debug, Clone)]
struct Cascade {
    a: [[f32; 2]; 3],
    /// The output scale: the kernel sums to 1, or peaks at 1.
    gain: f32,
    /// Zero border: the backward sections' start `[t_j[len], t_j[len+1]]` (rows) from the
    /// forward sections' last state `[s_j[len-1], s_j[len-2]]` (columns).
    tail: [[f32; 6]; 6],
    /// Circular border: the weights of the cell `k` steps before (forward) or after (backward)
    /// a line's end in the sections' start states `[s_0[-1], s_0[-2], s_1[-1], ..]`: each
    /// section's response to an impulse folded onto the ring, at `k` and `k - 1`.
    periodic: Option<Vec<[f32; 6]>>,
}

impl Cascade {
    fn new(sigma: f32, normalized: bool, len: usize, border: Border) -> Self {
        let sigma = f64::from(sigma);
        let a = sections(sigma);
        // the slowest pole decays as e^(-1.18 k / sigma): 30 sigma is far below f32
        let reach = (30.0 * sigma).ceil() as usize + 32;
        let impulse = |k: usize| if k == 0 { 1.0 } else { 0.0 };
        let h = run_sections(&a, &mut [[0.0; 2]; 3], (0..reach).map(impulse));
        let (sum, energy) = h
            .iter()
            .fold((0.0, 0.0), |(s, e), v| (s + v[2], e + v[2] * v[2]));
        // the kernel h * reversed(h) sums to (sum h)^2 and peaks at sum h^2
        let gain = if normalized {
            1.0 / (sum * sum)
        } else {
            1.0 / energy
        } as f32;
        let mut tail = [[0.0f32; 6]; 6];
        for col in 0..6 {
            let mut state = [[0.0; 2]; 3];
            state[col / 2][col % 2] = 1.0;
            // the forward filter ringing on past the edge, then the backward one over that
            // ringing from far out (at rest) back to the edge
            let ringing: Vec<f64> = run_sections(&a, &mut state, (0..reach).map(|_| 0.0))
                .iter()
                .map(|v| v[2])
                .collect();
            let back = run_sections(&a, &mut [[0.0; 2]; 3], ringing.iter().rev().copied());
            let (at_len, after) = (back[reach - 1], back[reach - 2]);
            for j in 0..3 {
                tail[2 * j][col] = at_len[j] as f32;
                tail[2 * j + 1][col] = after[j] as f32;
            }
        }
        let periodic = (border == Border::Circular).then(|| {
            let rings: [Vec<f32>; 3] = std::array::from_fn(|j| fold(h.iter().map(|v| v[j]), len));
            let reach = rings.iter().map(Vec::len).max().unwrap_or(0);
            let at = |j: usize, k: usize| rings[j].get(k).copied().unwrap_or(0.0);
            (0..(reach + 1).min(len))
                .map(|k| {
                    let before = (k + len - 1) % len;
                    std::array::from_fn(|q| at(q / 2, if q % 2 == 0 { k } else { before }))
                })
                .collect()
        });
        Self {
            a,
            gain,
            tail,
            periodic,
        }
    }
}

/// One Gaussian along lines of one length.
#[derive(Debug, Clone)]
pub(super) struct LineFilter {
    len: usize,
    kind: Kind,
}

#[derive(Debug, Clone)]
enum Kind {
    Recursive(Box<Cascade>),
    /// Outside [`RECURSIVE_SIGMAS`]: the sampled taps, folded onto the line (circular) or cut
    /// at it (zero), `taps[k]` weighing the cell `k - radius` away.
    Taps {
        taps: Vec<f32>,
        radius: usize,
        circular: bool,
    },
}

impl LineFilter {
    /// The filter of the Gaussian `t` (normalised to sum 1, or peak 1 per axis, as its taps)
    /// along lines of `len` cells.
    pub(super) fn new(t: &Taps, normalized: bool, len: usize, border: Border) -> Self {
        let kind = if by_recursion(t.sigma) {
            Kind::Recursive(Box::new(Cascade::new(t.sigma, normalized, len, border)))
        } else if border == Border::Circular {
            // every image of the kernel on the ring: at most `len` taps per cell
            let radius = (len - 1) / 2;
            let mut taps = vec![0.0f32; len];
            for (k, &w) in t.taps.iter().enumerate() {
                let d = k as isize - t.radius as isize + radius as isize;
                taps[d.rem_euclid(len as isize) as usize] += w;
            }
            Kind::Taps {
                taps,
                radius,
                circular: true,
            }
        } else {
            // nothing beyond `len - 1` cells away lands on the line
            let radius = t.radius.min(len - 1);
            Kind::Taps {
                taps: t.taps[t.radius - radius..=t.radius + radius].to_vec(),
                radius,
                circular: false,
            }
        };
        Self { len, kind }
    }

    /// What [`Output::Unscaled`] leaves out.
    pub(super) fn scale(&self) -> f32 {
        match &self.kind {
            Kind::Recursive(c) => c.gain,
            Kind::Taps { .. } => 1.0,
        }
    }
}

/// Whether a Gaussian of width `sigma` is done by recursion (else by its taps).
fn by_recursion(sigma: f32) -> bool {
    (RECURSIVE_SIGMAS.0..=RECURSIVE_SIGMAS.1).contains(&sigma)
}

/// Vector operations per cell of one pass of the Gaussian `t` along `len`-cell lines (for
/// choosing a method): a recursion's 13, and on a circular border up to 12 more for the
/// periodic starts (six multiply-adds per cell of the ring, each way); or one per tap.
pub(super) fn ops_per_cell(t: &Taps, len: usize, border: Border) -> usize {
    if by_recursion(t.sigma) {
        match border {
            Border::Zero => 13,
            Border::Circular => 25,
        }
    } else {
        t.taps.len().min(len)
    }
}

/// Working memory of the passes, sized for the largest line set of a field.
#[derive(Debug, Clone)]
pub(super) struct PassBuffers {
    /// The forward filter's output.
    forward: Vec<f32>,
}

impl PassBuffers {
    pub(super) fn new(len: usize, lanes: usize) -> Self {
        Self {
            forward: vec![0.0; len * lanes],
        }
    }
}

/// What a pass does with the filtered lines `g * src`.
#[derive(Debug, Clone, Copy)]
pub(super) enum Output {
    /// `dst = w (g * src)`.
    Set(f32),
    /// `dst += w (g * src)`.
    Add(f32),
    /// `dst = (g * src) / f.scale()`: saves a multiply when another pass scales anyway.
    Unscaled,
}

/// The filtered lines `g * src` along `f.len`-cell lines in `lanes` lanes (`(n, l)` at
/// `n * lanes + l`; `lanes` is 1 or a multiple of 8) into `dst`, as `output` says: its lines
/// are `dst_stride` cells apart and hold the first `lanes.min(dst_stride)` lanes (so the last
/// pass can write a field whose width is no multiple of 8 in place).
///
/// The lanes go through in blocks of 16 or 8 with the recursions' states in registers (16 lanes
/// keep two independent recursions in flight: one alone waits on each multiply-add's latency);
/// the code is a macro so that every multiply-add sits in this function, compiled per target (a
/// fused multiply-add only where the CPU has one: elsewhere `mul_add` would be a slow library
/// call).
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
    dst_stride: usize,
    output: Output,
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
    let valid = lanes.min(dst_stride);
    let src = &src[..cells];
    let dst = &mut dst[..(len - 1) * dst_stride + valid];
    let c = match &f.kind {
        Kind::Recursive(c) => c,
        Kind::Taps {
            taps,
            radius,
            circular,
        } => {
            let (weight, accumulate) = match output {
                Output::Set(w) => (w, false),
                Output::Add(w) => (w, true),
                Output::Unscaled => (1.0, false),
            };
            let line = |n: usize| n * lanes..n * lanes + valid;
            for n in 0..len {
                let out = &mut dst[n * dst_stride..][..valid];
                if !accumulate {
                    out.fill(0.0);
                }
                for (k, &w) in taps.iter().enumerate() {
                    let at = n as isize + k as isize - *radius as isize;
                    let at = if *circular {
                        at.rem_euclid(len as isize) as usize
                    } else if (0..len as isize).contains(&at) {
                        at as usize
                    } else {
                        continue;
                    };
                    let (w, x) = (weight * w, &src[line(at)]);
                    for (o, &x) in out.iter_mut().zip(x) {
                        *o = mad!(w, x, *o);
                    }
                }
            }
            return;
        }
    };
    let forward = &mut bufs.forward[..cells];
    let [[a01, a02], [a11, a12], [a21, a22]] = c.a;
    let (gain, accumulate, unscaled) = match output {
        Output::Set(w) => (w * c.gain, false, false),
        Output::Add(w) => (w * c.gain, true, false),
        Output::Unscaled => (1.0, false, true),
    };

    macro_rules! block {
        ($w:expr, $o:expr) => {{
            const W: usize = $w;
            let o = $o;
            let at = |v: &[f32], k: usize| -> [f32; W] {
                v[k * lanes + o..][..W].try_into().expect("W lanes")
            };
            // the sections' states at two steps, in the periodic steady state: the folded
            // responses against `$v` at the cells `$a(k)`, one load per cell for all six
            macro_rules! periodic {
                ($weights:expr, $v:expr, $a:expr) => {{
                    let mut s = [[0.0f32; W]; 6];
                    for (k, w) in $weights.iter().enumerate() {
                        let x = at($v, $a(k));
                        for (s, &w) in s.iter_mut().zip(w) {
                            for l in 0..W {
                                s[l] = mad!(w, x[l], s[l]);
                            }
                        }
                    }
                    [[s[0], s[1]], [s[2], s[3]], [s[4], s[5]]]
                }};
            }
            // states [n-1], [n-2] of the three sections
            let s = match &c.periodic {
                Some(weights) => periodic!(weights, src, |k| len - 1 - k),
                None => [[[0.0f32; W]; 2]; 3],
            };
            let [[mut p1, mut p2], [mut q1, mut q2], [mut r1, mut r2]] = s;
            // one step of the three sections on `$x`, the last section's output
            macro_rules! sections {
                ($x:expr) => {{
                    let x = $x;
                    let (mut p, mut q, mut r) = ([0.0f32; W], [0.0f32; W], [0.0f32; W]);
                    for l in 0..W {
                        // the term that waits on the previous step goes last
                        p[l] = mad!(a01, p1[l], mad!(a02, p2[l], x[l]));
                        q[l] = mad!(a11, q1[l], mad!(a12, q2[l], p[l]));
                        r[l] = mad!(a21, r1[l], mad!(a22, r2[l], q[l]));
                    }
                    (p2, p1, q2, q1, r2, r1) = (p1, p, q1, q, r1, r);
                    r
                }};
            }
            for n in 0..len {
                let r = sections!(at(src, n));
                forward[n * lanes + o..][..W].copy_from_slice(&r);
            }
            // the backward start: states [n+1], [n+2]
            let mut t = [[[0.0f32; W]; 2]; 3];
            if let Some(weights) = &c.periodic {
                t = periodic!(weights, forward, |k| k);
            } else {
                let last = [p1, p2, q1, q2, r1, r2];
                for (row, m) in c.tail.iter().enumerate() {
                    let v = &mut t[row / 2][row % 2];
                    for (&m, x) in m.iter().zip(&last) {
                        for l in 0..W {
                            v[l] = mad!(m, x[l], v[l]);
                        }
                    }
                }
            }
            [[p1, p2], [q1, q2], [r1, r2]] = t;
            // the output lanes of this block: all W, or the last few of a line that
            // ends inside the block
            macro_rules! store {
                ($out:expr, $r:expr) => {{
                    let (out, r) = ($out, $r);
                    if accumulate {
                        for (o, &r) in out.iter_mut().zip(r) {
                            *o = mad!(gain, r, *o);
                        }
                    } else if unscaled {
                        out.copy_from_slice(r);
                    } else {
                        for (o, &r) in out.iter_mut().zip(r) {
                            *o = gain * r;
                        }
                    }
                }};
            }
            let k = W.min(valid - o);
            if k == W {
                for n in (0..len).rev() {
                    let r = sections!(at(forward, n));
                    let out: &mut [f32; W] = (&mut dst[n * dst_stride + o..][..W])
                        .try_into()
                        .expect("W lanes");
                    store!(out, &r);
                }
            } else {
                for n in (0..len).rev() {
                    let r = sections!(at(forward, n));
                    store!(&mut dst[n * dst_stride + o..][..k], &r[..k]);
                }
            }
        }};
    }
    if lanes.is_multiple_of(8) {
        let mut o = 0;
        while o + 16 <= valid {
            block!(16, o);
            o += 16;
        }
        while o < valid {
            block!(8, o);
            o += 8;
        }
    } else {
        for o in 0..valid {
            block!(1, o);
        }
    }
}

/// The 8 x 8 transpose of the tile whose row `i` is `$row(i)` (a `&[f32; 8]`-like slice), as
/// eight columns; to be used inside a multiversioned function. With AVX, rows i and i + 4 are
/// paired by halves as they load (inserts, not cross-lane shuffles), then come two in-lane 4 x 4
/// transposes (LLVM picks the shuffles: 16 for 64 values instead of 24); elsewhere element by
/// element. A macro, not a closure: a closure would not inherit the clone's target features,
/// and each intrinsic would become a call.
macro_rules! tile8 {
    ($row:expr) => {
        multiversion::target::match_target! {
            "x86_64+avx" => {
            use std::arch::x86_64::{
                __m128, __m256, _mm256_blend_ps, _mm256_castps128_ps256, _mm256_insertf128_ps,
                _mm256_shuffle_ps, _mm256_unpackhi_ps, _mm256_unpacklo_ps,
            };
            macro_rules! half {
                ($i:expr, $h:expr) => {{
                    let q: [f32; 4] = ($row)($i)[4 * $h..4 * $h + 4].try_into().expect("a half");
                    bytemuck::cast::<[f32; 4], __m128>(q)
                }};
            }
            macro_rules! pair {
                ($i:expr, $h:expr) => {
                    _mm256_insertf128_ps::<1>(
                        _mm256_castps128_ps256(half!($i, $h)),
                        half!($i + 4, $h),
                    )
                };
            }
            // four rows (each the half of rows i and i + 4) to four columns
            macro_rules! four {
                ($h:expr) => {{
                    let (a, b, c, d) = (pair!(0, $h), pair!(1, $h), pair!(2, $h), pair!(3, $h));
                    let (t0, t1) = (_mm256_unpacklo_ps(a, b), _mm256_unpackhi_ps(a, b));
                    let (t2, t3) = (_mm256_unpacklo_ps(c, d), _mm256_unpackhi_ps(c, d));
                    let v = _mm256_shuffle_ps::<0x4E>(t0, t2);
                    let w = _mm256_shuffle_ps::<0x4E>(t1, t3);
                    [
                        _mm256_blend_ps::<0xCC>(t0, v),
                        _mm256_blend_ps::<0xCC>(v, t2),
                        _mm256_blend_ps::<0xCC>(t1, w),
                        _mm256_blend_ps::<0xCC>(w, t3),
                    ]
                }};
            }
            // SAFETY: this arm is compiled only into the clone that multiversion dispatches to
            // after detecting AVX at run time; the intrinsics touch registers only.
            let c: [__m256; 8] = unsafe {
                let (lo, hi) = (four!(0), four!(1));
                [lo[0], lo[1], lo[2], lo[3], hi[0], hi[1], hi[2], hi[3]]
            };
            c.map(bytemuck::cast::<__m256, [f32; 8]>)
            }
            _ => std::array::from_fn::<[f32; 8], 8, _>(|j| std::array::from_fn(|i| ($row)(i)[j])),
        }
    };
}

/// Tile edge of the transposes.
const T: usize = 8;

/// A tile of `rows` rows by `w` columns from `(r0, c0)` of `src`, padded with zeros (inlined,
/// and copied cell by cell: a short copy of run-time length would be a library call).
#[inline(always)]
fn edge_tile(
    src: &[f32],
    stride: usize,
    (r0, c0): (usize, usize),
    (rows, w): (usize, usize),
) -> [[f32; T]; T] {
    let mut pad = [[0.0f32; T]; T];
    for (i, p) in pad.iter_mut().enumerate().take(rows) {
        for (p, &x) in p.iter_mut().zip(&src[(r0 + i) * stride + c0..][..w]) {
            *p = x;
        }
    }
    pad
}

/// Into lines of `DST` cells (a compile-time stride: a tile's eight stores then sit at fixed
/// offsets from one index, one bounds check): `dst[c * DST + r] = src[r * src_stride + c]` for
/// a `rows` x `cols` block, `rows <= DST`, `dst` holding `padded(cols)` lines; its cells beyond
/// the block (to `padded(rows)`) are written 0. The rows of a strip share one length, so their loads need one
/// bounds check per tile too.
#[multiversion(targets("x86_64+avx2+fma", "x86_64+avx", "aarch64+neon"))]
pub(super) fn transpose_in<const DST: usize>(
    src: &[f32],
    src_stride: usize,
    rows: usize,
    cols: usize,
    dst: &mut [f32],
) {
    macro_rules! store {
        ($t:expr, $r0:expr, $c0:expr) => {{
            let out = &mut dst[$c0 * DST + $r0..][..(T - 1) * DST + T];
            for (j, col) in $t.iter().enumerate() {
                out[j * DST..][..T].copy_from_slice(col);
            }
        }};
    }
    for r0 in (0..rows).step_by(T) {
        let n = T.min(rows - r0);
        let mut c0 = 0;
        if n == T {
            let strip: [&[f32]; T] = std::array::from_fn(|i| &src[(r0 + i) * src_stride..][..cols]);
            while c0 + T <= cols {
                let t = tile8!(|i: usize| &strip[i][c0..c0 + T]);
                store!(t, r0, c0);
                c0 += T;
            }
        }
        while c0 < cols {
            let pad = edge_tile(src, src_stride, (r0, c0), (n, T.min(cols - c0)));
            let t = tile8!(|i: usize| &pad[i]);
            store!(t, r0, c0);
            c0 += T;
        }
    }
}

/// From lines of `SRC` cells (compile-time, as [`transpose_in`]'s `DST`):
/// `dst[c * dst_stride + r] = src[r * SRC + c]` for a `rows` x `cols` block, `cols` a multiple
/// of 8 and at most `SRC`, `dst` holding `cols` whole lines of `dst_stride >= padded(rows)`
/// cells; its cells beyond the block (to `padded(rows)`) are written 0. The eight output lines
/// of a tile column are taken once and share one length.
#[multiversion(targets("x86_64+avx2+fma", "x86_64+avx", "aarch64+neon"))]
pub(super) fn transpose_out<const SRC: usize>(
    src: &[f32],
    rows: usize,
    cols: usize,
    dst: &mut [f32],
    dst_stride: usize,
) {
    assert!(
        cols.is_multiple_of(T) && cols <= SRC,
        "transpose_out: whole vectors of lanes"
    );
    let rp = padded(rows);
    for (c0, lines) in (0..cols)
        .step_by(T)
        .zip(dst.chunks_exact_mut(T * dst_stride))
    {
        let mut lines = lines.chunks_exact_mut(dst_stride).map(|l| &mut l[..rp]);
        let mut lines: [&mut [f32]; T] =
            std::array::from_fn(|_| lines.next().expect("eight lines"));
        macro_rules! store {
            ($t:expr, $r0:expr) => {{
                for (line, col) in lines.iter_mut().zip(&$t) {
                    line[$r0..$r0 + T].copy_from_slice(col);
                }
            }};
        }
        let mut r0 = 0;
        while r0 + T <= rows {
            let tile = &src[r0 * SRC + c0..][..(T - 1) * SRC + T];
            let t = tile8!(|i: usize| &tile[i * SRC..][..T]);
            store!(t, r0);
            r0 += T;
        }
        if r0 < rows {
            let pad = edge_tile(src, SRC, (r0, c0), (rows - r0, T));
            let t = tile8!(|i: usize| &pad[i]);
            store!(t, r0);
        }
    }
}

/// `n` rounded up to whole 8-lane vectors.
fn padded(n: usize) -> usize {
    n.div_ceil(8) * 8
}

/// Rows per block of the x pass: a block's transposes and filter run in L1.
const BLOCK: usize = 16;

/// The recursive convolution of one field shape.
#[derive(Debug, Clone)]
pub(super) struct RecursiveConv {
    rows: usize,
    cols: usize,
    /// Per Gaussian: signed weight, filter along x (rows of `cols` cells), along y.
    components: Vec<(f32, LineFilter, Option<LineFilter>)>,
    /// A block of rows transposed (`padded(cols)` lines of `BLOCK` lanes), and its x pass.
    block: Vec<f32>,
    block_pass: Vec<f32>,
    /// Per Gaussian its x pass back in rows (`padded(rows)` lines of `padded(cols)` lanes; lanes
    /// beyond the field stay 0). The y passes write their sum straight into the output.
    passes: Vec<Vec<f32>>,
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
        let (block_len, pass_len) = if two_d {
            (padded(cols) * BLOCK, padded(rows) * padded(cols))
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
                        LineFilter::new(t, normalized, cols, border),
                        two_d.then(|| LineFilter::new(t, normalized, rows, border)),
                    )
                })
                .collect(),
            block: vec![0.0; block_len],
            block_pass: vec![0.0; block_len],
            passes: vec![vec![0.0; pass_len]; components.len()],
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
                let output = if i > 0 {
                    Output::Add(*w)
                } else {
                    Output::Set(*w)
                };
                filter_lines(fx, input, 1, &mut self.bufs, out, 1, output);
            }
            return;
        }
        let cp = padded(cols);
        // x runs along rows: per block of rows, the pass on its transpose (lines of `cols`
        // cells, the block's rows as lanes), then back into rows
        for r0 in (0..rows).step_by(BLOCK) {
            let n = BLOCK.min(rows - r0);
            let lanes = padded(n);
            let rows_in = &input[r0 * cols..];
            if lanes == BLOCK {
                transpose_in::<BLOCK>(rows_in, cols, n, cols, &mut self.block);
            } else {
                transpose_in::<T>(rows_in, cols, n, cols, &mut self.block);
            }
            for ((_, fx, _), pass) in self.components.iter().zip(&mut self.passes) {
                filter_lines(
                    fx,
                    &self.block,
                    lanes,
                    &mut self.bufs,
                    &mut self.block_pass,
                    lanes,
                    Output::Unscaled,
                );
                let rows_out = &mut pass[r0 * cp..];
                if lanes == BLOCK {
                    transpose_out::<BLOCK>(&self.block_pass, cols, lanes, rows_out, cp);
                } else {
                    transpose_out::<T>(&self.block_pass, cols, lanes, rows_out, cp);
                }
            }
        }
        for (i, ((w, fx, fy), pass)) in self.components.iter().zip(&self.passes).enumerate() {
            let fy = fy.as_ref().expect("2-D fields have a y filter");
            // the x pass's scale goes with the weight
            let w = *w * fx.scale();
            let output = if i > 0 {
                Output::Add(w)
            } else {
                Output::Set(w)
            };
            filter_lines(fy, pass, cp, &mut self.bufs, out, cols, output);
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
        filter_lines(f, &x, 1, &mut bufs, &mut y, 1, Output::Set(1.0));
        y
    }

    fn gaussian(d: f64, sigma: f64) -> f64 {
        (-d * d / (2.0 * sigma * sigma)).exp()
    }

    /// The filter of a Gaussian of width `sigma`, peak 1 or sum 1.
    fn filter(sigma: f32, normalized: bool, len: usize, border: Border) -> LineFilter {
        let k = super::super::KernelParams {
            normalized,
            ..Default::default()
        };
        let g = super::super::Gaussian {
            amplitude: 1.0,
            sigma,
        };
        let t = super::super::taps(g, 1.0, &k).expect("a Gaussian");
        LineFilter::new(&t, normalized, len, border)
    }

    /// Worst difference between the response to a centred impulse and the sampled Gaussian
    /// (peak 1), and the sum of the normalised response.
    fn errors(sigma: f32) -> (f64, f32) {
        let len = (12.0 * sigma) as usize + 20;
        let at = len / 2;
        let y = impulse_response(&filter(sigma, false, len, Border::Zero), at);
        let worst = y
            .iter()
            .enumerate()
            .map(|(n, &v)| (f64::from(v) - gaussian(n as f64 - at as f64, sigma.into())).abs())
            .fold(0.0, f64::max);
        let y = impulse_response(&filter(sigma, true, len, Border::Zero), at);
        (worst, y.iter().sum())
    }

    #[test]
    fn the_recursion_follows_the_sampled_gaussian_at_every_width() {
        // every 2% from 3 to 100 cells: grid points of the fit and the widths between them
        let mut sigma = 3.0f32;
        while sigma <= 100.0 {
            let (worst, sum) = errors(sigma);
            // the fit's 1.4e-4 (2.4e-4 at 3 cells), the interpolation's and f32's rounding
            assert!(
                worst < 4e-4,
                "sigma {sigma}: worst error {worst} of the peak"
            );
            // f32 rounding over the recursion grows with the width: 1e-4 at sigma 100
            // f32 rounding over the recursion, and the kernel's tails beyond the line
            assert!((sum - 1.0).abs() < 3e-4, "sigma {sigma}: sum {sum}");
            sigma *= 1.02;
        }
    }

    #[test]
    fn narrow_and_very_wide_gaussians_use_their_exact_taps() {
        for sigma in [0.5f32, 1.0, 2.9, 101.0, 300.0] {
            assert!(matches!(
                filter(sigma, true, 50, Border::Zero).kind,
                Kind::Taps { .. }
            ));
            let (worst, sum) = errors(sigma);
            // the taps are the sampled Gaussian, cut at 5 sigma (e^-12.5 = 3.7e-6)
            assert!(worst < 5e-6, "sigma {sigma}: worst error {worst}");
            assert!((sum - 1.0).abs() < 1e-5, "sigma {sigma}: sum {sum}");
        }
    }

    #[test]
    fn a_circular_border_wraps_the_response_around() {
        let (len, sigma) = (40usize, 6.0f32);
        let f = filter(sigma, false, len, Border::Circular);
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
        let f = filter(4.0, true, 30, Border::Zero);
        let y = impulse_response(&f, 0);
        let sum: f32 = y.iter().sum();
        // half the Gaussian and the centre cell stay on the line
        let kept = 0.5 + 0.5 / (4.0 * (2.0 * std::f32::consts::PI).sqrt());
        assert!((sum - kept).abs() < 2e-3, "{sum} vs {kept}");
    }

    #[test]
    fn transposes_swap_rows_and_columns_and_pad_with_zeros() {
        let (rows, cols) = (19, 37);
        let src: Vec<f32> = (0..rows * cols).map(|i| i as f32).collect();
        // in: 37 lines of 24 cells, the last 5 cells of each and the last 3 lines padding
        const RP: usize = 24;
        let cp = padded(cols);
        let mut t = vec![f32::NAN; RP * cp];
        transpose_in::<RP>(&src, cols, rows, cols, &mut t);
        for c in 0..cp {
            for r in 0..RP {
                let expected = if r < rows && c < cols {
                    src[r * cols + c]
                } else {
                    0.0
                };
                assert_eq!(t[c * RP + r], expected, "in: row {r}, column {c}");
            }
        }
        // and back out, from lines of 24 lanes into 24 lines of 48 cells: the first 40 hold
        // the 37 columns and zeros
        let mut back = vec![f32::NAN; RP * 48];
        transpose_out::<RP>(&t, cols, RP, &mut back, 48);
        for r in 0..RP {
            for c in 0..48 {
                let cell = back[r * 48 + c];
                if c < cp {
                    let expected = if r < rows && c < cols {
                        src[r * cols + c]
                    } else {
                        0.0
                    };
                    assert_eq!(cell, expected, "out: row {r}, column {c}");
                } else {
                    assert!(
                        cell.is_nan(),
                        "out: row {r}, column {c} is beyond the block"
                    );
                }
            }
        }
    }
}
