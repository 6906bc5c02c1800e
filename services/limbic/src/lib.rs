//! The limbic system of the thesis (chapter 4, section 4.2): the amygdala turns each perceived
//! event into an emotion and a reward, the hippocampus keeps the recent performance and an
//! episodic memory of it, and the basal ganglia choose the robot's next action from both.
//!
//! The model is a pure library (deterministic, no I/O); the `bica-limbic` daemon runs it on its
//! loop (1 ms by default, `daemons.limbic.period_us`), and [`daemon`] is that daemon's logic.
//! [`equations`] holds the thesis's formulas, each with its guards.

#![forbid(unsafe_code)]

pub mod amygdala;
pub mod basal_ganglia;
pub mod daemon;
pub mod emotion;
pub mod equations;
pub mod error;
pub mod hippocampus;
pub mod memory;
pub mod plane;
pub mod session;
pub mod substrate;
pub mod system;
pub mod tissue;

pub use error::ConfigError;
