//! What the motor daemon's loop does with motions never allocates: starting a gesture's page,
//! playing it, clamping its goals (a counting global allocator). Being an integration test,
//! this also has `cargo test` build the `bica-motor` binary that the system tests start.

use std::sync::Arc;

use bica_alloc_count::allocations;
use bica_hw::bioloid::Bioloid;
use bica_motor::gestures::{self, Gesture};
use bica_motor::motion::Player;
use bica_motor::mtn::SLOTS;

#[test]
fn starting_playing_and_clamping_gestures_do_not_allocate() {
    let library = Arc::new(gestures::library());
    let robot = Bioloid::embedded();
    let mut ticks = 0;
    let n = allocations(|| {
        for g in Gesture::ALL {
            let mut p = Player::new(&library, g as usize + 1, [512.0; SLOTS]).unwrap();
            loop {
                let f = p.advance(0.01);
                for id in 1..=18u8 {
                    let goal = f.positions[usize::from(id)].round() as u16;
                    std::hint::black_box(robot.clamp(id, goal));
                }
                ticks += 1;
                if f.done {
                    break;
                }
            }
        }
    });
    assert_eq!(n, 0, "allocations in {ticks} ticks of the 13 gestures");
    assert!(ticks > 13 * 50, "{ticks} ticks");
}

#[test]
fn playing_and_stopping_a_walk_of_the_official_file_does_not_allocate() {
    let path = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../../hw/robot/bio_prm_humanoidtypea_en.mtn"
    );
    let file = Arc::new(bica_motor::mtn::MotionFile::read(std::path::Path::new(path)).unwrap());
    let walk = file.select("F_M_L").unwrap().number;
    let mut ticks = 0;
    let n = allocations(|| {
        let mut p = Player::new(&file, walk, [512.0; SLOTS]).unwrap();
        for _ in 0..500 {
            std::hint::black_box(p.advance(0.01));
        }
        p.stop();
        while !p.advance(0.01).done {
            ticks += 1;
        }
    });
    assert_eq!(n, 0, "allocations in a walk and its stop");
    assert!(ticks > 10, "{ticks} ticks to stop");
}

#[test]
fn the_control_loops_tick_does_not_allocate() {
    use bica_motor::control::{self, Control, GestureInput, Inputs, PointInput, Settings};
    use bica_motor::servo_bus::Seen;
    use bica_shm_types::task::{Gesture, Requester};
    let lib = Arc::new(control::library(None).unwrap().0);
    let settings = Settings {
        period_ns: 10_000_000,
        hold_after_ms: 5000,
        limp_after_ms: 0,
        cool_torque: 512,
    };
    let mut c = Control::new(Bioloid::embedded(), lib, settings, 0).unwrap();
    let mut seen = Seen::default();
    let mut commands = 0;
    let n = allocations(|| {
        for k in 0..600u64 {
            // the servos answer one by one, a gesture is chosen every 2 s, a pointing request
            // made every 1.5 s (left, right, out of reach by turns), and a demonstration asked
            // every 2.5 s (arms up, then a gesture the robot cannot show)
            if k < 18 {
                seen.responded[k as usize] = 1;
                seen.position[k as usize] = 300 + 10 * k as u16;
            }
            let out = c.tick(Inputs {
                now_ns: k * 10_000_000,
                seen: Some(seen),
                heartbeat: true,
                action: Some((k / 200, (k / 200) as u32 % 7)),
                point: Some(PointInput {
                    number: k / 150 + 1,
                    target_m: [[1.0, 0.1, -0.17], [1.0, -0.1, -0.17], [-1.0, 0.0, 0.0]]
                        [(k / 150) as usize % 3],
                    hold_ms: 300,
                    requester: Requester::Scenario.id(),
                }),
                gesture: Some(GestureInput {
                    number: (k / 250 + 1) as u32,
                    gesture: [Gesture::ArmsUp, Gesture::Idle][(k / 250) as usize % 2].id(),
                    requester: Requester::Scenario.id(),
                }),
            });
            commands += usize::from(out.command.is_some());
        }
    });
    assert_eq!(n, 0, "allocations in 600 ticks");
    assert!(commands > 500);
}
