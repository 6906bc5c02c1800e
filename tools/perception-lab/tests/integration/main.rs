//! The offline evaluation and the person's plays, scored against the world's truth.
//!
//! One test binary for the crate (cargo-nextest runs each test in its own process), so the
//! build compiles and links its dependencies once rather than once per file.

mod evaluate;
mod person_world;
