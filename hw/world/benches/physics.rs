//! One physics step of the Bioloid with all 18 motors active (standing, torque on), at the
//! default 400 Hz step and at 200 Hz.
//!
//! `cargo bench -p bica-world --bench physics`

use bica_hw::dynamixel::drive::{JointSense, MotorCommand};
use bica_hw::dynamixel::virtual_servo::STANDING;
use bica_world::body::{Body, BodyConfig, RobotDescription};
use criterion::{Criterion, criterion_group, criterion_main};
use std::hint::black_box;

fn commands() -> [MotorCommand; 18] {
    STANDING.map(|p| MotorCommand::factory_hold(f64::from(p)))
}

fn step(c: &mut Criterion) {
    let desc = RobotDescription::embedded().expect("embedded description");
    for hz in [400.0f32, 200.0] {
        let mut body = Body::new(
            &desc,
            &BodyConfig {
                dt_s: 1.0 / hz,
                ..BodyConfig::default()
            },
        )
        .expect("body");
        let mut cmds = commands();
        let mut senses = [JointSense::default(); 18];
        // settle first: the robot standing on its feet, contacts made
        for _ in 0..hz as usize {
            body.step(&cmds, &mut senses);
        }
        let mut i = 0u64;
        c.bench_function(&format!("body_step_18_motors_{hz:.0}hz"), |b| {
            b.iter(|| {
                // the arms sway slowly so the motors keep working
                i += 1;
                let sway = ((i % 400) as f64 / 400.0 * std::f64::consts::TAU).sin() * 20.0;
                cmds[0].goal = f64::from(STANDING[0]) + sway;
                cmds[1].goal = f64::from(STANDING[1]) - sway;
                body.step(black_box(&cmds), &mut senses);
                black_box(&senses);
            })
        });
    }
}

criterion_group!(benches, step);
criterion_main!(benches);
