//! The world's per-period work allocates nothing once it runs: the physics side's step and
//! view (what the daemon's real-time loop does), and the camera side's frame.

use bica_motor::motion::Player;
use bica_motor::mtn::MotionFile;
use bica_shm_types::task::{Asker, Game, Gesture};
use bica_shm_types::{KinectFrame, TaskRequest, WorldTruth};
use bica_world::scene::Scene;
use bica_world::world::{CameraSide, PhysicsSide, start_positions};
use std::sync::Arc;

#[global_allocator]
static ALLOC: bica_alloc_count::Counting = bica_alloc_count::Counting;

/// rapier3d and parry3d are the patched copies in `vendor/` (their published releases
/// allocate in every step that follows a motor change, and on every moving box contact).
#[test]
fn the_physics_step_allocates_nothing_after_the_start() {
    let (step, _) = measure();
    assert_eq!(step, 0, "physics steps allocated {step} times in 3 s");
}

/// Moving, the contacts change every step: feet and seat slide on the floor, hands touch it.
/// Once a first sit-down and stand-up have sized rapier's buffers, a second allocates nothing.
#[test]
fn sitting_down_and_standing_up_again_allocates_nothing() {
    let text = include_str!("../../robot/bio_prm_humanoidtypea_en.mtn");
    let file = Arc::new(MotionFile::parse("bio_prm_humanoidtypea_en.mtn", text).unwrap());
    let scene = Scene::embedded();
    let mut physics = PhysicsSide::new(&scene).unwrap();
    physics.hold(&start_positions(&scene.robot.start_pose));
    let cycle = |physics: &mut PhysicsSide| {
        let mut allocated = 0;
        for name in ["Sit down", "Stand up"] {
            let page = file.page_named(name).unwrap().number;
            let mut from = [512.0; bica_motor::mtn::SLOTS];
            for (k, c) in physics.commands_mut().iter().enumerate() {
                from[k + 1] = c.goal;
            }
            let mut player = Player::new(&file, page, from).unwrap();
            let dt = f64::from(physics.dt_s());
            // the page, then half a second holding its end
            let mut after = 0.0;
            while after < 0.5 {
                let f = player.advance(dt);
                for (k, c) in physics.commands_mut().iter_mut().enumerate() {
                    c.goal = f.positions[k + 1];
                }
                allocated += bica_alloc_count::allocations(|| physics.step());
                if f.done {
                    after += dt;
                }
            }
        }
        allocated
    };
    let first = cycle(&mut physics);
    eprintln!("the first sit-down and stand-up allocated {first} times");
    let again = cycle(&mut physics);
    let status = physics.body().status();
    assert!(!status.fallen && status.falls == 0, "{status:?}");
    assert_eq!(
        again, 0,
        "the second sit-down and stand-up allocated {again} times"
    );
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
