//! The renderer allocates nothing per frame once it has drawn a scene of that many primitives.

use bica_hw::camera::RGB;
use bica_world::render::{Images, Renderer, demo};
use glam::{Affine3A, Quat};

#[test]
fn frames_after_the_first_allocate_nothing() {
    let scene = demo::bench_scene();
    let mut r = Renderer::new(RGB);
    let mut rgb = vec![0u8; RGB.width * RGB.height * 3];
    let mut depth = vec![0u16; RGB.width * RGB.height];
    // one thread: all the work, bands included, runs on the thread being counted
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(1)
        .build()
        .unwrap();
    let mut draw = |frame: u64, cam: &Affine3A, prims: &[bica_world::geometry::Primitive]| {
        pool.install(|| {
            bica_alloc_count::allocations(|| {
                r.render(
                    prims,
                    cam,
                    &scene.lighting,
                    4,
                    frame,
                    &mut Images {
                        rgb: &mut rgb,
                        depth: &mut depth,
                    },
                )
            })
        })
    };
    draw(0, &scene.camera, &scene.prims);
    for frame in 1..6 {
        // the head turns and the light changes: other triangles, other clipping
        let cam = Affine3A::from_quat(Quat::from_rotation_z(0.3 * frame as f32)) * scene.camera;
        assert_eq!(draw(frame, &cam, &scene.prims), 0, "frame {frame}");
    }
    // all the primitives turned into spheres: the same count, other meshes
    let mut spheres = scene.prims.clone();
    for p in &mut spheres {
        p.shape = bica_world::geometry::Shape::Sphere { radius: 0.2 };
    }
    assert_eq!(draw(9, &scene.camera, &spheres), 0, "other shapes");
}
