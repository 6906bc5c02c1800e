//! The visual cortex (thesis 3.3.2.1, Fig 3.3): from the thalamus's colour map and depth to the
//! objects on the table and their features.
//!
//! The cascade, per frame:
//! 1. **The region of interest** ([`table`]): the table top found from depth and gravity.
//! 2. **Threshold** ([`mask`]): a pixel is set where the colour map is saturated and bright
//!    enough (the blocks are strongly coloured; the table, the skin and the room are not) and its
//!    point lies above the table top, over its footprint, lower than the tallest block. Then an
//!    opening removes specks.
//! 3. **Blob analysis** ([`blobs`]): the connected components, cut where neighbouring pixels'
//!    depths jump (a block seen just above a nearer one touches it in the image).
//! 4. **Valid objects**: blobs of a plausible size, with their features:
//!    - colour `[r, g, b]`: the blob's mean colour divided by its brightest channel, so the
//!      light's level cancels and its colour remains (the classifier learns the rest);
//!    - shape `[dx, dy, dx/dy]`: the bounding box's width and height in metres at the blob's
//!      depth (pixels times depth over the focal length), so a block's size does not change
//!      with its distance; and its fill (pixels over the box's area), which tells a cube from
//!      a cylinder or a ball when their boxes agree; and from depth, its height above the table
//!      and the share of its points near that height (a flat top or not). The thesis's three
//!      box features alone tell the five shapes apart in about 70% of cases (a nearest-centroid
//!      check on 1,798 samples of 200 scenes, 60 scenes held out); the depth features are what
//!      a Kinect adds to the image;
//!    - location: the centroid in the image, its 3-D point (the mean of its pixels' points) in
//!      skeleton space, and where it stands on the table (along the camera's forward direction
//!      and across).

pub mod blobs;
pub mod mask;
pub mod table;

use bica_hw::camera::Intrinsics;
use glam::{Vec2, Vec3};

use crate::region::Region;
use crate::thalamus::depth::DepthImage;
use crate::thalamus::hsv::HsvImage;
use blobs::Blobs;
use mask::Mask;
use table::Table;

/// Points within this of an object's highest point belong to its top (metres).
const FLAT_TOP_M: f32 = 0.01;

/// The cascade's thresholds.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct VisualSettings {
    /// Least saturation of an object's pixel (0-255).
    pub min_saturation: u8,
    /// Least value (brightness) of an object's pixel (0-255).
    pub min_value: u8,
    /// An object's pixel lies at least this far above the table top (metres): the top's depth
    /// noise stays below it.
    pub min_above_m: f32,
    /// ... and at most this far (metres): taller things are not blocks (a hand, a sleeve).
    pub max_above_m: f32,
    /// How far past the footprint's edges an object may reach (metres).
    pub margin_m: f32,
    /// Fewest pixels of an object.
    pub min_pixels: u32,
    /// Most pixels of an object (a block near the camera fills a few thousand).
    pub max_pixels: u32,
    /// Two neighbouring pixels whose depths differ by more belong to different objects
    /// (metres): a block's surface changes by a few millimetres a pixel, the gap to a block
    /// behind it by centimetres.
    pub max_depth_step_m: f32,
}

impl Default for VisualSettings {
    fn default() -> Self {
        Self {
            min_saturation: 110,
            min_value: 40,
            min_above_m: 0.006,
            max_above_m: 0.12,
            margin_m: 0.02,
            min_pixels: 40,
            max_pixels: 20_000,
            max_depth_step_m: 0.015,
        }
    }
}

/// One object found on the table.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Object {
    /// Its blob's label in the last labelling.
    pub label: u32,
    /// Pixels.
    pub pixels: u32,
    /// Mean colour over the brightest channel's mean: `[r, g, b]`, the largest 1.
    pub colour: [f32; 3],
    /// Mean colour, 0..1 per channel.
    pub mean_rgb: [f32; 3],
    /// Bounding box width and height (metres) and their ratio.
    pub shape: [f32; 3],
    /// Pixels over the bounding box's area.
    pub fill: f32,
    /// How far its highest point stands above the table top (metres).
    pub height_m: f32,
    /// The share of its pixels (with a depth reading) within 1 cm of its highest point: near 1
    /// for a block with a flat top seen from above, low for a ball or a prism's ridge.
    pub flat_top: f32,
    /// Bounding box: left, top, right, bottom (pixels, inclusive).
    pub bbox: [u32; 4],
    /// Centroid, pixel-centre coordinates.
    pub centroid: Vec2,
    /// The mean of its pixels' points, skeleton space.
    pub position: Vec3,
    /// Where it stands on the table: along the camera's forward direction, and across (to the
    /// camera's left), metres.
    pub on_table: Vec2,
}

/// Per blob, the sums its features come from.
#[derive(Debug, Clone, Copy, Default)]
struct Sums {
    rgb: [u64; 3],
    point: [f64; 3],
    points: u32,
    highest: f32,
    near_top: u32,
}

/// The visual cortex's buffers.
pub struct VisualCortex {
    settings: VisualSettings,
    intrinsics: Intrinsics,
    /// The thresholded, opened mask of the last frame.
    pub mask: Mask,
    /// The last frame's blobs.
    pub blobs: Blobs,
    sums: Vec<Sums>,
    objects: Vec<Object>,
}

impl VisualCortex {
    /// A visual cortex for images from a camera with these intrinsics.
    pub fn new(intrinsics: Intrinsics, settings: VisualSettings) -> Self {
        let (w, h) = (intrinsics.width, intrinsics.height);
        Self {
            settings,
            intrinsics,
            mask: Mask::new(w, h),
            blobs: Blobs::new(w, h),
            sums: Vec::with_capacity(w * h / 2 + 2),
            objects: Vec::with_capacity(w * h / 2 + 2),
        }
    }

    /// The objects of the last frame, largest first.
    pub fn objects(&self) -> &[Object] {
        &self.objects
    }

    /// The part of the image where objects on `table` can be: what [`VisualCortex::see`]
    /// looks at, and so all of the colour map it needs.
    pub fn region(&self, table: &Table) -> Region {
        let s = self.settings;
        table.image_region(&self.intrinsics, s.margin_m, s.max_above_m)
    }

    /// Finds the objects on `table` in one frame: its colour image (`rgb`, packed bytes), the
    /// colour map (converted at least in [`VisualCortex::region`]) and the depth made from it.
    /// It works in that region only.
    ///
    /// # Panics
    /// If the images are not the size this cortex was made for (a programming error).
    pub fn see(
        &mut self,
        rgb: &[u8],
        hsv: &HsvImage,
        depth: &DepthImage,
        table: &Table,
    ) -> &[Object] {
        let s = self.settings;
        let w = self.intrinsics.width;
        assert_eq!(
            rgb.len(),
            self.mask.bits.len() * 3,
            "the colour image's size"
        );
        let region = self.region(table);
        let (x0, x1) = region.x;
        // clear outside the region, where the stages below do not look
        self.mask.bits.fill(0);
        let rows = (region.y.0..region.y.1).filter_map(|v| Some((v, depth.row(v)?)));
        for (v, row) in rows {
            let at = v * w;
            let bits = &mut self.mask.bits[at + x0..at + x1];
            let (sat, val) = (&hsv.saturation[at..at + w], &hsv.value[at..at + w]);
            for (u, bit) in (x0..x1).zip(bits) {
                let coloured = sat[u] >= s.min_saturation && val[u] >= s.min_value;
                *bit = u8::from(
                    coloured
                        && row.point(u).is_some_and(|p| {
                            let above = table.above(p);
                            above >= s.min_above_m
                                && above <= s.max_above_m
                                && table.over(p, s.margin_m)
                        }),
                );
            }
        }
        self.mask.open_within(region);
        // touching blocks, one behind the other in the image, part at a depth edge
        let z = &depth.z;
        let step = s.max_depth_step_m;
        self.blobs
            .label_by_within(&self.mask, region, |a, b| (z[a] - z[b]).abs() <= step);
        let n = self.blobs.blobs().len();
        self.sums.clear();
        self.sums.resize(n + 1, Sums::default());
        for (i, &l, p) in labelled(&self.blobs.labels, w, region, depth) {
            let sum = &mut self.sums[l as usize];
            for (k, c) in sum.rgb.iter_mut().enumerate() {
                *c += u64::from(rgb[i * 3 + k]);
            }
            if let Some(p) = p {
                for (k, c) in sum.point.iter_mut().enumerate() {
                    *c += f64::from(p[k]);
                }
                sum.points += 1;
                sum.highest = sum.highest.max(table.above(p));
            }
        }
        // a second pass for the share near each blob's top
        for (_, &l, p) in labelled(&self.blobs.labels, w, region, depth) {
            if let Some(p) = p {
                let sum = &mut self.sums[l as usize];
                sum.near_top += u32::from(table.above(p) >= sum.highest - FLAT_TOP_M);
            }
        }
        self.objects.clear();
        for b in self.blobs.blobs() {
            let sum = self.sums[b.label as usize];
            if b.area < s.min_pixels || b.area > s.max_pixels || sum.points == 0 {
                continue;
            }
            let mean_rgb = sum
                .rgb
                .map(|c| (c as f64 / f64::from(b.area) / 255.0) as f32);
            let top = mean_rgb[0].max(mean_rgb[1]).max(mean_rgb[2]).max(1e-6);
            let position = Vec3::from_array(sum.point.map(|c| (c / f64::from(sum.points)) as f32));
            let (dx, dy) = (
                b.width() as f32 * position.z / self.intrinsics.fx,
                b.height() as f32 * position.z / self.intrinsics.fy,
            );
            let (cx, cy) = b.centroid();
            self.objects.push(Object {
                label: b.label,
                pixels: b.area,
                colour: mean_rgb.map(|c| c / top),
                mean_rgb,
                shape: [dx, dy, dx / dy],
                fill: b.area as f32 / (b.width() * b.height()) as f32,
                height_m: sum.highest,
                flat_top: sum.near_top as f32 / sum.points as f32,
                bbox: [b.x.0, b.y.0, b.x.1, b.y.1],
                centroid: Vec2::new(cx, cy),
                position,
                on_table: Vec2::new(position.dot(table.forward), position.dot(table.left)),
            });
        }
        // largest first, ties by label: the same order for the same frame
        self.objects
            .sort_unstable_by(|a, b| b.pixels.cmp(&a.pixels).then(a.label.cmp(&b.label)));
        &self.objects
    }
}

/// The labelled pixels of `labels` (rows of `w`) in `region`: index, label, and the pixel's
/// point.
fn labelled<'a>(
    labels: &'a [u32],
    w: usize,
    region: Region,
    depth: &'a DepthImage,
) -> impl Iterator<Item = (usize, &'a u32, Option<Vec3>)> + 'a {
    (region.y.0..region.y.1).flat_map(move |v| {
        let row = depth.row(v);
        let at = v * w;
        labels[at + region.x.0..at + region.x.1]
            .iter()
            .zip(region.x.0..)
            .filter(|(l, _)| **l != blobs::UNLABELLED)
            .map(move |(l, u)| (at + u, l, row.and_then(|r| r.point(u))))
    })
}
