//! States from the Bioloid's 18 AX-12A servos, in the servo's own units (AX-12A control
//! table), as the motor daemon read them from the bus. Nothing outside the motor daemon commands
//! the servos: it takes requests (point, gesture) and keeps its goals on its own bus thread.

use bytemuck::{Pod, Zeroable};
use iceoryx2::prelude::ZeroCopySend;

use crate::header::FrameHeader;

/// Servos on the Bioloid humanoid.
pub const SERVO_COUNT: usize = 18;

/// What the servos reported in one bus read.
#[repr(C)]
#[derive(Debug, Clone, Copy, PartialEq, Pod, Zeroable, ZeroCopySend)]
#[type_name("bica.ServoStates")]
pub struct ServoStates {
    /// The common header.
    pub header: FrameHeader,
    /// Present position, 0..1023.
    pub present_position: [u16; SERVO_COUNT],
    /// Present speed, AX-12A encoding (bit 10 = direction).
    pub present_speed: [u16; SERVO_COUNT],
    /// Present load, AX-12A encoding (bit 10 = direction).
    pub present_load: [u16; SERVO_COUNT],
    /// Supply voltage, 0.1 V units.
    pub voltage: [u8; SERVO_COUNT],
    /// Internal temperature, degrees Celsius.
    pub temperature: [u8; SERVO_COUNT],
    /// Error byte of the last status packet (AX-12A error bits).
    pub error: [u8; SERVO_COUNT],
    /// 1 when the servo answered in this read, 0 when it timed out.
    pub responded: [u8; SERVO_COUNT],
    /// What the motor daemon's watchdog allows: 0 playing commands, 1 holding, 2 torque off.
    pub guard: u8,
    /// The gesture playing, its number + 1 (`bica_motor::gestures::Gesture`); 0 for none.
    pub playing: u8,
    /// Failed bus transactions so far (timeouts, bad replies, I/O errors), saturating.
    pub bus_errors: u16,
    /// The number of the last `GestureRequest` that started playing (0: none yet) ...
    pub gesture_started: u32,
    /// ... and of the last one that is over: played to its end, stopped by the safety rules,
    /// refused (a gesture the robot cannot show) or dropped after waiting too long.
    pub gesture_ended: u32,
    /// Who asked for what is playing, a `Requester` id + 1 (0: nothing plays).
    pub playing_for: u8,
    /// Reserved, zero.
    pub reserved: [u8; 7],
}
// Schema 3: `gesture_started`, `gesture_ended`, `playing_for`.
crate::impl_frame!(ServoStates, "bica.ServoStates", 3);
crate::assert_frame_size!(ServoStates, 32 + 3 * 36 + 4 * 18 + 4 + 16);
