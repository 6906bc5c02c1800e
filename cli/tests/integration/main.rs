//! The `bica` command as a program.
//!
//! One test binary for the crate (cargo-nextest runs each test in its own process), so the
//! build compiles and links its dependencies once rather than once per file.

mod cli;
mod report;
mod study;
