//! bica-hw's integration tests: the servo bus on real pseudo-terminals, the decoder's properties.
//!
//! One test binary for the crate (cargo-nextest runs each test in its own process), so the
//! build compiles and links its dependencies once rather than once per file.

mod bus;
mod decoder_props;
mod virtual_bus;
