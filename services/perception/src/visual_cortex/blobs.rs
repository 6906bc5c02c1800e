//! Blob analysis (thesis 3.3.2.1: "the objects in the scene are detected using blob analysis"):
//! the connected components of a mask, 8-connected, each with its area, bounding box and
//! centroid.
//!
//! Two passes over the mask with a union-find of provisional labels, in buffers sized at start
//! (a mask of n pixels has at most n/2 + 1 provisional labels with 8-connectivity).

use super::mask::Mask;
use crate::region::Region;

/// Label of a clear pixel.
pub const UNLABELLED: u32 = 0;

/// One connected component.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Blob {
    /// Its label in [`Blobs::labels`] (1, 2, ...).
    pub label: u32,
    /// Pixels.
    pub area: u32,
    /// Leftmost and rightmost column.
    pub x: (u32, u32),
    /// Top and bottom row.
    pub y: (u32, u32),
    /// Sums of the pixels' columns and rows (for the centroid).
    pub sum: (u64, u64),
}

impl Blob {
    /// Bounding box width in pixels.
    pub fn width(&self) -> u32 {
        self.x.1 - self.x.0 + 1
    }

    /// Bounding box height in pixels.
    pub fn height(&self) -> u32 {
        self.y.1 - self.y.0 + 1
    }

    /// The centroid, pixel-centre coordinates.
    pub fn centroid(&self) -> (f32, f32) {
        let n = self.area.max(1) as f64;
        (
            (self.sum.0 as f64 / n + 0.5) as f32,
            (self.sum.1 as f64 / n + 0.5) as f32,
        )
    }
}

/// The labeller's buffers and its last result.
pub struct Blobs {
    width: usize,
    /// Per pixel: its blob's label (1..=blob count, in order of each blob's first pixel), or
    /// [`UNLABELLED`].
    pub labels: Vec<u32>,
    parent: Vec<u32>,
    /// Per provisional root: its final label.
    remap: Vec<u32>,
    blobs: Vec<Blob>,
    /// Where the last call labelled (labels elsewhere are all clear).
    last: Region,
}

impl Blobs {
    /// Buffers for masks of this size.
    pub fn new(width: usize, height: usize) -> Self {
        let n = width * height;
        let most = n / 2 + 2;
        Self {
            width,
            labels: vec![UNLABELLED; n],
            parent: Vec::with_capacity(most),
            remap: Vec::with_capacity(most),
            blobs: Vec::with_capacity(most),
            last: Region::whole(0, 0),
        }
    }

    /// The blobs of the last [`Blobs::label`], in order of their first pixel (top row first).
    pub fn blobs(&self) -> &[Blob] {
        &self.blobs
    }

    fn root(parent: &mut [u32], mut a: u32) -> u32 {
        while parent[a as usize] != a {
            // path halving
            let p = parent[a as usize];
            parent[a as usize] = parent[p as usize];
            a = p;
        }
        a
    }

    fn union(parent: &mut [u32], a: u32, b: u32) -> u32 {
        let (ra, rb) = (Self::root(parent, a), Self::root(parent, b));
        // the smaller label stays the root, so roots come in first-pixel order
        let (lo, hi) = if ra < rb { (ra, rb) } else { (rb, ra) };
        parent[hi as usize] = lo;
        lo
    }

    /// Labels `mask`'s connected components.
    ///
    /// # Panics
    /// If `mask` is not the size these buffers were made for (a programming error).
    pub fn label(&mut self, mask: &Mask) {
        self.label_by(mask, |_, _| true);
    }

    /// Labels `mask`'s connected components, two neighbouring set pixels (their indices) being
    /// connected only where `joined` says so: a depth edge between two touching blocks, say.
    ///
    /// # Panics
    /// If `mask` is not the size these buffers were made for (a programming error).
    pub fn label_by(&mut self, mask: &Mask, joined: impl Fn(usize, usize) -> bool) {
        let whole = Region::whole(mask.width, mask.height);
        self.label_by_within(mask, whole, joined);
    }

    /// [`Blobs::label_by`] of a mask whose set pixels all lie in `region`, working there only:
    /// the same labels and blobs (labels run in the same raster order, and a neighbour outside
    /// the region is clear). Labels left from the last call outside `region` are cleared, so
    /// [`Blobs::labels`] is the whole image's. A region reaching outside the image is clipped.
    ///
    /// # Panics
    /// As [`Blobs::label_by`].
    pub fn label_by_within(
        &mut self,
        mask: &Mask,
        region: Region,
        joined: impl Fn(usize, usize) -> bool,
    ) {
        let w = self.width;
        assert_eq!(mask.bits.len(), self.labels.len(), "the mask's size");
        let h = self.labels.len() / w.max(1);
        let r = region.clipped(w, h);
        let (x0, x1) = r.x;
        for y in self.last.y.0..self.last.y.1 {
            self.labels[y * w + self.last.x.0..y * w + self.last.x.1].fill(UNLABELLED);
        }
        self.last = r;
        self.parent.clear();
        self.parent.push(UNLABELLED);
        for y in r.y.0..r.y.1 {
            for x in x0..x1 {
                let i = y * w + x;
                if mask.bits[i] == 0 {
                    self.labels[i] = UNLABELLED;
                    continue;
                }
                let mut found = UNLABELLED;
                let mut take = |j: usize, l: u32, parent: &mut Vec<u32>| {
                    if l != UNLABELLED && joined(j, i) {
                        found = if found == UNLABELLED {
                            Self::root(parent, l)
                        } else {
                            Self::union(parent, found, l)
                        };
                    }
                };
                if x > x0 {
                    take(i - 1, self.labels[i - 1], &mut self.parent);
                }
                if y > r.y.0 {
                    let above = i - w;
                    if x > x0 {
                        take(above - 1, self.labels[above - 1], &mut self.parent);
                    }
                    take(above, self.labels[above], &mut self.parent);
                    if x + 1 < x1 {
                        take(above + 1, self.labels[above + 1], &mut self.parent);
                    }
                }
                self.labels[i] = if found == UNLABELLED {
                    let l = self.parent.len() as u32;
                    self.parent.push(l);
                    l
                } else {
                    found
                };
            }
        }
        // final labels in order of the roots (first pixels), and each blob's figures
        self.remap.clear();
        self.remap.resize(self.parent.len(), UNLABELLED);
        self.blobs.clear();
        for l in 1..self.parent.len() as u32 {
            let root = Self::root(&mut self.parent, l);
            if root == l {
                let label = self.blobs.len() as u32 + 1;
                self.remap[l as usize] = label;
                self.blobs.push(Blob {
                    label,
                    area: 0,
                    x: (u32::MAX, 0),
                    y: (u32::MAX, 0),
                    sum: (0, 0),
                });
            }
        }
        for y in r.y.0..r.y.1 {
            for x in x0..x1 {
                let l = &mut self.labels[y * w + x];
                if *l == UNLABELLED {
                    continue;
                }
                let root = Self::root(&mut self.parent, *l);
                *l = self.remap[root as usize];
                let b = &mut self.blobs[*l as usize - 1];
                let (x, y) = (x as u32, y as u32);
                b.area += 1;
                b.x = (b.x.0.min(x), b.x.1.max(x));
                b.y = (b.y.0.min(y), b.y.1.max(y));
                b.sum = (b.sum.0 + u64::from(x), b.sum.1 + u64::from(y));
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use image::{GrayImage, Luma};
    use imageproc::region_labelling::{Connectivity, connected_components};
    use rand::{RngExt, SeedableRng};

    fn mask(rows: &[&str]) -> Mask {
        let mut m = Mask::new(rows[0].len(), rows.len());
        for (y, r) in rows.iter().enumerate() {
            for (x, c) in r.chars().enumerate() {
                m.bits[y * m.width + x] = u8::from(c == '#');
            }
        }
        m
    }

    #[test]
    fn a_u_shape_a_diagonal_and_a_dot_by_hand() {
        // the U's arms get separate provisional labels that its bottom row joins; the
        // diagonal is one blob by 8-connectivity
        let m = mask(&["#.#....#", "#.#...#.", "###..#..", "........", "...#...."]);
        let mut b = Blobs::new(m.width, m.height);
        b.label(&m);
        let blobs = b.blobs();
        assert_eq!(blobs.len(), 3, "{blobs:?}");
        let u = blobs[0];
        assert_eq!((u.area, u.x, u.y), (7, (0, 2), (0, 2)));
        assert_eq!((u.width(), u.height()), (3, 3));
        // centroid of the U: columns 0,0,0,1,2,2,2 -> 1; rows 0,1,2,2,0,1,2 -> 8/7
        let (cx, cy) = u.centroid();
        assert!((cx - 1.5).abs() < 1e-6 && (cy - (8.0 / 7.0 + 0.5)).abs() < 1e-6);
        let d = blobs[1];
        assert_eq!((d.area, d.x, d.y), (3, (5, 7), (0, 2)));
        assert_eq!((blobs[2].area, blobs[2].x, blobs[2].y), (1, (3, 3), (4, 4)));
        assert_eq!(b.labels[2 * 8 + 1], 1);
        assert_eq!(b.labels[8 + 6], 2);
        assert_eq!(b.labels[4 * 8 + 3], 3);
        assert_eq!(b.labels[3 * 8], UNLABELLED);
    }

    #[test]
    fn labels_agree_with_imageproc_on_random_masks() {
        let mut rng = rand_xoshiro::Xoshiro256PlusPlus::seed_from_u64(9);
        for round in 0..20 {
            let (w, h) = (rng.random_range(1..70), rng.random_range(1..50));
            let density = rng.random_range(0.2..0.7);
            let mut m = Mask::new(w, h);
            for b in &mut m.bits {
                *b = u8::from(rng.random_bool(density));
            }
            let img = GrayImage::from_fn(w as u32, h as u32, |x, y| {
                Luma([m.bits[y as usize * w + x as usize]])
            });
            let theirs = connected_components(&img, Connectivity::Eight, Luma([0u8]));
            let mut b = Blobs::new(w, h);
            b.label(&m);
            // the same partition: a one-to-one map between the two labellings
            let mut to_theirs = vec![None; b.blobs().len() + 1];
            let mut areas = vec![0u32; b.blobs().len() + 1];
            for (i, &l) in b.labels.iter().enumerate() {
                let t = theirs.get_pixel((i % w) as u32, (i / w) as u32)[0];
                assert_eq!(l == UNLABELLED, t == 0, "round {round}, pixel {i}");
                if l != UNLABELLED {
                    let seen = to_theirs[l as usize].get_or_insert(t);
                    assert_eq!(*seen, t, "round {round}: blob {l} spans two of theirs");
                    areas[l as usize] += 1;
                }
            }
            let mut mapped: Vec<u32> = to_theirs.iter().flatten().copied().collect();
            let n = mapped.len();
            mapped.sort_unstable();
            mapped.dedup();
            assert_eq!(
                mapped.len(),
                n,
                "round {round}: two blobs map to one of theirs"
            );
            for blob in b.blobs() {
                assert_eq!(blob.area, areas[blob.label as usize]);
            }
        }
    }

    #[test]
    fn a_cut_between_neighbours_splits_a_blob() {
        // one 4x3 rectangle; pixels left of column 2 and from column 2 on are never joined
        let m = mask(&["####", "####", "####"]);
        let mut b = Blobs::new(4, 3);
        b.label_by(&m, |a, c| (a % 4 < 2) == (c % 4 < 2));
        assert_eq!(b.blobs().len(), 2);
        assert_eq!((b.blobs()[0].x, b.blobs()[1].x), ((0, 1), (2, 3)));
        assert_eq!((b.blobs()[0].area, b.blobs()[1].area), (6, 6));
    }

    #[test]
    fn an_empty_and_a_full_mask() {
        let mut b = Blobs::new(5, 4);
        b.label(&Mask::new(5, 4));
        assert!(b.blobs().is_empty());
        let mut full = Mask::new(5, 4);
        full.bits.fill(1);
        b.label(&full);
        assert_eq!(b.blobs().len(), 1);
        assert_eq!(b.blobs()[0].area, 20);
    }

    #[test]
    fn labelling_within_a_region_equals_labelling_the_whole() {
        let mut rng = rand_xoshiro::Xoshiro256PlusPlus::seed_from_u64(21);
        let (w, h) = (50, 40);
        // one labeller across all rounds, so each round starts from the last one's labels
        let mut within = Blobs::new(w, h);
        for round in 0..12 {
            let (x0, y0) = (rng.random_range(0..w), rng.random_range(0..h));
            let r = Region {
                x: (x0, rng.random_range(x0..=w)),
                y: (y0, rng.random_range(y0..=h)),
            };
            let mut m = Mask::new(w, h);
            for y in r.y.0..r.y.1 {
                for x in r.x.0..r.x.1 {
                    m.bits[y * w + x] = u8::from(rng.random_bool(0.5));
                }
            }
            let mut whole = Blobs::new(w, h);
            // a depth-like rule too: pixels join only within the same tenth of the columns
            let rule = |a: usize, b: usize| (a % w) / 5 == (b % w) / 5;
            whole.label_by(&m, rule);
            within.label_by_within(&m, r, rule);
            assert_eq!(within.labels, whole.labels, "round {round}, {r:?}");
            assert_eq!(within.blobs(), whole.blobs(), "round {round}");
        }
    }
}
