//! Branch-free elementary functions for the field loops, written so the compiler vectorises them.

/// `a b + c`, fused (one rounding) when `FUSED`. Fused only where the caller is compiled for a
/// CPU with FMA: elsewhere `mul_add` is a slow library call.
#[inline(always)]
fn mad<const FUSED: bool>(a: f32, b: f32, c: f32) -> f32 {
    if FUSED { a.mul_add(b, c) } else { a * b + c }
}

/// e^x for f32, relative error below 3e-7 on [-87, 88] (inputs outside are clamped).
#[inline(always)]
pub fn exp(x: f32) -> f32 {
    exp_with::<false>(x)
}

/// e^x as [`exp`], with fused multiply-adds when `FUSED` (10 of its 16 operations; the bits then
/// differ from `exp`'s by an ulp or two).
///
/// Cody-Waite range reduction x = n ln2 + r with |r| <= ln2/2, a degree-5 minimax polynomial
/// for e^r, and 2^n put into the exponent bits. No branches, no table: a loop over it
/// vectorises.
#[inline(always)]
pub fn exp_with<const FUSED: bool>(x: f32) -> f32 {
    const LOG2E: f32 = std::f32::consts::LOG2_E;
    const LN2_HI: f32 = 0.693_359_4;
    const LN2_LO: f32 = -2.121_944_4e-4;
    // minimax for relative error on [-ln2/2, ln2/2] (7.5e-8 in exact arithmetic), fitted by
    // neural/tools/fit_exp_polynomial.py
    const C: [f32; 6] = [
        1.000_000_1,
        0.999_999_7,
        0.499_988_94,
        0.166_675_75,
        0.041_915_383,
        0.008_297_655,
    ];
    let x = x.clamp(-87.0, 88.0);
    // Round to nearest by adding 1.5 * 2^23: the sum's low mantissa bits then hold n as an
    // integer, which gives 2^n by bit arithmetic alone (no libm call, no float-to-int
    // conversion: the loop vectorises).
    const ROUND: f32 = 12_582_912.0;
    let t = mad::<FUSED>(x, LOG2E, ROUND);
    let n = t - ROUND;
    let r = mad::<FUSED>(n, -LN2_LO, mad::<FUSED>(n, -LN2_HI, x));
    let mut p = C[5];
    for &c in C[..5].iter().rev() {
        p = mad::<FUSED>(p, r, c);
    }
    let n_bits = t.to_bits().wrapping_sub(ROUND.to_bits());
    let scale = f32::from_bits(n_bits.wrapping_add(127) << 23);
    p * scale
}

/// ln x for finite x > 0 (f32), absolute error below 1e-6 on (0, 1] (relative elsewhere).
///
/// x = m 2^e with m in [sqrt(1/2), sqrt(2)); ln m = 2 atanh(t), t = (m - 1) / (m + 1), by its
/// odd series to t^9 (|t| <= 0.172: truncation below 2e-9). Branch-free bit arithmetic: a loop
/// over it vectorises.
#[inline(always)]
pub fn ln(x: f32) -> f32 {
    const SQRT_HALF_BITS: u32 = 0x3f35_04f3; // sqrt(1/2)
    let bits = x.to_bits();
    // shift the exponent so the mantissa lands in [sqrt(1/2), sqrt(2))
    let shifted = bits.wrapping_sub(SQRT_HALF_BITS);
    let e = ((shifted as i32) >> 23) as f32;
    let m = f32::from_bits((shifted & 0x007f_ffff).wrapping_add(SQRT_HALF_BITS));
    let t = (m - 1.0) / (m + 1.0);
    let t2 = t * t;
    let series =
        t * (2.0 + t2 * (2.0 / 3.0 + t2 * (2.0 / 5.0 + t2 * (2.0 / 7.0 + t2 * (2.0 / 9.0)))));
    e * std::f32::consts::LN_2 + series
}

/// (cos 2 pi x, sin 2 pi x) for x in [0, 1) (f32, error below 5e-7).
///
/// The nearest quarter turn k/4 is split off, the rest (|phi| <= pi/4) goes through Taylor
/// polynomials to phi^10 / phi^9, and the quadrant rotates the pair: no branches.
#[inline(always)]
pub fn cos_sin_turns(x: f32) -> (f32, f32) {
    const ROUND: f32 = 12_582_912.0; // 1.5 * 2^23: adding it rounds to an integer
    let q = (4.0 * x + ROUND) - ROUND;
    let phi = (x - 0.25 * q) * std::f32::consts::TAU;
    let p2 = phi * phi;
    let s = phi
        * (1.0
            + p2 * (-1.0 / 6.0
                + p2 * (1.0 / 120.0 + p2 * (-1.0 / 5040.0 + p2 * (1.0 / 362_880.0)))));
    let c = 1.0
        + p2 * (-0.5
            + p2 * (1.0 / 24.0
                + p2 * (-1.0 / 720.0 + p2 * (1.0 / 40_320.0 + p2 * (-1.0 / 3_628_800.0)))));
    let k = (q as i32) & 3;
    let (c, s) = if k & 1 == 1 { (-s, c) } else { (c, s) };
    if k & 2 == 2 { (-c, -s) } else { (c, s) }
}

/// The field's sigmoid 1 / (1 + e^(-beta u)).
#[inline(always)]
pub fn sigmoid(beta: f32, u: f32) -> f32 {
    sigmoid_with::<false>(beta, u)
}

/// [`sigmoid`] on [`exp_with`].
#[inline(always)]
pub fn sigmoid_with<const FUSED: bool>(beta: f32, u: f32) -> f32 {
    1.0 / (1.0 + exp_with::<FUSED>(-beta * u))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn exp_matches_the_standard_library() {
        let (mut worst, mut worst_fused) = (0.0f64, 0.0f64);
        let mut x = -87.0f32;
        while x < 88.0 {
            let exact = f64::from(x).exp();
            let error = |fast: f32| ((f64::from(fast) - exact) / exact).abs();
            worst = worst.max(error(exp(x)));
            worst_fused = worst_fused.max(error(exp_with::<true>(x)));
            x += 0.0137;
        }
        assert!(worst < 3e-7, "worst relative error {worst}");
        assert!(
            worst_fused < 3e-7,
            "worst relative error, fused {worst_fused}"
        );
    }

    #[test]
    fn ln_matches_the_standard_library() {
        let mut worst = 0.0f64;
        let mut x = 1e-8f32;
        while x < 1e6 {
            let (fast, exact) = (f64::from(ln(x)), f64::from(x).ln());
            worst = worst.max((fast - exact).abs() / exact.abs().max(1.0));
            x *= 1.000_37;
        }
        assert!(worst < 1e-6, "worst error {worst}");
    }

    #[test]
    fn cos_sin_turns_matches_the_standard_library() {
        let mut worst = 0.0f64;
        for i in 0..100_000 {
            let x = i as f32 / 100_000.0;
            let (c, s) = cos_sin_turns(x);
            let a = f64::from(x) * std::f64::consts::TAU;
            worst = worst.max(
                (f64::from(c) - a.cos())
                    .abs()
                    .max((f64::from(s) - a.sin()).abs()),
            );
        }
        assert!(worst < 5e-7, "worst error {worst}");
    }

    #[test]
    fn sigmoid_is_bounded_and_centred() {
        assert_eq!(sigmoid(4.0, 0.0), 0.5);
        assert!(sigmoid(4.0, -1000.0) >= 0.0 && sigmoid(4.0, -1000.0) < 1e-30);
        assert!((sigmoid(4.0, 1000.0) - 1.0).abs() < 1e-7);
    }
}
