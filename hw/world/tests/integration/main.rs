//! The simulated world's integration tests: physics, people, renderer, microphones, and what allocates.
//!
//! One test binary for the crate (cargo-nextest runs each test in its own process), so the
//! build compiles and links its dependencies once rather than once per file.

// The counting allocator of the "never allocates" tests; it only counts inside
// `bica_alloc_count::allocations`, so the other tests run as on the system allocator.
#[global_allocator]
static ALLOC: bica_alloc_count::Counting = bica_alloc_count::Counting;

mod audio;
mod audio_no_alloc;
mod people_no_alloc;
mod render_alloc;
mod settle;
mod world;
mod world_alloc;
