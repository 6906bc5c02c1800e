//! A fixed scene for the renderer's benchmark and tests, close to what the robot sees in the
//! game (thesis 3.4.1): a room (floor and three walls), a small table with eight blocks, the
//! robot's own arms reaching forward in the lower part of the view (25 primitives for its body,
//! most below the view as they are from its head), and a child of 20 capsules and ellipsoids
//! standing beyond the table. 62 primitives. It is not the scene file's scene (see `scene`).

use crate::geometry::{BodyPart, Label, Lighting, Primitive, Shape};
use glam::{Affine3A, Quat, Vec3};

/// A scene and the camera that looks at it.
#[derive(Debug, Clone)]
pub struct DemoScene {
    /// What to draw.
    pub prims: Vec<Primitive>,
    /// The robot's head camera: world from skeleton space.
    pub camera: Affine3A,
    /// The room's light.
    pub lighting: Lighting,
}

/// Where the demo scene's camera is (world frame): the robot's head.
pub const EYE: Vec3 = Vec3::new(0.03, 0.0, 0.38);

fn prim(shape: Shape, at: Vec3, colour: Vec3, label: Label) -> Primitive {
    Primitive {
        shape,
        pose: Affine3A::from_translation(at),
        colour,
        label,
    }
}

fn turned(shape: Shape, at: Vec3, yaw: f32, colour: Vec3, label: Label) -> Primitive {
    Primitive {
        shape,
        pose: Affine3A::from_rotation_translation(Quat::from_rotation_z(yaw), at),
        colour,
        label,
    }
}

/// A capsule of radius `r` from `a` to `b`.
pub fn capsule_between(a: Vec3, b: Vec3, r: f32, colour: Vec3, label: Label) -> Primitive {
    let d = b - a;
    let rot = Quat::from_rotation_arc(Vec3::Z, d.normalize_or(Vec3::Z));
    Primitive {
        shape: Shape::Capsule {
            radius: r,
            half_height: d.length() / 2.0,
        },
        pose: Affine3A::from_rotation_translation(rot, (a + b) / 2.0),
        colour,
        label,
    }
}

/// The benchmark's scene: 62 primitives seen from the robot's head.
pub fn bench_scene() -> DemoScene {
    let mut p = Vec::with_capacity(64);
    let (floor, wall) = (Vec3::new(0.42, 0.30, 0.20), Vec3::new(0.78, 0.74, 0.66));
    let cuboid = |x: f32, y: f32, z: f32| Shape::Cuboid {
        half: Vec3::new(x, y, z),
    };
    // the room: 5 x 4.4 m, the back wall 3.3 m ahead
    p.push(prim(
        cuboid(2.5, 2.2, 0.02),
        Vec3::new(1.0, 0.0, -0.02),
        floor,
        Label::Room,
    ));
    p.push(prim(
        cuboid(0.05, 2.2, 1.3),
        Vec3::new(3.3, 0.0, 1.3),
        wall,
        Label::Room,
    ));
    for y in [2.2, -2.2] {
        p.push(prim(
            cuboid(2.5, 0.05, 1.3),
            Vec3::new(1.0, y, 1.3),
            wall * 0.95,
            Label::Room,
        ));
    }
    // the table: top 0.28 m high, 0.6 x 0.9 m
    let table = Vec3::new(0.86, 0.84, 0.78);
    p.push(prim(
        cuboid(0.3, 0.45, 0.02),
        Vec3::new(0.75, 0.0, 0.26),
        table,
        Label::Table,
    ));
    for (x, y) in [(0.5, 0.4), (1.0, 0.4), (0.5, -0.4), (1.0, -0.4)] {
        p.push(prim(
            Shape::Cylinder {
                radius: 0.02,
                half_height: 0.12,
            },
            Vec3::new(x, y, 0.12),
            table * 0.8,
            Label::Table,
        ));
    }
    // eight blocks on the table
    let (red, green, blue, yellow) = (
        Vec3::new(0.8, 0.05, 0.05),
        Vec3::new(0.05, 0.6, 0.1),
        Vec3::new(0.05, 0.15, 0.8),
        Vec3::new(0.85, 0.75, 0.05),
    );
    let top = 0.28;
    let blocks = [
        (
            cuboid(0.02, 0.02, 0.02),
            Vec3::new(0.6, 0.16, top + 0.02),
            0.3,
            red,
        ),
        (
            cuboid(0.04, 0.02, 0.02),
            Vec3::new(0.7, -0.12, top + 0.02),
            -0.4,
            green,
        ),
        (
            Shape::Cylinder {
                radius: 0.02,
                half_height: 0.02,
            },
            Vec3::new(0.8, 0.04, top + 0.02),
            0.0,
            blue,
        ),
        (
            Shape::Prism {
                half: Vec3::new(0.025, 0.02, 0.02),
            },
            Vec3::new(0.72, 0.26, top + 0.02),
            0.5,
            yellow,
        ),
        (
            cuboid(0.02, 0.02, 0.02),
            Vec3::new(0.9, -0.25, top + 0.02),
            0.8,
            blue,
        ),
        (
            cuboid(0.04, 0.02, 0.02),
            Vec3::new(0.95, 0.2, top + 0.02),
            1.2,
            red,
        ),
        (
            Shape::Cylinder {
                radius: 0.02,
                half_height: 0.02,
            },
            Vec3::new(0.62, -0.3, top + 0.02),
            0.0,
            yellow,
        ),
        (
            Shape::Prism {
                half: Vec3::new(0.025, 0.02, 0.02),
            },
            Vec3::new(0.85, -0.05, top + 0.02),
            -0.9,
            green,
        ),
    ];
    for (i, (shape, at, yaw, colour)) in blocks.into_iter().enumerate() {
        p.push(turned(shape, at, yaw, colour, Label::Object(i as u8)));
    }
    robot(&mut p);
    child(&mut p, Vec3::new(1.55, 0.0, 0.0));
    let camera = super::camera_looking_at(EYE, EYE + Vec3::X).unwrap_or(Affine3A::IDENTITY);
    DemoScene {
        prims: p,
        camera,
        lighting: Lighting::default(),
    }
}

/// The robot's body (25 primitives): arms reaching toward the table, the rest below the view.
fn robot(p: &mut Vec<Primitive>) {
    let (grey, dark) = (Vec3::new(0.55, 0.55, 0.58), Vec3::new(0.08, 0.08, 0.1));
    let start = p.len();
    let part = |p: &mut Vec<Primitive>, shape: Shape, at: Vec3, colour: Vec3| {
        p.push(prim(shape, at, colour, Label::Robot(0)));
    };
    let cuboid = |x: f32, y: f32, z: f32| Shape::Cuboid {
        half: Vec3::new(x, y, z),
    };
    part(
        p,
        cuboid(0.04, 0.06, 0.05),
        Vec3::new(-0.01, 0.0, 0.27),
        grey,
    );
    part(
        p,
        cuboid(0.03, 0.05, 0.02),
        Vec3::new(-0.01, 0.0, 0.19),
        dark,
    );
    for side in [1.0f32, -1.0] {
        let y = 0.085 * side;
        part(p, cuboid(0.02, 0.02, 0.02), Vec3::new(0.0, y, 0.31), dark);
        // upper arm, elbow servo, forearm, gripper: reaching forward and a little down
        let (shoulder, elbow, wrist) = (
            Vec3::new(0.01, y, 0.31),
            Vec3::new(0.12, y, 0.30),
            Vec3::new(0.22, 0.07 * side, 0.29),
        );
        p.push(capsule_between(
            shoulder,
            elbow,
            0.016,
            grey,
            Label::Robot(0),
        ));
        part(p, cuboid(0.018, 0.018, 0.018), elbow, dark);
        p.push(capsule_between(elbow, wrist, 0.014, grey, Label::Robot(0)));
        part(p, cuboid(0.02, 0.012, 0.015), wrist + Vec3::X * 0.02, dark);
        // hip, thigh, knee, shin, ankle, foot
        let hy = 0.035 * side;
        part(p, cuboid(0.02, 0.02, 0.02), Vec3::new(0.0, hy, 0.16), dark);
        p.push(capsule_between(
            Vec3::new(0.0, hy, 0.15),
            Vec3::new(0.0, hy, 0.09),
            0.018,
            grey,
            Label::Robot(0),
        ));
        part(
            p,
            cuboid(0.018, 0.02, 0.018),
            Vec3::new(0.0, hy, 0.085),
            dark,
        );
        p.push(capsule_between(
            Vec3::new(0.0, hy, 0.08),
            Vec3::new(0.0, hy, 0.03),
            0.016,
            grey,
            Label::Robot(0),
        ));
        part(
            p,
            cuboid(0.05, 0.03, 0.006),
            Vec3::new(0.01, hy, 0.006),
            grey,
        );
    }
    part(
        p,
        cuboid(0.012, 0.03, 0.012),
        Vec3::new(0.0, 0.0, 0.34),
        dark,
    );
    part(
        p,
        cuboid(0.01, 0.04, 0.03),
        Vec3::new(0.035, 0.0, 0.26),
        dark,
    );
    part(
        p,
        cuboid(0.015, 0.04, 0.03),
        Vec3::new(-0.06, 0.0, 0.26),
        dark,
    );
    // each link its own index, in order
    for (k, prim) in p[start..].iter_mut().enumerate() {
        prim.label = Label::Robot(k as u8);
    }
}

/// A child about 1.05 m tall standing at `at`, facing the robot (-x): 20 primitives.
fn child(p: &mut Vec<Primitive>, at: Vec3) {
    let skin = Vec3::new(0.85, 0.62, 0.5);
    let (shirt, trousers, hair) = (
        Vec3::new(0.15, 0.45, 0.75),
        Vec3::new(0.2, 0.2, 0.35),
        Vec3::new(0.25, 0.15, 0.08),
    );
    let person = |part: BodyPart| Label::Person(0, part as u16);
    let w = |x: f32, y: f32, z: f32| at + Vec3::new(x, y, z);
    let ellipsoid = |rx: f32, ry: f32, rz: f32| Shape::Ellipsoid {
        radii: Vec3::new(rx, ry, rz),
    };
    p.push(prim(
        ellipsoid(0.08, 0.075, 0.095),
        w(0.0, 0.0, 0.95),
        skin,
        person(BodyPart::Head),
    ));
    p.push(prim(
        ellipsoid(0.03, 0.06, 0.07),
        w(-0.06, 0.0, 0.93),
        skin,
        person(BodyPart::Face),
    ));
    p.push(prim(
        ellipsoid(0.085, 0.08, 0.07),
        w(0.015, 0.0, 0.99),
        hair,
        person(BodyPart::Hair),
    ));
    for y in [0.025, -0.025] {
        p.push(prim(
            Shape::Sphere { radius: 0.01 },
            w(-0.085, y, 0.96),
            Vec3::splat(0.05),
            person(BodyPart::Face),
        ));
    }
    p.push(capsule_between(
        w(0.0, 0.0, 0.82),
        w(0.0, 0.0, 0.87),
        0.03,
        skin,
        person(BodyPart::Neck),
    ));
    p.push(prim(
        ellipsoid(0.08, 0.13, 0.17),
        w(0.0, 0.0, 0.67),
        shirt,
        person(BodyPart::Torso),
    ));
    p.push(prim(
        ellipsoid(0.07, 0.11, 0.07),
        w(0.0, 0.0, 0.53),
        trousers,
        person(BodyPart::Pelvis),
    ));
    for (side, parts) in [
        (
            1.0f32,
            [
                BodyPart::UpperArmLeft,
                BodyPart::ForearmLeft,
                BodyPart::HandLeft,
            ],
        ),
        (
            -1.0,
            [
                BodyPart::UpperArmRight,
                BodyPart::ForearmRight,
                BodyPart::HandRight,
            ],
        ),
    ] {
        let (shoulder, elbow, wrist) = (
            w(0.0, 0.13 * side, 0.79),
            w(-0.02, 0.16 * side, 0.61),
            w(-0.06, 0.17 * side, 0.45),
        );
        p.push(capsule_between(
            shoulder,
            elbow,
            0.03,
            shirt,
            person(parts[0]),
        ));
        p.push(capsule_between(elbow, wrist, 0.025, skin, person(parts[1])));
        p.push(prim(
            ellipsoid(0.03, 0.02, 0.045),
            wrist - Vec3::Z * 0.05,
            skin,
            person(parts[2]),
        ));
    }
    for (side, parts) in [
        (
            1.0f32,
            [BodyPart::ThighLeft, BodyPart::ShinLeft, BodyPart::FootLeft],
        ),
        (
            -1.0,
            [
                BodyPart::ThighRight,
                BodyPart::ShinRight,
                BodyPart::FootRight,
            ],
        ),
    ] {
        let (hip, knee, ankle) = (
            w(0.0, 0.065 * side, 0.52),
            w(-0.01, 0.07 * side, 0.29),
            w(0.0, 0.07 * side, 0.06),
        );
        p.push(capsule_between(
            hip,
            knee,
            0.045,
            trousers,
            person(parts[0]),
        ));
        p.push(capsule_between(
            knee,
            ankle,
            0.035,
            trousers,
            person(parts[1]),
        ));
        p.push(prim(
            ellipsoid(0.08, 0.035, 0.03),
            ankle + Vec3::new(-0.04, 0.0, -0.03),
            Vec3::splat(0.9),
            person(parts[2]),
        ));
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_bench_scene_has_the_issues_mix() {
        let s = bench_scene();
        let count = |f: &dyn Fn(&Label) -> bool| s.prims.iter().filter(|p| f(&p.label)).count();
        assert_eq!(count(&|l| *l == Label::Room), 4);
        assert_eq!(count(&|l| matches!(l, Label::Object(_))), 8);
        assert_eq!(count(&|l| matches!(l, Label::Robot(_))), 25);
        assert_eq!(count(&|l| matches!(l, Label::Person(..))), 20);
        assert!((55..=65).contains(&s.prims.len()));
    }
}
