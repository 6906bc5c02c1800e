//! The colour map: each pixel's hue, saturation and value (thesis 3.3.1, "colour map is obtained
//! by HSV conversion").
//!
//! Hue is kept in 2-degree steps, 0..=179, so that it fits a byte (0 red, 30 yellow, 60 green,
//! 90 cyan, 120 blue, 150 magenta); saturation and value are 0..=255. A grey pixel (saturation 0)
//! has hue 0. The thresholds of the visual cortex read these planes.

use crate::region::Region;

/// Hue steps in a full turn: a hue of `HUE_STEPS` would be 360 degrees.
pub const HUE_STEPS: u16 = 180;

/// One pixel: `[hue, saturation, value]`.
pub fn rgb_to_hsv(r: u8, g: u8, b: u8) -> [u8; 3] {
    let max = r.max(g).max(b);
    let min = r.min(g).min(b);
    let delta = i32::from(max - min);
    if delta == 0 {
        return [0, 0, max];
    }
    let m = i32::from(max);
    let s = (delta * 255 + m / 2) / m;
    let (ri, gi, bi) = (i32::from(r), i32::from(g), i32::from(b));
    // the sixth of the turn the brightest channel starts (in steps), and how far past it
    let (base, num) = if max == r {
        (0, gi - bi)
    } else if max == g {
        (60, bi - ri)
    } else {
        (120, ri - gi)
    };
    // rounded to the nearest step, then wrapped into 0..180
    let steps = base * 2 * delta + num * 60;
    let h = (steps + delta).div_euclid(2 * delta);
    [h.rem_euclid(i32::from(HUE_STEPS)) as u8, s as u8, max]
}

/// `x / d` for `x < 2^X_BITS` is `(x * ceil(2^SHIFT / d)) >> SHIFT` when SHIFT is X_BITS plus
/// d's bits (Granlund and Montgomery 1994, theorem 4.2): a multiplication instead of a division.
const fn reciprocals<const N: usize>(shift: u32, scale: u64) -> [u64; N] {
    let mut out = [0u64; N];
    let mut d = 1;
    while d < N {
        let div = d as u64 * scale;
        out[d] = (1u64 << shift).div_ceil(div);
        d += 1;
    }
    out
}

/// The saturation's numerator is below 2^16 and its divisor (the brightest channel) below 2^8.
const SAT_SHIFT: u32 = 16 + 8;
const SAT_RECIP: [u64; 256] = reciprocals(SAT_SHIFT, 1);
/// The hue's numerator (shifted up by half a turn to be positive) is below 2^18, its divisor
/// (twice the channels' spread) below 2^9.
const HUE_SHIFT: u32 = 18 + 9;
const HUE_RECIP: [u64; 256] = reciprocals(HUE_SHIFT, 2);

/// [`rgb_to_hsv`] with the divisions made multiplications: the same bytes for every colour
/// (tested on all 2^24), about three times faster over a frame.
#[inline]
pub fn rgb_to_hsv_fast(r: u8, g: u8, b: u8) -> [u8; 3] {
    let max = r.max(g).max(b);
    let min = r.min(g).min(b);
    // no branch for a grey pixel: with no spread both numerators below are 0 (the saturation's
    // rounds down to 0), and each reciprocal of 0 is 0; branches on the pixel mispredict on a
    // natural image, and the selects below compile to conditional moves
    let delta = u32::from(max - min);
    let m = u32::from(max);
    let s = (u64::from(delta * 255 + m / 2) * SAT_RECIP[m as usize]) >> SAT_SHIFT;
    let (ri, gi, bi) = (i32::from(r), i32::from(g), i32::from(b));
    let (is_r, is_g) = (max == r, max == g);
    let base = if is_r {
        0
    } else if is_g {
        60
    } else {
        120
    };
    let num = if is_r {
        gi - bi
    } else if is_g {
        bi - ri
    } else {
        ri - gi
    };
    let d = delta as i32;
    // as in rgb_to_hsv, plus 180 steps (360 d) so the numerator is never negative
    let n = (base * 2 * d + num * 60 + d + 360 * d) as u64;
    let h = ((n * HUE_RECIP[delta as usize]) >> HUE_SHIFT) as u32;
    let h = h - u32::from(h >= u32::from(HUE_STEPS)) * u32::from(HUE_STEPS);
    [h as u8, s as u8, max]
}

/// Why an image was not converted.
#[derive(Debug, Clone, Copy, PartialEq, Eq, thiserror::Error)]
pub enum HsvError {
    /// The colour buffer's length, not the map's pixels x 3.
    #[error("a colour image of {0} bytes, not the map's size x 3")]
    Size(usize),
    /// A region reaching outside the image.
    #[error("the region {0:?} reaches outside the image")]
    Region(Region),
}

/// The colour map of one image: three planes of `width * height` bytes.
pub struct HsvImage {
    /// Image width in pixels.
    pub width: usize,
    /// Image height in pixels.
    pub height: usize,
    /// Hue, 2-degree steps (0..=179).
    pub hue: Vec<u8>,
    /// Saturation, 0..=255.
    pub saturation: Vec<u8>,
    /// Value (the brightest channel), 0..=255.
    pub value: Vec<u8>,
}

impl HsvImage {
    /// A map for images of this size, all black.
    pub fn new(width: usize, height: usize) -> Self {
        let n = width * height;
        Self {
            width,
            height,
            hue: vec![0; n],
            saturation: vec![0; n],
            value: vec![0; n],
        }
    }

    /// Converts `rgb` (packed R, G, B bytes, row-major, this map's size), allocating nothing.
    ///
    /// # Errors
    /// [`HsvError::Size`] when the buffer is not `width * height * 3` bytes.
    pub fn convert(&mut self, rgb: &[u8]) -> Result<(), HsvError> {
        self.convert_within(rgb, Region::whole(self.width, self.height))
    }

    /// [`HsvImage::convert`] of the pixels in `region` only (the rest keep what they held): the
    /// pipeline converts the table's part of the frame, where objects are looked for.
    ///
    /// # Errors
    /// As [`HsvImage::convert`], and [`HsvError::Region`] for a region outside the image.
    pub fn convert_within(&mut self, rgb: &[u8], region: Region) -> Result<(), HsvError> {
        let w = self.width;
        if rgb.len() != self.hue.len() * 3 {
            return Err(HsvError::Size(rgb.len()));
        }
        if !region.fits(w, self.height) {
            return Err(HsvError::Region(region));
        }
        let (x0, x1) = region.x;
        for v in region.y.0..region.y.1 {
            let (a, b) = (v * w + x0, v * w + x1);
            let planes = self.hue[a..b]
                .iter_mut()
                .zip(&mut self.saturation[a..b])
                .zip(&mut self.value[a..b]);
            for (((h, s), v), px) in planes.zip(rgb[a * 3..b * 3].chunks_exact(3)) {
                [*h, *s, *v] = rgb_to_hsv_fast(px[0], px[1], px[2]);
            }
        }
        Ok(())
    }

    /// The pixel at column `u`, row `v`: `[hue, saturation, value]`.
    pub fn at(&self, u: usize, v: usize) -> [u8; 3] {
        let i = v * self.width + u;
        [self.hue[i], self.saturation[i], self.value[i]]
    }
}

/// Whether hue `h` lies in the arc from `from` to `to` (both included, 2-degree steps), going up
/// and wrapping past 179: (170, 5) holds 170..=179 and 0..=5.
pub fn hue_in(h: u8, from: u8, to: u8) -> bool {
    if from <= to {
        (from..=to).contains(&h)
    } else {
        h >= from || h <= to
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn primaries_and_secondaries_land_on_their_hues() {
        // worked out by hand: hue degrees / 2, s = (max - min) / max * 255, v = max
        assert_eq!(rgb_to_hsv(255, 0, 0), [0, 255, 255]);
        assert_eq!(rgb_to_hsv(255, 255, 0), [30, 255, 255]);
        assert_eq!(rgb_to_hsv(0, 255, 0), [60, 255, 255]);
        assert_eq!(rgb_to_hsv(0, 255, 255), [90, 255, 255]);
        assert_eq!(rgb_to_hsv(0, 0, 255), [120, 255, 255]);
        assert_eq!(rgb_to_hsv(255, 0, 255), [150, 255, 255]);
    }

    #[test]
    fn mixed_colours_by_hand() {
        // orange (255, 128, 0): hue 60 * 128/255 = 30.1 degrees -> 15 steps
        assert_eq!(rgb_to_hsv(255, 128, 0), [15, 255, 255]);
        // a dull red (200, 50, 50): s = 150/200 * 255 = 191.25 -> 191, hue 0
        assert_eq!(rgb_to_hsv(200, 50, 50), [0, 191, 200]);
        // a pinkish red just below 360 degrees (255, 0, 20): 360 - 60 * 20/255 = 355.3 -> 177.6
        // steps -> 178
        assert_eq!(rgb_to_hsv(255, 0, 20), [178, 255, 255]);
        // a violet (100, 0, 200): 240 + 60 * 100/200 = 270 degrees -> 135
        assert_eq!(rgb_to_hsv(100, 0, 200), [135, 255, 200]);
        // a red at 359.9 degrees rounds up to 180 steps and wraps to 0
        assert_eq!(rgb_to_hsv(255, 0, 1)[0], 0);
    }

    #[test]
    fn the_fast_conversion_agrees_on_every_colour() {
        for rgb in 0..1u32 << 24 {
            let [r, g, b] = [(rgb >> 16) as u8, (rgb >> 8) as u8, rgb as u8];
            assert_eq!(rgb_to_hsv_fast(r, g, b), rgb_to_hsv(r, g, b), "{r} {g} {b}");
        }
    }

    #[test]
    fn greys_have_no_saturation() {
        assert_eq!(rgb_to_hsv(0, 0, 0), [0, 0, 0]);
        assert_eq!(rgb_to_hsv(128, 128, 128), [0, 0, 128]);
        assert_eq!(rgb_to_hsv(255, 255, 255), [0, 0, 255]);
    }

    #[test]
    fn every_colour_gives_a_hue_in_range() {
        for r in (0..=255).step_by(5) {
            for g in (0..=255).step_by(5) {
                for b in (0..=255).step_by(5) {
                    let [h, _, v] = rgb_to_hsv(r, g, b);
                    assert!(u16::from(h) < HUE_STEPS, "{r} {g} {b}");
                    assert_eq!(v, r.max(g).max(b));
                }
            }
        }
    }

    #[test]
    fn an_image_converts_pixel_by_pixel_and_refuses_a_wrong_size() {
        let mut map = HsvImage::new(2, 1);
        map.convert(&[0, 0, 255, 255, 255, 0]).unwrap();
        assert_eq!(map.at(0, 0), [120, 255, 255]);
        assert_eq!(map.at(1, 0), [30, 255, 255]);
        assert_eq!(map.convert(&[0; 5]), Err(HsvError::Size(5)));
    }

    #[test]
    fn a_region_converts_its_pixels_only() {
        let mut map = HsvImage::new(3, 2);
        // blue everywhere; only the middle column of the lower row is converted
        let rgb = [0, 0, 255].repeat(6);
        let r = Region {
            x: (1, 2),
            y: (1, 2),
        };
        map.convert_within(&rgb, r).unwrap();
        for (u, v) in [(0, 0), (1, 0), (2, 0), (0, 1), (2, 1)] {
            assert_eq!(map.at(u, v), [0, 0, 0], "({u}, {v}) is left as it was");
        }
        assert_eq!(map.at(1, 1), [120, 255, 255]);
        let outside = Region {
            x: (2, 4),
            y: (0, 1),
        };
        assert_eq!(
            map.convert_within(&rgb, outside),
            Err(HsvError::Region(outside))
        );
    }

    #[test]
    fn a_hue_arc_may_wrap_past_red() {
        assert!(hue_in(175, 170, 5) && hue_in(3, 170, 5) && !hue_in(90, 170, 5));
        assert!(hue_in(60, 50, 70) && !hue_in(71, 50, 70));
    }
}
