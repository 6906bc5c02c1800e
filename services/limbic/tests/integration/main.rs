//! The limbic system in-process: its tick never allocates, and its dynamics at other tick
//! periods match those at 1 ms.
//!
//! One test binary for the crate (cargo-nextest runs each test in its own process), so the
//! build compiles and links its dependencies once rather than once per file.

// The counting allocator of the "never allocates" test; it only counts inside
// `bica_alloc_count::allocations`, so the other tests run as on the system allocator.
#[global_allocator]
static ALLOC: bica_alloc_count::Counting = bica_alloc_count::Counting;

mod no_alloc;
mod tick_period;
