//! The scenario manager (thesis 4.3-4.4, Appendix A): a session of turn-taking games, each
//! trial demonstrated, asked, waited for and scored, the limbic system's reaction taken and
//! recorded, and the next trial chosen.
//!
//! - [`plan`]: the session plan (who plays, who asks, the games with their trials, time-outs
//!   and the robot's role), TOML with an embedded default.
//! - [`trial`]: a trial's score from perception's answer to its request.
//! - [`session`]: the session's course, game by game and trial by trial.
//! - [`course`]: a tick of the session apart from its transport: the reaction, the record and
//!   the words around the runner's steps (the daemon's and `bica study`'s).
//! - [`record`]: the trials on their way to the interaction history, off the loop.
//! - [`resume`]: a new session, or the one a killed daemon left open.
//! - [`voice`]: the robot's words, and the thread that speaks them.
//! - [`daemon`]: the `bica-scenario` daemon's task.

#![forbid(unsafe_code)]
#![warn(missing_docs)]

pub mod course;
pub mod daemon;
pub mod plan;
pub mod record;
pub mod resume;
pub mod session;
pub mod trial;
pub mod voice;
