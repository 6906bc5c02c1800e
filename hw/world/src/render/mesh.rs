//! Triangle meshes for the primitives' shapes.
//!
//! One unit mesh per shape kind, made once; a primitive's mesh is its kind's unit mesh with each
//! vertex placed at `unit * scale + shift_sign * shift` (so a capsule's hemispheres move apart
//! along z without stretching) and its normal turned by the inverse transpose of the scale. Boxes
//! and prisms have flat faces (their vertices are split per face); spheres, ellipsoids, cylinders
//! and capsules have smooth per-vertex normals.

use crate::geometry::Shape;
use glam::Vec3;

/// Slices around the z axis and stacks from pole to pole (even, so a capsule splits at the
/// equator) of the round shapes: the full level of detail.
const FINE: Detail = Detail {
    slices: 18,
    stacks: 12,
};
/// The coarse level for round shapes small in the image (see [`COARSE_BELOW_PX`]).
const COARSE: Detail = Detail {
    slices: 12,
    stacks: 8,
};
/// Round shapes whose radius is under this many pixels get the coarse meshes: a 12-gon's
/// outline is then within 0.5 pixel of the circle's (r (1 - cos 15 deg) < 0.5).
pub(crate) const COARSE_BELOW_PX: f32 = 14.5;

#[derive(Debug, Clone, Copy)]
struct Detail {
    slices: usize,
    stacks: usize,
}

/// One vertex of a unit mesh.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Vertex {
    /// Position in the unit shape.
    pub pos: Vec3,
    /// Outward unit normal in the unit shape.
    pub normal: Vec3,
    /// How far along the shape's `shift` vector this vertex moves (-1, 0 or +1).
    pub shift: f32,
}

/// A unit mesh: vertices and counter-clockwise (seen from outside) triangles.
#[derive(Debug, Clone, Default)]
pub(crate) struct Mesh {
    pub verts: Vec<Vertex>,
    pub tris: Vec<[u16; 3]>,
}

/// The unit meshes of every shape kind.
#[derive(Debug, Clone)]
pub(crate) struct Meshes {
    cuboid: Mesh,
    cylinder: Mesh,
    capsule: Mesh,
    prism: Mesh,
    sphere: Mesh,
    coarse_cylinder: Mesh,
    coarse_capsule: Mesh,
    coarse_sphere: Mesh,
}

/// How a primitive's shape is drawn: its unit mesh, scaled and shifted.
pub(crate) struct Placed<'a> {
    pub mesh: &'a Mesh,
    pub scale: Vec3,
    pub shift: Vec3,
    /// The radius (shape units) of its round cross-section, if it is round.
    pub round: Option<f32>,
}

impl Meshes {
    pub fn new() -> Self {
        Self {
            cuboid: cuboid(),
            cylinder: cylinder(FINE),
            capsule: round(true, FINE),
            prism: prism(),
            sphere: round(false, FINE),
            coarse_cylinder: cylinder(COARSE),
            coarse_capsule: round(true, COARSE),
            coarse_sphere: round(false, COARSE),
        }
    }

    /// The largest vertex and triangle counts of any unit mesh.
    pub fn max_counts(&self) -> (usize, usize) {
        let all = [
            &self.cuboid,
            &self.cylinder,
            &self.capsule,
            &self.prism,
            &self.sphere,
        ];
        (
            all.iter().map(|m| m.verts.len()).max().unwrap_or(0),
            all.iter().map(|m| m.tris.len()).max().unwrap_or(0),
        )
    }

    /// How to draw `shape`, or `None` for a degenerate one (a size that is zero, negative or
    /// not finite), which is skipped.
    pub fn place(&self, shape: &Shape) -> Option<Placed<'_>> {
        let (mesh, scale, shift) = match *shape {
            Shape::Cuboid { half } => (&self.cuboid, half, Vec3::ZERO),
            Shape::Cylinder {
                radius,
                half_height,
            } => (
                &self.cylinder,
                Vec3::new(radius, radius, half_height),
                Vec3::ZERO,
            ),
            // a capsule of zero cylindrical length is a sphere, still drawable
            Shape::Capsule {
                radius,
                half_height,
            } => (
                &self.capsule,
                Vec3::splat(radius),
                Vec3::new(0.0, 0.0, half_height),
            ),
            Shape::Prism { half } => (&self.prism, half, Vec3::ZERO),
            Shape::Sphere { radius } => (&self.sphere, Vec3::splat(radius), Vec3::ZERO),
            Shape::Ellipsoid { radii } => (&self.sphere, radii, Vec3::ZERO),
        };
        let round = match *shape {
            Shape::Cylinder { radius, .. } | Shape::Capsule { radius, .. } => Some(radius),
            Shape::Sphere { radius } => Some(radius),
            Shape::Ellipsoid { radii } => Some(radii.max_element()),
            Shape::Cuboid { .. } | Shape::Prism { .. } => None,
        };
        let sizes_ok = scale.is_finite() && scale.min_element() > 1e-6;
        let shift_ok = shift.is_finite() && shift.min_element() >= 0.0;
        (sizes_ok && shift_ok).then_some(Placed {
            mesh,
            scale,
            shift,
            round,
        })
    }

    /// The coarse mesh of a round shape's kind ([`Self::place`]'s mesh otherwise).
    pub fn coarse<'a>(&'a self, placed: Placed<'a>) -> Placed<'a> {
        let mesh = if std::ptr::eq(placed.mesh, &self.cylinder) {
            &self.coarse_cylinder
        } else if std::ptr::eq(placed.mesh, &self.capsule) {
            &self.coarse_capsule
        } else if std::ptr::eq(placed.mesh, &self.sphere) {
            &self.coarse_sphere
        } else {
            placed.mesh
        };
        Placed { mesh, ..placed }
    }
}

impl Mesh {
    fn push(&mut self, pos: Vec3, normal: Vec3, shift: f32) -> u16 {
        self.verts.push(Vertex { pos, normal, shift });
        (self.verts.len() - 1) as u16
    }

    /// A flat convex polygon (its corners in order, either way round), turned to face away
    /// from the origin (inside every unit solid here).
    fn flat(&mut self, corners: &[Vec3]) {
        let centre = corners.iter().copied().sum::<Vec3>() / corners.len() as f32;
        let mut n = (corners[1] - corners[0])
            .cross(corners[2] - corners[0])
            .normalize();
        let reversed = n.dot(centre) < 0.0;
        if reversed {
            n = -n;
        }
        let first = self.verts.len() as u16;
        for &c in corners {
            self.push(c, n, 0.0);
        }
        for i in 1..corners.len() as u16 - 1 {
            let (b, c) = (first + i, first + i + 1);
            self.tris.push(if reversed {
                [first, c, b]
            } else {
                [first, b, c]
            });
        }
    }

    /// Joins ring `a` to ring `b` (each `SLICES + 1` vertices, the last repeating the first's
    /// place), `a` above `b`; `skip_a`/`skip_b` drop the triangles that would collapse onto a
    /// pole.
    fn band(&mut self, slices: usize, a: u16, b: u16, skip_a: bool, skip_b: bool) {
        for j in 0..slices as u16 {
            let (a0, a1, b0, b1) = (a + j, a + j + 1, b + j, b + j + 1);
            if !skip_b {
                self.tris.push([a0, b0, b1]);
            }
            if !skip_a {
                self.tris.push([a0, b1, a1]);
            }
        }
    }

    /// A ring of `SLICES + 1` vertices at height `z` and radius `r`, normals from `normal(c, s)`.
    fn ring(
        &mut self,
        slices: usize,
        (r, z, shift): (f32, f32, f32),
        normal: impl Fn(f32, f32) -> Vec3,
    ) -> u16 {
        let first = self.verts.len() as u16;
        for j in 0..=slices {
            let phi = std::f32::consts::TAU * j as f32 / slices as f32;
            let (s, c) = phi.sin_cos();
            self.push(Vec3::new(r * c, r * s, z), normal(c, s), shift);
        }
        first
    }
}

/// The box [-1, 1]^3.
fn cuboid() -> Mesh {
    let mut m = Mesh::default();
    for axis in 0..3 {
        for sign in [-1.0f32, 1.0] {
            let n = Vec3::AXES[axis] * sign;
            let u = Vec3::AXES[(axis + 1) % 3];
            let v = Vec3::AXES[(axis + 2) % 3];
            m.flat(&[n - u - v, n + u - v, n + u + v, n - u + v]);
        }
    }
    m
}

/// The prism of [`Shape::Prism`] in its unit bounding box.
fn prism() -> Mesh {
    let mut m = Mesh::default();
    let tri = |y: f32| {
        [
            Vec3::new(-1.0, y, -1.0),
            Vec3::new(1.0, y, -1.0),
            Vec3::new(0.0, y, 1.0),
        ]
    };
    let (front, back) = (tri(-1.0), tri(1.0));
    m.flat(&front);
    m.flat(&back);
    for i in 0..3 {
        let k = (i + 1) % 3;
        m.flat(&[front[i], front[k], back[k], back[i]]);
    }
    m
}

/// The cylinder of radius 1 along z over [-1, 1], smooth sides and flat caps.
fn cylinder(detail: Detail) -> Mesh {
    let slices = detail.slices;
    let mut m = Mesh::default();
    let side = |c: f32, s: f32| Vec3::new(c, s, 0.0);
    let top = m.ring(slices, (1.0, 1.0, 0.0), side);
    let bottom = m.ring(slices, (1.0, -1.0, 0.0), side);
    m.band(slices, top, bottom, false, false);
    for (z, n) in [(1.0f32, Vec3::Z), (-1.0, Vec3::NEG_Z)] {
        let centre = m.push(Vec3::new(0.0, 0.0, z), n, 0.0);
        let ring = m.ring(slices, (1.0, z, 0.0), |_, _| n);
        for j in 0..slices as u16 {
            let (a, b) = (ring + j, ring + j + 1);
            m.tris.push(if z > 0.0 {
                [centre, a, b]
            } else {
                [centre, b, a]
            });
        }
    }
    m
}

/// The unit sphere; for a capsule its equator is doubled, the upper half shifting by +1 and
/// the lower by -1 (the band between them is the capsule's cylinder).
fn round(capsule: bool, detail: Detail) -> Mesh {
    let Detail { slices, stacks } = detail;
    let mut m = Mesh::default();
    let mut rings = Vec::new();
    for i in 0..=stacks {
        let theta = std::f32::consts::PI * i as f32 / stacks as f32;
        let (st, ct) = theta.sin_cos();
        let shifts: &[f32] = match (capsule, i.cmp(&(stacks / 2))) {
            (false, _) => &[0.0],
            (true, std::cmp::Ordering::Less) => &[1.0],
            (true, std::cmp::Ordering::Equal) => &[1.0, -1.0],
            (true, std::cmp::Ordering::Greater) => &[-1.0],
        };
        for &shift in shifts {
            rings.push(m.ring(slices, (st, ct, shift), |c, s| {
                Vec3::new(st * c, st * s, ct)
            }));
        }
    }
    let last = rings.len() - 2;
    for (k, pair) in rings.windows(2).enumerate() {
        m.band(slices, pair[0], pair[1], k == 0, k == last);
    }
    m
}

#[cfg(test)]
mod tests {
    use super::*;

    fn all() -> Vec<(&'static str, Mesh)> {
        vec![
            ("cuboid", cuboid()),
            ("cylinder", cylinder(FINE)),
            ("capsule", round(true, FINE)),
            ("prism", prism()),
            ("sphere", round(false, FINE)),
            ("coarse cylinder", cylinder(COARSE)),
            ("coarse capsule", round(true, COARSE)),
            ("coarse sphere", round(false, COARSE)),
        ]
    }

    #[test]
    fn every_triangle_faces_outward_with_unit_normals() {
        for (name, m) in all() {
            assert!(!m.tris.is_empty(), "{name}");
            for t in &m.tris {
                let p = t.map(|i| m.verts[i as usize]);
                // a capsule with half height 1: where its vertices really are
                let at = |v: Vertex| v.pos + Vec3::Z * v.shift;
                let geometric = (at(p[1]) - at(p[0])).cross(at(p[2]) - at(p[0]));
                assert!(geometric.length() > 1e-6, "{name}: degenerate {t:?}");
                let mean: Vec3 = p.iter().map(|v| v.normal).sum();
                assert!(geometric.dot(mean) > 0.0, "{name}: inward {t:?}");
                let centre = (at(p[0]) + at(p[1]) + at(p[2])) / 3.0;
                assert!(
                    geometric.dot(centre) > 0.0,
                    "{name}: faces the inside {t:?}"
                );
                for v in p {
                    assert!((v.normal.length() - 1.0).abs() < 1e-5, "{name}");
                }
            }
        }
    }

    #[test]
    fn meshes_are_closed() {
        // every directed edge has its reverse exactly once: no holes, consistent winding
        for (name, m) in all() {
            let key = |i: u16| {
                let v = m.verts[i as usize];
                let p = v.pos + Vec3::Z * v.shift;
                (p * 1e4).round().as_ivec3()
            };
            let mut edges = Vec::new();
            for t in &m.tris {
                for k in 0..3 {
                    edges.push((key(t[k]), key(t[(k + 1) % 3])));
                }
            }
            for &(a, b) in &edges {
                let back = edges.iter().filter(|&&(c, d)| c == b && d == a).count();
                assert_eq!(back, 1, "{name}: edge {a:?}->{b:?}");
            }
        }
    }

    #[test]
    fn degenerate_shapes_are_skipped() {
        let m = Meshes::new();
        assert!(m.place(&Shape::Sphere { radius: 0.0 }).is_none());
        assert!(
            m.place(&Shape::Cuboid {
                half: Vec3::new(0.1, 0.0, 0.1)
            })
            .is_none()
        );
        assert!(m.place(&Shape::Sphere { radius: f32::NAN }).is_none());
        assert!(
            m.place(&Shape::Capsule {
                radius: 0.1,
                half_height: -1.0
            })
            .is_none()
        );
        assert!(
            m.place(&Shape::Capsule {
                radius: 0.1,
                half_height: 0.0
            })
            .is_some()
        );
    }
}
