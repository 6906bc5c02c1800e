//! Dynamixel AX-12A servos on a protocol-1.0 bus.
//!
//! - [`protocol`]: packets, checksums and a decoder for the bytes that come back.
//! - [`ax12`]: the AX-12A's control table and its units.
//! - [`bus`]: the host's side: transactions over a serial port, timed by the wire, retried, counted.
//! - [`drive`]: the seam between a virtual servo and a simulated joint.
//! - [`ids`]: ID lists as people write them (`1-18`).
//! - [`virtual_servo`]: a chain of virtual AX-12A servos answering packets and moving.
//! - [`virtual_bus`]: that chain answering on a pseudo-terminal, on the wire's schedule.

pub mod ax12;
pub mod bus;
pub mod drive;
pub mod ids;
pub mod protocol;
pub mod virtual_bus;
pub mod virtual_servo;
