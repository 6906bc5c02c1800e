//! The world's camera frame allocates nothing once it runs. Its physics step may allocate
//! (rapier3d does, when joint motors change and when it meets a contact: docs/world.md), which
//! is why the world's loop runs SCHED_OTHER and the configuration refuses it SCHED_FIFO.

use bica_shm_types::task::{Asker, Game, Gesture};
use bica_shm_types::{KinectFrame, TaskRequest, WorldTruth};
use bica_world::scene::Scene;
use bica_world::world::{CameraSide, PhysicsSide, start_positions};

#[test]
fn the_camera_frame_allocates_nothing_after_the_start() {
    let capture = measure();
    assert_eq!(capture, 0, "camera frames allocated {capture} times in 3 s");
}

/// Allocations in 3 s of camera frames, with the physics stepping between them (uncounted),
/// after 2 s of warming up.
fn measure() -> u64 {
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
        let mut capture = 0;
        for k in 0..frames {
            for _ in 0..13 {
                physics.step();
            }
            let view = physics.view();
            let t = k as f64 / 30.0;
            capture += pool.install(|| {
                bica_alloc_count::allocations(|| {
                    camera.capture(t, 0, &view, Some(&ask), &mut frame, &mut truth)
                })
            });
        }
        capture
    };
    // warm up: the first frames size the renderer's buffers
    run(60, &mut physics, &mut camera);
    run(90, &mut physics, &mut camera)
}
