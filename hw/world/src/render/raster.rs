//! The z-buffered triangle rasteriser: clipping in camera space, projection, exact fixed-point
//! coverage, and attribute planes for perspective-correct interpolation.
//!
//! Triangles are clipped against the near plane and a guard band a little wider than the image
//! (so nothing behind the camera or far off-screen reaches the fixed-point stage), projected,
//! snapped to 1/16 pixel and culled when they face away. Coverage is decided with integer edge
//! functions and a tie rule on edges, so triangles sharing an edge cover each pixel centre on it
//! exactly once (no cracks, no double cover). Attributes (1/z, and the normal times 1/z) are
//! planes over the pixel grid, evaluated directly at each pixel: a pixel's value depends only on
//! its triangle and its position, never on how the image is split between threads.

use bica_hw::camera::Intrinsics;
use glam::Vec3;

/// Sub-pixel steps per pixel of the snapped vertices.
const SUB: i64 = 16;
/// How far (pixels) beyond the image's edges triangles are kept before clipping them.
const GUARD: f32 = 32.0;
/// The near clipping plane, metres in front of the camera.
pub(crate) const NEAR_M: f32 = 0.05;
/// Most triangles one triangle becomes after clipping against five planes (an octagon's fan).
pub(crate) const MAX_SPLIT: usize = 6;

/// A linear function over the pixel grid: `c + gx * (col - col0) + gy * (row - row0)` at the
/// centre of pixel (col, row), with (col0, row0) the triangle's first column and row.
#[derive(Debug, Clone, Copy, Default)]
pub(crate) struct Plane {
    pub c: f32,
    pub gx: f32,
    pub gy: f32,
}

impl Plane {
    #[inline]
    pub fn at(&self, dx: f32, dy: f32) -> f32 {
        self.c + self.gx * dx + self.gy * dy
    }
}

/// A projected triangle ready to rasterise.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Tri {
    /// Vertices in 1/16 pixel, counter-clockwise in image coordinates (positive area).
    pub x: [i32; 3],
    pub y: [i32; 3],
    /// First and last column and row whose centres may be covered (inside the image).
    pub col0: i32,
    pub col1: i32,
    pub row0: i32,
    pub row1: i32,
    /// 1/z (1/metres) over the pixels.
    pub inv_z: Plane,
    /// The primitive it belongs to.
    pub prim: u32,
}

/// A vertex with what a view makes of it ([`View::vertex`]).
#[derive(Debug, Clone, Copy, Default)]
pub(crate) struct ViewVertex {
    pub v: ClipVertex,
    /// Whether the fields below are worked out yet.
    ready: bool,
    /// Bit k: outside clip plane k (a distance that is not a number counts as outside).
    outside: u8,
    /// Whether every clip distance is finite.
    finite: bool,
    /// Snapped image position and 1/z (meaningful only when inside every plane).
    sx: i32,
    sy: i32,
    iz: f32,
}

impl ViewVertex {
    /// A vertex not yet seen by a view.
    pub fn new(v: ClipVertex) -> Self {
        Self {
            v,
            ..Self::default()
        }
    }
}

/// One camera: the pinhole it projects through and the planes it clips against.
#[derive(Debug, Clone, Copy)]
pub(crate) struct View {
    fx: f32,
    fy: f32,
    cx: f32,
    cy: f32,
    width: i32,
    height: i32,
    /// Clip planes `n . p + d >= 0` (camera space): near, then the guard band's four sides.
    planes: [(Vec3, f32); 5],
}

/// A vertex being clipped: camera-space position and (world) normal.
#[derive(Debug, Clone, Copy, Default)]
pub(crate) struct ClipVertex {
    pub p: Vec3,
    pub n: Vec3,
}

impl View {
    /// A view through `intr` whose principal point is moved right by `extra_left` pixels and
    /// whose image is `extra_left + extra_right` wider.
    pub fn new(intr: &Intrinsics, extra_left: usize, extra_right: usize) -> Self {
        let cx = intr.cx + extra_left as f32;
        let w = (intr.width + extra_left + extra_right) as f32;
        let h = intr.height as f32;
        let (fx, fy, cy) = (intr.fx, intr.fy, intr.cy);
        // u = cx - fx x / z >= -G  <=>  (cx + G) z - fx x >= 0, and so on (z > 0 by then)
        let planes = [
            (Vec3::Z, -NEAR_M),
            (Vec3::new(-fx, 0.0, cx + GUARD), 0.0),
            (Vec3::new(fx, 0.0, w + GUARD - cx), 0.0),
            (Vec3::new(0.0, -fy, cy + GUARD), 0.0),
            (Vec3::new(0.0, fy, h + GUARD - cy), 0.0),
        ];
        Self {
            fx,
            fy,
            cx,
            cy,
            width: w as i32,
            height: intr.height as i32,
            planes,
        }
    }

    /// A vertex's clip tests and projection, worked out once for every triangle sharing it.
    pub fn vertex(&self, v: ClipVertex) -> ViewVertex {
        let (mut outside, mut finite) = (0u8, true);
        for (k, (n, d)) in self.planes.iter().enumerate() {
            let dist = n.dot(v.p) + d;
            // NaN is outside too (and not finite)
            let inside = dist >= 0.0;
            outside |= u8::from(!inside) << k;
            finite &= dist.is_finite();
        }
        let (sx, sy, iz) = self.project(v.p);
        ViewVertex {
            v,
            ready: true,
            outside,
            finite,
            sx,
            sy,
            iz,
        }
    }

    /// A camera-space point's snapped image position (1/16 pixel) and 1/z.
    #[inline]
    fn project(&self, p: Vec3) -> (i32, i32, f32) {
        // keep snapped coordinates inside the guard band (clipping leaves them there up to
        // rounding), so the integer arithmetic below has known bounds
        let lim_x = (self.width as f32 + 2.0 * GUARD) * SUB as f32;
        let lim_y = (self.height as f32 + 2.0 * GUARD) * SUB as f32;
        let z = p.z.max(NEAR_M * 0.5);
        let iz = 1.0 / z;
        let u = self.cx - self.fx * p.x * iz;
        let v = self.cy - self.fy * p.y * iz;
        let sx = round(u * SUB as f32).clamp(-lim_x, lim_x) as i32;
        let sy = round(v * SUB as f32).clamp(-lim_y, lim_y) as i32;
        (sx, sy, iz)
    }

    /// Clips, projects and culls one triangle (counter-clockwise seen from outside its solid),
    /// handing each visible piece to `emit` with the clipped vertices behind its corners.
    #[cfg(test)]
    pub fn setup(&self, tri: [ClipVertex; 3], prim: u32, emit: impl FnMut(Tri, [ClipVertex; 3])) {
        let mut verts = tri.map(ViewVertex::new);
        self.setup_vertices(&mut verts, [0, 1, 2], prim, emit);
    }

    /// [`Self::setup`] of the triangle `corners` of `verts`, each vertex clip-tested and
    /// projected ([`Self::vertex`]) the first time a triangle facing the eye uses it.
    pub fn setup_vertices(
        &self,
        verts: &mut [ViewVertex],
        corners: [u16; 3],
        prim: u32,
        mut emit: impl FnMut(Tri, [ClipVertex; 3]),
    ) {
        let corners = corners.map(usize::from);
        let tri = corners.map(|i| verts[i].v);
        // a triangle whose plane faces away from the eye (at the origin) is culled before any
        // clipping or projection: about half of every closed mesh. Only clear cases (by a
        // relative margin); edge-on ones are left to the exact test on the snapped corners.
        let (p0, p1, p2) = (tri[0].p, tri[1].p, tri[2].p);
        let normal = (p1 - p0).cross(p2 - p0);
        let facing = normal.dot(p0);
        // facing the eye (the sign alone) needs no lengths
        if facing > 0.0 && facing > 1e-3 * normal.length() * p0.length() {
            return;
        }
        for &i in &corners {
            if !verts[i].ready {
                verts[i] = self.vertex(verts[i].v);
            }
        }
        let corners = corners.map(|i| verts[i]);
        // wholly outside one plane, or not a number somewhere: nothing to draw
        let [a, b, c] = corners;
        if a.outside & b.outside & c.outside != 0 || !(a.finite && b.finite && c.finite) {
            return;
        }
        let clipped = (a.outside | b.outside | c.outside) != 0;
        let mut poly = [ClipVertex::default(); 9];
        let mut count = 3;
        poly[..3].copy_from_slice(&tri);
        if clipped {
            let mut scratch = [ClipVertex::default(); 9];
            for (n, d) in &self.planes {
                let mut out = 0;
                for i in 0..count {
                    let a = poly[i];
                    let b = poly[(i + 1) % count];
                    let (da, db) = (n.dot(a.p) + d, n.dot(b.p) + d);
                    if da >= 0.0 {
                        scratch[out] = a;
                        out += 1;
                    }
                    if (da >= 0.0) != (db >= 0.0) {
                        let t = da / (da - db);
                        scratch[out] = ClipVertex {
                            p: a.p + (b.p - a.p) * t,
                            n: a.n + (b.n - a.n) * t,
                        };
                        out += 1;
                    }
                }
                count = out;
                poly[..count].copy_from_slice(&scratch[..count]);
                if count < 3 {
                    return;
                }
            }
        }
        let mut sx = [0i32; 9];
        let mut sy = [0i32; 9];
        let mut iz = [0.0f32; 9];
        if clipped {
            for i in 0..count {
                (sx[i], sy[i], iz[i]) = self.project(poly[i].p);
            }
        } else {
            for (i, c) in corners.iter().enumerate() {
                (sx[i], sy[i], iz[i]) = (c.sx, c.sy, c.iz);
            }
        }
        for k in 1..count - 1 {
            // front faces are clockwise in image coordinates (v grows downward): swap two
            // corners so the kept triangle has positive area
            let idx = [0, k + 1, k];
            let (x, y) = (idx.map(|i| sx[i]), idx.map(|i| sy[i]));
            let area = i64::from(x[1] - x[0]) * i64::from(y[2] - y[0])
                - i64::from(y[1] - y[0]) * i64::from(x[2] - x[0]);
            if area <= 0 {
                continue;
            }
            // pixels whose centres (16 col + 8 in fixed point) lie inside the bounding box
            let first = |m: i32| -(-(i64::from(m) - SUB / 2)).div_euclid(SUB);
            let last = |m: i32| (i64::from(m) - SUB / 2).div_euclid(SUB);
            let col0 = first(*x.iter().min().unwrap_or(&0)).max(0);
            let col1 = last(*x.iter().max().unwrap_or(&0)).min(i64::from(self.width) - 1);
            let row0 = first(*y.iter().min().unwrap_or(&0)).max(0);
            let row1 = last(*y.iter().max().unwrap_or(&0)).min(i64::from(self.height) - 1);
            if col0 > col1 || row0 > row1 {
                continue;
            }
            let (col0, col1, row0, row1) = (col0 as i32, col1 as i32, row0 as i32, row1 as i32);
            let mut tri = Tri {
                x,
                y,
                col0,
                col1,
                row0,
                row1,
                inv_z: Plane::default(),
                prim,
            };
            tri.inv_z = tri.plane(idx.map(|i| iz[i]));
            emit(tri, idx.map(|i| poly[i]));
        }
    }
}

/// The nearest integer (ties to even) of a value of magnitude below 2^22, NaN kept (the
/// clamp after it is what bounds it): without SSE4.1 `f32::round` is a library call.
#[inline]
fn round(x: f32) -> f32 {
    const MAGIC: f32 = 12_582_912.0; // 1.5 * 2^23: keeps negatives in the same binade
    if x.abs() < 4_194_304.0 {
        (x + MAGIC) - MAGIC
    } else {
        x
    }
}

impl Tri {
    /// The plane over this triangle's pixels through the values `a` at its corners.
    pub fn plane(&self, a: [f32; 3]) -> Plane {
        self.basis().plane(a)
    }

    /// [`Self::plane`] of several attributes, sharing the work on the corners.
    pub fn planes<const N: usize>(&self, a: [[f32; 3]; N]) -> [Plane; N] {
        let basis = self.basis();
        a.map(|a| basis.plane(a))
    }

    fn basis(&self) -> PlaneBasis {
        let px = |fixed: i32| fixed as f32 / SUB as f32;
        PlaneBasis::new(
            self.x.map(px),
            self.y.map(px),
            self.col0 as f32 + 0.5,
            self.row0 as f32 + 0.5,
        )
    }
}

/// The plane through attribute values `a` at the (pixel-unit) corners `x`, `y`, expressed
/// relative to the point (`ox`, `oy`).
#[cfg(test)]
pub(crate) fn attribute_plane(x: [f32; 3], y: [f32; 3], a: [f32; 3], ox: f32, oy: f32) -> Plane {
    PlaneBasis::new(x, y, ox, oy).plane(a)
}

/// What the planes of one triangle's attributes share: its corners' offsets and determinant.
struct PlaneBasis {
    d1x: f64,
    d1y: f64,
    d2x: f64,
    d2y: f64,
    det: f64,
    /// The origin's offset from corner 0.
    ox: f64,
    oy: f64,
}

impl PlaneBasis {
    fn new(x: [f32; 3], y: [f32; 3], ox: f32, oy: f32) -> Self {
        let (d1x, d1y) = (f64::from(x[1] - x[0]), f64::from(y[1] - y[0]));
        let (d2x, d2y) = (f64::from(x[2] - x[0]), f64::from(y[2] - y[0]));
        Self {
            d1x,
            d1y,
            d2x,
            d2y,
            det: d1x * d2y - d1y * d2x,
            ox: f64::from(ox) - f64::from(x[0]),
            oy: f64::from(oy) - f64::from(y[0]),
        }
    }

    #[inline]
    fn plane(&self, a: [f32; 3]) -> Plane {
        if self.det == 0.0 {
            return Plane {
                c: a[0],
                ..Plane::default()
            };
        }
        let (a0, da1, da2) = (
            f64::from(a[0]),
            f64::from(a[1] - a[0]),
            f64::from(a[2] - a[0]),
        );
        let gx = (da1 * self.d2y - da2 * self.d1y) / self.det;
        let gy = (da2 * self.d1x - da1 * self.d2x) / self.det;
        let c = a0 + gx * self.ox + gy * self.oy;
        Plane {
            c: c as f32,
            gx: gx as f32,
            gy: gy as f32,
        }
    }
}

/// Calls `visit(col, row, dx, dy)` for every pixel of rows `rows.0..rows.1` whose centre `tri`
/// covers (`dx`, `dy`: the pixel's offset from the triangle's first column and row).
#[cfg(test)]
pub(crate) fn cover(tri: &Tri, rows: (i32, i32), mut visit: impl FnMut(i32, i32, f32, f32)) {
    spans(tri, rows, |row, lo, hi| {
        let dy = (row - tri.row0) as f32;
        for i in lo..=hi {
            visit(tri.col0 + i, row, i as f32, dy);
        }
    });
}

/// Calls `visit(row, lo, hi)` for every row of `rows.0..rows.1` that `tri` covers, with the
/// covered pixel centres `tri.col0 + lo ..= tri.col0 + hi` (never an empty span).
#[inline]
pub(crate) fn spans(tri: &Tri, rows: (i32, i32), mut visit: impl FnMut(i32, i32, i32)) {
    let r0 = tri.row0.max(rows.0);
    let r1 = tri.row1.min(rows.1 - 1);
    if r0 > r1 {
        return;
    }
    // edge k runs from corner k+1 to corner k+2; E >= 0 inside (with the tie rule below)
    let mut base = [0i64; 3];
    let mut step_x = [0i64; 3];
    let mut step_y = [0i64; 3];
    for k in 0..3 {
        let (a, b) = ((k + 1) % 3, (k + 2) % 3);
        let (ax, ay) = (i64::from(tri.x[a]), i64::from(tri.y[a]));
        let (bx, by) = (i64::from(tri.x[b]), i64::from(tri.y[b]));
        let (ex, ey) = (bx - ax, by - ay);
        // the value at the centre of pixel (col0, 0)
        let cx = i64::from(tri.col0) * SUB + SUB / 2;
        let cy = SUB / 2;
        // an edge owns the centres exactly on it if it runs down, or left along a row; its
        // reverse (the neighbour's) then does not
        let owns = ey > 0 || (ey == 0 && ex < 0);
        base[k] = ex * (cy - ay) - ey * (cx - ax) - i64::from(!owns);
        step_x[k] = -ey * SUB;
        step_y[k] = ex * SUB;
    }
    // each edge's crossing walked row by row in integers: for a step a > 0, the first i with
    // e + a i >= 0 is q = ceil(-e / a), kept with the remainder r = e + a q in [0, a); for
    // a < 0 the last one is q = floor(e / -a), with r = e + a q in [0, -a). A row adds step_y
    // to e: q moves by the quotient of step_y (worked out once), and by one more when the
    // remainders add up past the step. No division or multiplication per row.
    let mut walk = [EdgeWalk::default(); 3];
    for k in 0..3 {
        let e = base[k] + step_y[k] * i64::from(r0);
        walk[k] = EdgeWalk::new(e, step_x[k], step_y[k]);
    }
    let span = i64::from(tri.col1 - tri.col0);
    for row in r0..=r1 {
        let (mut lo, mut hi) = (0i64, span);
        for w in &mut walk {
            match w.kind {
                EdgeKind::Level => {
                    if w.q < 0 {
                        hi = -1;
                    }
                    w.q += w.step_q;
                }
                EdgeKind::Rising => {
                    lo = lo.max(w.q);
                    w.q -= w.step_q;
                    w.r += w.step_r;
                    if w.r >= w.m {
                        w.r -= w.m;
                        w.q -= 1;
                    }
                }
                EdgeKind::Falling => {
                    hi = hi.min(w.q);
                    w.q += w.step_q;
                    w.r += w.step_r;
                    if w.r >= w.m {
                        w.r -= w.m;
                        w.q += 1;
                    }
                }
            }
        }
        if lo <= hi {
            visit(row, lo as i32, hi as i32);
        }
    }
}

/// How an edge function changes along a row ([`spans`]).
#[derive(Debug, Clone, Copy, Default)]
enum EdgeKind {
    /// Not at all: the row is inside or not (`q` holds the edge's value).
    #[default]
    Level,
    /// Growing: inside from a first column on.
    Rising,
    /// Falling: inside up to a last column.
    Falling,
}

/// One edge's crossing of the current row, walked from row to row ([`spans`]).
#[derive(Debug, Clone, Copy, Default)]
struct EdgeWalk {
    kind: EdgeKind,
    /// The first (rising) or last (falling) column inside, or the value (level).
    q: i64,
    /// The remainder, in [0, m).
    r: i64,
    /// |step along x|.
    m: i64,
    /// The row step's quotient and remainder by m (its value for a level edge).
    step_q: i64,
    step_r: i64,
}

impl EdgeWalk {
    fn new(e: i64, a: i64, step_y: i64) -> Self {
        match a.signum() {
            0 => Self {
                kind: EdgeKind::Level,
                q: e,
                step_q: step_y,
                ..Self::default()
            },
            1 => {
                // ceil(-e / a) = -floor(e / a), and e + a q is then floor's remainder
                let (f, r) = floor_div(e, a);
                let (step_q, step_r) = floor_div(step_y, a);
                Self {
                    kind: EdgeKind::Rising,
                    q: -f,
                    r,
                    m: a,
                    step_q,
                    step_r,
                }
            }
            _ => {
                let m = -a;
                let (q, r) = floor_div(e, m);
                let (step_q, step_r) = floor_div(step_y, m);
                Self {
                    kind: EdgeKind::Falling,
                    q,
                    r,
                    m,
                    step_q,
                    step_r,
                }
            }
        }
    }
}

/// floor(n / d) and its remainder in [0, d), for d > 0: a float estimate made exact (an
/// integer division costs several times more).
#[inline]
fn floor_div(n: i64, d: i64) -> (i64, i64) {
    let mut q = (n as f64 / d as f64) as i64;
    let mut r = n - d * q;
    while r < 0 {
        q -= 1;
        r += d;
    }
    while r >= d {
        q += 1;
        r -= d;
    }
    (q, r)
}

#[cfg(test)]
mod tests {
    use super::*;

    const INTR: Intrinsics = bica_hw::camera::RGB;

    fn v(x: f32, y: f32, z: f32) -> ClipVertex {
        ClipVertex {
            p: Vec3::new(x, y, z),
            n: Vec3::NEG_Z,
        }
    }

    fn covered(view: &View, tri: [ClipVertex; 3]) -> Vec<u32> {
        let mut count = vec![0u32; INTR.width * INTR.height];
        view.setup(tri, 0, |t, _| {
            cover(&t, (0, INTR.height as i32), |c, r, _, _| {
                count[r as usize * INTR.width + c as usize] += 1;
            })
        });
        count
    }

    #[test]
    fn two_triangles_of_a_quad_cover_each_pixel_once() {
        let view = View::new(&INTR, 0, 0);
        // a quad facing the camera at 2 m, split along a diagonal; corners seen
        // counter-clockwise from the camera (x is to the camera's left)
        let (a, b, c, d) = (
            v(0.5, -0.4, 2.0),
            v(-0.7, -0.3, 2.0),
            v(-0.6, 0.5, 2.5),
            v(0.4, 0.6, 2.5),
        );
        let one = covered(&view, [a, b, c]);
        let two = covered(&view, [a, c, d]);
        let both: Vec<u32> = one.iter().zip(&two).map(|(p, q)| p + q).collect();
        assert!(both.iter().all(|&n| n <= 1), "a pixel covered twice");
        let total: u32 = both.iter().sum();
        assert!(total > 50_000, "{total}");
        // no cracks: inside the quad's pixel rows, covered pixels form one run per row
        for row in 0..INTR.height {
            let line = &both[row * INTR.width..(row + 1) * INTR.width];
            let starts = line.windows(2).filter(|w| w[0] == 0 && w[1] == 1).count();
            assert!(starts <= 1, "row {row} has a gap");
        }
        // seen from behind, it is culled
        assert!(covered(&view, [a, c, b]).iter().all(|&n| n == 0));
    }

    #[test]
    fn a_triangle_through_the_camera_plane_is_clipped_not_wrapped() {
        let view = View::new(&INTR, 0, 0);
        // one corner behind the camera, two in front: only the front part is drawn, and its
        // 1/z never exceeds the near plane's
        let tri = [v(0.3, -0.1, 1.0), v(-0.3, -0.1, 1.0), v(0.0, -0.1, -1.0)];
        let tri = [tri[0], tri[2], tri[1]];
        let mut pieces = 0;
        view.setup(tri, 0, |t, _| {
            pieces += 1;
            cover(&t, (0, INTR.height as i32), |_, _, dx, dy| {
                let iz = t.inv_z.at(dx, dy);
                assert!(iz > 0.0 && iz <= 1.0 / NEAR_M + 1e-3, "{iz}");
            });
        });
        assert!(pieces >= 1);
        // wholly behind: nothing
        let behind = [v(0.3, 0.0, -1.0), v(0.0, 0.3, -1.0), v(-0.3, 0.0, -1.0)];
        assert!(covered(&view, behind).iter().all(|&n| n == 0));
    }

    #[test]
    fn floor_division_matches_the_integer_one() {
        for n in [
            -1_000_000_007i64,
            -17,
            -16,
            -15,
            -1,
            0,
            1,
            15,
            16,
            17,
            99_999_999_999,
        ] {
            for d in [1i64, 3, 16, 17, 4096, 1_000_003] {
                assert_eq!(
                    floor_div(n, d),
                    (n.div_euclid(d), n.rem_euclid(d)),
                    "{n} {d}"
                );
            }
        }
    }

    #[test]
    fn attribute_planes_interpolate_their_corners() {
        let p = attribute_plane(
            [10.0, 30.0, 10.0],
            [5.0, 5.0, 25.0],
            [1.0, 3.0, 5.0],
            10.0,
            5.0,
        );
        assert!((p.at(0.0, 0.0) - 1.0).abs() < 1e-6);
        assert!((p.at(20.0, 0.0) - 3.0).abs() < 1e-6);
        assert!((p.at(0.0, 20.0) - 5.0).abs() < 1e-6);
    }
}
