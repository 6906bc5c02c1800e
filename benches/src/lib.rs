//! bica's benchmarks.
//!
//! - [`ticks`]: the tick-latency harness behind `bica bench ticks` (the cyclictest method: a loop
//!   under the runtime next to a bare `clock_nanosleep` loop, under load, in one run).
//! - [`limbic`]: the limbic deadline harness behind `bica bench limbic` (the limbic tick at
//!   1 kHz under the runtime's loop, fed a scripted session, under the same load).
//! - [`load`]: the harness's second process, publishing Kinect-sized and 64 B frames at 30 Hz and
//!   burning CPU.
//! - [`servos`]: the servo-bus benchmark behind `bica bench servos` (sync-write cycles and state
//!   reads of 18 virtual AX-12A servos at 1 Mbps, against the wire's limit).
//! - [`world`]: the limbic tick's execution time without and with the simulated world beside it
//!   (`bica bench world`).
//! - [`perception`]: the limbic tick's execution time without and with perception's loop
//!   beside it, and perception's own tick (`bica bench perception`).
//! - [`idle`]: idle-state residency of the CPUs during a run, and a per-CPU wake-up latency.
//! - [`hgrm`]: HdrHistogram's percentile-distribution text format.
//! - [`plot`]: the latency picture.

#![forbid(unsafe_code)]

pub mod hgrm;
pub mod idle;
pub mod limbic;
pub mod load;
pub mod perception;
pub mod plot;
pub mod probe;
pub mod probe_streams;
pub mod servos;
pub mod ticks;
pub mod world;
