//! The Kinect's colour and depth images by rasterisation.
//!
//! Each frame: every primitive's unit mesh ([`mesh`]) is placed, moved into the colour camera's
//! frame (skeleton space) and clipped, projected and culled ([`raster`]); the same triangles
//! moved to the IR projector's place make a second, depth-only set. The image is then drawn in
//! bands of rows in parallel (rayon): each band rasterises both sets into its rows of the two
//! z-buffers, then resolves its pixels — Lambert shading, white balance, sRGB and sensor noise
//! for the colour ([`shade`]); quantised raw disparity, the valid range, IR shadows and depth
//! noise for the depth ([`depth`]). A band's pixels depend only on the triangles and their
//! positions, so the bytes do not depend on the number of threads. The projector shares the
//! colour camera's rows (it sits beside it along x), so a band needs only its own rows of the
//! projector's buffer (drawn at half the rows: its even ones, and the next band's first, which
//! that band draws too).
//!
//! Depth is registered to the colour image: pixel (u, v) of the depth image is pixel (u, v) of
//! the colour image, both drawn with the colour camera's intrinsics.

pub mod demo;
pub mod depth;
mod mesh;
pub mod pictures;
pub mod pool;
mod raster;
pub mod shade;
#[cfg(test)]
mod tests;

use crate::geometry::{Label, Lighting, Primitive};
use bica_hw::camera::{Intrinsics, NO_READING};
use glam::{Affine3A, Mat3A, Vec3, Vec3A};
use raster::{ClipVertex, Plane, Tri, View, ViewVertex};
use rayon::prelude::*;
use std::mem::take;

/// Rows of the image drawn by one parallel task.
const BAND_ROWS: usize = 16;
/// Rows of the projector's buffer per band: its even rows, and the next band's first (the
/// projector is drawn at half the rows, see [`Renderer::draw`]).
const PROJECTOR_BAND_ROWS: usize = BAND_ROWS / 2 + 1;
/// Primitives the buffers hold from the start (more make them grow once).
const INITIAL_PRIMITIVES: usize = 96;

/// The outputs of one frame.
pub struct Images<'a> {
    /// 8-bit RGB, row-major, width * height * 3 bytes.
    pub rgb: &'a mut [u8],
    /// Raw 11-bit disparity, registered to `rgb`, width * height values.
    pub depth: &'a mut [u16],
}

/// How much sensor noise the images get.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Noise {
    /// Amplitude of the colour noise in 8-bit levels: a triangular variate in
    /// [-amplitude, +amplitude] per channel (standard deviation amplitude / sqrt 6).
    pub colour_levels: f32,
    /// Scale of the depth noise model ([`depth::noise_sigma_m`]); 0 for none.
    pub depth_scale: f32,
}

impl Noise {
    /// No noise at all: the images are exact renderings.
    pub const NONE: Noise = Noise {
        colour_levels: 0.0,
        depth_scale: 0.0,
    };
}

impl Default for Noise {
    /// About 1.2 levels of colour noise, and the Kinect's measured depth noise.
    fn default() -> Self {
        Self {
            colour_levels: 3.0,
            depth_scale: 1.0,
        }
    }
}

/// What a primitive's pixels are shaded with.
#[derive(Debug, Clone, Copy, Default)]
struct PrimShade {
    label: u32,
    /// Colour under the ambient light alone.
    ambient: Vec3,
    /// Colour added per unit of cos(normal, light).
    direct: Vec3,
}

/// Draws the Kinect's colour, depth and label images of a set of primitives.
pub struct Renderer {
    intr: Intrinsics,
    noise: Noise,
    camera: View,
    projector: View,
    projector_width: usize,
    meshes: mesh::Meshes,
    srgb: shade::SrgbTable,
    /// Per pixel: 1/z while drawing, then z (metres, infinite for nothing).
    z: Vec<f32>,
    /// Per pixel: the index of the triangle drawn there, `u32::MAX` for none.
    ids: Vec<u32>,
    labels: Vec<u32>,
    /// The projector's 1/z, [`PROJECTOR_BAND_ROWS`] rows per band of `projector_width`
    /// columns: its view's columns from
    /// [`depth::PROJECTOR_MARGIN`] on (the ones left of that are never looked up: a point's
    /// projector column is its own plus a shift that is never negative, and the margin).
    projector_z: Vec<f32>,
    /// One primitive's vertices in camera space, with world normals, as each view sees them.
    verts: Vec<ViewVertex>,
    projector_verts: Vec<ViewVertex>,
    tris: Vec<Tri>,
    /// Per triangle in `tris`: how its normal varies over it.
    normals: Vec<TriNormal>,
    projector_tris: Vec<Tri>,
    shading: Vec<PrimShade>,
    /// Per primitive: its pixels in the last render (the bands' counts summed).
    visible: Vec<u32>,
    /// Which triangles of `tris` / `projector_tris` reach each band.
    bins: Bins,
    projector_bins: Bins,
    /// Per band: the row being resolved.
    scratch: Vec<RowScratch>,
    noise_tables: shade::NoiseTables,
    /// Primitives the triangle lists are sized for.
    capacity: usize,
    /// The last colour temperature and its light colour.
    light: (f32, Vec3),
    /// Whether the colour image is drawn (the depth, the labels and the pixel counts always
    /// are).
    colour: bool,
}

impl Renderer {
    /// A renderer for a camera with these intrinsics, with the default sensor noise.
    pub fn new(intrinsics: Intrinsics) -> Self {
        Self::with_noise(intrinsics, Noise::default())
    }

    /// A renderer with the given sensor noise.
    pub fn with_noise(intrinsics: Intrinsics, noise: Noise) -> Self {
        let pixels = intrinsics.width * intrinsics.height;
        let margin = depth::PROJECTOR_MARGIN;
        // the projector is on the camera's left (+x): it sees the colour image's content
        // shifted right, so its buffer extends on both sides by the margin
        let projector_width = intrinsics.width + margin;
        let meshes = mesh::Meshes::new();
        let mut r = Self {
            intr: intrinsics,
            noise,
            camera: View::new(&intrinsics, 0, 0),
            projector: View::new(&intrinsics, margin, margin),
            projector_width,
            srgb: shade::SrgbTable::new(),
            z: vec![0.0; pixels],
            ids: vec![u32::MAX; pixels],
            labels: vec![0; pixels],
            projector_z: vec![
                0.0;
                projector_width
                    * PROJECTOR_BAND_ROWS
                    * intrinsics.height.div_ceil(BAND_ROWS)
            ],
            verts: Vec::with_capacity(meshes.max_counts().0),
            projector_verts: Vec::with_capacity(meshes.max_counts().0),
            meshes,
            tris: Vec::new(),
            normals: Vec::new(),
            projector_tris: Vec::new(),
            shading: Vec::new(),
            visible: Vec::new(),
            scratch: (0..intrinsics.height.div_ceil(BAND_ROWS))
                .map(|_| RowScratch::new(intrinsics.width, projector_width))
                .collect(),
            noise_tables: shade::NoiseTables::new(intrinsics.width),
            bins: Bins::default(),
            projector_bins: Bins::default(),
            capacity: 0,
            light: (shade::WHITE_BALANCE_K, Vec3::ONE),
            colour: true,
        };
        r.reserve(INITIAL_PRIMITIVES);
        r
    }

    /// Sizes the lists for `prims` primitives of any shapes, each triangle split by clipping
    /// as much as it can be.
    fn reserve(&mut self, prims: usize) {
        if prims <= self.capacity {
            return;
        }
        let tris = prims * self.meshes.max_counts().1 * raster::MAX_SPLIT;
        self.tris.reserve(tris);
        self.normals.reserve(tris);
        self.projector_tris.reserve(tris);
        // a triangle may reach every band: address space reserved, only the used part touched
        let bands = self.intr.height.div_ceil(BAND_ROWS);
        self.bins.reserve(bands, tris);
        self.projector_bins.reserve(bands, tris);
        self.shading.reserve(prims);
        self.visible.reserve(prims);
        for s in &mut self.scratch {
            s.pixels.reserve(prims);
        }
        self.capacity = prims;
    }

    /// Draw the colour image (the default), or leave it as it is: for a consumer that reads
    /// only the depth, the labels and the skeletons (`bica study`: the person's stages of
    /// perception), a third of a frame's cost. The depth and the labels are the same bytes
    /// either way (their noise does not depend on the colour's).
    pub fn set_colour(&mut self, on: bool) {
        self.colour = on;
    }

    /// The intrinsics it draws with.
    pub fn intrinsics(&self) -> &Intrinsics {
        &self.intr
    }

    /// Draws `prims` seen from `camera` (world from skeleton space) under `lighting` into
    /// `out`. `noise_seed` and `frame` seed the sensor noise: the same inputs give the same
    /// bytes, whatever the number of threads. Nothing is allocated after the first call with
    /// a given number of primitives. Degenerate primitives (a zero or non-finite size or pose)
    /// are skipped.
    ///
    /// # Panics
    /// If `out`'s buffers are not width * height * 3 and width * height long (a caller's
    /// programming error, not input from outside).
    pub fn render(
        &mut self,
        prims: &[Primitive],
        camera: &Affine3A,
        lighting: &Lighting,
        noise_seed: u64,
        frame: u64,
        out: &mut Images<'_>,
    ) {
        let (w, h) = (self.intr.width, self.intr.height);
        assert_eq!(out.rgb.len(), w * h * 3, "the RGB buffer's size");
        assert_eq!(out.depth.len(), w * h, "the depth buffer's size");
        if w == 0 || h == 0 {
            return;
        }
        self.reserve(prims.len());
        let light_dir = finite_or(lighting.direction.normalize_or_zero(), Vec3::ZERO);
        self.prepare(prims, camera, lighting);
        self.draw(light_dir, noise_seed, frame, out);
    }

    /// The label of each pixel of the last render ([`Label::pack`]; the background where
    /// nothing was drawn).
    pub fn labels(&self) -> &[u32] {
        &self.labels
    }

    /// How many pixels each primitive of the last render covers (in the order they were
    /// given): what the label image would count, without a pass over it.
    pub fn visible_pixels(&self) -> &[u32] {
        &self.visible
    }

    /// The depth of each pixel of the last render: metres along the optical axis, infinite
    /// where nothing was drawn.
    pub fn z(&self) -> &[f32] {
        &self.z
    }

    fn light_colour(&mut self, kelvin: f32) -> Vec3 {
        let kelvin = if kelvin.is_finite() {
            kelvin
        } else {
            shade::WHITE_BALANCE_K
        };
        if self.light.0 != kelvin {
            self.light = (kelvin, shade::light_colour(kelvin));
        }
        self.light.1
    }

    /// Places, clips and projects every primitive's triangles for both passes, the camera's
    /// and the projector's side by side (each in primitive order: the same lists whatever the
    /// threads).
    fn prepare(&mut self, prims: &[Primitive], camera: &Affine3A, lighting: &Lighting) {
        let light = self.light_colour(lighting.colour_temperature_k);
        let level = |v: f32| if v.is_finite() { v.max(0.0) } else { 0.0 };
        let (ambient, intensity) = (level(lighting.ambient), level(lighting.intensity));
        let view = camera.inverse();
        self.shading.clear();
        for prim in prims {
            let albedo = finite_or(prim.colour, Vec3::ZERO).clamp(Vec3::ZERO, Vec3::ONE);
            self.shading.push(PrimShade {
                label: prim.label.pack(),
                ambient: albedo * light * ambient,
                direct: albedo * light * intensity,
            });
        }
        let meshes = &self.meshes;
        let fx = self.intr.fx;
        let (camera_view, projector_view) = (&self.camera, &self.projector);
        let (tris, normals) = (&mut self.tris, &mut self.normals);
        let (projector_tris, projector_verts) =
            (&mut self.projector_tris, &mut self.projector_verts);
        let verts = &mut self.verts;
        let to_projector = Vec3::X * depth::IR_PROJECTOR_X_M;
        // Each side moves its vectors into locals of its own thread while it pushes: the
        // vectors' headers (their lengths, written at every push) sit side by side in the
        // renderer, and two threads writing one cache line made both sides about twice slower
        // than either alone.
        rayon::join(
            || {
                let mut local = (take(tris), take(normals), take(verts));
                let (t, n, v) = (&mut local.0, &mut local.1, &mut local.2);
                t.clear();
                n.clear();
                place_all(
                    meshes,
                    prims,
                    &view,
                    (Vec3::ZERO, true),
                    fx,
                    v,
                    |v, c, i| {
                        camera_view.setup_vertices(v, c, i, |tri, corners| {
                            n.push(TriNormal::new(&tri, &corners));
                            t.push(tri);
                        });
                    },
                );
                (*tris, *normals, *verts) = local;
            },
            || {
                let mut local = (take(projector_tris), take(projector_verts));
                let (t, v) = (&mut local.0, &mut local.1);
                t.clear();
                place_all(
                    meshes,
                    prims,
                    &view,
                    (to_projector, false),
                    fx,
                    v,
                    |v, c, i| {
                        projector_view.setup_vertices(v, c, i, |tri, _| t.push(tri));
                    },
                );
                (*projector_tris, *projector_verts) = local;
            },
        );
    }

    /// Rasterises and resolves the image band by band.
    fn draw(&mut self, light_dir: Vec3, seed: u64, frame: u64, out: &mut Images<'_>) {
        let w = self.intr.width;
        let pw = self.projector_width;
        let ctx = Resolve {
            w,
            height: self.intr.height,
            fx: self.intr.fx,
            light_dir,
            noise: shade::NoiseTables::offsets(shade::frame_key(seed, frame, 0)),
            noise_tables: &self.noise_tables,
            pixels: w * self.intr.height,
            amplitude: shade::noise_amplitude_q(self.noise.colour_levels),
            depth_scale: self.noise.depth_scale,
            srgb: &self.srgb,
            tris: &self.tris,
            normals: &self.normals,
            shading: &self.shading,
            colour: self.colour,
        };
        let bands = self.intr.height.div_ceil(BAND_ROWS);
        self.bins.fill(&self.tris, bands, 0);
        // a band's projector rows reach the next band's first row
        self.projector_bins.fill(&self.projector_tris, bands, 1);
        let (bins, projector_bins) = (&self.bins, &self.projector_bins);
        let band = BAND_ROWS * w;
        self.z
            .par_chunks_mut(band)
            .zip(self.ids.par_chunks_mut(band))
            .zip(self.labels.par_chunks_mut(band))
            .zip(self.projector_z.par_chunks_mut(PROJECTOR_BAND_ROWS * pw))
            .zip(out.rgb.par_chunks_mut(band * 3))
            .zip(out.depth.par_chunks_mut(band))
            .zip(self.scratch.par_iter_mut())
            .enumerate()
            // a band a job: rayon would otherwise run a few bands in one go per thread, and
            // a thread that is held up (another daemon's turn on its CPU) holds the frame
            .with_max_len(1)
            .for_each(|(b, ((((((z, ids), labels), pz), rgb), depth), lin))| {
                let y0 = b * BAND_ROWS;
                let rows = (y0 as i32, (y0 + z.len() / w) as i32);
                z.fill(0.0);
                ids.fill(u32::MAX);
                pz.fill(0.0);
                lin.pixels.clear();
                lin.pixels.resize(ctx.shading.len(), 0);
                depth_pass(ctx.tris, bins.band(b), rows, (w, 0), z, Some(ids));
                let (projector_tris, skip) = (&self.projector_tris, depth::PROJECTOR_MARGIN);
                // the projector at half the rows: rows y0, y0 + 2, ..., y0 + 16 (the next
                // band's first, drawn again here: the same values). An odd row's shadow test
                // reads the farther (per pixel) of the rows above and below it, as a column
                // between two projector pixels does, so a surface sloping up or down does not
                // shadow itself; a shadow's horizontal edge moves by at most one row (toward
                // the shadow: a pixel next to the edge is shadowed only if both rows are).
                let last = ctx.height as i32 - 1;
                let projector_rows = (rows.0, (rows.0 + BAND_ROWS as i32).min(last) + 1);
                let pass = (pw, skip as i32);
                depth_pass_even(
                    projector_tris,
                    projector_bins.band(b),
                    projector_rows,
                    pass,
                    pz,
                );
                for row in 0..z.len() / w {
                    let span = row * w..(row + 1) * w;
                    let (above, below) = (row / 2, row.div_ceil(2));
                    let below = if y0 + 2 * below > last as usize {
                        above
                    } else {
                        below
                    };
                    let proj_rows = [above, below].map(|r| &pz[r * pw..(r + 1) * pw]);
                    ctx.resolve_row(
                        y0 + row,
                        &mut z[span.clone()],
                        &ids[span.clone()],
                        &mut labels[span.clone()],
                        proj_rows,
                        &mut rgb[span.start * 3..span.end * 3],
                        &mut depth[span],
                        lin,
                    );
                }
            });
        self.visible.clear();
        self.visible.resize(self.shading.len(), 0);
        for band in &self.scratch {
            for (v, n) in self.visible.iter_mut().zip(&band.pixels) {
                *v += n;
            }
        }
    }
}

/// What resolving a pixel needs, shared by the bands.
struct Resolve<'a> {
    w: usize,
    height: usize,
    fx: f32,
    light_dir: Vec3,
    noise: shade::NoiseOffsets,
    noise_tables: &'a shade::NoiseTables,
    pixels: usize,
    amplitude: i16,
    depth_scale: f32,
    srgb: &'a shade::SrgbTable,
    tris: &'a [Tri],
    normals: &'a [TriNormal],
    shading: &'a [PrimShade],
    colour: bool,
}

/// A triangle's world normal over its pixels.
#[derive(Debug, Clone, Copy)]
struct TriNormal {
    /// The normal times 1/z, x y z (perspective-correct interpolation).
    planes: [Plane; 3],
    /// The normal of a flat face (its three corners' normals alike): one shade for all of it.
    flat: Option<Vec3>,
}

impl TriNormal {
    fn new(tri: &Tri, c: &[ClipVertex; 3]) -> Self {
        let at = |k: usize| c.map(|v| v.n[k] / v.p.z.max(raster::NEAR_M * 0.5));
        let flat = (c[0].n == c[1].n && c[1].n == c[2].n).then_some(c[0].n);
        Self {
            planes: tri.planes([at(0), at(1), at(2)]),
            flat,
        }
    }
}

/// One row's intermediate values while it is resolved.
struct RowScratch {
    /// Per channel plane (red, green, blue): the sRGB table's index, then the encoded level.
    level: Vec<i32>,
    /// Per channel plane: the bytes.
    bytes: Vec<u8>,
    /// Per pixel: the projector pixel it is seen at (-1 for none).
    column: Vec<i32>,
    /// Per pixel: 1/z (the z-buffer holds z by then).
    inv_z: Vec<f32>,
    /// An odd row's projector 1/z: the farther of the rows above and below.
    projector: Vec<f32>,
    /// Per primitive: its pixels in this band.
    pixels: Vec<u32>,
}

impl RowScratch {
    fn new(w: usize, projector_width: usize) -> Self {
        Self {
            level: vec![0; 3 * w],
            bytes: vec![0; 3 * w],
            column: vec![0; w],
            inv_z: vec![0.0; w],
            projector: vec![0.0; projector_width],
            pixels: Vec::new(),
        }
    }
}

impl Resolve<'_> {
    /// Resolves one row in straight loops the compiler vectorises: labels and the sRGB table's
    /// indices run by run of pixels showing the same triangle, the table looked up, the noise
    /// added and rounded per channel plane, the planes interleaved; then the depth, and the IR
    /// shadows. `z` holds 1/z on entry and z on return.
    #[allow(clippy::too_many_arguments)]
    #[inline(never)]
    fn resolve_row(
        &self,
        y: usize,
        z: &mut [f32],
        ids: &[u32],
        labels: &mut [u32],
        proj_rows: [&[f32]; 2],
        rgb: &mut [u8],
        depth: &mut [u16],
        s: &mut RowScratch,
    ) {
        use shade::SrgbTable;
        let w = self.w;
        let (ir, rest) = s.level.split_at_mut(w);
        let (ig, ib) = rest.split_at_mut(w);
        let background = Label::Background.pack();
        let l = self.light_dir;
        let mut c = 0;
        while c < w {
            let id = ids[c];
            let mut e = c + 1;
            while e < w && ids[e] == id {
                e += 1;
            }
            let run = c..e;
            c = e;
            if id == u32::MAX {
                labels[run.clone()].fill(background);
                if !self.colour {
                    continue;
                }
                let black = self.srgb.at(0);
                ir[run.clone()].fill(black);
                ig[run.clone()].fill(black);
                ib[run].fill(black);
                continue;
            }
            let t = &self.tris[id as usize];
            let sh = &self.shading[t.prim as usize];
            let normal = &self.normals[id as usize];
            labels[run.clone()].fill(sh.label);
            s.pixels[t.prim as usize] += run.len() as u32;
            if !self.colour {
                continue;
            }
            let (a, d) = (sh.ambient, sh.direct);
            if let Some(n) = normal.flat {
                // a flat face: the per-pixel normal is this one times 1/z, whose direction
                // (all the shading uses) does not change over the face
                let len = n.length();
                let len = if len > 1e-12 { len } else { 1e-12 };
                let cos = n.dot(l) / len;
                let cos = if cos > 0.0 { cos } else { 0.0 };
                let level = |a: f32, d: f32| self.srgb.at(SrgbTable::index(a + d * cos));
                ir[run.clone()].fill(level(a.x, d.x));
                ig[run.clone()].fill(level(a.y, d.y));
                ib[run].fill(level(a.z, d.z));
            } else {
                let [px, py, pz] = normal.planes;
                let dy = (y as i32 - t.row0) as f32;
                let first = run.start as i32 - t.col0;
                let out = ir[run.clone()]
                    .iter_mut()
                    .zip(&mut ig[run.clone()])
                    .zip(&mut ib[run.clone()]);
                for (k, ((r, g), b)) in out.enumerate() {
                    let dx = (first + k as i32) as f32;
                    let (nx, ny, nz) = (px.at(dx, dy), py.at(dx, dy), pz.at(dx, dy));
                    // comparisons, not f32::max (its NaN rules cost instructions)
                    let len = (nx * nx + ny * ny + nz * nz).sqrt();
                    let len = if len > 1e-12 { len } else { 1e-12 };
                    let cos = (nx * l.x + ny * l.y + nz * l.z) / len;
                    let cos = if cos > 0.0 { cos } else { 0.0 };
                    *r = SrgbTable::index(a.x + d.x * cos);
                    *g = SrgbTable::index(a.y + d.y * cos);
                    *b = SrgbTable::index(a.z + d.z * cos);
                }
                for v in ir[run.clone()].iter_mut() {
                    *v = self.srgb.at(*v);
                }
                for v in ig[run.clone()].iter_mut() {
                    *v = self.srgb.at(*v);
                }
                for v in ib[run].iter_mut() {
                    *v = self.srgb.at(*v);
                }
            }
        }
        let at = y * w;
        if self.colour {
            self.colour_row(at, rgb, s);
        }
        self.depth_row(at, z, proj_rows, depth, s);
    }

    /// The row's colour levels with their noise, interleaved into `rgb`.
    fn colour_row(&self, at: usize, rgb: &mut [u8], s: &mut RowScratch) {
        let w = self.w;
        for k in 0..3 {
            let plane = k * w..(k + 1) * w;
            let (na, nb) = self
                .noise_tables
                .slices(self.noise, k * self.pixels + at, w);
            let (level, bytes) = (&s.level[plane.clone()], &mut s.bytes[plane]);
            let amplitude = self.amplitude;
            for (((o, &lv), &a), &b) in bytes.iter_mut().zip(level).zip(na).zip(nb) {
                *o = shade::to_byte(lv + shade::table_colour_noise(a, b, amplitude));
            }
        }
        let (br, rest) = s.bytes.split_at(w);
        let (bg, bb) = rest.split_at(w);
        // four pixels at a time as three words: fewer, wider stores than byte by byte
        let (rgb4, rgb_rest) = rgb.split_at_mut(w / 4 * 12);
        let planes4 = br
            .chunks_exact(4)
            .zip(bg.chunks_exact(4))
            .zip(bb.chunks_exact(4));
        for (p, ((r, g), b)) in rgb4.chunks_exact_mut(12).zip(planes4) {
            let words = [
                [r[0], g[0], b[0], r[1]],
                [g[1], b[1], r[2], g[2]],
                [b[2], r[3], g[3], b[3]],
            ];
            for (out, word) in p.chunks_exact_mut(4).zip(words) {
                out.copy_from_slice(&u32::from_le_bytes(word).to_le_bytes());
            }
        }
        let tail = w / 4 * 4;
        for (p, ((&r, &g), &b)) in rgb_rest
            .chunks_exact_mut(3)
            .zip(br[tail..].iter().zip(&bg[tail..]).zip(&bb[tail..]))
        {
            p.copy_from_slice(&[r, g, b]);
        }
    }

    /// The row's depth readings with their noise, and the IR projector's shadows.
    fn depth_row(
        &self,
        at: usize,
        z: &mut [f32],
        proj_rows: [&[f32]; 2],
        depth: &mut [u16],
        s: &mut RowScratch,
    ) {
        let w = self.w;
        let (fx, scale) = (self.fx, self.depth_scale);
        // the projector's view is the buffer's width and the margin left of it that it skips
        let [above, below] = proj_rows;
        let (skip, pw) = (
            depth::PROJECTOR_MARGIN,
            above.len() + depth::PROJECTOR_MARGIN,
        );
        let (na, nb) = self
            .noise_tables
            .slices(self.noise, 3 * self.pixels + at, w);
        let cells = z.iter_mut().zip(depth.iter_mut()).zip(&mut s.column);
        let cells = cells.zip(&mut s.inv_z).zip(na.iter().zip(nb));
        for (i, ((((zc, dc), q), iz), (&a, &b))) in cells.enumerate() {
            let inv_z = *zc;
            // nothing drawn: 1/z stayed 0 (every drawn 1/z is positive)
            let drawn = inv_z > 0.0;
            let zm = 1.0 / inv_z;
            let g = shade::table_unit_triangular(a, b);
            let raw = depth::raw_at(inv_z, zm, g, scale);
            *dc = if drawn { raw } else { NO_READING };
            *zc = if drawn { zm } else { f32::INFINITY };
            *iz = inv_z;
            // an index into the buffer: every pixel inside the view is at or right of the
            // skipped margin, and the ones outside (-1) stay negative
            *q = depth::projector_index(depth::projector_position(fx, i, inv_z), pw) - skip as i32;
        }
        let proj_row = if std::ptr::eq(above, below) {
            above
        } else {
            // an odd row: the farther of the projector's rows above and below
            let farther = s.projector.iter_mut().zip(above).zip(below);
            for ((m, &a), &b) in farther {
                *m = if a < b { a } else { b };
            }
            &s.projector[..]
        };
        for ((&q, dc), &inv_z) in s.column.iter().zip(depth.iter_mut()).zip(&s.inv_z) {
            // no branch on the data: which pixels are shadowed follows the scene's edges, too
            // irregular to predict
            *dc = if depth::shadowed(proj_row, q, inv_z) {
                NO_READING
            } else {
                *dc
            };
        }
    }
}

/// The triangles reaching each band of rows, in the order they were made (so the nearest-kept
/// test breaks ties the same way in every band): a counting sort into one flat list.
#[derive(Default)]
struct Bins {
    /// Per band b, its triangles are `ids[start[b]..start[b + 1]]`.
    start: Vec<u32>,
    ids: Vec<u32>,
}

impl Bins {
    fn reserve(&mut self, bands: usize, tris: usize) {
        self.start.reserve(bands + 1);
        self.ids.reserve(bands * tris);
    }

    /// Bins `tris`, each in the bands its rows reach and in the `reach` bands before those.
    fn fill(&mut self, tris: &[Tri], bands: usize, reach: usize) {
        let span = |t: &Tri| {
            (t.row0 as usize / BAND_ROWS).saturating_sub(reach)..=(t.row1 as usize / BAND_ROWS)
        };
        self.start.clear();
        self.start.resize(bands + 1, 0);
        for t in tris {
            for b in span(t) {
                self.start[b + 1] += 1;
            }
        }
        for b in 0..bands {
            self.start[b + 1] += self.start[b];
        }
        self.ids.clear();
        self.ids.resize(self.start[bands] as usize, 0);
        // start[b] walks forward as band b fills, then is moved back
        for (id, t) in tris.iter().enumerate() {
            for b in span(t) {
                self.ids[self.start[b] as usize] = id as u32;
                self.start[b] += 1;
            }
        }
        for b in (1..=bands).rev() {
            self.start[b] = self.start[b - 1];
        }
        self.start[0] = 0;
    }

    fn band(&self, b: usize) -> &[u32] {
        &self.ids[self.start[b] as usize..self.start[b + 1] as usize]
    }
}

/// Rasterises the triangles `ids` of `tris` into the band of `rows` of a z-buffer `w` wide
/// (1/z, nearest kept), noting in `ids_out` which triangle each pixel shows. The buffer holds
/// the view's columns from `skip` on: the ones left of that are not drawn.
#[inline(never)]
fn depth_pass(
    tris: &[Tri],
    ids: &[u32],
    rows: (i32, i32),
    (w, skip): (usize, i32),
    z: &mut [f32],
    mut ids_out: Option<&mut [u32]>,
) {
    for &id in ids {
        let t = &tris[id as usize];
        if t.col1 < skip {
            continue;
        }
        let p = t.inv_z;
        raster::spans(t, rows, |row, lo, hi| {
            // the same plane offsets (from col0) whatever is skipped: the same values
            let lo = lo.max(skip - t.col0);
            if lo > hi {
                return;
            }
            // pixels col0 + lo ..= col0 + hi of `row`: straight select loops that vectorise
            let start = (row - rows.0) as usize * w + (t.col0 + lo - skip) as usize;
            let n = (hi - lo + 1) as usize;
            let dy = (row - t.row0) as f32;
            let zs = &mut z[start..start + n];
            match ids_out.as_deref_mut() {
                Some(ids) => {
                    let is = &mut ids[start..start + n];
                    for (k, (zc, ic)) in zs.iter_mut().zip(is.iter_mut()).enumerate() {
                        let iz = p.at((lo + k as i32) as f32, dy);
                        // a mask, not a branch: the loop vectorises
                        let m = 0u32.wrapping_sub(u32::from(iz > *zc));
                        *zc = f32::from_bits((iz.to_bits() & m) | (zc.to_bits() & !m));
                        *ic = (id & m) | (*ic & !m);
                    }
                }
                None => {
                    for (k, zc) in zs.iter_mut().enumerate() {
                        let iz = p.at((lo + k as i32) as f32, dy);
                        let m = 0u32.wrapping_sub(u32::from(iz > *zc));
                        *zc = f32::from_bits((iz.to_bits() & m) | (zc.to_bits() & !m));
                    }
                }
            }
        });
    }
}

/// [`depth_pass`] of the rows `rows.0`, `rows.0 + 2`, ... (below `rows.1`) into consecutive rows
/// of `z`, with no triangle ids.
#[inline(never)]
fn depth_pass_even(
    tris: &[Tri],
    ids: &[u32],
    rows: (i32, i32),
    (w, skip): (usize, i32),
    z: &mut [f32],
) {
    for &id in ids {
        let t = &tris[id as usize];
        if t.col1 < skip {
            continue;
        }
        let p = t.inv_z;
        raster::spans(t, rows, |row, lo, hi| {
            let lo = lo.max(skip - t.col0);
            if (row - rows.0) % 2 != 0 || lo > hi {
                return;
            }
            let start = (row - rows.0) as usize / 2 * w + (t.col0 + lo - skip) as usize;
            let n = (hi - lo + 1) as usize;
            let dy = (row - t.row0) as f32;
            for (k, zc) in z[start..start + n].iter_mut().enumerate() {
                let iz = p.at((lo + k as i32) as f32, dy);
                let m = 0u32.wrapping_sub(u32::from(iz > *zc));
                *zc = f32::from_bits((iz.to_bits() & m) | (zc.to_bits() & !m));
            }
        });
    }
}

/// Places every primitive's unit mesh, moves it into the camera's frame and then by `-shift`
/// (the projector's place), and hands each triangle to `each` with its primitive's index and
/// the primitive's vertices (world normals if `with_normals`, else zero).
fn place_all(
    meshes: &mesh::Meshes,
    prims: &[Primitive],
    view: &Affine3A,
    (shift, with_normals): (Vec3, bool),
    fx: f32,
    verts: &mut Vec<ViewVertex>,
    mut each: impl FnMut(&mut [ViewVertex], [u16; 3], u32),
) {
    for (index, prim) in prims.iter().enumerate() {
        let Some(placed) = meshes.place(&prim.shape) else {
            continue;
        };
        if !(prim.pose.is_finite() && view.is_finite()) {
            continue;
        }
        let model = *view * prim.pose;
        let placed = match placed.round {
            Some(r) if small_in_image(&model, &placed, r, fx) => meshes.coarse(placed),
            _ => placed,
        };
        let turn: Mat3A = prim.pose.matrix3;
        let inv_scale = placed.scale.recip();
        verts.clear();
        for v in &placed.mesh.verts {
            let local = v.pos * placed.scale + placed.shift * v.shift;
            let n = if with_normals {
                Vec3::from(turn * Vec3A::from(v.normal * inv_scale)).normalize_or_zero()
            } else {
                Vec3::ZERO
            };
            verts.push(ViewVertex::new(ClipVertex {
                p: model.transform_point3(local) - shift,
                n,
            }));
        }
        for t in &placed.mesh.tris {
            each(verts, *t, index as u32);
        }
    }
}

/// Whether a round shape's cross-section of radius `r` (shape units, scaled by nothing: it is
/// a size in metres) spans fewer than [`mesh::COARSE_BELOW_PX`] pixels from its nearest point,
/// taken from its centre's camera depth (the same in both passes: the projector sits along x).
fn small_in_image(model: &Affine3A, placed: &mesh::Placed<'_>, r: f32, fx: f32) -> bool {
    let reach = placed.scale.length() + placed.shift.length();
    let nearest = model.translation.z - reach;
    nearest > raster::NEAR_M && fx * r < mesh::COARSE_BELOW_PX * nearest
}

fn finite_or(v: Vec3, fallback: Vec3) -> Vec3 {
    if v.is_finite() { v } else { fallback }
}

/// The pose of a camera at `eye` looking at `target` with the world's z up: world from skeleton
/// space (x to the camera's left, y up, z along the view). `None` if the two points coincide or
/// the view is vertical.
pub fn camera_looking_at(eye: Vec3, target: Vec3) -> Option<Affine3A> {
    let forward = (target - eye).try_normalize()?;
    let left = Vec3::Z.cross(forward).try_normalize()?;
    let up = forward.cross(left);
    Some(Affine3A::from_mat3_translation(
        glam::Mat3::from_cols(left, up, forward),
        eye,
    ))
}
