//! What perception hands the limbic system: objects, the partner's gesture, speech and attention
//! (thesis chapter 3 and section 4.2.1). Later issues fill the producers; the layout is fixed here.

use bytemuck::{Pod, Zeroable};
use iceoryx2::prelude::ZeroCopySend;

use crate::header::FrameHeader;

/// Objects one percept can carry.
pub const MAX_OBJECTS: usize = 8;
/// "No class / no label" in the id fields.
pub const NONE: u32 = u32::MAX;

/// One object found by blob analysis in the region of interest (thesis 3.3.2.1).
#[repr(C)]
#[derive(Debug, Clone, Copy, PartialEq, Default, Pod, Zeroable, ZeroCopySend)]
pub struct ObjectPercept {
    /// Colour feature [r, g, b]: the mean colour over its brightest channel, the largest 1.
    pub colour: [f32; 3],
    /// Shape feature [dx, dy, dx/dy]: the bounding box's width and height on the table
    /// (metres) and their ratio.
    pub shape: [f32; 3],
    /// Location: image x, y (pixels) and depth z (metres).
    pub location: [f32; 3],
    /// Recognised colour class, or [`NONE`].
    pub colour_class: u32,
    /// Recognised shape class, or [`NONE`].
    pub shape_class: u32,
    /// Classifier confidence of the two classes, 0..1.
    pub confidence: f32,
    /// The mean of its points in the Kinect's skeleton space (metres: x left, y up, z out of
    /// the camera).
    pub position: [f32; 3],
    /// Where it stands on the table top: along the camera's forward direction and across (to
    /// the camera's left), metres.
    pub on_table: [f32; 2],
    /// `position` in the robot's torso frame (metres; x forward, y left, z up, the origin
    /// between the shoulder pitch joints), through the Kinect's mount and tilt: the target a
    /// `PointRequest` points the robot's arm at.
    pub target_m: [f32; 3],
}

/// One perception result.
#[repr(C)]
#[derive(Debug, Clone, Copy, PartialEq, Pod, Zeroable, ZeroCopySend)]
#[type_name("bica.PerceptFrame")]
pub struct PerceptFrame {
    /// The common header.
    pub header: FrameHeader,
    /// `seq` of the Kinect frame this percept was computed from.
    pub source_seq: u64,
    /// Objects; the first `object_count` are valid.
    pub objects: [ObjectPercept; MAX_OBJECTS],
    /// Valid entries of `objects`.
    pub object_count: u32,
    /// The partner's postural gesture in this frame, or [`NONE`] when no one is tracked
    /// (thesis 4.2.1).
    pub gesture: u32,
    /// The latest answer's gesture error, 0..100, larger = worse (thesis 4.2.1, eq 4.2's input).
    pub gesture_error: f32,
    /// The latest answer's response time: from its request to the gesture's onset, seconds
    /// (eq 4.1's input); the time-out for a request left unanswered.
    pub response_time_s: f32,
    /// Partner's hand-pointing angle below the horizontal and head direction (radians):
    /// [pointing, head yaw, head pitch]. The head's two are 0 for now: the skeleton gives no
    /// head orientation, and nothing measures it yet.
    pub pointing: [f32; 3],
    /// Recognised spoken word, or [`NONE`] (thesis 3.3.2.3).
    pub spoken_label: u32,
    /// The latest answer's TF bit: 1 when it was what was asked, else 0.
    pub tf_event: u32,
    /// Joint-attention pointing error x_r^h (eq 3.3), metres, [x, y].
    pub pointing_error: [f32; 2],
    /// Windowed performance p (eq 3.4) over the answers so far.
    pub performance: f32,
    /// Number of the partner's latest answer; the `answer_*` fields, `gesture_error`,
    /// `response_time_s` and `tf_event` describe it. It grows by one per answer, 0 before the
    /// first. A consumer that sees it change has a new event; repeated frames of one answer
    /// carry the same number.
    pub answer: u32,
    /// 1 when a face is in view (peek-a-boo), else 0.
    pub face_present: u32,
    /// The object the partner attends to (index into `objects`), or [`NONE`].
    pub attention_object: u32,
    /// The `TaskRequest` number the latest answer answers (0 before the first).
    pub answer_request: u32,
    /// The gesture the latest answer's request asked for, or [`NONE`].
    pub answer_asked: u32,
    /// The gesture the partner answered with, or [`NONE`] when the request timed out.
    pub answer_gesture: u32,
    /// The likelihood of `gesture` in this frame, 0..1.
    pub gesture_probability: f32,
    /// The partner's posture in this frame, from their hips: one of [`posture`]'s values.
    pub posture: u32,
    /// When the latest answer was complete: its Kinect frame's capture time (ns, the
    /// system's monotonic clock), 0 before the first.
    pub answered_ns: u64,
}
crate::impl_frame!(PerceptFrame, "bica.PerceptFrame", 5);

/// [`PerceptFrame::posture`]'s values.
pub mod posture {
    /// No one tracked, their hips or knees not seen, or between the two (rising, sitting).
    pub const UNKNOWN: u32 = 0;
    /// Thighs along the torso.
    pub const STANDING: u32 = 1;
    /// Thighs across it.
    pub const SEATED: u32 = 2;
}
crate::assert_frame_size!(ObjectPercept, 80);
crate::assert_frame_size!(PerceptFrame, 32 + 8 + 8 * 80 + 88);
