//! The latency harness's own two transport streams. They are not the robot's, so they live here
//! rather than in the production configuration: their service names take the system's prefix
//! like every other stream, and the harness runs them on a private prefix of its own.

use bica_rt_config::StreamConfig;

/// A small (64 B) frame's stream.
pub fn small() -> StreamConfig {
    probe("bica/bench/small", 8)
}

/// A Kinect-sized (1.5 MB) frame's stream.
pub fn large() -> StreamConfig {
    probe("bica/bench/large", 2)
}

fn probe(service: &str, subscriber_buffer: usize) -> StreamConfig {
    StreamConfig {
        service: service.to_owned(),
        subscriber_buffer,
        history: 0,
        max_publishers: 1,
        max_subscribers: 8,
        expected_period_us: 0,
        silent_after_periods: 2,
    }
}
