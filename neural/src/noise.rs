//! Seeded randomness: one portable generator (xoshiro256++), so a seed gives the same numbers on
//! every machine and every run.

use rand::{Rng as _, SeedableRng};
use rand_distr::{Distribution, StandardNormal};

/// The generator every stochastic element uses.
pub type Rng = rand_xoshiro::Xoshiro256PlusPlus;

/// A generator from a seed.
pub fn rng(seed: u64) -> Rng {
    Rng::seed_from_u64(seed)
}

/// One standard normal sample.
#[inline]
pub fn normal(rng: &mut Rng) -> f64 {
    StandardNormal.sample(rng)
}

/// One uniform sample in [0, 1).
#[inline]
pub fn uniform(rng: &mut Rng) -> f64 {
    rand::RngExt::random::<f64>(rng)
}

/// Fills `out` with standard normal samples, fast: Box-Muller on two 24-bit uniforms cut from
/// each 64-bit draw, with the branch-free [`fastmath`](crate::fastmath) ln and cos/sin so the
/// transform vectorises. `draws` is scratch for the uniforms (`out.len()` + 1 values). The
/// tails end at 5.8 sd (the smallest uniform is 2^-24); same seed, same samples on every CPU.
pub fn fill_normal(rng: &mut Rng, draws: &mut [u32], out: &mut [f32]) {
    let pairs = out.len().div_ceil(2);
    let (radii, angles) = draws[..2 * pairs].split_at_mut(pairs);
    for (r, a) in radii.iter_mut().zip(angles.iter_mut()) {
        let d = rng.next_u64();
        (*r, *a) = ((d >> 40) as u32, (d >> 8) as u32 & 0xff_ffff);
    }
    box_muller(radii, angles, out);
}

/// Pair i of 24-bit uniforms becomes `out[i]` and `out[h + i]` (h = half of `out`, rounded
/// down; an odd last sample takes the cosine of the last pair).
#[multiversion::multiversion(targets("x86_64+avx2+fma", "x86_64+avx", "aarch64+neon"))]
fn box_muller(radii: &[u32], angles: &[u32], out: &mut [f32]) {
    use crate::fastmath::{cos_sin_turns, ln};
    const UNIT: f32 = 1.0 / 16_777_216.0; // 2^-24
    let pair = |r: u32, a: u32| {
        // 24-bit integers as i32: the conversion to f32 is one vector instruction
        let u1 = (r as i32 + 1) as f32 * UNIT; // (0, 1]: ln is finite
        let u2 = a as i32 as f32 * UNIT; // [0, 1)
        let radius = (-2.0 * ln(u1)).sqrt();
        let (c, s) = cos_sin_turns(u2);
        (radius * c, radius * s)
    };
    let h = out.len() / 2;
    let (cosines, rest) = out.split_at_mut(h);
    let (sines, last) = rest.split_at_mut(h);
    let uniforms = radii.iter().zip(angles);
    for ((c, s), (&r, &a)) in cosines.iter_mut().zip(sines.iter_mut()).zip(uniforms) {
        (*c, *s) = pair(r, a);
    }
    if let ([last], Some(&r), Some(&a)) = (last, radii.get(h), angles.get(h)) {
        *last = pair(r, a).0;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn fast_normals_have_the_normal_moments_and_quantiles() {
        let n: usize = 1_000_001; // odd: the last sample comes from half a pair
        let mut rng = rng(7);
        let mut draws = vec![0u32; n + 1];
        let mut z = vec![0.0f32; n];
        fill_normal(&mut rng, &mut draws, &mut z);
        let mean = z.iter().map(|&x| f64::from(x)).sum::<f64>() / n as f64;
        let var = z
            .iter()
            .map(|&x| (f64::from(x) - mean).powi(2))
            .sum::<f64>()
            / n as f64;
        let kurt = z
            .iter()
            .map(|&x| (f64::from(x) - mean).powi(4))
            .sum::<f64>()
            / n as f64
            / (var * var);
        assert!(mean.abs() < 0.005, "mean {mean}");
        assert!((var - 1.0).abs() < 0.005, "variance {var}");
        assert!((kurt - 3.0).abs() < 0.05, "kurtosis {kurt}");
        // the fractions within 1, 2 and 3 sd
        for (k, expected) in [(1.0, 0.682_689), (2.0, 0.954_500), (3.0, 0.997_300)] {
            let inside = z.iter().filter(|x| x.abs() < k).count() as f64 / n as f64;
            assert!(
                (inside - expected).abs() < 0.002,
                "{k} sd: {inside} vs {expected}"
            );
        }
        assert!(z.iter().all(|x| x.is_finite()));
        // the same seed gives the same samples
        let mut again = vec![0.0f32; n];
        fill_normal(&mut super::rng(7), &mut draws, &mut again);
        assert_eq!(z, again);
    }
}
