//! `CLOCK_MONOTONIC`: the one clock of the system. Frame timestamps, loop wake-ups and latency
//! figures all use it, so they compare across processes on one host. The calls themselves live
//! in the OS layer, `bica_os::clock`.

pub use bica_os::clock::{now_ns, sleep_until_ns};
