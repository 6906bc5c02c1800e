//! Perception's frame (issue 14, "Speed and placement"): the stages built so far on one Kinect
//! frame of the default scene (thalamus, table, visual cortex, recognition, pointing), on one
//! thread, as the daemon's 33 ms tick will run them.
//!
//! A plain loop of 300 frames prints p50/p99/max of the wall clock (the frames are made by the
//! world beforehand and not timed); then criterion measures the same frame.
//! `cargo bench -p bica-perception --bench frame`

use std::hint::black_box;
use std::time::Instant;

use bica_perception::gestures::model::PeopleModels;
use bica_perception::pipeline::Pipeline;
use bica_perception::temporal::models::Models;
use bica_shm_types::{KinectFrame, WorldTruth};
use bica_world::scene::Scene;
use bica_world::world::World;
use criterion::{Criterion, criterion_group};

const FRAMES: usize = 300;

/// Thirty frames of the default scene, a second apart in the world's time.
fn frames() -> Vec<Box<KinectFrame>> {
    let mut world = World::new(Scene::embedded()).expect("the default scene");
    let mut truth: Box<WorldTruth> = bytemuck::zeroed_box();
    let mut out = Vec::new();
    for k in 0..30 * 30 {
        let mut frame: Box<KinectFrame> = bytemuck::zeroed_box();
        world.next_frame(None, &mut frame, &mut truth);
        if k % 30 == 29 {
            out.push(frame);
        }
    }
    out
}

fn quantiles(mut v: Vec<f64>) -> (f64, f64, f64) {
    v.sort_by(f64::total_cmp);
    let q = |p: f64| v[((v.len() - 1) as f64 * p).round() as usize];
    (q(0.5), q(0.99), v[v.len() - 1])
}

fn timing_loop(frames: &[Box<KinectFrame>]) {
    let mut p = Pipeline::new(
        Models::embedded().expect("the embedded models"),
        PeopleModels::embedded().expect("the embedded people networks"),
    );
    let mut wall = Vec::new();
    for i in 0..FRAMES + 10 {
        let f = &frames[i % frames.len()];
        let t0 = Instant::now();
        let sight = p.see(f);
        let t1 = Instant::now();
        black_box(&sight);
        if i >= 10 {
            wall.push((t1 - t0).as_secs_f64() * 1e3);
        }
    }
    let (p50, p99, max) = quantiles(wall);
    println!(
        "perception frame, default scene, 1 thread, {FRAMES} frames: p50 {p50:.2} ms, p99 {p99:.2} ms, max {max:.2} ms"
    );
}

fn bench(c: &mut Criterion) {
    let frames = frames();
    let mut p = Pipeline::new(
        Models::embedded().expect("the embedded models"),
        PeopleModels::embedded().expect("the embedded people networks"),
    );
    let mut i = 0;
    c.bench_function("perception_frame", |b| {
        b.iter(|| {
            i += 1;
            black_box(p.see(&frames[i % frames.len()]).ok())
        })
    });
}

criterion_group!(benches, bench);

fn main() {
    timing_loop(&frames());
    benches();
    Criterion::default().configure_from_args().final_summary();
}
