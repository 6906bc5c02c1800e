//! `bica study`: the thesis's study (4.3.3; Tables 4.2-4.5) played in simulated time, in one
//! process, by the same components the daemons run: the world's children, perception's
//! pipeline, the limbic system and the scenario's course, written into the interaction history
//! and reported as `bica report` does.
//!
//! The world's children answer with their group's figures from the thesis's tables, so that
//! the study's tables match the thesis's proves nothing by itself. What it shows is that the
//! chain measures what happened: the ability scores and response times that perception and the
//! scenario measured from the frames are compared, cell by cell, with what the children really
//! did, read off the world's truth frames ([`agreement`]).
//!
//! - [`cohort`]: the children, the two conditions, the plans.
//! - [`robot`]: the robot's timing (its body stands still in the study).
//! - [`truth`]: the children's answers from the truth frames.
//! - [`simulate`]: one session in simulated time.
//! - [`agreement`]: measured against true, with the sampling error.
//! - [`study`]: every session, on threads, into the history.

#![forbid(unsafe_code)]
#![warn(missing_docs)]

pub mod agreement;
pub mod cohort;
pub mod robot;
pub mod simulate;
pub mod study;
pub mod truth;
