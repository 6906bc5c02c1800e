//! What the world is drawn from: solid primitives with a pose, a colour and a label, and the
//! room's lighting. The physics, the scene and the people produce primitives; the renderer draws
//! them; the label says whose each pixel is (for the truth frame and the tests).
//!
//! World frame: metres, right-handed, z up, the floor at z = 0; the robot stands near the origin
//! facing +x, toward the table and the child.

use glam::{Affine3A, Vec3};

/// A solid's shape in its own frame, centred on its origin.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Shape {
    /// A box with these half extents.
    Cuboid {
        /// Half extents along x, y, z.
        half: Vec3,
    },
    /// A cylinder along its z axis.
    Cylinder {
        /// Radius.
        radius: f32,
        /// Half its length along z.
        half_height: f32,
    },
    /// A capsule along its z axis (a cylinder with hemispherical ends beyond `half_height`).
    Capsule {
        /// Radius.
        radius: f32,
        /// Half the length of its cylindrical part along z.
        half_height: f32,
    },
    /// A triangular prism: an isosceles triangle in the x-z plane (base along x at
    /// z = -half.z, apex at z = +half.z), extruded along y over +-half.y.
    Prism {
        /// Half extents of its bounding box.
        half: Vec3,
    },
    /// A sphere.
    Sphere {
        /// Radius.
        radius: f32,
    },
    /// An ellipsoid with these semi-axes along x, y, z.
    Ellipsoid {
        /// Semi-axes.
        radii: Vec3,
    },
}

/// Who a pixel belongs to. Packed into a `u32` for label images: kind in the top byte, the
/// index (object, link or person) in the next, the part in the low 16 bits.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Label {
    /// Nothing drawn there.
    Background,
    /// Walls, floor, furniture other than the table.
    Room,
    /// The table.
    Table,
    /// A block on the table: its index in the scene's objects.
    Object(u8),
    /// One of the robot's links (its index in the robot description).
    Robot(u8),
    /// A person (0 the child, 1 the teacher) and a body part ([`BodyPart`] as u16).
    Person(u8, u16),
}

/// Parts of a person's body, for labels.
#[repr(u16)]
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
#[allow(missing_docs)]
pub enum BodyPart {
    Head = 0,
    /// The front of the head: what "the face is visible" means.
    Face,
    Neck,
    Torso,
    Pelvis,
    UpperArmLeft,
    ForearmLeft,
    HandLeft,
    UpperArmRight,
    ForearmRight,
    HandRight,
    ThighLeft,
    ShinLeft,
    FootLeft,
    ThighRight,
    ShinRight,
    FootRight,
    Hair,
    Clothes,
}

impl Label {
    /// The label packed into a label image's pixel.
    pub fn pack(self) -> u32 {
        match self {
            Label::Background => 0,
            Label::Room => 1 << 24,
            Label::Table => 2 << 24,
            Label::Object(i) => (3 << 24) | (u32::from(i) << 16),
            Label::Robot(i) => (4 << 24) | (u32::from(i) << 16),
            Label::Person(i, part) => (5 << 24) | (u32::from(i) << 16) | u32::from(part),
        }
    }

    /// The label a pixel holds; an unknown kind reads as the background.
    pub fn unpack(v: u32) -> Label {
        let (kind, index, part) = ((v >> 24) as u8, (v >> 16) as u8, v as u16);
        match kind {
            1 => Label::Room,
            2 => Label::Table,
            3 => Label::Object(index),
            4 => Label::Robot(index),
            5 => Label::Person(index, part),
            _ => Label::Background,
        }
    }
}

/// One solid to draw.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Primitive {
    /// Its shape.
    pub shape: Shape,
    /// Where it is: world from the shape's own frame (rotation and translation only).
    pub pose: Affine3A,
    /// Its diffuse colour, linear RGB 0..1 under white light.
    pub colour: Vec3,
    /// Whose it is.
    pub label: Label,
}

/// The room's light: an ambient part and one directional light.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Lighting {
    /// Ambient level, 0..1 of full white.
    pub ambient: f32,
    /// Directional light's level, 0..1.
    pub intensity: f32,
    /// Unit vector from the scene toward the light, world frame.
    pub direction: Vec3,
    /// The light's colour temperature, kelvin (about 2700 warm lamps, 6500 daylight).
    pub colour_temperature_k: f32,
}

impl Default for Lighting {
    fn default() -> Self {
        Self {
            ambient: 0.35,
            intensity: 0.75,
            direction: Vec3::new(-0.3, 0.2, 0.93).normalize(),
            colour_temperature_k: 4500.0,
        }
    }
}
