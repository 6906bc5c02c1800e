//! Labelled samples of the table's objects, from the simulated world (`bica perception
//! dataset`): what the temporal lobe's classifiers learn from and are scored on.
//!
//! Each scene is the default one with its blocks drawn anew from its own seed: 3 to 6 blocks of
//! random colours and shapes at random places on the table top (apart, and inside the camera's
//! view), and the lighting varied well beyond the scene file's own jitter (ambient 0.2-0.5,
//! direct 0.5-1.0, colour temperature 3000-6500 K, the light's direction anywhere in a cone of
//! 35 degrees about the default). A few frames of each scene are seen by the thalamus and the
//! visual cortex; each object found is labelled with the block that at least 80% of its pixels
//! show in the world's own label image. An object that is no block's, or a mixture, is left
//! out and counted.
//!
//! The scene seed of a sample is recorded, so a split by scene keeps every frame of a scene on
//! one side.

use std::fmt::Write as _;

use bica_hw::camera::RGB;
use bica_shm_types::task::{Colour, Shape};
use bica_shm_types::{KinectFrame, WorldTruth};
use bica_world::geometry::Label;
use bica_world::scene::Scene;
use bica_world::world::World;
use glam::{Vec2, Vec3};
use rand::{RngExt, SeedableRng};
use rand_xoshiro::Xoshiro256PlusPlus;

use bica_perception::thalamus::depth::DepthImage;
use bica_perception::thalamus::hsv::HsvImage;
use bica_perception::visual_cortex::table::{Table, TableFinder, TableSearch};
use bica_perception::visual_cortex::{Object, VisualCortex, VisualSettings};

/// Side of an object's patches (pixels): the CNN's input.
pub const PATCH: usize = 16;

/// The dataset file's first line: a change of columns makes a new version.
pub const CSV_VERSION_LINE: &str = "# bica perception dataset, version 2";

/// The column names (the file's second line).
pub const CSV_HEADER: &str = "scene,frame,colour,shape,r,g,b,dx_m,dy_m,ratio,fill,height_m,flat_top,pixels,patch,colour_patch,height_patch";

/// One labelled object.
#[derive(Debug, Clone, PartialEq)]
pub struct Sample {
    /// The scene's seed.
    pub scene: u64,
    /// The frame it was seen in.
    pub frame: u32,
    /// The block's colour.
    pub colour: Colour,
    /// The block's shape.
    pub shape: Shape,
    /// The colour feature (mean over its brightest channel).
    pub rgb: [f32; 3],
    /// The shape feature: width, height (m) and their ratio.
    pub size: [f32; 3],
    /// Pixels over its bounding box's area.
    pub fill: f32,
    /// Its height above the table (m).
    pub height_m: f32,
    /// The share of its points near its top.
    pub flat_top: f32,
    /// Its pixels.
    pub pixels: u32,
    /// Its mask in a square about its bounding box's centre, the box's longer side across,
    /// resampled to `PATCH` x `PATCH`; row-major, 1 set.
    pub patch: [u8; PATCH * PATCH],
    /// The colour image's bytes (r, g, b) at the same places, 0 outside the mask.
    pub colour_patch: [u8; PATCH * PATCH * 3],
    /// Each place's height above the table (mm, at most 255), 0 outside the mask or where
    /// depth has no reading.
    pub height_patch: [u8; PATCH * PATCH],
}

/// Why a dataset could not be made.
#[derive(Debug, thiserror::Error)]
pub enum DatasetError {
    /// No scene could be drawn for a seed (every draw refused).
    #[error("scene seed {seed}: no arrangement of blocks was accepted: {last}")]
    Scene {
        /// The seed.
        seed: u64,
        /// The last refusal.
        last: String,
    },
    /// The world could not be built.
    #[error("scene seed {seed}: {why}")]
    World {
        /// The seed.
        seed: u64,
        /// What failed.
        why: String,
    },
}

/// A scene's blocks and lighting, drawn from `seed`, as scene-file text over the default.
pub fn scene_text(seed: u64) -> String {
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(seed ^ 0x0DA7_A5E7);
    let blocks = rng.random_range(3..=6usize);
    let mut placed: Vec<Vec2> = Vec::new();
    let mut text = String::new();
    let ambient = rng.random_range(0.2..0.5f32);
    let intensity = rng.random_range(0.5..1.0f32);
    let kelvin = rng.random_range(3000.0..6500.0f32);
    // the default light direction, turned by up to 35 degrees about a random axis
    let base = Vec3::new(-0.3, 0.2, 0.93).normalize();
    let axis = Vec3::new(
        rng.random_range(-1.0..1.0),
        rng.random_range(-1.0..1.0),
        rng.random_range(-1.0..1.0),
    )
    .try_normalize()
    .unwrap_or(Vec3::X);
    let turn = glam::Quat::from_axis_angle(axis, rng.random_range(0.0..35f32).to_radians());
    let d = turn * base;
    let _ = writeln!(text, "seed = {seed}");
    let _ = writeln!(
        text,
        "[lighting]\nambient = {ambient}\nintensity = {intensity}\ndirection = [{}, {}, {}]\ncolour_temperature_k = {kelvin}",
        d.x, d.y, d.z
    );
    for _ in 0..blocks {
        // a place 11 cm from every other block's: room for two bricks turned any way
        let mut at = None;
        for _ in 0..200 {
            let p = Vec2::new(rng.random_range(0.88..1.2), rng.random_range(-0.22..0.22));
            if placed.iter().all(|q| q.distance(p) > 0.11) {
                at = Some(p);
                break;
            }
        }
        let Some(p) = at else { break };
        placed.push(p);
        let colour = Colour::ALL[rng.random_range(0..Colour::ALL.len())];
        let shape = Shape::ALL[rng.random_range(0..Shape::ALL.len())];
        let yaw = rng.random_range(-30.0..30.0f32);
        let _ = writeln!(
            text,
            "[[objects]]\ncolour = \"{}\"\nshape = \"{}\"\nposition = [{}, {}]\nyaw_deg = {yaw}",
            colour.name(),
            shape.name(),
            p.x,
            p.y
        );
    }
    text
}

/// What collecting found beside the samples.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct Tally {
    /// Scenes seen.
    pub scenes: u32,
    /// Frames seen.
    pub frames: u32,
    /// Objects found that are one block's (the samples).
    pub labelled: u32,
    /// Objects found that are no block's, or a mixture (under 80% one block's pixels).
    pub unmatched: u32,
    /// Blocks showing 150 pixels or more that no object covered.
    pub missed: u32,
    /// Frames in which no table was found.
    pub no_table: u32,
}

/// The pipeline's buffers, kept across scenes.
pub struct Collector {
    hsv: HsvImage,
    depth: DepthImage,
    finder: TableFinder,
    cortex: VisualCortex,
    frame: Box<KinectFrame>,
    truth: Box<WorldTruth>,
    /// Counts so far.
    pub tally: Tally,
}

impl Default for Collector {
    fn default() -> Self {
        Self::new()
    }
}

impl Collector {
    /// A collector with the default settings.
    pub fn new() -> Self {
        Self {
            hsv: HsvImage::new(RGB.width, RGB.height),
            depth: DepthImage::new(RGB),
            finder: TableFinder::new(TableSearch::default()),
            cortex: VisualCortex::new(RGB, VisualSettings::default()),
            frame: bytemuck::zeroed_box(),
            truth: bytemuck::zeroed_box(),
            tally: Tally::default(),
        }
    }

    /// The samples of scene `seed` at the frames `at` (30 Hz frame numbers, ascending).
    pub fn scene(&mut self, seed: u64, at: &[u32]) -> Result<Vec<Sample>, DatasetError> {
        let mut last = String::new();
        let mut scene = None;
        // a draw the scene refuses (two blocks too close once turned) is drawn again
        for attempt in 0..8u64 {
            let text = scene_text(seed.wrapping_add(attempt << 40));
            match Scene::from_toml(&format!("dataset scene {seed}"), &text) {
                Ok(s) => {
                    scene = Some(s.with_seed(seed));
                    break;
                }
                Err(e) => last = e.to_string(),
            }
        }
        let scene = scene.ok_or(DatasetError::Scene { seed, last })?;
        let mut world = World::new(scene).map_err(|e| DatasetError::World {
            seed,
            why: e.to_string(),
        })?;
        self.tally.scenes += 1;
        let mut out = Vec::new();
        let mut frame = 0u32;
        for &want in at {
            while frame <= want {
                world.next_frame(None, &mut self.frame, &mut self.truth);
                frame += 1;
            }
            self.tally.frames += 1;
            self.see(seed, want, world.camera().renderer().labels(), &mut out);
        }
        Ok(out)
    }

    /// Labels the objects of the current frame by the world's own label image (`truth`): an
    /// object is the block most of its pixels show, if at least 80% of them show it.
    fn see(&mut self, seed: u64, frame: u32, truth: &[u32], out: &mut Vec<Sample>) {
        let f = &*self.frame;
        if self.hsv.convert(&f.rgb).is_err() || self.depth.convert(&f.depth).is_err() {
            return;
        }
        let Ok(table) = self.finder.find(&self.depth, Vec3::from_array(f.accel)) else {
            self.tally.no_table += 1;
            return;
        };
        self.cortex.see(&f.rgb, &self.hsv, &self.depth, &table);
        let objects = self.cortex.objects();
        let t = &*self.truth;
        let blocks = &t.objects[..(t.object_count as usize).min(t.objects.len())];
        let mut covered = [false; bica_shm_types::world::MAX_TRUTH_OBJECTS];
        let labels = &self.cortex.blobs.labels;
        for o in objects {
            let Some(i) = block_under(o, labels, truth, RGB.width).filter(|&i| i < blocks.len())
            else {
                self.tally.unmatched += 1;
                continue;
            };
            covered[i] = true;
            let (Some(colour), Some(shape)) = (
                Colour::from_id(blocks[i].colour),
                Shape::from_id(blocks[i].shape),
            ) else {
                continue;
            };
            self.tally.labelled += 1;
            let p = patches(o, labels, &f.rgb, &self.depth, &table, RGB.width);
            out.push(Sample {
                scene: seed,
                frame,
                colour,
                shape,
                rgb: o.colour,
                size: o.shape,
                fill: o.fill,
                height_m: o.height_m,
                flat_top: o.flat_top,
                pixels: o.pixels,
                patch: p.mask,
                colour_patch: p.colour,
                height_patch: p.height,
            });
        }
        for (b, c) in blocks.iter().zip(covered) {
            if !c && b.visible_pixels >= 150 {
                self.tally.missed += 1;
            }
        }
    }
}

/// The block (its index in the scene) that at least 80% of the object's pixels show in the
/// world's label image, or `None`.
fn block_under(o: &Object, labels: &[u32], truth: &[u32], width: usize) -> Option<usize> {
    let mut counts = [0u32; 256];
    let [l, t, r, b] = o.bbox.map(|v| v as usize);
    for y in t..=b {
        for x in l..=r {
            let i = y * width + x;
            if labels.get(i) == Some(&o.label)
                && let Some(&v) = truth.get(i)
                && let Label::Object(k) = Label::unpack(v)
            {
                counts[usize::from(k)] += 1;
            }
        }
    }
    let (k, &n) = counts.iter().enumerate().max_by_key(|(_, n)| **n)?;
    (n * 5 >= o.pixels * 4).then_some(k)
}

/// An object's patches: its mask, colour and height at `PATCH` x `PATCH` places.
#[derive(Debug, Clone, PartialEq)]
pub struct Patches {
    /// See [`Sample::patch`].
    pub mask: [u8; PATCH * PATCH],
    /// See [`Sample::colour_patch`].
    pub colour: [u8; PATCH * PATCH * 3],
    /// See [`Sample::height_patch`].
    pub height: [u8; PATCH * PATCH],
}

/// The object's patches (see [`Sample::patch`]): `labels` is the blob labelling the object
/// came from, `rgb` the frame's colour image (packed bytes), rows of `width`.
pub fn patches(
    o: &Object,
    labels: &[u32],
    rgb: &[u8],
    depth: &DepthImage,
    table: &Table,
    width: usize,
) -> Patches {
    let [l, t, r, b] = o.bbox.map(|v| v as f32);
    let side = (r - l + 1.0).max(b - t + 1.0);
    let (cx, cy) = ((l + r + 1.0) / 2.0, (t + b + 1.0) / 2.0);
    let mut out = Patches {
        mask: [0; PATCH * PATCH],
        colour: [0; PATCH * PATCH * 3],
        height: [0; PATCH * PATCH],
    };
    for k in 0..PATCH * PATCH {
        let (i, j) = ((k % PATCH) as f32, (k / PATCH) as f32);
        let x = cx + (i + 0.5) / PATCH as f32 * side - side / 2.0;
        let y = cy + (j + 0.5) / PATCH as f32 * side - side / 2.0;
        if x < 0.0 || y < 0.0 {
            continue;
        }
        let (x, y) = (x as usize, y as usize);
        let at = y * width + x;
        if x >= width || labels.get(at) != Some(&o.label) {
            continue;
        }
        out.mask[k] = 1;
        if let Some(c) = rgb.get(at * 3..at * 3 + 3) {
            out.colour[k * 3..k * 3 + 3].copy_from_slice(c);
        }
        if let Some(p) = depth.point(x, y) {
            // millimetres, kept off 0 (which means no reading) by the clamp's lower end
            out.height[k] = (table.above(p) * 1000.0).round().clamp(1.0, 255.0) as u8;
        }
    }
    out
}

/// The samples as CSV: the version line, the header, then one line each; the mask patch as
/// `PATCH * PATCH` digits, the colour and height patches as two hex digits a byte.
pub fn to_csv(samples: &[Sample]) -> String {
    let mut s = format!("{CSV_VERSION_LINE}\n{CSV_HEADER}\n");
    for x in samples {
        let patch: String = x
            .patch
            .iter()
            .map(|&b| if b == 1 { '1' } else { '0' })
            .collect();
        let _ = writeln!(
            s,
            "{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{}",
            x.scene,
            x.frame,
            x.colour.name(),
            x.shape.name(),
            x.rgb[0],
            x.rgb[1],
            x.rgb[2],
            x.size[0],
            x.size[1],
            x.size[2],
            x.fill,
            x.height_m,
            x.flat_top,
            x.pixels,
            patch,
            hex(&x.colour_patch),
            hex(&x.height_patch)
        );
    }
    s
}

fn hex(bytes: &[u8]) -> String {
    let mut s = String::with_capacity(bytes.len() * 2);
    for b in bytes {
        let _ = write!(s, "{b:02x}");
    }
    s
}

/// `text` as two hex digits a byte into `out`, or `None` if it is not exactly that.
fn unhex(text: &str, out: &mut [u8]) -> Option<()> {
    let t = text.as_bytes();
    if t.len() != out.len() * 2 {
        return None;
    }
    let digit = |c: u8| char::from(c).to_digit(16);
    for (o, pair) in out.iter_mut().zip(t.chunks_exact(2)) {
        *o = u8::try_from(digit(pair[0])? * 16 + digit(pair[1])?).ok()?;
    }
    Some(())
}

/// Why a dataset file was refused.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("{origin}, line {line}: {why}")]
pub struct ParseError {
    /// The file.
    pub origin: String,
    /// The line (1-based).
    pub line: usize,
    /// What is wrong.
    pub why: String,
}

/// Samples from CSV made by [`to_csv`].
pub fn from_csv(origin: &str, text: &str) -> Result<Vec<Sample>, ParseError> {
    let fail = |line: usize, why: String| ParseError {
        origin: origin.to_owned(),
        line,
        why,
    };
    let mut lines = text.lines().enumerate();
    match lines.next() {
        Some((_, v)) if v == CSV_VERSION_LINE => {}
        Some((_, h)) if h.starts_with("scene,frame,colour,shape,") => {
            return Err(fail(
                1,
                "a dataset of an older version (without the colour and height patches): make it again with `bica perception dataset`".into(),
            ));
        }
        Some((_, v)) if v.starts_with("# bica perception dataset") => {
            return Err(fail(
                1,
                format!("{v:?}: this build reads {CSV_VERSION_LINE:?}"),
            ));
        }
        _ => return Err(fail(1, "not a bica perception dataset (no header)".into())),
    }
    match lines.next() {
        Some((_, h)) if h == CSV_HEADER => {}
        _ => return Err(fail(2, format!("the header is not {CSV_HEADER:?}"))),
    }
    let mut out = Vec::new();
    for (i, line) in lines {
        let n = i + 1;
        if line.trim().is_empty() {
            continue;
        }
        let f: Vec<&str> = line.split(',').collect();
        let [
            scene,
            frame,
            colour,
            shape,
            r,
            g,
            b,
            dx,
            dy,
            ratio,
            fill,
            height,
            flat,
            pixels,
            patch,
            colour_patch,
            height_patch,
        ] = f[..]
        else {
            return Err(fail(n, format!("{} fields, not 17", f.len())));
        };
        let num = |name: &str, v: &str| -> Result<f32, ParseError> {
            v.parse::<f32>()
                .ok()
                .filter(|x| x.is_finite())
                .ok_or_else(|| fail(n, format!("{name} {v:?} is not a finite number")))
        };
        let mut bits = [0u8; PATCH * PATCH];
        if patch.len() != bits.len() || !patch.bytes().all(|c| c == b'0' || c == b'1') {
            return Err(fail(
                n,
                format!("the patch is not {} digits 0/1", bits.len()),
            ));
        }
        for (o, c) in bits.iter_mut().zip(patch.bytes()) {
            *o = c - b'0';
        }
        let mut colours = [0u8; PATCH * PATCH * 3];
        unhex(colour_patch, &mut colours).ok_or_else(|| {
            fail(
                n,
                format!("the colour patch is not {} hex digits", colours.len() * 2),
            )
        })?;
        let mut heights = [0u8; PATCH * PATCH];
        unhex(height_patch, &mut heights).ok_or_else(|| {
            fail(
                n,
                format!("the height patch is not {} hex digits", heights.len() * 2),
            )
        })?;
        out.push(Sample {
            scene: scene
                .parse()
                .map_err(|_| fail(n, format!("scene {scene:?}")))?,
            frame: frame
                .parse()
                .map_err(|_| fail(n, format!("frame {frame:?}")))?,
            colour: Colour::from_name(colour)
                .ok_or_else(|| fail(n, format!("colour {colour:?}")))?,
            shape: Shape::from_name(shape).ok_or_else(|| fail(n, format!("shape {shape:?}")))?,
            rgb: [num("r", r)?, num("g", g)?, num("b", b)?],
            size: [num("dx_m", dx)?, num("dy_m", dy)?, num("ratio", ratio)?],
            fill: num("fill", fill)?,
            height_m: num("height_m", height)?,
            flat_top: num("flat_top", flat)?,
            pixels: pixels
                .parse()
                .map_err(|_| fail(n, format!("pixels {pixels:?}")))?,
            patch: bits,
            colour_patch: colours,
            height_patch: heights,
        });
    }
    Ok(out)
}

/// A sample's colour features (as [`colour_features`](bica_perception::temporal::models::colour_features) of its object).
pub fn sample_colour(s: &Sample) -> Vec<f32> {
    s.rgb.to_vec()
}

/// A sample's shape features (as [`shape_features`](bica_perception::temporal::models::shape_features) of its object).
pub fn sample_shape(s: &Sample) -> Vec<f32> {
    vec![
        s.size[0], s.size[1], s.size[2], s.fill, s.height_m, s.flat_top,
    ]
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn scenes_are_drawn_from_their_seed_and_parse() {
        assert_eq!(scene_text(5), scene_text(5));
        assert_ne!(scene_text(5), scene_text(6));
        for seed in 0..30 {
            let text = scene_text(seed);
            let blocks = text.matches("[[objects]]").count();
            assert!((3..=6).contains(&blocks), "seed {seed}: {blocks} blocks");
            Scene::from_toml("test", &text).unwrap_or_else(|e| panic!("seed {seed}: {e}\n{text}"));
        }
    }

    #[test]
    fn samples_round_trip_through_csv_and_bad_lines_are_named() {
        let mut patch = [0u8; PATCH * PATCH];
        patch[3] = 1;
        let s = Sample {
            scene: 4,
            frame: 15,
            colour: Colour::Purple,
            shape: Shape::Prism,
            rgb: [0.7, 0.1, 1.0],
            size: [0.05, 0.04, 1.25],
            fill: 0.6,
            height_m: 0.05,
            flat_top: 0.4,
            pixels: 900,
            patch,
            colour_patch: std::array::from_fn(|i| (i * 7 % 256) as u8),
            height_patch: std::array::from_fn(|i| (i % 256) as u8),
        };
        let text = to_csv(&[s.clone(), s.clone()]);
        assert_eq!(from_csv("t", &text).unwrap(), vec![s.clone(), s]);
        let head = format!("{CSV_VERSION_LINE}\n{CSV_HEADER}");
        let bad = |line: &str| from_csv("f.csv", &format!("{head}\n{line}\n")).unwrap_err();
        let good = text.lines().nth(2).unwrap();
        assert_eq!(bad("1,2,3").line, 3);
        let last = good.rsplit(',').next().unwrap();
        assert!(
            bad(&good.replace(last, &last.replacen('0', "g", 1)))
                .why
                .contains("height patch")
        );
        // a file of the first version (no colour or height patch) is named as such
        let old =
            "scene,frame,colour,shape,r,g,b,dx_m,dy_m,ratio,fill,height_m,flat_top,pixels,patch\n";
        assert!(
            from_csv("old.csv", old)
                .unwrap_err()
                .why
                .contains("older version")
        );
        assert!(bad(&good.replace("purple", "pink")).why.contains("colour"));
        assert!(bad(&good.replace("0.6", "NaN")).why.contains("fill"));
        assert!(bad(&good.replace(",0001", ",0002")).why.contains("patch"));
        assert!(
            from_csv("f.csv", "hello\n")
                .unwrap_err()
                .why
                .contains("header")
        );
    }
}
