//! Binary masks and their morphological clean-up (thesis 3.3.2.1: "a threshold function is
//! applied on colour map image to acquire binary image").
//!
//! A mask is one byte a pixel, 1 set and 0 clear, row-major. Opening (an erosion, then a
//! dilation, with a 3x3 square) removes specks and one-pixel bridges between blobs; pixels
//! outside the image count as clear. Each pass is separable (a row pass and a column pass) and
//! works in buffers sized at start.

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
        self.pass(Op::Min);
        self.pass(Op::Max);
    }

    /// One 3x3 pass: rows into the scratch, then columns back.
    fn pass(&mut self, op: Op) {
        let (w, h) = (self.width, self.height);
        if w == 0 || h == 0 {
            return;
        }
        let f = op.f();
        for (src, dst) in self
            .bits
            .chunks_exact(w)
            .zip(self.scratch.chunks_exact_mut(w))
        {
            for x in 0..w {
                let l = if x > 0 { src[x - 1] } else { 0 };
                let r = if x + 1 < w { src[x + 1] } else { 0 };
                dst[x] = f(f(l, src[x]), r);
            }
        }
        for y in 0..h {
            let row = y * w;
            for x in 0..w {
                let up = if y > 0 { self.scratch[row - w + x] } else { 0 };
                let down = if y + 1 < h {
                    self.scratch[row + w + x]
                } else {
                    0
                };
                self.bits[row + x] = f(f(up, self.scratch[row + x]), down);
            }
        }
    }
}

#[derive(Clone, Copy)]
enum Op {
    Min,
    Max,
}

impl Op {
    fn f(self) -> fn(u8, u8) -> u8 {
        match self {
            Op::Min => |a, b| a.min(b),
            Op::Max => |a, b| a.max(b),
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
}
