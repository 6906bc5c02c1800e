//! The robot's hardware behind interfaces the daemons use, each with a simulated stand-in so the
//! system runs where the hardware is absent (CI, a developer's laptop).
//!
//! - [`camera`]: the Kinect v1's optics, skeleton space and raw-disparity encoding.
//! - [`kinect`]: the Kinect v1 on the robot's head (RGB-D, skeletons, audio, tilt).
//! - [`dynamixel`]: the AX-12A servos' bus.
//! - [`bioloid`]: the humanoid's 18 joints and their limits, from its robot description.
//! - [`pointing`]: the arm's kinematics and the regression it points at a target with.

#![forbid(unsafe_code)]

pub mod bioloid;
pub mod camera;
pub mod dynamixel;
pub mod kinect;
pub mod pointing;
pub mod units;
