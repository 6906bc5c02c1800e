//! The thalamus (thesis 3.3.1): the Kinect's raw streams turned into the features the sensory
//! cortex works on. Nothing here decides anything; it changes representations.
//!
//! - [`hsv`]: the colour image as a colour map of hue, saturation and value.
//! - [`depth`]: raw 11-bit disparity to metres, and pixels to skeleton-space points.
//! - [`skeleton`]: the tracked person's joints projected onto the image, the joint angles of
//!   shoulders, elbows, hips and knees.
//! - [`body`]: the robot's servo positions as joint angles.
//! - [`up_of`] and [`tracked_person`]: a frame's up from its accelerometer, its first tracked
//!   skeleton.
//!
//! The audio goes to the speech stage of a later issue unchanged: the frame's samples are its
//! input, and nothing here reads them yet.

pub mod body;
pub mod depth;
pub mod hsv;
pub mod skeleton;

use bica_shm_types::KinectFrame;
use bica_shm_types::kinect::{Skeleton, tracking};
use glam::Vec3;

/// The camera's up from a frame's accelerometer (the camera's own y when it reads nothing).
pub fn up_of(frame: &KinectFrame) -> Vec3 {
    Vec3::from_array(frame.accel)
        .try_normalize()
        .unwrap_or(Vec3::Y)
}

/// The first fully tracked skeleton of a frame (a count past the array reads as the array).
pub fn tracked_person(frame: &KinectFrame) -> Option<&Skeleton> {
    let n = (frame.skeleton_count as usize).min(frame.skeletons.len());
    frame.skeletons[..n]
        .iter()
        .find(|s| s.state == tracking::TRACKED)
}
