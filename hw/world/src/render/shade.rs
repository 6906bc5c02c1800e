//! The colour camera's image model: the light's colour from its colour temperature, the
//! camera's fixed white balance, sRGB encoding and seeded per-pixel sensor noise.
//!
//! **Light colour.** A light of colour temperature T is taken to be a black body: Planck's law
//! is integrated against the CIE 1931 2-degree colour-matching functions (in the analytic
//! multi-lobe form of Wyman, Sloan and Shirley, JCGT 2(2), 2013) over 380-780 nm in 5 nm steps,
//! giving its XYZ; the sRGB matrix (IEC 61966-2-1) turns that into linear RGB, scaled to
//! luminance 1. This is the Planckian locus computed rather than looked up; its chromaticities
//! agree with the published ones (2700 K: x 0.460 y 0.411; 5000 K: 0.345, 0.352; 6500 K: 0.313,
//! 0.324) to about 0.002 (see the tests).
//!
//! **White balance.** The camera's white balance is fixed at [`WHITE_BALANCE_K`]: each channel
//! is divided by that temperature's RGB, so a 5000 K light renders white, a 2700 K lamp orange
//! and 6500 K daylight bluish, as a camera with a fixed balance sees them.

use glam::Vec3;

/// The colour camera's fixed white balance, kelvin.
pub const WHITE_BALANCE_K: f32 = 5000.0;

/// Entries of the linear-to-sRGB table (u16, 32 KB): the nearest entry is within 0.11 of a
/// level even at the dark end, where the curve is steepest.
const SRGB_TABLE: usize = 16384;

/// Linear RGB (luminance 1) of a black body at `kelvin` (clamped to 1000-40000 K).
pub fn blackbody_rgb(kelvin: f32) -> Vec3 {
    let xyz = blackbody_xyz(kelvin);
    let rgb = xyz_to_linear_srgb(xyz);
    rgb / xyz.y
}

/// The CIE XYZ of a black body at `kelvin`, unnormalised.
pub fn blackbody_xyz(kelvin: f32) -> Vec3 {
    let t = f64::from(kelvin.clamp(1000.0, 40000.0));
    // second radiation constant h c / k, metre kelvin
    const C2: f64 = 1.438_776_877e-2;
    let mut xyz = [0.0f64; 3];
    let mut nm = 380.0f64;
    while nm <= 780.0 {
        let lambda = nm * 1e-9;
        let radiance = lambda.powi(-5) / ((C2 / (lambda * t)).exp() - 1.0);
        let cmf = colour_matching(nm);
        for k in 0..3 {
            xyz[k] += radiance * cmf[k];
        }
        nm += 5.0;
    }
    let peak = xyz[1].max(f64::MIN_POSITIVE);
    Vec3::new((xyz[0] / peak) as f32, 1.0, (xyz[2] / peak) as f32)
}

/// CIE 1931 x-bar, y-bar, z-bar at `nm`: Wyman, Sloan and Shirley's piecewise Gaussians
/// (weight, mean nm, sigma below the mean, sigma above).
fn colour_matching(nm: f64) -> [f64; 3] {
    let g = |mu: f64, below: f64, above: f64| {
        let s = if nm < mu { below } else { above };
        (-0.5 * ((nm - mu) / s).powi(2)).exp()
    };
    [
        1.056 * g(599.8, 37.9, 31.0) + 0.362 * g(442.0, 16.0, 26.7) - 0.065 * g(501.1, 20.4, 26.2),
        0.821 * g(568.8, 46.9, 40.5) + 0.286 * g(530.9, 16.3, 31.1),
        1.217 * g(437.0, 11.8, 36.0) + 0.681 * g(459.0, 26.0, 13.8),
    ]
}

/// CIE XYZ to linear sRGB (D65), IEC 61966-2-1.
fn xyz_to_linear_srgb(c: Vec3) -> Vec3 {
    Vec3::new(
        3.2406 * c.x - 1.5372 * c.y - 0.4986 * c.z,
        -0.9689 * c.x + 1.8758 * c.y + 0.0415 * c.z,
        0.0557 * c.x - 0.2040 * c.y + 1.0570 * c.z,
    )
}

/// What the camera multiplies a white surface's irradiance by under a light of `kelvin`: the
/// light's colour after the camera's fixed white balance (a 5000 K light gives 1, 1, 1).
pub fn light_colour(kelvin: f32) -> Vec3 {
    let wb = blackbody_rgb(WHITE_BALANCE_K);
    (blackbody_rgb(kelvin) / wb).max(Vec3::ZERO)
}

/// sRGB's transfer function: linear 0..1 to encoded 0..1.
pub fn srgb_encode(linear: f32) -> f32 {
    let l = linear.clamp(0.0, 1.0);
    if l <= 0.003_130_8 {
        12.92 * l
    } else {
        1.055 * l.powf(1.0 / 2.4) - 0.055
    }
}

/// The sRGB curve tabulated: linear 0..1 to encoded levels in 1/256 of a level (0..65280),
/// so a pixel's encoding, noise and rounding are integer work.
pub(crate) struct SrgbTable {
    levels: Box<[u16; SRGB_TABLE]>,
}

/// Fixed-point units per 8-bit level.
pub(crate) const LEVEL_ONE: i32 = 256;

impl SrgbTable {
    pub fn new() -> Self {
        let mut levels = Box::new([0u16; SRGB_TABLE]);
        for (i, l) in levels.iter_mut().enumerate() {
            let linear = i as f32 / (SRGB_TABLE - 1) as f32;
            *l = (255.0 * LEVEL_ONE as f32 * srgb_encode(linear)).round() as u16;
        }
        Self { levels }
    }

    /// Encoded level of a linear value (clamped to 0..1) in 1/256 of a level.
    #[cfg(test)]
    pub fn level(&self, linear: f32) -> i32 {
        self.at(Self::index(linear))
    }

    /// The table's entry for a linear value: held in the table (NaN and negatives give 0),
    /// branch-free so a loop of them vectorises.
    #[inline]
    pub fn index(linear: f32) -> i32 {
        // comparisons, not f32::max/min (whose NaN rules cost instructions): NaN fails the
        // first and becomes 0; adding 2^23 to a value in 0..2^23 leaves its nearest integer
        // in the mantissa's bits (a cast would saturate lane by lane, unvectorised)
        const MAGIC: f32 = 8_388_608.0;
        const TOP: f32 = (SRGB_TABLE - 1) as f32;
        let x = linear * TOP;
        let x = if x > 0.0 { x } else { 0.0 };
        let x = if x < TOP { x } else { TOP };
        ((x + MAGIC).to_bits() - MAGIC.to_bits()) as i32
    }

    /// The level at an index from [`Self::index`] (another index wraps into the table).
    #[inline]
    pub fn at(&self, index: i32) -> i32 {
        // the table's length is a power of two: the mask keeps any index in it (no bounds
        // check in the loop); indices from `index` are in it already
        i32::from(self.levels[index as usize & (SRGB_TABLE - 1)])
    }
}

/// Length of each of the two noise tables (a power of two, larger than the four planes of a
/// 640x480 frame: three colour channels and the depth, so no entry is used twice in a frame).
const NOISE_TABLE: usize = 1 << 21;

/// Sensor noise from two tables of independent uniform bytes, read from offsets seeded by
/// (seed, frame): a sample is the sum of one entry of each (a triangular variate, as from a
/// hash), and since the two offsets are independent a frame's noise is not a shifted copy of
/// another's. Contiguous slices of them feed the straight per-row loops that vectorise (a
/// 64-bit hash per pixel does not, on the baseline x86-64 instruction set).
pub(crate) struct NoiseTables {
    /// Uniform in -128..=127; each `NOISE_TABLE + span` long, the tail repeating the head so a
    /// row's slice never wraps.
    a: Vec<i8>,
    b: Vec<i8>,
    span: usize,
}

/// Where one frame's noise is read from the two tables.
#[derive(Debug, Clone, Copy)]
pub(crate) struct NoiseOffsets {
    a: usize,
    b: usize,
}

impl NoiseTables {
    /// Tables whose slices can be `span` long (an image row).
    pub fn new(span: usize) -> Self {
        let table = |key: u64| -> Vec<i8> {
            let mut t = Vec::with_capacity(NOISE_TABLE + span);
            for i in 0..NOISE_TABLE.div_ceil(8) as u64 {
                t.extend(mix(key ^ i).to_le_bytes().map(|b| b as i8));
            }
            t.truncate(NOISE_TABLE);
            for i in 0..span {
                t.push(t[i % NOISE_TABLE]);
            }
            t
        };
        Self {
            a: table(0x6a09_e667_f3bc_c908),
            b: table(0xbb67_ae85_84ca_a73b),
            span,
        }
    }

    /// The offsets of a frame from its key ([`frame_key`]).
    pub fn offsets(key: u64) -> NoiseOffsets {
        NoiseOffsets {
            a: (mix(key ^ 1) % NOISE_TABLE as u64) as usize,
            b: (mix(key ^ 2) % NOISE_TABLE as u64) as usize,
        }
    }

    /// The two tables' slices for samples `at .. at + len` of a frame (`len` at most the span).
    #[inline]
    pub fn slices(&self, o: NoiseOffsets, at: usize, len: usize) -> (&[i8], &[i8]) {
        let len = len.min(self.span);
        let a = (o.a + at) % NOISE_TABLE;
        let b = (o.b + at) % NOISE_TABLE;
        (&self.a[a..a + len], &self.b[b..b + len])
    }
}

/// The colour noise (1/256 level units, within +-amplitude levels) of two table entries, for
/// `amplitude_q` from [`noise_amplitude_q`]: a triangular variate.
#[inline]
pub(crate) fn table_colour_noise(a: i8, b: i8, amplitude_q: i16) -> i32 {
    // 16-bit factors (the sum is within +-255): SSE2 multiplies those a vector at a time,
    // 32-bit ones only two lanes at a time
    let sum = i16::from(a) + i16::from(b) + 1;
    i32::from(sum) * i32::from(amplitude_q) / 256
}

/// The depth noise (unit standard deviation, within +-2.45) of two table entries: the same
/// triangular variate.
#[inline]
pub(crate) fn table_unit_triangular(a: i8, b: i8) -> f32 {
    (i32::from(a) + i32::from(b) + 1) as f32 * (2.449_489_7 / 255.0)
}

/// One 8-bit channel: an encoded level (1/256 units) plus noise, rounded and held in 0..255.
#[inline]
pub(crate) fn to_byte(level: i32) -> u8 {
    // rounded by a shift first, then held in 0..255 as an i16 (SSE2 has 16-bit min and max,
    // not 32-bit ones); a level plus noise is within +-2^23 (the table's 0..65280 plus at
    // most 64 levels), so the shifted value fits
    let v = ((level + LEVEL_ONE / 2) >> LEVEL_ONE.trailing_zeros()) as i16;
    v.clamp(0, 255) as u8
}

/// The colour noise's amplitude (levels, held in 0..64) as [`table_colour_noise`] takes it.
pub(crate) fn noise_amplitude_q(levels: f32) -> i16 {
    let l = if levels.is_finite() {
        levels.clamp(0.0, 64.0)
    } else {
        0.0
    };
    // at most 64 * 65536 / 255 = 16448: an i16
    (l * (LEVEL_ONE * 256) as f32 / 255.0) as i16
}

/// A 64-bit mix (the finaliser of SplitMix64): consecutive inputs give unrelated outputs.
#[inline]
pub(crate) fn mix(mut z: u64) -> u64 {
    z = z.wrapping_add(0x9e37_79b9_7f4a_7c15);
    z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
    z ^ (z >> 31)
}

/// The key of one frame's noise: a pixel's noise is `mix(key ^ pixel stream)`, so it depends on
/// the seed, the frame and the pixel only, never on which thread drew it.
pub(crate) fn frame_key(seed: u64, frame: u64, stream: u64) -> u64 {
    mix(mix(mix(seed) ^ frame) ^ stream.wrapping_mul(0xd6e8_feb8_6659_fd93))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn chromaticity(kelvin: f32) -> (f32, f32) {
        let c = blackbody_xyz(kelvin);
        let s = c.x + c.y + c.z;
        (c.x / s, c.y / s)
    }

    #[test]
    fn the_planckian_locus_matches_the_published_chromaticities() {
        // published CIE 1931 chromaticities of black bodies at these temperatures
        for (k, x, y) in [
            (2700.0, 0.4599, 0.4106),
            (5000.0, 0.3451, 0.3516),
            (6500.0, 0.3135, 0.3237),
        ] {
            let (cx, cy) = chromaticity(k);
            assert!(
                (cx - x).abs() < 0.003 && (cy - y).abs() < 0.003,
                "{k} K: ({cx}, {cy}) vs ({x}, {y})"
            );
        }
    }

    #[test]
    fn the_white_balance_makes_5000_k_white_warm_light_warm_and_daylight_cool() {
        let w = light_colour(5000.0);
        assert!((w - Vec3::ONE).abs().max_element() < 1e-4, "{w}");
        let warm = light_colour(2700.0);
        assert!(warm.x > 1.0 && warm.z < 0.6 * warm.x, "{warm}");
        let cool = light_colour(6500.0);
        assert!(cool.z > cool.x, "{cool}");
        // luminance stays about 1: only the colour changes
        for k in [2700.0, 6500.0] {
            let c = light_colour(k);
            let y = 0.2126 * c.x + 0.7152 * c.y + 0.0722 * c.z;
            assert!((0.8..1.25).contains(&y), "{k}: {y}");
        }
    }

    #[test]
    fn the_srgb_table_follows_the_curve() {
        let t = SrgbTable::new();
        let level = |l: f32| t.level(l) as f32 / LEVEL_ONE as f32;
        assert_eq!(level(0.0), 0.0);
        assert_eq!(level(1.0), 255.0);
        assert_eq!(level(2.0), 255.0);
        assert_eq!(level(f32::NAN), 0.0);
        assert_eq!(level(-1.0), 0.0);
        // mid grey: linear 0.214 encodes to about 128
        assert!((level(0.214) - 127.9).abs() < 0.5, "{}", level(0.214));
        for i in 0..1000 {
            let l = i as f32 / 1000.0;
            assert!((level(l) - 255.0 * srgb_encode(l)).abs() < 0.12, "{l}");
        }
        assert_eq!(to_byte(-5000), 0);
        assert_eq!(to_byte(300 * LEVEL_ONE), 255);
        assert_eq!(to_byte(100 * LEVEL_ONE + 127), 100);
        assert_eq!(to_byte(100 * LEVEL_ONE + 128), 101);
    }

    #[test]
    fn noise_variates_are_bounded_and_centred() {
        let (mut sum, mut sq) = (0.0f64, 0.0f64);
        let n = 20000;
        let tables = NoiseTables::new(640);
        let (ta, tb) = tables.slices(NoiseTables::offsets(frame_key(1, 2, 0)), 1000, 640);
        let (ta2, tb2) = tables.slices(NoiseTables::offsets(frame_key(1, 3, 0)), 1000, 640);
        assert_ne!((ta, tb), (ta2, tb2), "another frame reads other entries");
        let amplitude = noise_amplitude_q(3.0);
        let (mut lo, mut hi) = (0, 0);
        for i in 0..n {
            let o = NoiseTables::offsets(mix(i as u64));
            let (a, b) = tables.slices(o, (i * 7919) % (NOISE_TABLE + 640), 1);
            let g = table_unit_triangular(a[0], b[0]);
            assert!(g.abs() <= 2.45);
            sum += f64::from(g);
            sq += f64::from(g * g);
            // within +-3 levels, and reaching near both ends
            let c = table_colour_noise(a[0], b[0], amplitude);
            assert!(c.abs() <= 3 * LEVEL_ONE, "{c}");
            (lo, hi) = (lo.min(c), hi.max(c));
        }
        assert!(lo < -2 * LEVEL_ONE && hi > 2 * LEVEL_ONE, "{lo} {hi}");
        let mean = sum / n as f64;
        let var = sq / n as f64 - mean * mean;
        assert!(
            mean.abs() < 0.03 && (var - 1.0).abs() < 0.05,
            "{mean} {var}"
        );
    }
}
