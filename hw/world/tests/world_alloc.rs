//! The world's per-period work allocates nothing once it runs: the physics side's step and
//! view (what the daemon's real-time loop does), and the camera side's frame.

use bica_shm_types::task::{Asker, Game, Gesture};
use bica_shm_types::{KinectFrame, TaskRequest, WorldTruth};
use bica_world::scene::Scene;
use bica_world::world::{CameraSide, PhysicsSide, start_positions};

#[global_allocator]
static ALLOC: bica_alloc_count::Counting = bica_alloc_count::Counting;

/// Ignored: rapier3d 0.36 allocates about 17 times per step (inside `PhysicsPipeline::step`;
/// bica's own code around it does not), so the world's physics loop runs SCHED_OTHER by default
/// (`rt-config/default.toml`) until it does not. Run with `-- --ignored` to see the count.
#[test]
#[ignore]
fn the_physics_step_allocates_nothing_after_the_start() {
    let (step, _) = measure();
    assert_eq!(step, 0, "physics steps allocated {step} times in 3 s");
}

#[test]
fn the_camera_frame_allocates_nothing_after_the_start() {
    let (_, capture) = measure();
    assert_eq!(capture, 0, "camera frames allocated {capture} times in 3 s");
}

/// Allocations in 3 s of physics steps and of camera frames, after 2 s of warming up.
fn measure() -> (u64, u64) {
    let scene = Scene::embedded();
    let mut physics = PhysicsSide::new(&scene).unwrap();
    physics.hold(&start_positions(&scene.robot.start_pose));
    let mut camera = CameraSide::new(scene).unwrap();
    let mut frame: Box<KinectFrame> = bytemuck::zeroed_box();
    let mut truth: Box<WorldTruth> = bytemuck::zeroed_box();
    let mut ask = TaskRequest::none();
    ask.request = 1;
    ask.game = Game::JustImitate.id();
    ask.gesture = Gesture::Clapping.id();
    ask.asker = Asker::Robot.id();
    ask.timeout_ms = 10_000;
    // the renderer's work on the counted thread
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(1)
        .build()
        .unwrap();
    let mut run = |frames: u64, physics: &mut PhysicsSide, camera: &mut CameraSide| {
        let (mut step, mut capture) = (0, 0);
        for k in 0..frames {
            step += bica_alloc_count::allocations(|| {
                for _ in 0..13 {
                    physics.step();
                }
            });
            let view = physics.view();
            let t = k as f64 / 30.0;
            capture += pool.install(|| {
                bica_alloc_count::allocations(|| {
                    camera.capture(t, 0, &view, Some(&ask), &mut frame, &mut truth)
                })
            });
        }
        (step, capture)
    };
    // warm up: the first frames size the buffers (rapier's, the renderer's)
    run(60, &mut physics, &mut camera);
    run(90, &mut physics, &mut camera)
}
