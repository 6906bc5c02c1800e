//! Dynamixel AX-12A servos on a protocol-1.0 bus.
//!
//! - [`protocol`]: packets, checksums and a decoder for the bytes that come back.

pub mod protocol;
