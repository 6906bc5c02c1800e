//! System tests: real bica processes over real iceoryx2, one module per subject.
//!
//! One test binary for the crate (cargo-nextest runs each test in its own process), so the
//! build compiles and links its dependencies once rather than once per file.

mod bench;
mod dxl;
mod frames;
mod limbic;
mod motor;
mod motor_files;
mod motor_world_port;
mod perception;
mod pointing;
mod session;
mod session_kill;
mod supervisor;
mod workspace;
mod world;
