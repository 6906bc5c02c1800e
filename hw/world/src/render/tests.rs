//! The renderer's behaviour: geometry, depth, shadows, light, determinism, clipping.

use super::*;
use crate::geometry::Shape;
use bica_hw::camera::{self, RGB};
use glam::{Quat, Vec2};

const W: usize = RGB.width;
const H: usize = RGB.height;

struct Frame {
    rgb: Vec<u8>,
    depth: Vec<u16>,
    labels: Vec<u32>,
    z: Vec<f32>,
}

fn draw(
    r: &mut Renderer,
    prims: &[Primitive],
    camera: &Affine3A,
    light: &Lighting,
    seed: u64,
) -> Frame {
    let mut rgb = vec![0u8; W * H * 3];
    let mut depth = vec![0u16; W * H];
    r.render(
        prims,
        camera,
        light,
        seed,
        7,
        &mut Images {
            rgb: &mut rgb,
            depth: &mut depth,
        },
    );
    Frame {
        rgb,
        depth,
        labels: r.labels().to_vec(),
        z: r.z().to_vec(),
    }
}

/// The camera at the origin 0.4 m up, looking along +x, level.
fn level_camera() -> Affine3A {
    let eye = Vec3::new(0.0, 0.0, 0.4);
    camera_looking_at(eye, eye + Vec3::X).unwrap()
}

fn cube(at: Vec3, half: f32, colour: Vec3, label: Label) -> Primitive {
    Primitive {
        shape: Shape::Cuboid {
            half: Vec3::splat(half),
        },
        pose: Affine3A::from_translation(at),
        colour,
        label,
    }
}

fn wall(x: f32) -> Primitive {
    Primitive {
        shape: Shape::Cuboid {
            half: Vec3::new(0.05, 5.0, 5.0),
        },
        pose: Affine3A::from_translation(Vec3::new(x + 0.05, 0.0, 0.0)),
        colour: Vec3::splat(0.6),
        label: Label::Room,
    }
}

const RED: Vec3 = Vec3::new(0.8, 0.05, 0.05);

/// Pixels holding `label`: their count and centroid (pixel-centre coordinates).
fn blob(f: &Frame, label: Label) -> (usize, Vec2) {
    let (mut n, mut sum) = (0usize, Vec2::ZERO);
    for (i, &l) in f.labels.iter().enumerate() {
        if l == label.pack() {
            n += 1;
            sum += Vec2::new((i % W) as f32 + 0.5, (i / W) as f32 + 0.5);
        }
    }
    (n, sum / n.max(1) as f32)
}

#[test]
fn an_object_appears_at_its_projected_pixel_with_its_label_and_depth() {
    let cam = level_camera();
    let centre = Vec3::new(2.0, 0.3, 0.55);
    let prims = [cube(centre, 0.05, RED, Label::Object(3)), wall(3.5)];
    let px = RGB.project(cam.inverse().transform_point3(centre)).unwrap();
    assert!(RGB.contains(px));
    // left of the camera (+y in the world) and above it: left of and above the centre
    assert!(px.x < RGB.cx && px.y < RGB.cy);
    for noise in [Noise::NONE, Noise::default()] {
        let mut r = Renderer::with_noise(RGB, noise);
        let f = draw(&mut r, &prims, &cam, &Lighting::default(), 1);
        let (n, mid) = blob(&f, Label::Object(3));
        // a 10 cm cube at 1.95 m is about 27 pixels across
        assert!((500..1000).contains(&n), "{n} pixels");
        assert!(
            (mid - px).length() < 1.0,
            "centroid {mid} vs projected {px}"
        );
        let i = px.y as usize * W + px.x as usize;
        assert_eq!(Label::unpack(f.labels[i]), Label::Object(3));
        // the front face is 5 cm nearer than the centre, square to the view
        let truth = 1.95;
        assert!((f.z[i] - truth).abs() < 1e-4, "z {}", f.z[i]);
        let back = camera::raw_to_metres(f.depth[i]).expect("a reading");
        let allowed = camera::quantisation_m(truth) / 2.0
            + 2.45 * noise.depth_scale * depth::noise_sigma_m(truth)
            + 1e-4;
        assert!((back - truth).abs() <= allowed, "{back} vs {truth}");
        // and it is red
        let c = &f.rgb[i * 3..i * 3 + 3];
        assert!(c[0] > 100 && c[1] < 60 && c[2] < 60, "{c:?}");
    }
}

#[test]
fn raw_depth_round_trips_to_the_rendered_z_within_its_quantisation() {
    let scene = demo::bench_scene();
    let mut r = Renderer::with_noise(RGB, Noise::NONE);
    let f = draw(&mut r, &scene.prims, &scene.camera, &scene.lighting, 3);
    let (mut valid, mut in_range) = (0, 0);
    for (&raw, &z) in f.depth.iter().zip(&f.z) {
        let ranged = (camera::MIN_DEPTH_M..=camera::MAX_DEPTH_M).contains(&z);
        in_range += usize::from(ranged);
        if !ranged {
            assert_eq!(raw, camera::NO_READING, "z {z}");
            continue;
        }
        if raw == camera::NO_READING {
            // an IR shadow
            continue;
        }
        valid += 1;
        let back = camera::raw_to_metres(raw).unwrap();
        assert!(
            (back - z).abs() <= camera::quantisation_m(z) / 2.0 + 1e-4,
            "{z} -> {raw} -> {back}"
        );
    }
    // the room fills the view; shadows take a few percent
    assert!(in_range > W * H / 2, "{in_range}");
    assert!(
        valid as f32 > 0.9 * in_range as f32,
        "{valid} of {in_range}"
    );
}

#[test]
fn an_ir_shadow_falls_beside_a_near_edge_on_the_projectors_far_side() {
    let cam = level_camera();
    // a board 1 m ahead in front of a wall at 3 m
    let board = Primitive {
        shape: Shape::Cuboid {
            half: Vec3::new(0.01, 0.2, 0.3),
        },
        pose: Affine3A::from_translation(Vec3::new(1.01, 0.0, 0.4)),
        colour: Vec3::splat(0.5),
        label: Label::Object(0),
    };
    let mut r = Renderer::new(RGB);
    let f = draw(&mut r, &[board, wall(3.0)], &cam, &Lighting::default(), 5);
    let row = RGB.cy as usize;
    let line = |i: usize| row * W + i;
    let cols: Vec<usize> = (0..W)
        .filter(|&c| f.labels[line(c)] == Label::Object(0).pack())
        .collect();
    let (left, right) = (cols[0], *cols.last().unwrap());
    assert!(left > 100 && right < W - 100);
    // the board itself has readings
    assert!((left..=right).all(|c| f.depth[line(c)] != camera::NO_READING));
    // expected width: fx * 0.05 * (1/1 - 1/3), about 17.6 pixels
    let width = RGB.fx * depth::IR_PROJECTOR_X_M * (1.0 / 1.0 - 1.0 / 3.0);
    let shadowed = |range: std::ops::Range<usize>| {
        range
            .filter(|&c| f.depth[line(c)] == camera::NO_READING)
            .count()
    };
    let beyond_right = shadowed(right + 1..right + 1 + 30);
    assert!(
        (beyond_right as f32 - width).abs() <= 2.0,
        "{beyond_right} shadowed pixels right of the board, expected about {width}"
    );
    assert_eq!(
        shadowed(left.saturating_sub(30)..left),
        0,
        "left of the board"
    );
    // the shadowed pixels still show the wall (colour and label): only the depth is missing
    assert_eq!(f.labels[line(right + 5)], Label::Room.pack());
    assert!((f.z[line(right + 5)] - 3.0).abs() < 1e-3);
    // and beyond the shadow the wall reads again
    assert_ne!(f.depth[line(right + 40)], camera::NO_READING);
}

fn mean_rgb(f: &Frame, label: Label) -> Vec3 {
    let (mut n, mut sum) = (0.0f32, Vec3::ZERO);
    for (i, &l) in f.labels.iter().enumerate() {
        if l == label.pack() {
            n += 1.0;
            let c = &f.rgb[i * 3..i * 3 + 3];
            sum += Vec3::new(c[0].into(), c[1].into(), c[2].into());
        }
    }
    sum / n
}

#[test]
fn lighting_changes_the_colours_but_a_red_cube_stays_reddest_in_red() {
    let cam = level_camera();
    let prims = [
        cube(Vec3::new(2.0, 0.0, 0.4), 0.1, RED, Label::Object(0)),
        wall(3.0),
    ];
    let mut r = Renderer::new(RGB);
    let light = |kelvin: f32, ambient: f32| Lighting {
        ambient,
        colour_temperature_k: kelvin,
        ..Lighting::default()
    };
    let mut seen = Vec::new();
    for (k, a) in [(2700.0, 0.35), (6500.0, 0.35), (4500.0, 0.1), (4500.0, 0.6)] {
        let f = draw(&mut r, &prims, &cam, &light(k, a), 9);
        let red = mean_rgb(&f, Label::Object(0));
        assert!(
            red.x > 2.0 * red.y && red.x > 2.0 * red.z,
            "{k} K, {a}: {red}"
        );
        seen.push((red, mean_rgb(&f, Label::Room)));
    }
    let (warm, cool) = (seen[0].1, seen[1].1);
    // a grey wall looks orange under a warm lamp and bluish in daylight (white balance 5000 K)
    assert!(warm.x > warm.z + 20.0, "{warm}");
    assert!(cool.z > cool.x + 5.0, "{cool}");
    // more ambient light: everything brighter
    assert!(seen[3].0.x > seen[2].0.x + 10.0 && seen[3].1.y > seen[2].1.y + 10.0);
}

#[test]
fn the_same_inputs_give_the_same_bytes_whatever_the_threads() {
    let scene = demo::bench_scene();
    let run = |threads: usize, seed: u64| {
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .unwrap();
        pool.install(|| {
            let mut r = Renderer::new(RGB);
            draw(&mut r, &scene.prims, &scene.camera, &scene.lighting, seed)
        })
    };
    let a = run(1, 11);
    let b = run(2, 11);
    assert!(a.rgb == b.rgb && a.depth == b.depth && a.labels == b.labels);
    assert!(
        a.z.iter()
            .zip(&b.z)
            .all(|(p, q)| p.to_bits() == q.to_bits())
    );
    let c = run(2, 12);
    assert!(a.rgb != c.rgb, "another seed, other colour noise");
    assert!(a.depth != c.depth, "another seed, other depth noise");
    assert_eq!(a.labels, c.labels, "the noise does not move the geometry");
    // another frame number with the same seed: other noise too
    let mut r = Renderer::new(RGB);
    let mut rgb = vec![0u8; W * H * 3];
    let mut depth = vec![0u16; W * H];
    r.render(
        &scene.prims,
        &scene.camera,
        &scene.lighting,
        11,
        8,
        &mut Images {
            rgb: &mut rgb,
            depth: &mut depth,
        },
    );
    assert!(rgb != a.rgb);
}

#[test]
fn without_colour_the_depth_labels_and_counts_are_the_same_bytes() {
    let scene = demo::bench_scene();
    let mut r = Renderer::new(RGB);
    let full = draw(&mut r, &scene.prims, &scene.camera, &scene.lighting, 5);
    let counts = r.visible_pixels().to_vec();
    let mut r = Renderer::new(RGB);
    r.set_colour(false);
    let bare = draw(&mut r, &scene.prims, &scene.camera, &scene.lighting, 5);
    assert!(full.depth == bare.depth && full.labels == bare.labels);
    assert_eq!(r.visible_pixels(), &counts[..]);
    assert!(
        bare.rgb.iter().all(|&b| b == 0),
        "the colour image is left alone"
    );
    assert!(full.rgb.iter().any(|&b| b != 0));
    // and back on: the colour again
    r.set_colour(true);
    let again = draw(&mut r, &scene.prims, &scene.camera, &scene.lighting, 5);
    assert!(again.rgb == full.rgb);
}

/// Per label: the pixels the label image holds, and the pixels the renderer counted for the
/// primitives carrying it.
fn counts_by_label(r: &Renderer, prims: &[Primitive]) -> Vec<(u32, usize, usize)> {
    let mut out: Vec<(u32, usize, usize)> = Vec::new();
    for (p, &n) in prims.iter().zip(r.visible_pixels()) {
        let label = p.label.pack();
        match out.iter_mut().find(|(l, _, _)| *l == label) {
            Some(e) => e.2 += n as usize,
            None => out.push((label, 0, n as usize)),
        }
    }
    for e in &mut out {
        e.1 = r.labels().iter().filter(|&&l| l == e.0).count();
    }
    out
}

#[test]
fn each_primitives_pixel_count_is_what_the_label_image_holds() {
    let scene = demo::bench_scene();
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(2)
        .build()
        .unwrap();
    let mut r = Renderer::new(RGB);
    pool.install(|| draw(&mut r, &scene.prims, &scene.camera, &scene.lighting, 3));
    assert_eq!(r.visible_pixels().len(), scene.prims.len());
    let counts = counts_by_label(&r, &scene.prims);
    assert!(counts.len() > 5, "the demo scene has many labels");
    for (label, in_image, counted) in &counts {
        assert_eq!(in_image, counted, "label {label:#x}");
    }
    let drawn = r
        .labels()
        .iter()
        .filter(|&&l| l != Label::Background.pack())
        .count();
    let total: u32 = r.visible_pixels().iter().sum();
    assert_eq!(total as usize, drawn);
    assert!(drawn > W * H / 2, "the scene fills most of the image");

    // fewer primitives after more: the counts follow, none are left over from before
    let few = &scene.prims[..3];
    pool.install(|| draw(&mut r, few, &scene.camera, &scene.lighting, 3));
    assert_eq!(r.visible_pixels().len(), 3);
    for (label, in_image, counted) in counts_by_label(&r, few) {
        assert_eq!(in_image, counted, "label {label:#x}, three primitives");
    }
}

#[test]
fn clipping_partial_views_and_degenerate_primitives_are_handled() {
    let cam = level_camera();
    let eye = cam.translation.into();
    let mut prims = vec![
        // a floor from behind the camera to far ahead, under it
        Primitive {
            shape: Shape::Cuboid {
                half: Vec3::new(5.0, 5.0, 0.02),
            },
            pose: Affine3A::from_translation(Vec3::new(0.0, 0.0, -0.02)),
            colour: Vec3::splat(0.4),
            label: Label::Room,
        },
        // a wall behind the camera
        Primitive {
            shape: Shape::Cuboid {
                half: Vec3::new(0.1, 4.0, 4.0),
            },
            pose: Affine3A::from_translation(Vec3::new(-2.0, 0.0, 0.0)),
            colour: Vec3::ONE,
            label: Label::Room,
        },
        wall(3.0),
        // a capsule through the camera's plane, from behind it to in front
        demo::capsule_between(
            Vec3::new(-1.0, -0.3, 0.3),
            Vec3::new(1.5, -0.3, 0.3),
            0.05,
            Vec3::ONE,
            Label::Object(1),
        ),
        // a sphere around the camera itself
        Primitive {
            shape: Shape::Sphere { radius: 0.02 },
            pose: Affine3A::from_translation(eye),
            colour: Vec3::ONE,
            label: Label::Object(2),
        },
        // degenerate ones: zero size, a non-finite pose
        Primitive {
            shape: Shape::Cuboid { half: Vec3::ZERO },
            pose: Affine3A::from_translation(Vec3::new(2.0, 0.0, 0.4)),
            colour: Vec3::ONE,
            label: Label::Object(3),
        },
        Primitive {
            shape: Shape::Sphere { radius: 0.3 },
            pose: Affine3A::from_translation(Vec3::new(f32::NAN, 0.0, 0.4)),
            colour: Vec3::ONE,
            label: Label::Object(4),
        },
    ];
    // a cube straddling the image's left edge, about 2 m ahead
    let edge_y = (RGB.cx / RGB.fx) * 1.95;
    prims.push(cube(
        Vec3::new(2.0, edge_y, 0.4),
        0.1,
        RED,
        Label::Object(5),
    ));
    let mut r = Renderer::new(RGB);
    let f = draw(&mut r, &prims, &cam, &Lighting::default(), 2);
    let count = |l: Label| f.labels.iter().filter(|&&v| v == l.pack()).count();
    assert_eq!(count(Label::Object(3)), 0, "zero size");
    assert_eq!(count(Label::Object(4)), 0, "NaN pose");
    assert_eq!(
        count(Label::Object(2)),
        0,
        "the sphere around the eye is seen from inside"
    );
    // the capsule is drawn from the near plane on, below and right of the centre
    let (n, mid) = blob(&f, Label::Object(1));
    assert!(n > 1000 && mid.x > RGB.cx && mid.y > RGB.cy, "{n} {mid}");
    // every capsule pixel is in front of the camera
    for (i, &l) in f.labels.iter().enumerate() {
        if l == Label::Object(1).pack() {
            assert!(f.z[i] >= raster::NEAR_M * 0.99, "{}", f.z[i]);
        }
    }
    // the cube on the left edge: covers column 0 and ends where its inner side's far edge
    // projects
    let row = RGB.cy as usize;
    let cols: Vec<usize> = (0..W)
        .filter(|&c| f.labels[row * W + c] == Label::Object(5).pack())
        .collect();
    assert_eq!(cols[0], 0);
    let inner = RGB
        .project(
            cam.inverse()
                .transform_point3(Vec3::new(2.1, edge_y - 0.1, 0.4)),
        )
        .unwrap();
    assert!(
        (*cols.last().unwrap() as f32 + 0.5 - inner.x).abs() <= 1.0,
        "{:?} vs {inner}",
        cols.last()
    );
    // the background wall is all that is left: no pixel empty
    assert_eq!(count(Label::Background), 0);
}

#[test]
fn a_camera_behind_everything_or_tilted_sees_sensible_things() {
    // looking away from the scene: nothing drawn, no reading anywhere, no panic
    let eye = Vec3::new(0.0, 0.0, 0.4);
    let away = camera_looking_at(eye, eye - Vec3::X).unwrap();
    let prims = [cube(Vec3::new(2.0, 0.0, 0.4), 0.1, RED, Label::Object(0))];
    let mut r = Renderer::new(RGB);
    let f = draw(&mut r, &prims, &away, &Lighting::default(), 1);
    assert!(f.labels.iter().all(|&l| l == 0));
    assert!(f.depth.iter().all(|&d| d == camera::NO_READING));
    assert!(f.z.iter().all(|z| z.is_infinite()));
    // rolled about the view axis: the cube still at its projected pixel
    let cam = level_camera() * Affine3A::from_quat(Quat::from_rotation_z(1.2));
    let centre = Vec3::new(2.0, 0.2, 0.6);
    let prims = [cube(centre, 0.05, RED, Label::Object(0))];
    let f = draw(&mut r, &prims, &cam, &Lighting::default(), 1);
    let px = RGB.project(cam.inverse().transform_point3(centre)).unwrap();
    let (_, mid) = blob(&f, Label::Object(0));
    assert!((mid - px).length() < 1.5, "{mid} vs {px}");
}

#[test]
fn smooth_shapes_shade_smoothly() {
    // a sphere lit from the side: neighbouring pixels differ by a few levels at most (flat
    // facets would jump), while the shading spans a wide range
    let cam = level_camera();
    let prims = [Primitive {
        shape: Shape::Sphere { radius: 0.3 },
        pose: Affine3A::from_translation(Vec3::new(1.5, 0.0, 0.4)),
        colour: Vec3::splat(0.8),
        label: Label::Object(0),
    }];
    let light = Lighting {
        ambient: 0.1,
        intensity: 0.9,
        direction: Vec3::new(-0.5, 1.0, 0.3).normalize(),
        colour_temperature_k: 5000.0,
    };
    let mut r = Renderer::with_noise(RGB, Noise::NONE);
    let f = draw(&mut r, &prims, &cam, &light, 1);
    let row = RGB.cy as usize;
    let g: Vec<i32> = (0..W)
        .filter(|&c| f.labels[row * W + c] != 0)
        .map(|c| i32::from(f.rgb[(row * W + c) * 3 + 1]))
        .collect();
    assert!(g.len() > 150);
    let span = g.iter().max().unwrap() - g.iter().min().unwrap();
    assert!(span > 100, "{span}");
    let jump = g.windows(2).map(|w| (w[1] - w[0]).abs()).max().unwrap();
    assert!(jump <= 12, "largest step {jump}");
}

/// Writes the demo scene's pictures for a person to look at:
/// `BICA_RENDER_PICTURES=DIR cargo test -p bica-world pictures_of_the_demo -- --ignored`
#[test]
#[ignore = "writes pictures into $BICA_RENDER_PICTURES"]
fn pictures_of_the_demo_scene() {
    let Some(dir) = std::env::var_os("BICA_RENDER_PICTURES") else {
        return;
    };
    let dir = std::path::PathBuf::from(dir);
    let scene = demo::bench_scene();
    let mut r = Renderer::new(RGB);
    let f = draw(&mut r, &scene.prims, &scene.camera, &scene.lighting, 1);
    pictures::write_rgb_png(&dir.join("colour.png"), &f.rgb, W, H).unwrap();
    pictures::write_depth_png(&dir.join("depth.png"), &f.depth, W, H).unwrap();
    let mut labels = vec![0u8; W * H * 3];
    for (px, &l) in labels.chunks_exact_mut(3).zip(&f.labels) {
        let h = shade::mix(u64::from(l));
        px.copy_from_slice(&[h as u8, (h >> 8) as u8, (h >> 16) as u8]);
    }
    pictures::write_rgb_png(&dir.join("labels.png"), &labels, W, H).unwrap();
}

#[test]
fn a_small_far_sphere_gets_the_coarse_mesh_and_keeps_its_outline() {
    let cam = level_camera();
    let view = cam.inverse();
    let meshes = mesh::Meshes::new();
    let sphere = |radius: f32, at: Vec3| Primitive {
        shape: Shape::Sphere { radius },
        pose: Affine3A::from_translation(at),
        colour: RED,
        label: Label::Object(5),
    };
    let small = |p: &Primitive| {
        let placed = meshes.place(&p.shape).unwrap();
        small_in_image(&(view * p.pose), &placed, placed.round.unwrap(), RGB.fx)
    };
    // 3 cm at 2 m is about 8 pixels in radius: coarse; 20 cm at 1 m is not, nor is a small
    // sphere right in front of the eye
    let far = sphere(0.03, Vec3::new(2.0, 0.1, 0.45));
    assert!(small(&far));
    assert!(!small(&sphere(0.2, Vec3::new(1.0, 0.0, 0.4))));
    assert!(!small(&sphere(0.03, Vec3::new(0.1, 0.0, 0.4))));
    let mut r = Renderer::with_noise(RGB, Noise::NONE);
    let f = draw(&mut r, &[far, wall(3.5)], &cam, &Lighting::default(), 1);
    let (n, mid) = blob(&f, Label::Object(5));
    let centre = view.transform_point3(far.pose.translation.into());
    let px = RGB.project(centre).unwrap();
    // the disc's area (radius fx r / z, the silhouette of a sphere seen from 1.97 m is a
    // touch wider) within 8 %: a 12-gon holds 95.5 % of its circle
    let radius = RGB.fx * 0.03 / (centre.z * centre.z - 0.03 * 0.03).sqrt();
    let area = std::f32::consts::PI * radius * radius;
    assert!(
        (n as f32 - area).abs() < 0.08 * area,
        "{n} pixels vs {area}"
    );
    assert!((mid - px).length() < 0.5, "centroid {mid} vs {px}");
}
