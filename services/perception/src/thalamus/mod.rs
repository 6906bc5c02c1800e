//! The thalamus (thesis 3.3.1): the Kinect's raw streams turned into the features the sensory
//! cortex works on. Nothing here decides anything; it changes representations.
//!
//! - [`hsv`]: the colour image as a colour map of hue, saturation and value.
//! - [`depth`]: raw 11-bit disparity to metres, and pixels to skeleton-space points.
//! - [`skeleton`]: the tracked person's joints projected onto the image, the joint angles of
//!   shoulders, elbows, hips and knees.
//! - [`body`]: the robot's servo positions as joint angles.
//!
//! The audio goes to the speech stage of a later issue unchanged: the frame's samples are its
//! input, and nothing here reads them yet.

pub mod body;
pub mod depth;
pub mod hsv;
pub mod skeleton;
