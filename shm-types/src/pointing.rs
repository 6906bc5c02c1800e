//! Requests to the motor daemon to point at a place: the pointing gesture (thesis 3.3.2.2),
//! whose target is an object's location, and requests to play a gesture: the robot's
//! demonstrations in the games (thesis 4.3). Each names who asked for it
//! ([`crate::task::Requester`]); the motor daemon's arbitration between them and the limbic
//! system's feedback is documented in `bica_motor::control`.

use bytemuck::{Pod, Zeroable};
use iceoryx2::prelude::ZeroCopySend;

use crate::header::FrameHeader;

/// "Point at this place": the motor daemon moves the arm on the target's side to the posture
/// its pointing regression gives, holds it, and brings the arm back to where it was. A new
/// request has a new `request` number; repeated frames of one request carry the same number,
/// so the daemon acts once per number. A later request (or a later action selection) replaces
/// the pointing under way.
#[repr(C)]
#[derive(Debug, Clone, Copy, PartialEq, Pod, Zeroable, ZeroCopySend)]
#[type_name("bica.PointRequest")]
pub struct PointRequest {
    /// The common header.
    pub header: FrameHeader,
    /// Number of the request, from 1; 0 means "no request yet".
    pub request: u64,
    /// The target in the robot's torso frame (metres; x forward, y left, z up, the origin
    /// between the shoulder pitch joints: the robot description's root link).
    pub target_m: [f32; 3],
    /// How long to hold the arm pointing before bringing it back, ms (0: the daemon's
    /// default).
    pub hold_ms: u32,
    /// Who asks, a [`crate::task::Requester`] id.
    pub requester: u32,
    /// Reserved, zero.
    pub reserved: u32,
}
// Schema 2: `requester`.
crate::impl_frame!(PointRequest, "bica.PointRequest", 2);
crate::assert_frame_size!(PointRequest, 32 + 8 + 24);

/// "Play this gesture": a demonstration, which the motor daemon never cuts short (only its
/// safety rules stop one). A new request has a new `request` number; repeated frames of one
/// request carry the same number, so the daemon acts once per number. The daemon's
/// `ServoStates` say when the request started and when it ended.
#[repr(C)]
#[derive(Debug, Clone, Copy, PartialEq, Pod, Zeroable, ZeroCopySend)]
#[type_name("bica.GestureRequest")]
pub struct GestureRequest {
    /// The common header.
    pub header: FrameHeader,
    /// Number of the request, from 1; 0 means "no request yet".
    pub request: u32,
    /// The gesture, a [`crate::task::Gesture`] id: the person's gesture the robot shows.
    pub gesture: u32,
    /// Who asks, a [`crate::task::Requester`] id.
    pub requester: u32,
    /// Reserved, zero.
    pub reserved: u32,
}
crate::impl_frame!(GestureRequest, "bica.GestureRequest", 1);
crate::assert_frame_size!(GestureRequest, 32 + 16);
