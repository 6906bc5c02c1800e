//! The thalamus and the visual cortex on the simulated world's frames: the table found where the
//! scene put it, and each block the camera sees found once, where the truth frame says it is.

use bica_hw::camera::RGB;
use bica_perception::thalamus::depth::DepthImage;
use bica_perception::thalamus::hsv::HsvImage;
use bica_perception::visual_cortex::table::{TableFinder, TableSearch};
use bica_perception::visual_cortex::{VisualCortex, VisualSettings};
use bica_shm_types::{KinectFrame, WorldTruth};
use bica_world::scene::Scene;
use bica_world::world::World;
use glam::{Vec2, Vec3};

/// Blocks showing at least this many pixels must be found.
const MUST_FIND_PIXELS: u32 = 150;

struct Seen {
    truth: Box<WorldTruth>,
    table_height: f32,
    expected_height: f32,
    forward_m: (f32, f32),
    objects: Vec<bica_perception::visual_cortex::Object>,
}

/// The frame at `frames` (30 Hz) of the default scene under `seed`, seen.
fn see(seed: u64, frames: usize) -> Seen {
    let scene = Scene::embedded().with_seed(seed);
    let top_z = scene.table.top_z();
    let mut world = World::new(scene).unwrap();
    let mut frame: Box<KinectFrame> = bytemuck::zeroed_box();
    let mut truth: Box<WorldTruth> = bytemuck::zeroed_box();
    for _ in 0..frames {
        world.next_frame(None, &mut frame, &mut truth);
    }
    let mut hsv = HsvImage::new(RGB.width, RGB.height);
    hsv.convert(&frame.rgb).unwrap();
    let mut depth = DepthImage::new(RGB);
    depth.convert(&frame.depth).unwrap();
    let table = TableFinder::new(TableSearch::default())
        .find(&depth, Vec3::from_array(frame.accel))
        .unwrap();
    let mut cortex = VisualCortex::new(RGB, VisualSettings::default());
    let objects = cortex.see(&frame.rgb, &hsv, &depth, &table).to_vec();
    // the camera's height above the top, from its pose in the world
    let camera_z = truth.camera_pose[11];
    Seen {
        table_height: table.height,
        expected_height: top_z - camera_z,
        forward_m: table.forward_m,
        truth,
        objects,
    }
}

#[test]
fn the_table_top_is_found_at_the_scenes_height() {
    for seed in [1, 7, 23] {
        let s = see(seed, 20);
        assert!(
            (s.table_height - s.expected_height).abs() < 0.01,
            "seed {seed}: the top at {:.3} m, the scene's at {:.3} m",
            s.table_height,
            s.expected_height
        );
        // the default table's near edge is 0.8 m from the robot, its far edge 1.3 m
        let (near, far) = s.forward_m;
        assert!(
            (0.7..0.95).contains(&near) && (1.15..1.45).contains(&far),
            "seed {seed}: {near} {far}"
        );
    }
}

#[test]
fn every_visible_block_is_found_once_where_it_is() {
    for seed in [1, 7, 23] {
        let s = see(seed, 20);
        let t = &s.truth;
        let visible: Vec<_> = t.objects[..t.object_count as usize]
            .iter()
            .filter(|o| o.visible_pixels >= MUST_FIND_PIXELS)
            .collect();
        assert!(
            visible.len() >= 3,
            "seed {seed}: the scene shows its blocks"
        );
        let mut used = vec![false; s.objects.len()];
        for o in &visible {
            let at = Vec2::from_array(o.pixel);
            let k = s
                .objects
                .iter()
                .position(|f| {
                    let [l, top, r, b] = f.bbox.map(|v| v as f32);
                    at.x >= l - 2.0 && at.x <= r + 3.0 && at.y >= top - 2.0 && at.y <= b + 3.0
                })
                .unwrap_or_else(|| {
                    panic!(
                        "seed {seed}: no object over the block at {at}: {:?}",
                        s.objects
                    )
                });
            assert!(!used[k], "seed {seed}: one object for two blocks");
            used[k] = true;
            let f = &s.objects[k];
            // the mean of the visible surface lies within a block's half size of its centre
            let d = (f.position - Vec3::from_array(o.camera)).length();
            assert!(
                d < 0.05,
                "seed {seed}: the object is {d:.3} m from the block's centre"
            );
            // about as many pixels as the camera shows of it (the opening trims its rim)
            let ratio = f.pixels as f32 / o.visible_pixels as f32;
            assert!(
                (0.6..1.1).contains(&ratio),
                "seed {seed}: {} of {} pixels",
                f.pixels,
                o.visible_pixels
            );
        }
        let extra: Vec<_> = s
            .objects
            .iter()
            .zip(&used)
            .filter(|(f, u)| !**u && f.pixels >= MUST_FIND_PIXELS)
            .collect();
        assert!(
            extra.is_empty(),
            "seed {seed}: objects where no block is: {extra:?}"
        );
    }
}
