//! The table top, found from depth: the region of interest the objects lie in (thesis 3.3.2.1,
//! "valid objects are determined in a region of interest").
//!
//! 1. **Up** comes from the Kinect's accelerometer (gravity's reaction, in the camera's axes).
//! 2. **The height**: a histogram of the depth points' heights within the robot's reach. The top
//!    is the highest height (nearest below the camera) whose 3 cm window holds enough points: a
//!    block's top is too small to qualify, and the floor lies lower.
//! 3. **The plane, fitted**: an accelerometer is off by a degree or so (the world's, like a real
//!    one, reads a swaying head), which over half a metre of table smears its height over 2-3 cm.
//!    So the plane is fitted to the points near the rough height (their height regressed on
//!    where they lie, along and across), twice, the second time with a tighter band.
//! 4. **The footprint**: the extent of the points on the plane along the camera's forward
//!    direction and across it, the extreme 1% at either end trimmed (stray points at the top's
//!    height elsewhere).
//!
//! All buffers are sized at start.

use glam::Vec3;

use bica_hw::camera::Intrinsics;

use crate::region::Region;
use crate::thalamus::depth::DepthImage;

/// What the search looks at, metres unless named otherwise.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TableSearch {
    /// Horizontal distance from the camera within which the table may lie (the robot's reach
    /// and a little more): nearest and farthest.
    pub range_m: (f32, f32),
    /// How far below the camera the top may lie: least and most.
    pub below_camera_m: (f32, f32),
    /// Height bins of the histogram (its windows are three bins).
    pub bin_m: f32,
    /// Points within this of the fitted plane belong to it.
    pub on_plane_m: f32,
    /// Fewest points a height's window must hold (of the sampled ones) to be the top.
    pub min_points: u32,
    /// Sample every `stride`-th pixel in each direction.
    pub stride: usize,
}

impl Default for TableSearch {
    fn default() -> Self {
        Self {
            range_m: (0.5, 1.6),
            below_camera_m: (0.05, 1.2),
            bin_m: 0.01,
            on_plane_m: 0.01,
            min_points: 1500,
            stride: 2,
        }
    }
}

/// The table top: a horizontal plane and its footprint.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Table {
    /// Up, unit, in skeleton space.
    pub up: Vec3,
    /// The camera's forward direction along the table (horizontal, unit).
    pub forward: Vec3,
    /// Across the table, to the camera's left (horizontal, unit): `up x forward`.
    pub left: Vec3,
    /// The top's height along `up` (a point `p` is `p.dot(up) - height` above it): negative,
    /// as the top lies below the camera.
    pub height: f32,
    /// The footprint along `forward`: nearest and farthest edge.
    pub forward_m: (f32, f32),
    /// The footprint along `left`: rightmost and leftmost edge.
    pub left_m: (f32, f32),
    /// Sampled points on the top.
    pub points: u32,
}

impl Table {
    /// How far `p` is above the top.
    pub fn above(&self, p: Vec3) -> f32 {
        p.dot(self.up) - self.height
    }

    /// Whether `p`'s foot on the plane lies within the footprint, grown by `margin`.
    pub fn over(&self, p: Vec3, margin: f32) -> bool {
        let (f, l) = (p.dot(self.forward), p.dot(self.left));
        f >= self.forward_m.0 - margin
            && f <= self.forward_m.1 + margin
            && l >= self.left_m.0 - margin
            && l <= self.left_m.1 + margin
    }

    /// The image rectangle that holds every point over the footprint grown by `margin_m` and
    /// from the top up to `max_above_m` above it: the bounds of that box's eight corners seen
    /// by `camera` (a box wholly in front of the camera projects inside its corners' hull),
    /// padded by two pixels. The whole image when a corner is not in front of the camera.
    pub fn image_region(&self, camera: &Intrinsics, margin_m: f32, max_above_m: f32) -> Region {
        let whole = Region::whole(camera.width, camera.height);
        let (f, l) = (
            (self.forward_m.0 - margin_m, self.forward_m.1 + margin_m),
            (self.left_m.0 - margin_m, self.left_m.1 + margin_m),
        );
        let mut u = (f32::INFINITY, f32::NEG_INFINITY);
        let mut v = u;
        for (along, across) in [(f.0, l.0), (f.0, l.1), (f.1, l.0), (f.1, l.1)] {
            for above in [0.0, max_above_m] {
                let corner =
                    self.forward * along + self.left * across + self.up * (self.height + above);
                let Some(px) = camera.project(corner) else {
                    return whole;
                };
                u = (u.0.min(px.x), u.1.max(px.x));
                v = (v.0.min(px.y), v.1.max(px.y));
            }
        }
        Region::covering(u, v, 2, camera.width, camera.height)
    }
}

/// Why no table was found.
#[derive(Debug, Clone, Copy, PartialEq, thiserror::Error)]
pub enum NoTable {
    /// The accelerometer does not read about 1 g.
    #[error("the accelerometer reads {0:.2} m/s^2, not about 9.8: no up direction")]
    NoGravity(f32),
    /// The camera looks straight up or down: no forward direction along a horizontal plane.
    #[error("the camera looks along the vertical: no forward direction")]
    Vertical,
    /// No height holds enough points.
    #[error("no horizontal surface within reach ({0} points at the best height)")]
    TooFewPoints(u32),
    /// The frame was seen for the person only ([`crate::pipeline::Pipeline::see_person`]).
    #[error("the table was not looked for")]
    NotLooked,
}

/// Bins of the footprint's histograms: 1 cm over +-4 m.
const FOOT_BINS: usize = 800;
const FOOT_BIN_M: f32 = 0.01;

/// The table finder's buffers.
pub struct TableFinder {
    search: TableSearch,
    heights: Vec<u32>,
    forward: Vec<u32>,
    left: Vec<u32>,
    /// The sampled points within reach, then those near the rough height: the fits and the
    /// footprint run over these rather than over the image again.
    points: Vec<Vec3>,
}

/// How far from the rough height a point is kept for the fits (m): wider than the first fit's
/// band (two bins) by what a tilted table's far corner can differ from the level plane.
const KEEP_BAND_M: f32 = 0.06;

impl TableFinder {
    /// A finder with these settings.
    pub fn new(search: TableSearch) -> Self {
        let bins = ((search.below_camera_m.1 - search.below_camera_m.0) / search.bin_m).ceil();
        Self {
            search,
            heights: vec![0; (bins.max(1.0) as usize) + 1],
            forward: vec![0; FOOT_BINS],
            left: vec![0; FOOT_BINS],
            points: Vec::new(),
        }
    }

    /// The table in this depth image, with `accel` the accelerometer's reading (skeleton-space
    /// axes, m/s^2; it reads gravity's reaction, which points up).
    pub fn find(&mut self, depth: &DepthImage, accel: Vec3) -> Result<Table, NoTable> {
        let g = accel.length();
        if !(7.0..=12.5).contains(&g) {
            return Err(NoTable::NoGravity(if g.is_finite() { g } else { 0.0 }));
        }
        let up = accel / g;
        let mut plane = Plane::level(up, 0.0).ok_or(NoTable::Vertical)?;
        plane.height = self.rough_height(depth, up)?;
        // the plane fitted to the points near it, in narrowing bands: the table's front edge
        // (its thickness, seen from above) drops away from the top, and the first, wide band
        // holds some of it
        let on = self.search.on_plane_m;
        for band in [2.0 * self.search.bin_m, on, 0.6 * on] {
            plane = self.fit(&plane, band).unwrap_or(plane);
        }
        let (near2, far2) = self.range2();
        self.forward.fill(0);
        self.left.fill(0);
        let mut n = 0u32;
        for &p in &self.points {
            let height = p.dot(plane.up);
            let d2 = (p - plane.up * height).length_squared();
            if (height - plane.height).abs() > self.search.on_plane_m || d2 < near2 || d2 > far2 {
                continue;
            }
            n += 1;
            let (f, l) = (foot_bin(p.dot(plane.forward)), foot_bin(p.dot(plane.left)));
            if f < FOOT_BINS && l < FOOT_BINS {
                self.forward[f] += 1;
                self.left[l] += 1;
            }
        }
        Ok(Table {
            up: plane.up,
            forward: plane.forward,
            left: plane.left,
            height: plane.height,
            forward_m: trimmed_extent(&self.forward),
            left_m: trimmed_extent(&self.left),
            points: n,
        })
    }

    /// The squared nearest and farthest horizontal distance searched.
    fn range2(&self) -> (f32, f32) {
        let (a, b) = self.search.range_m;
        (a * a, b * b)
    }

    /// The top's height along `up` from the histogram: the highest 3-bin window holding enough
    /// points, moved down to the fullest window next to it.
    fn rough_height(&mut self, depth: &DepthImage, up: Vec3) -> Result<f32, NoTable> {
        let s = self.search;
        let (near2, far2) = self.range2();
        let stride = s.stride.max(1);
        let (w, h) = (depth.intrinsics().width, depth.intrinsics().height);
        self.heights.fill(0);
        self.points.clear();
        // room for every sample: this allocates at the first frame only
        self.points.reserve(w.div_ceil(stride) * h.div_ceil(stride));
        let bins = self.heights.len();
        for row in (0..h).step_by(stride).filter_map(|v| depth.row(v)) {
            for u in (0..w).step_by(stride) {
                let Some(p) = row.point(u) else { continue };
                let below = -p.dot(up);
                let d2 = (p + up * below).length_squared();
                if d2 < near2 || d2 > far2 {
                    continue;
                }
                self.points.push(p);
                if below < s.below_camera_m.0 {
                    continue;
                }
                let bin = ((below - s.below_camera_m.0) / s.bin_m) as usize;
                if bin < bins {
                    self.heights[bin] += 1;
                }
            }
        }
        let windows = self.heights.windows(3).map(|w| w[0] + w[1] + w[2]);
        let Some(mut best) = windows.clone().position(|c| c >= s.min_points) else {
            return Err(NoTable::TooFewPoints(windows.max().unwrap_or(0)));
        };
        let count = |b: usize| self.heights[b..b + 3].iter().sum::<u32>();
        while best + 3 < bins && count(best + 1) > count(best) {
            best += 1;
        }
        let height = -(s.below_camera_m.0 + (best as f32 + 1.5) * s.bin_m);
        self.points
            .retain(|p| (p.dot(up) - height).abs() <= KEEP_BAND_M);
        Ok(height)
    }

    /// The plane fitted to the sampled points within `band` of `plane`: their heights
    /// regressed on where they lie along and across it, `h = a f + b l + c`; `None` for too few
    /// points or a degenerate spread.
    fn fit(&self, plane: &Plane, band: f32) -> Option<Plane> {
        let (near2, far2) = self.range2();
        // sums over (f, l, 1) x (f, l, 1) and (f, l, 1) x height, in f64
        let mut m = [[0.0f64; 3]; 3];
        let mut r = [0.0f64; 3];
        let mut n = 0u32;
        for &p in &self.points {
            let height = p.dot(plane.up);
            let d2 = (p - plane.up * height).length_squared();
            if (height - plane.height).abs() > band || d2 < near2 || d2 > far2 {
                continue;
            }
            let x = [
                f64::from(p.dot(plane.forward)),
                f64::from(p.dot(plane.left)),
                1.0,
            ];
            for i in 0..3 {
                for j in 0..3 {
                    m[i][j] += x[i] * x[j];
                }
                r[i] += x[i] * f64::from(height);
            }
            n += 1;
        }
        if n < self.search.min_points {
            return None;
        }
        let [a, b, c] = solve3(m, r)?;
        // points on the plane satisfy p.up - a p.forward - b p.left = c
        let normal = plane.up.as_dvec3() - a * plane.forward.as_dvec3() - b * plane.left.as_dvec3();
        let len = normal.length();
        Plane::level((normal / len).as_vec3(), (c / len) as f32)
    }
}

/// A horizontal plane with the directions along it.
#[derive(Debug, Clone, Copy)]
struct Plane {
    up: Vec3,
    forward: Vec3,
    left: Vec3,
    height: f32,
}

impl Plane {
    /// The plane of normal `up` at `height`, `forward` the optical axis laid onto it; `None`
    /// when the camera looks along `up`.
    fn level(up: Vec3, height: f32) -> Option<Plane> {
        let forward = (Vec3::Z - up * up.z).try_normalize()?;
        Some(Plane {
            up,
            forward,
            left: up.cross(forward),
            height,
        })
    }
}

/// Solves the 3x3 system `m x = r` by Cramer's rule; `None` when it is (nearly) singular.
fn solve3(m: [[f64; 3]; 3], r: [f64; 3]) -> Option<[f64; 3]> {
    let det = |a: [[f64; 3]; 3]| {
        a[0][0] * (a[1][1] * a[2][2] - a[1][2] * a[2][1])
            - a[0][1] * (a[1][0] * a[2][2] - a[1][2] * a[2][0])
            + a[0][2] * (a[1][0] * a[2][1] - a[1][1] * a[2][0])
    };
    let d = det(m);
    let scale = m
        .iter()
        .flatten()
        .map(|v| v.abs())
        .fold(0.0, f64::max)
        .max(1e-300);
    if !d.is_finite() || d.abs() < 1e-12 * scale * scale * scale {
        return None;
    }
    let mut out = [0.0; 3];
    for (k, o) in out.iter_mut().enumerate() {
        let mut a = m;
        for (row, &v) in a.iter_mut().zip(&r) {
            row[k] = v;
        }
        *o = det(a) / d;
    }
    out.iter().all(|v| v.is_finite()).then_some(out)
}

/// The footprint histogram's bin of a coordinate, or `FOOT_BINS` off its range.
fn foot_bin(x: f32) -> usize {
    let b = (x / FOOT_BIN_M).floor() + (FOOT_BINS / 2) as f32;
    if (0.0..FOOT_BINS as f32).contains(&b) {
        b as usize
    } else {
        FOOT_BINS
    }
}

/// The extent a footprint histogram covers, the extreme 1% of its points at either end left out.
fn trimmed_extent(hist: &[u32]) -> (f32, f32) {
    let total: u32 = hist.iter().sum();
    let cut = total / 100;
    let (mut lo, mut acc) = (0, 0);
    while lo < hist.len() && acc + hist[lo] <= cut {
        acc += hist[lo];
        lo += 1;
    }
    let (mut hi, mut acc) = (hist.len(), 0);
    while hi > lo && acc + hist[hi - 1] <= cut {
        acc += hist[hi - 1];
        hi -= 1;
    }
    let at = |b: usize| (b as f32 - FOOT_BINS as f32 / 2.0) * FOOT_BIN_M;
    (at(lo), at(hi))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_three_by_three_system_by_hand() {
        // x + y + z = 6, 2y + 5z = -4, 2x + 5y - z = 27: x = 5, y = 3, z = -2
        let m = [[1.0, 1.0, 1.0], [0.0, 2.0, 5.0], [2.0, 5.0, -1.0]];
        let x = solve3(m, [6.0, -4.0, 27.0]).unwrap();
        for (got, want) in x.iter().zip([5.0, 3.0, -2.0]) {
            assert!((got - want).abs() < 1e-12, "{x:?}");
        }
        assert_eq!(
            solve3(
                [[1.0, 2.0, 3.0], [2.0, 4.0, 6.0], [0.0, 0.0, 1.0]],
                [1.0; 3]
            ),
            None
        );
    }

    #[test]
    fn a_footprint_leaves_out_its_extreme_percent() {
        let mut hist = vec![0u32; FOOT_BINS];
        // 1000 points from -0.30 to +0.29 m, and 5 strays far out at +2 m
        for h in &mut hist[foot_bin(-0.30)..foot_bin(0.295)] {
            *h += 1000 / 60;
        }
        hist[foot_bin(2.0)] += 5;
        let (lo, hi) = trimmed_extent(&hist);
        assert!(
            (lo + 0.30).abs() < 0.011 && (hi - 0.30).abs() < 0.011,
            "{lo} {hi}"
        );
        assert_eq!(foot_bin(-4.01), FOOT_BINS);
        assert_eq!(foot_bin(f32::NAN), FOOT_BINS);
    }

    #[test]
    fn no_gravity_or_no_surface_is_an_error() {
        let depth = DepthImage::new(bica_hw::camera::RGB);
        let mut finder = TableFinder::new(TableSearch::default());
        assert!(matches!(
            finder.find(&depth, Vec3::ZERO),
            Err(NoTable::NoGravity(_))
        ));
        assert!(matches!(
            finder.find(&depth, Vec3::splat(f32::NAN)),
            Err(NoTable::NoGravity(_))
        ));
        assert!(matches!(
            finder.find(&depth, Vec3::Z * 9.8),
            Err(NoTable::Vertical)
        ));
        assert_eq!(
            finder.find(&depth, Vec3::Y * 9.8),
            Err(NoTable::TooFewPoints(0)),
            "no readings at all"
        );
    }

    fn level_table(forward_m: (f32, f32)) -> Table {
        Table {
            up: Vec3::Y,
            forward: Vec3::Z,
            left: Vec3::X,
            height: -0.5,
            forward_m,
            left_m: (-0.25, 0.25),
            points: 1,
        }
    }

    #[test]
    fn the_image_region_by_hand_holds_every_point_over_the_table() {
        let camera = Intrinsics {
            fx: 500.0,
            fy: 500.0,
            cx: 320.0,
            cy: 240.0,
            width: 640,
            height: 480,
        };
        let table = level_table((1.0, 1.5));
        // grown by 0.1 m: 0.9-1.6 m ahead, 0.35 m either side, 0-0.5 m above the top (which
        // lies 0.5 m below the camera). Its near corners at x = +-0.35, z = 0.9 project to
        // u = 320 -+ 500 * 0.35 / 0.9 = 125.6 and 514.4; its near bottom edge to
        // v = 240 + 500 * 0.5 / 0.9 = 517.8 (below the image); its top to v = 240.
        let r = table.image_region(&camera, 0.1, 0.5);
        assert_eq!(
            r,
            Region {
                x: (123, 517),
                y: (238, 480)
            }
        );
        let mut rng = rand_xoshiro::Xoshiro256PlusPlus::seed_from_u64(11);
        use rand::{RngExt, SeedableRng};
        for _ in 0..2000 {
            let p = Vec3::new(
                rng.random_range(-0.35..0.35),
                -0.5 + rng.random_range(0.0..0.5),
                rng.random_range(0.9..1.6),
            );
            assert!(table.over(p, 0.1) && (0.0..=0.5).contains(&table.above(p)));
            let px = camera.project(p).unwrap();
            if camera.contains(px) {
                assert!(r.contains(px.x as usize, px.y as usize), "{p} at {px}");
            }
        }
        // a footprint reaching behind the camera: the whole image
        let behind = level_table((-0.5, 1.5));
        assert_eq!(
            behind.image_region(&camera, 0.0, 0.1),
            Region::whole(640, 480)
        );
    }
}
