//! An image rectangle the stages confine their work to.
//!
//! Objects are found only over the table, and the table fills a part of the image (a fifth of
//! it in the default scene), so the colour map, the mask, its clean-up and the blobs run over
//! the rectangle that holds the table's top and what stands on it, not over the whole frame.

/// Columns `x.0..x.1` and rows `y.0..y.1` (ends excluded) of a `width` x `height` image.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Region {
    /// First column and one past the last.
    pub x: (usize, usize),
    /// First row and one past the last.
    pub y: (usize, usize),
}

impl Region {
    /// The whole of a `width` x `height` image.
    pub fn whole(width: usize, height: usize) -> Self {
        Self {
            x: (0, width),
            y: (0, height),
        }
    }

    /// The pixels covering `[u0, u1] x [v0, v1]` (image coordinates, any order), grown by `pad`
    /// pixels each way and clipped to a `width` x `height` image; empty when it misses it.
    /// Non-finite bounds give the whole image.
    pub fn covering(
        (u0, u1): (f32, f32),
        (v0, v1): (f32, f32),
        pad: usize,
        width: usize,
        height: usize,
    ) -> Self {
        if ![u0, u1, v0, v1].iter().all(|c| c.is_finite()) {
            return Self::whole(width, height);
        }
        let span = |a: f32, b: f32, n: usize| {
            let (lo, hi) = (a.min(b).floor(), a.max(b).floor());
            let pad = pad as f32;
            // clipped in f32 first, so a far-off bound cannot overflow the cast
            let first = (lo - pad).clamp(0.0, n as f32) as usize;
            let end = (hi + 1.0 + pad).clamp(0.0, n as f32) as usize;
            (first, end.max(first))
        };
        Self {
            x: span(u0, u1, width),
            y: span(v0, v1, height),
        }
    }

    /// The part of it inside a `width` x `height` image (empty, never inverted, when it
    /// misses the image or ends before it starts).
    pub fn clipped(&self, width: usize, height: usize) -> Self {
        let span = |(a, b): (usize, usize), n: usize| (a.min(n), b.min(n).max(a.min(n)));
        Self {
            x: span(self.x, width),
            y: span(self.y, height),
        }
    }

    /// Its pixels (none for an inverted one).
    pub fn area(&self) -> usize {
        self.x.1.saturating_sub(self.x.0) * self.y.1.saturating_sub(self.y.0)
    }

    /// Whether it holds no pixel.
    pub fn is_empty(&self) -> bool {
        self.area() == 0
    }

    /// Whether pixel `(u, v)` lies in it.
    pub fn contains(&self, u: usize, v: usize) -> bool {
        (self.x.0..self.x.1).contains(&u) && (self.y.0..self.y.1).contains(&v)
    }

    /// Whether it lies inside a `width` x `height` image.
    pub fn fits(&self, width: usize, height: usize) -> bool {
        self.x.0 <= self.x.1 && self.x.1 <= width && self.y.0 <= self.y.1 && self.y.1 <= height
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_covering_rectangle_is_padded_and_clipped() {
        // pixels 10.0-12.99 and 20.0-20.99 are covered, then a pixel more each way
        let r = Region::covering((12.5, 10.2), (20.0, 20.9), 1, 640, 480);
        assert_eq!(
            r,
            Region {
                x: (9, 14),
                y: (19, 22)
            }
        );
        assert_eq!(r.area(), 15);
        assert!(r.contains(9, 19) && r.contains(13, 21));
        assert!(!r.contains(14, 21) && !r.contains(13, 22));
        // over the image's edges, it is clipped
        let r = Region::covering((-50.0, 700.0), (470.0, 1e30), 2, 640, 480);
        assert_eq!(
            r,
            Region {
                x: (0, 640),
                y: (468, 480)
            }
        );
        // beside it, it is empty
        let r = Region::covering((-50.0, -10.0), (10.0, 20.0), 2, 640, 480);
        assert!(r.is_empty() && r.fits(640, 480));
        // clipped to a smaller image
        let r = Region {
            x: (100, 700),
            y: (10, 20),
        }
        .clipped(640, 15);
        assert_eq!(
            r,
            Region {
                x: (100, 640),
                y: (10, 15)
            }
        );
        let r = Region {
            x: (50, 20),
            y: (700, 800),
        }
        .clipped(640, 480);
        assert_eq!(
            r,
            Region {
                x: (50, 50),
                y: (480, 480)
            }
        );
        assert!(r.is_empty() && r.fits(640, 480));
        // a bound at infinity or NaN gives the whole image
        assert_eq!(
            Region::covering((0.0, f32::NAN), (0.0, 1.0), 0, 640, 480),
            Region::whole(640, 480)
        );
    }
}
