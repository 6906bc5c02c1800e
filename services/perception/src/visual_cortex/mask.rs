//! Binary masks and their morphological clean-up (thesis 3.3.2.1: "a threshold function is
//! applied on colour map image to acquire binary image").
//!
//! A mask is one byte a pixel, 1 set and 0 clear, row-major. Opening (an erosion, then a
//! dilation, with a 3x3 square) removes specks and one-pixel bridges between blobs; pixels
//! outside the image count as clear. Each pass is separable (a row pass and a column pass) and
//! works in buffers sized at start.

use crate::region::Region;

/// A binary image and the scratch its clean-up needs.
pub struct Mask {
    /// Width in pixels.
    pub width: usize,
    /// Height in pixels.
    pub height: usize,
    /// 1 set, 0 clear.
    pub bits: Vec<u8>,
    scratch: Vec<u8>,
}

impl Mask {
    /// An all-clear mask.
    pub fn new(width: usize, height: usize) -> Self {
        Self {
            width,
            height,
            bits: vec![0; width * height],
            scratch: vec![0; width * height],
        }
    }

    /// Set pixels.
    pub fn count(&self) -> usize {
        self.bits.iter().map(|&b| usize::from(b)).sum()
    }

    /// An erosion then a dilation by a 3x3 square: a pixel stays set only where some 3x3 square
    /// of set pixels covers it.
    pub fn open(&mut self) {
        self.open_within(Region::whole(self.width, self.height));
    }

    /// [`Mask::open`] of a mask whose set pixels all lie in `region`, working there only (the
    /// same result: what lies outside counts as clear either way, and the opening never sets a
    /// pixel that was clear). A region reaching outside the image is clipped to it.
    pub fn open_within(&mut self, region: Region) {
        let r = region.clipped(self.width, self.height);
        if r.is_empty() {
            return;
        }
        self.pass(r, u8::min);
        self.pass(r, u8::max);
    }

    /// One separable 3x3 pass of `f` (min erodes, max dilates) over `r`, outside it clear;
    /// generic so that `f` inlines. Each step is a whole-row slice operation without bounds
    /// checks inside, which the compiler vectorises.
    fn pass(&mut self, r: Region, f: impl Fn(u8, u8) -> u8 + Copy) {
        let w = self.width;
        let (x0, x1) = r.x;
        let n = x1 - x0;
        for y in r.y.0..r.y.1 {
            let src = &self.bits[y * w + x0..y * w + x1];
            let dst = &mut self.scratch[y * w + x0..y * w + x1];
            if n == 1 {
                dst[0] = f(0, src[0]);
                continue;
            }
            dst[0] = f(f(0, src[0]), src[1]);
            dst[n - 1] = f(f(src[n - 2], src[n - 1]), 0);
            let inner = dst[1..n - 1].iter_mut();
            for (((d, &l), &c), &r) in inner.zip(&src[..n - 2]).zip(&src[1..]).zip(&src[2..]) {
                *d = f(f(l, c), r);
            }
        }
        let s = &self.scratch;
        let row = |y: usize| &s[y * w + x0..y * w + x1];
        for y in r.y.0..r.y.1 {
            let out = &mut self.bits[y * w + x0..y * w + x1];
            let up = (y > r.y.0).then(|| row(y - 1));
            let down = (y + 1 < r.y.1).then(|| row(y + 1));
            match (up, down) {
                (Some(up), Some(down)) => {
                    for (((o, &a), &c), &b) in out.iter_mut().zip(up).zip(row(y)).zip(down) {
                        *o = f(f(a, c), b);
                    }
                }
                (Some(one), None) | (None, Some(one)) => {
                    for ((o, &a), &c) in out.iter_mut().zip(one).zip(row(y)) {
                        *o = f(f(a, c), 0);
                    }
                }
                (None, None) => {
                    for (o, &c) in out.iter_mut().zip(row(y)) {
                        *o = f(c, 0);
                    }
                }
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use image::{GrayImage, Luma};
    use imageproc::distance_transform::Norm;
    use rand::{RngExt, SeedableRng};

    fn from_rows(rows: &[&str]) -> Mask {
        let mut m = Mask::new(rows[0].len(), rows.len());
        for (y, r) in rows.iter().enumerate() {
            for (x, c) in r.chars().enumerate() {
                m.bits[y * m.width + x] = u8::from(c == '#');
            }
        }
        m
    }

    fn rows(m: &Mask) -> Vec<String> {
        m.bits
            .chunks(m.width)
            .map(|r| r.iter().map(|&b| if b == 1 { '#' } else { '.' }).collect())
            .collect()
    }

    #[test]
    fn opening_removes_specks_and_thin_bridges_and_keeps_squares() {
        let mut m = from_rows(&[
            "..........",
            ".###......",
            ".###....#.",
            ".########.",
            "......###.",
            "......###.",
            "#.........",
        ]);
        m.open();
        assert_eq!(
            rows(&m),
            [
                "..........",
                ".###......",
                ".###......",
                ".###..###.",
                "......###.",
                "......###.",
                "..........",
            ]
        );
    }

    #[test]
    fn opening_agrees_with_imageproc() {
        // random blobs away from the border (imageproc and this mask may treat the border
        // differently; bica's frames have their objects inside)
        let mut rng = rand_xoshiro::Xoshiro256PlusPlus::seed_from_u64(3);
        let (w, h) = (64, 48);
        let mut m = Mask::new(w, h);
        for _ in 0..40 {
            let (x, y) = (rng.random_range(2..w - 8), rng.random_range(2..h - 8));
            let (bw, bh) = (rng.random_range(1..6), rng.random_range(1..6));
            for yy in y..y + bh {
                for xx in x..x + bw {
                    m.bits[yy * w + xx] = 1;
                }
            }
        }
        let img = GrayImage::from_fn(w as u32, h as u32, |x, y| {
            Luma([255 * m.bits[y as usize * w + x as usize]])
        });
        let want = imageproc::morphology::open(&img, Norm::LInf, 1);
        m.open();
        for y in 1..h - 1 {
            for x in 1..w - 1 {
                let theirs = u8::from(want.get_pixel(x as u32, y as u32)[0] > 0);
                assert_eq!(m.bits[y * w + x], theirs, "({x}, {y})");
            }
        }
        assert!(m.count() > 100, "the test keeps blobs: {}", m.count());
    }

    #[test]
    fn opening_within_a_region_equals_opening_the_whole() {
        let mut rng = rand_xoshiro::Xoshiro256PlusPlus::seed_from_u64(5);
        let (w, h) = (40, 30);
        // regions touching the image's edges, one pixel wide or high, and inside it
        for r in [
            Region {
                x: (0, 40),
                y: (0, 30),
            },
            Region {
                x: (0, 17),
                y: (9, 30),
            },
            Region {
                x: (5, 6),
                y: (3, 25),
            },
            Region {
                x: (3, 35),
                y: (12, 13),
            },
            Region {
                x: (7, 31),
                y: (4, 22),
            },
        ] {
            let mut m = Mask::new(w, h);
            for y in r.y.0..r.y.1 {
                for x in r.x.0..r.x.1 {
                    m.bits[y * w + x] = u8::from(rng.random_range(0..10) < 7);
                }
            }
            let mut whole = Mask::new(w, h);
            whole.bits.copy_from_slice(&m.bits);
            whole.open();
            m.open_within(r);
            assert_eq!(rows(&m), rows(&whole), "{r:?}");
        }
        // a region past the image is clipped; an empty one changes nothing
        let mut m = from_rows(&["...", "###", "###", "###"]);
        m.open_within(Region {
            x: (0, 9),
            y: (1, 9),
        });
        assert_eq!(rows(&m), ["...", "###", "###", "###"]);
        m.open_within(Region {
            x: (2, 2),
            y: (0, 3),
        });
        assert_eq!(m.count(), 9);
    }
}
