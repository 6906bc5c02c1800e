//! The renderer's speed (issue 13, point 6): a full frame (colour, depth, labels and the IR
//! projector's pass) of the 62-primitive demo scene, with one and with two rayon threads.
//!
//! First a plain loop of 300 frames per thread count prints p50/p99 of the wall-clock time (the
//! camera pans a little each frame, as the robot's head moves) and, for one thread, of the
//! rendering thread's on-CPU time; then criterion measures the same frame.
//! `cargo bench -p bica-world --bench render`

use bica_hw::camera::RGB;
use bica_world::render::pool::pinned_pool;
use bica_world::render::{Images, Renderer, demo};
use criterion::{Criterion, criterion_group};
use glam::{Affine3A, Quat};
use std::hint::black_box;
use std::time::Instant;

const FRAMES: usize = 300;

/// The world daemon's pool: thread i on the i-th CPU.
fn pool(threads: usize) -> rayon::ThreadPool {
    pinned_pool(threads, "bench-render").expect("a pinned rayon pool")
}

/// The camera turned a little from the scene's, differently each frame.
fn camera(scene: &demo::DemoScene, frame: usize) -> Affine3A {
    let yaw = 0.05 * ((frame as f32) * 0.1).sin();
    Affine3A::from_rotation_translation(Quat::from_rotation_z(yaw), scene.camera.translation.into())
        * Affine3A::from_mat3(scene.camera.matrix3.into())
}

fn timing_loop(threads: usize) {
    let scene = demo::bench_scene();
    let mut r = Renderer::new(RGB);
    let mut rgb = vec![0u8; RGB.width * RGB.height * 3];
    let mut depth = vec![0u16; RGB.width * RGB.height];
    let pool = pool(threads);
    let mut ms = Vec::with_capacity(FRAMES);
    let mut cpu = Vec::with_capacity(FRAMES);
    for frame in 0..FRAMES + 10 {
        let cam = camera(&scene, frame);
        let start = Instant::now();
        let on_cpu = pool.install(|| {
            let before = thread_cpu_ns();
            r.render(
                &scene.prims,
                &cam,
                &scene.lighting,
                1,
                frame as u64,
                &mut Images {
                    rgb: &mut rgb,
                    depth: &mut depth,
                },
            );
            thread_cpu_ns()
                .zip(before)
                .map(|(a, b)| (a - b) as f64 * 1e-6)
        });
        // the first frames warm the caches and the pool
        if frame >= 10 {
            ms.push(start.elapsed().as_secs_f64() * 1e3);
            if let (1, Some(c)) = (threads, on_cpu) {
                cpu.push(c);
            }
        }
    }
    ms.sort_by(f64::total_cmp);
    let q = |p: f64| ms[((ms.len() - 1) as f64 * p).round() as usize];
    println!(
        "render frame, {} primitives, {threads} thread(s), {FRAMES} frames: p50 {:.2} ms, p99 {:.2} ms, max {:.2} ms",
        scene.prims.len(),
        q(0.5),
        q(0.99),
        ms[ms.len() - 1]
    );
    if !cpu.is_empty() {
        // with one thread all the work is on the pool's thread: its time on a CPU, which a
        // busy machine does not inflate the way it does the wall clock
        cpu.sort_by(f64::total_cmp);
        let q = |p: f64| cpu[((cpu.len() - 1) as f64 * p).round() as usize];
        println!(
            "  on-CPU time of the rendering thread: p50 {:.2} ms, p99 {:.2} ms",
            q(0.5),
            q(0.99)
        );
    }
}

/// This thread's time on a CPU so far (ns), from /proc (the first field of schedstat).
fn thread_cpu_ns() -> Option<u64> {
    let s = std::fs::read_to_string("/proc/thread-self/schedstat").ok()?;
    s.split_whitespace().next()?.parse().ok()
}

fn bench(c: &mut Criterion) {
    let scene = demo::bench_scene();
    for threads in [1, 2] {
        let mut r = Renderer::new(RGB);
        let mut rgb = vec![0u8; RGB.width * RGB.height * 3];
        let mut depth = vec![0u16; RGB.width * RGB.height];
        let pool = pool(threads);
        let mut frame = 0u64;
        c.bench_function(&format!("render_frame_{threads}_threads"), |b| {
            b.iter(|| {
                frame += 1;
                pool.install(|| {
                    r.render(
                        black_box(&scene.prims),
                        &scene.camera,
                        &scene.lighting,
                        1,
                        frame,
                        &mut Images {
                            rgb: &mut rgb,
                            depth: &mut depth,
                        },
                    )
                });
            })
        });
    }
}

criterion_group!(benches, bench);

fn main() {
    timing_loop(1);
    timing_loop(2);
    benches();
    Criterion::default().configure_from_args().final_summary();
}
