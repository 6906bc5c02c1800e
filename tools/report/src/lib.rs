//! The session report (issue 15, thesis 4.4), read from the interaction history: how each
//! group did in each game under each condition, and whether the differences are significant.
//!
//! - [`stats`]: the one-way ANOVA and the paired t-test (p values from statrs).
//! - [`tables`]: ability scores, response times and rehabilitation rates per condition, game
//!   and group, and the tests over the participants.
//! - [`markdown`]: the report a person reads.

#![forbid(unsafe_code)]
#![warn(missing_docs)]

pub mod markdown;
pub mod stats;
pub mod tables;
