//! The depth camera's model: raw disparity with its quantisation, the valid range, IR shadows
//! and seeded depth noise.
//!
//! **IR shadows.** The Kinect measures depth where its IR camera sees the projector's speckle
//! pattern; a surface the projector cannot reach (hidden from it behind a nearer object) has no
//! reading. The projector sits [`IR_PROJECTOR_X_M`] along the colour camera's x, with the same
//! orientation, so a point at depth z seen at column u of the colour image appears in the
//! projector's view at the same row, at column `u + fx * IR_PROJECTOR_X_M / z`, at the same z.
//! The renderer draws a second z-buffer from the projector; a colour-camera pixel is in shadow
//! when the projector's nearest surface there (the farther of the two projector pixels that
//! bracket the point, so a sloping surface does not shadow itself) is nearer than the pixel's
//! own surface by more than [`SHADOW_TOLERANCE`]. With the projector on the camera's left (+x),
//! shadows fall to the right (larger u) of a near object's edge, about
//! `fx * 0.05 * (1/z_near - 1/z_far)` pixels wide.
//!
//! **Noise.** The axial noise of the Kinect v1 measured by Nguyen, Izadi and Lovell (3DIMPVT
//! 2012, "Modeling Kinect sensor noise for improved 3D reconstruction and tracking") for surfaces
//! facing it within 60 degrees: sigma(z) = 1.2 mm + 1.9 mm/m^2 * (z - 0.4 m)^2, 1.5 mm at 0.8 m,
//! 6 mm at 2 m, 2.6 cm at 4 m. Each pixel gets a seeded, bounded (+-2.45 sigma) triangular
//! error of that size (added in disparity units, see [`raw`]) before the quantisation, held
//! inside the raw values of 0.8-4 m: noise never turns a reading into none or a value outside
//! the encoding. Which pixels have a reading is decided on the true z.

use bica_hw::camera::{self, MAX_DEPTH_M, MIN_DEPTH_M, NO_READING};

pub use bica_hw::camera::IR_PROJECTOR_X_M;

/// How much nearer (relative) the projector's surface must be than a pixel's for an IR shadow.
pub const SHADOW_TOLERANCE: f32 = 0.01;

/// Extra columns of the projector's z-buffer on the side it looks toward, so it covers
/// everything the colour camera sees from 0.5 m on (fx * 0.05 / 0.5 = 53 pixels).
pub(crate) const PROJECTOR_MARGIN: usize = 56;

/// The standard deviation (metres) of the depth noise at `z` metres.
pub fn noise_sigma_m(z: f32) -> f32 {
    0.0012 + 0.0019 * (z - 0.4) * (z - 0.4)
}

/// Whether a surface at 1/z = `inv_z` seen at colour column `col` is hidden from the
/// projector, given the projector's 1/z along the same row (`proj_inv_z`, see
/// [`projector_column`]).
#[cfg(test)]
pub(crate) fn in_shadow(proj_inv_z: &[f32], fx: f32, col: usize, inv_z: f32) -> bool {
    let q = projector_position(fx, col, inv_z);
    shadowed(proj_inv_z, projector_index(q, proj_inv_z.len()), inv_z)
}

/// The projector pixel at or left of the fractional column `q` ([`projector_position`]), or
/// -1 when `q` is outside a buffer `width` columns wide (or not a number). Branch-free, so a
/// row's loop of it vectorises.
#[inline]
pub(crate) fn projector_index(q: f32, width: usize) -> i32 {
    const MAGIC: f32 = 8_388_608.0;
    let top = (width - 1) as f32;
    let inside = q >= 0.0 && q <= top;
    let q = if q > 0.0 { q } else { 0.0 };
    let q = if q < top { q } else { top };
    // the nearest integer by the 2^23 trick, then one less if that rounded up: the floor
    let nearest = (q + MAGIC) - MAGIC;
    let floor = if nearest > q { nearest - 1.0 } else { nearest };
    let i = ((floor + MAGIC).to_bits() - MAGIC.to_bits()) as i32;
    if inside { i } else { -1 }
}

/// Whether a surface at 1/z = `inv_z` seen at projector pixel `i0` ([`projector_index`]) is
/// hidden from the projector, given its 1/z along the row (`proj_inv_z`).
#[inline]
pub(crate) fn shadowed(proj_inv_z: &[f32], i0: i32, inv_z: f32) -> bool {
    // outside the projector's view (i0 < 0): it does not light this point. Clamped indices
    // and selects, no early return, so a row's loop has no data-dependent branch
    let last = proj_inv_z.len().saturating_sub(1);
    let i = (i0.max(0) as usize).min(last);
    let (Some(&a), Some(&b)) = (proj_inv_z.get(i), proj_inv_z.get((i + 1).min(last))) else {
        return true;
    };
    // the farther of the two bracketing projector pixels (1/z are never NaN)
    let farther = if a < b { a } else { b };
    let outside = usize::try_from(i0).map_or(true, |i0| i0 > last);
    outside | (farther > (1.0 + SHADOW_TOLERANCE) * inv_z)
}

/// The (fractional) projector column whose centre sees the point at 1/z = `inv_z` behind
/// colour column `col`, or `None` outside the projector's buffer of `width` columns.
#[cfg(test)]
pub(crate) fn projector_column(fx: f32, col: usize, inv_z: f32, width: usize) -> Option<f32> {
    let q = projector_position(fx, col, inv_z);
    (q >= 0.0 && q <= (width - 1) as f32).then_some(q)
}

/// The (fractional) projector column whose centre sees the point at 1/z = `inv_z` behind
/// colour column `col`, inside the projector's buffer or not.
#[inline]
pub(crate) fn projector_position(fx: f32, col: usize, inv_z: f32) -> f32 {
    // colour centre u = col + 0.5; projector u' = u + fx X / z, shifted by the margin; the
    // projector column whose centre is at u' is u' - 0.5
    // the column through i32 (the same value): a vector of u64 converts to f32 lane by lane
    col as i32 as f32 + fx * IR_PROJECTOR_X_M * inv_z + PROJECTOR_MARGIN as f32
}

/// The raw value of a surface at 1/z = `inv_z` (1/metres; 0 for none) with the noise variate
/// `g` (unit standard deviation, bounded) scaled by `noise_scale`.
///
/// The disparity is computed from 1/z directly (it is linear in 1/z: no division per pixel)
/// and the noise is added in disparity units: sigma_d = sigma_z(z) / (|DISPARITY_SCALE| z^2),
/// the same spread in metres to first order (about 0.5-0.8 of a raw step). The result is held
/// inside the raw values of 0.8 and 4 m.
#[cfg(test)]
pub(crate) fn raw(inv_z: f32, g: f32, noise_scale: f32) -> u16 {
    raw_at(inv_z, 1.0 / inv_z, g, noise_scale)
}

/// [`raw`] with z = 1 / `inv_z` given, branch-free so a row's loop of it vectorises.
///
/// In f32 (twice the lanes of f64): the disparity is worked out relative to 1024, so its
/// values (about -346..-21) keep a finer ulp than 678..1003 would. Against the same sum in f64
/// a value moves by one step only where it falls within about 1e-4 of a half-way point.
#[inline]
pub(crate) fn raw_at(inv_z: f32, z: f32, g: f32, noise_scale: f32) -> u16 {
    const PER_DISPARITY: f32 = (1.0 / camera::DISPARITY_SCALE) as f32;
    // the disparity of 1/z = 0 less 1024, worked out in f64 once
    const AT_ZERO: f32 = (-camera::DISPARITY_OFFSET / camera::DISPARITY_SCALE - 1024.0) as f32;
    let in_range = (MIN_DEPTH_M..=MAX_DEPTH_M).contains(&z);
    let sigma_d = noise_sigma_m(z) * inv_z * inv_z * -PER_DISPARITY;
    let d = inv_z * PER_DISPARITY + AT_ZERO + g * noise_scale * sigma_d;
    let (nearest, farthest) = valid_raw();
    // held in the valid raw values; adding 1.5 * 2^23 leaves the nearest integer (of a value
    // either side of 0) in the mantissa's low bits (a cast would saturate lane by lane)
    const MAGIC: f32 = 12_582_912.0;
    let (lo, hi) = (f32::from(nearest) - 1024.0, f32::from(farthest) - 1024.0);
    // comparisons (NaN fails the first and becomes `lo`), not f32::max/min
    let d = if d > lo { d } else { lo };
    let d = if d < hi { d } else { hi };
    let r = ((d + MAGIC).to_bits().wrapping_sub(MAGIC.to_bits()) as i32 + 1024) as u16;
    if in_range { r } else { NO_READING }
}

/// The raw values of the nearest and farthest valid depths.
#[inline]
fn valid_raw() -> (u16, u16) {
    // metres_to_raw(0.8) and metres_to_raw(4.0), checked in the tests
    (678, 1003)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn noise_grows_with_distance_and_stays_inside_the_encoding() {
        assert!((noise_sigma_m(0.8) - 0.0015).abs() < 1e-4);
        assert!((noise_sigma_m(4.0) - 0.0258).abs() < 1e-3);
        assert_eq!(
            valid_raw(),
            (
                camera::metres_to_raw(MIN_DEPTH_M),
                camera::metres_to_raw(MAX_DEPTH_M)
            )
        );
        for z in [0.8f32, 0.81, 2.0, 3.99, 4.0] {
            for g in [-2.45f32, 0.0, 2.45] {
                let r = raw(1.0 / z, g, 1.0);
                assert!(r < NO_READING, "{z} {g}");
                let back = camera::raw_to_metres(r).unwrap();
                // within the noise's bound (+-2.45 sigma) and half a step
                let allowed = 2.45 * noise_sigma_m(z) + camera::quantisation_m(z) * 0.6;
                assert!((back - z).abs() <= allowed, "{z} {g}: {back}");
            }
        }
        assert_eq!(raw(1.0 / 0.79, 3.0, 1.0), NO_READING);
        assert_eq!(raw(1.0 / 4.01, -3.0, 1.0), NO_READING);
        assert_eq!(raw(0.0, 0.0, 1.0), NO_READING);
        assert_eq!(raw(f32::NAN, 0.0, 1.0), NO_READING);
    }

    #[test]
    fn without_noise_the_raw_value_is_the_cameras_encoding() {
        // computed from 1/z in a different order: equal but at a handful of half-way points
        let mut differ = 0;
        for i in 0..=320_000 {
            let z = (MIN_DEPTH_M + i as f32 * 1e-5).min(MAX_DEPTH_M);
            let (mine, theirs) = (raw(1.0 / z, 0.0, 0.0), camera::metres_to_raw(z));
            assert!(mine.abs_diff(theirs) <= 1, "{z}: {mine} vs {theirs}");
            differ += usize::from(mine != theirs);
        }
        assert!(differ < 50, "{differ}");
    }

    #[test]
    fn the_projector_index_is_the_floor_inside_the_buffer() {
        for (q, i) in [
            (0.0, 0),
            (2.5, 2),
            (3.0, 3),
            (3.5, 3),
            (4.999, 4),
            (750.99, 750),
            (751.0, 751),
        ] {
            assert_eq!(projector_index(q, 752), i, "{q}");
        }
        for q in [-0.01, 751.01, 1e9, f32::NAN, f32::INFINITY] {
            assert_eq!(projector_index(q, 752), -1, "{q}");
        }
        assert!(shadowed(&[1.0; 4], -1, 0.5), "outside is unlit");
    }

    #[test]
    fn a_point_behind_a_nearer_projector_surface_is_shadowed() {
        let fx = camera::RGB.fx;
        let width = 640 + 2 * PROJECTOR_MARGIN;
        // the projector sees a wall at 3 m everywhere, except a near board at 1 m over some
        // columns
        let mut row = vec![1.0 / 3.0; width];
        for v in &mut row[400..450] {
            *v = 1.0;
        }
        let (iz, col) = (1.0 / 3.0, 300);
        let q = projector_column(fx, col, iz, width).unwrap() as usize;
        assert!(!in_shadow(&row, fx, col, iz), "lit wall");
        // move the board over the wall point's projector column
        row[q - 5..q + 5].iter_mut().for_each(|v| *v = 1.0);
        assert!(in_shadow(&row, fx, col, iz), "hidden wall");
        // the board itself is not in its own shadow
        let board_col = 420 - (fx * IR_PROJECTOR_X_M / 1.0) as usize - PROJECTOR_MARGIN;
        assert!(!in_shadow(&row, fx, board_col, 1.0));
    }
}
