//! A whole camera frame of the embedded scene (issue 13, point 6): the people moved on, the
//! colour, depth and label images rendered, the skeletons tracked, the microphones filled and
//! the truth written, as the world daemon's camera thread makes it, with one and two rayon
//! threads. The physics steps between frames (the standing robot, 30 Hz) are not timed; the
//! copy into shared memory is not included (the frame is an ordinary heap buffer here).
//!
//! A plain loop of 600 frames back to back per thread count prints p50/p99 of the wall-clock
//! time and of the pool's on-CPU time with one thread; a second loop of 300 frames paced as the
//! daemon paces them (one every 33.3 ms, the pool idle in between) prints the same; then
//! criterion measures the back-to-back frame. The pool is the daemon's: thread i on CPU i.
//! `cargo bench -p bica-world --bench frame`

use std::hint::black_box;
use std::time::Instant;

use bica_shm_types::kinect::FRAME_PERIOD_NS;
use bica_shm_types::{KinectFrame, WorldTruth};
use bica_world::render::pool::pinned_pool;
use bica_world::scene::Scene;
use bica_world::world::{CameraSide, PhysicsSide, start_positions};
use criterion::{Criterion, criterion_group};

const FRAMES: usize = 600;
const PACED_FRAMES: usize = 300;
const WARM_UP: usize = 10;

/// The embedded scene's two sides, the robot standing and held.
struct Bench {
    physics: PhysicsSide,
    camera: CameraSide,
    frame: Box<KinectFrame>,
    truth: Box<WorldTruth>,
    index: u64,
}

impl Bench {
    fn new() -> Self {
        let scene = Scene::embedded();
        let mut physics = PhysicsSide::new(&scene).expect("the embedded scene's body");
        physics.hold(&start_positions(&scene.robot.start_pose));
        Self {
            physics,
            camera: CameraSide::new(scene).expect("the embedded scene"),
            frame: bytemuck::zeroed_box(),
            truth: bytemuck::zeroed_box(),
            index: 0,
        }
    }

    /// Steps the physics to the next frame's time (not timed); returns the frame's time.
    fn advance(&mut self) -> f64 {
        let t = self.index as f64 * FRAME_PERIOD_NS as f64 / 1e9;
        while self.physics.body().sim_time_s() < t {
            self.physics.step();
        }
        self.index += 1;
        t
    }

    /// The frame at `t_s`, on the pool's threads.
    fn capture(&mut self, pool: &rayon::ThreadPool, t_s: f64) {
        let view = self.physics.view();
        let (camera, frame, truth) = (&mut self.camera, &mut *self.frame, &mut *self.truth);
        pool.install(|| camera.capture(t_s, 0, &view, None, frame, truth));
    }
}

/// The world daemon's pool: thread i on the i-th CPU.
fn pool(threads: usize) -> rayon::ThreadPool {
    pinned_pool(threads, "bench-render").expect("a pinned rayon pool")
}

fn quantiles(mut v: Vec<f64>) -> (f64, f64, f64) {
    v.sort_by(f64::total_cmp);
    let q = |p: f64| v[((v.len() - 1) as f64 * p).round() as usize];
    (q(0.5), q(0.99), v[v.len() - 1])
}

fn timing_loop(threads: usize, paced: bool) {
    let mut b = Bench::new();
    let pool = pool(threads);
    let frames = if paced { PACED_FRAMES } else { FRAMES };
    let (mut wall, mut cpu) = (Vec::with_capacity(frames), Vec::with_capacity(frames));
    let mut next = Instant::now();
    for i in 0..frames + WARM_UP {
        let t = b.advance();
        if paced {
            next += std::time::Duration::from_nanos(FRAME_PERIOD_NS);
            std::thread::sleep(next.saturating_duration_since(Instant::now()));
        }
        let start = Instant::now();
        let before = pool.install(thread_cpu_ns);
        b.capture(&pool, t);
        let after = pool.install(thread_cpu_ns);
        let elapsed = start.elapsed().as_secs_f64() * 1e3;
        if i >= WARM_UP {
            wall.push(elapsed);
            if let (1, Some(a), Some(b)) = (threads, after, before) {
                cpu.push((a - b) as f64 * 1e-6);
            }
        }
    }
    let (p50, p99, max) = quantiles(wall);
    let how = if paced {
        "paced at 30 Hz"
    } else {
        "back to back"
    };
    println!(
        "camera frame, embedded scene, {threads} thread(s), {frames} frames {how}: p50 {p50:.2} ms, p99 {p99:.2} ms, max {max:.2} ms"
    );
    if !cpu.is_empty() {
        // with one thread all the work is on the pool's one thread: its time on a CPU, which
        // a busy machine does not inflate the way it does the wall clock
        let (p50, p99, _) = quantiles(cpu);
        println!("  on-CPU time of the pool's thread: p50 {p50:.2} ms, p99 {p99:.2} ms");
    }
}

/// This thread's time on a CPU so far (ns), from /proc (the first field of schedstat).
fn thread_cpu_ns() -> Option<u64> {
    let s = std::fs::read_to_string("/proc/thread-self/schedstat").ok()?;
    s.split_whitespace().next()?.parse().ok()
}

fn bench(c: &mut Criterion) {
    for threads in [1, 2] {
        let mut b = Bench::new();
        let pool = pool(threads);
        c.bench_function(&format!("camera_frame_{threads}_threads"), |bencher| {
            // only the capture is timed, not the physics steps before it
            bencher.iter_custom(|iters| {
                let mut total = std::time::Duration::ZERO;
                for _ in 0..iters {
                    let t = b.advance();
                    let start = Instant::now();
                    b.capture(&pool, black_box(t));
                    total += start.elapsed();
                }
                total
            })
        });
    }
}

criterion_group!(benches, bench);

fn main() {
    for paced in [false, true] {
        timing_loop(1, paced);
        timing_loop(2, paced);
    }
    benches();
    Criterion::default().configure_from_args().final_summary();
}
