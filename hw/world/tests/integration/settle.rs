//! The robot placed in the world drops a few millimetres onto its feet in its first tenth of a
//! second (its accelerometer reads 0 g, then nearly 2 g). `PhysicsSide::settle` lets it come to
//! rest before the daemon's servo bus and camera start, so that what the motor daemon reads
//! first and what the camera shows first is a robot at rest, however late a loaded machine
//! runs the loop.

use bica_world::scene::Scene;
use bica_world::world::{PhysicsSide, start_positions};

#[test]
fn a_settled_robot_is_at_rest_on_its_feet() {
    let scene = Scene::embedded();
    let fresh = |settle_s: f32| {
        let mut p = PhysicsSide::new(&scene).unwrap();
        p.hold_until_torque(&start_positions(&scene.robot.start_pose));
        p.settle(settle_s);
        p
    };
    // unsettled, the first steps are a fall and a landing
    let mut p = fresh(0.0);
    let mut seen = Vec::new();
    for _ in 0..40 {
        p.step();
        seen.push(p.view().accel.length());
    }
    assert!(
        seen.iter().any(|&a| !(9.3..10.3).contains(&a)),
        "no landing to settle: {seen:?}"
    );
    // settled, the next half second reads gravity and the torso stays where it is
    let mut p = fresh(0.5);
    let height = p.view().status.torso_height_m;
    for k in 0..200 {
        p.step();
        let v = p.view();
        let g = v.accel.length();
        assert!((9.6..10.0).contains(&g), "step {k}: {g} m/s^2");
        assert!(
            (v.status.torso_height_m - height).abs() < 2e-4,
            "step {k}: the torso moved from {height} to {} m",
            v.status.torso_height_m
        );
        assert!(!v.status.fallen);
    }
}
