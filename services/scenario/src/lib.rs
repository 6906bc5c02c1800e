//! The scenario manager (thesis 4.3-4.4, Appendix A), being built under issue 15: a session of
//! turn-taking games, each trial asked, waited for and scored, the limbic system's reaction
//! taken, and the next trial chosen.
//!
//! - [`plan`]: the session plan (who plays, who asks, the games with their trials, time-outs
//!   and the robot's role), TOML with an embedded default.
//! - [`trial`]: a trial's score from perception's answer to its request.
//! - [`session`]: the session's course, game by game and trial by trial.

#![forbid(unsafe_code)]
#![warn(missing_docs)]

pub mod plan;
pub mod session;
pub mod trial;
