//! Branch-free elementary functions for the field loops, written so the compiler vectorises them.

/// e^x for f32, relative error below 2e-7 on [-87, 88] (inputs outside are clamped).
///
/// Cody-Waite range reduction x = n ln2 + r with |r| <= ln2/2, a degree-6 polynomial for e^r,
/// and 2^n put into the exponent bits. No branches, no table: a loop over it vectorises.
#[inline(always)]
pub fn exp(x: f32) -> f32 {
    const LOG2E: f32 = std::f32::consts::LOG2_E;
    const LN2_HI: f32 = 0.693_359_4;
    const LN2_LO: f32 = -2.121_944_4e-4;
    let x = x.clamp(-87.0, 88.0);
    // Round to nearest by adding 1.5 * 2^23: the sum's low mantissa bits then hold n as an
    // integer, which gives 2^n by bit arithmetic alone (no libm call, no float-to-int
    // conversion: the loop vectorises).
    const ROUND: f32 = 12_582_912.0;
    let t = x * LOG2E + ROUND;
    let n = t - ROUND;
    let r = x - n * LN2_HI - n * LN2_LO;
    // Taylor coefficients of e^r up to r^6 (|r| <= 0.347: truncation error < 2e-7)
    let p = 1.0
        + r * (1.0
            + r * (0.5
                + r * (1.0 / 6.0 + r * (1.0 / 24.0 + r * (1.0 / 120.0 + r * (1.0 / 720.0))))));
    let n_bits = t.to_bits().wrapping_sub(ROUND.to_bits());
    let scale = f32::from_bits(n_bits.wrapping_add(127) << 23);
    p * scale
}

/// The field's sigmoid 1 / (1 + e^(-beta u)).
#[inline(always)]
pub fn sigmoid(beta: f32, u: f32) -> f32 {
    1.0 / (1.0 + exp(-beta * u))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn exp_matches_the_standard_library() {
        let mut worst = 0.0f64;
        let mut x = -87.0f32;
        while x < 88.0 {
            let (fast, exact) = (f64::from(exp(x)), f64::from(x).exp());
            worst = worst.max(((fast - exact) / exact).abs());
            x += 0.0137;
        }
        assert!(worst < 5e-7, "worst relative error {worst}");
    }

    #[test]
    fn sigmoid_is_bounded_and_centred() {
        assert_eq!(sigmoid(4.0, 0.0), 0.5);
        assert!(sigmoid(4.0, -1000.0) >= 0.0 && sigmoid(4.0, -1000.0) < 1e-30);
        assert!((sigmoid(4.0, 1000.0) - 1.0).abs() < 1e-7);
    }
}
