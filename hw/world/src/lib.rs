//! The simulated world bica runs in where there is no robot: the Bioloid's body in rapier3d
//! behind virtual AX-12A servos, a table with coloured blocks, a child (and a teacher) driven by
//! a behaviour model, and the Kinect on the robot's head that sees and hears them.
//!
//! - [`geometry`]: primitives, labels and lighting, the common language of the parts below.
//! - [`body`]: the robot's description and its rigid-body physics, driven as AX-12As drive it.
//! - [`scene`]: the scene file (room, table, blocks, lighting, people, seeds).
//! - [`people`]: the child and the teacher: bodies of the Kinect's 20 joints, gestures, behaviour.
//! - [`render`]: the Kinect's colour and depth images by rasterisation.
//! - [`audio`]: the words people say, on the Kinect's four microphones.
//! - [`world`]: the parts put together: a physics side and a camera side, one thread or two.

#![forbid(unsafe_code)]

pub mod audio;
pub mod body;
pub mod geometry;
pub mod people;
pub mod render;
pub mod scene;
pub mod world;
