//! What every bica daemon runs on.
//!
//! - [`ipc`]: typed, schema-checked iceoryx2 publishers and subscribers of bica frames.
//! - [`clock`]: `CLOCK_MONOTONIC` time and absolute sleeps.
//! - [`periodic`]: the deadline-monitored periodic loop of a daemon's real-time thread.
//! - [`faults`]: bad input dropped and counted, failures counted instead of published.
//! - [`paths`]: where state that outlives a run is kept.
//! - [`stats`]: tick-latency histograms and their hand-over to the housekeeping thread.
//! - [`daemon`]: the process harness: configuration, signals, real-time setup, the loop thread,
//!   and the housekeeping thread that logs and publishes health.

pub mod clock;
pub mod daemon;
pub mod faults;
pub mod ipc;
pub mod paths;
pub mod periodic;
pub mod stats;

pub use daemon::{DaemonSpec, Setup, Task};
pub use ipc::{FramePublisher, FrameSubscriber, Ipc, IpcError};
pub use periodic::{PeriodicLoop, Tick};
