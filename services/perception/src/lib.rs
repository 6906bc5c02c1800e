//! Perception: what the robot makes of its Kinect's frames (thesis chapter 3 and 4.2.1).
//!
//! The stages follow the thesis's data flow, each a module of plain functions and small state
//! that the daemon runs once per 33 ms frame, into buffers sized at start:
//! - [`thalamus`] (3.3.1): the colour map in HSV, depth as metres and 3-D points registered to
//!   the colour image, the skeleton projected onto the image with its joint angles, the robot's
//!   own joint angles from its servos.
//! - [`visual_cortex`] (3.3.2.1): the table top found from depth, the colour map thresholded
//!   inside it, blobs, and the objects with their colour, shape and location features.
//! - [`temporal`] (3.3.2.3): the colour and shape classifiers.
//! - [`parietal`] (3.3.2.2): where the human points: the pointing arm's ray, the place it meets
//!   the table, the object standing there.
//! - [`robot_pointing`] (3.3.2.2): the regression from an object's location to the robot's
//!   pointing posture, trained on the robot's own kinematics (the motor daemon points with it).
//! - [`attention`] (3.3.3): the pointing error (eq 3.3) and the windowed performance (eq 3.4).
//! - [`gestures`] (4.2.1, 4.3.2): the person's gesture, their face's presence, their answers to
//!   the games' requests.
//! - [`pipeline`]: one frame through all of the above, allocation-free; the colour stages work
//!   in the table's [`region`] of the image only.
//! - [`percept`]: a frame's sight and the partner's answers as the `PerceptFrame`.
//! - [`daemon`]: the `bica-perception` daemon's task around all of it.
//!
//! The datasets, training and evaluation are offline work, in `bica-perception-lab`
//! (`tools/perception-lab/`): the daemon links neither the simulated world nor smartcore.

#![forbid(unsafe_code)]
#![warn(missing_docs)]

pub mod attention;
pub mod daemon;
pub mod gestures;
pub mod parietal;
pub mod percept;
pub mod pipeline;
pub mod region;
pub mod robot_pointing;
pub mod temporal;
pub mod thalamus;
pub mod visual_cortex;
