//! Perception's offline work, beside the daemon (`bica-perception`), on the daemon's own stages:
//! what its networks are trained on and how they are judged. Nothing here runs on the robot, so
//! the daemon links none of it (nor the simulated world, nor smartcore).
//!
//! - [`dataset`]: labelled objects from the simulated world, for the temporal lobe's models.
//! - [`play`]: the world's child in scripted games, for the gesture, face and answer stages.
//! - [`people_training`]: frames of the world's child labelled by the world's truth, and the
//!   gesture and face networks trained on them.
//! - [`scoring`]: a play's answers and frames against the truth.
//! - [`evaluate`]: the MLP against other classifiers (thesis Table 3.1), the pointing
//!   regressions (Table 3.2), the person's gestures, answers and face.

#![forbid(unsafe_code)]
#![warn(missing_docs)]

pub mod dataset;
pub mod evaluate;
pub mod people_training;
pub mod play;
pub mod scoring;
