//! What the simulated world knows and its sensors only show: the truth behind each Kinect frame
//! ([`WorldTruth`], for tests and for scoring perception, never for the robot's own decisions),
//! and the world's status ([`WorldStatus`]: where its servo bus is, whether the robot fell).

use bytemuck::{Pod, Zeroable};
use iceoryx2::prelude::ZeroCopySend;

use crate::fixed_str::FixedStr;
use crate::header::FrameHeader;
use crate::kinect::JOINT_COUNT;

/// Objects the truth frame can describe.
pub const MAX_TRUTH_OBJECTS: usize = 8;
/// People the truth frame can describe (a child, and a teacher).
pub const MAX_TRUTH_PEOPLE: usize = 2;

/// One block on the table.
#[repr(C)]
#[derive(Debug, Clone, Copy, PartialEq, Default, Pod, Zeroable, ZeroCopySend)]
pub struct ObjectTruth {
    /// Its colour, a [`crate::task::Colour`] id.
    pub colour: u32,
    /// Its shape, a [`crate::task::Shape`] id.
    pub shape: u32,
    /// Centre in the world frame (metres; z up, the floor at 0).
    pub position: [f32; 3],
    /// Orientation in the world frame, a unit quaternion [x, y, z, w].
    pub rotation: [f32; 4],
    /// Full extents along its own axes (metres).
    pub size: [f32; 3],
    /// Centre in Kinect skeleton space (metres; x to the camera's left, y up, z forward).
    pub camera: [f32; 3],
    /// Where the centre projects in the colour image (pixels; may lie outside it).
    pub pixel: [f32; 2],
    /// Colour-image pixels of the object that the camera sees (not hidden by anything).
    pub visible_pixels: u32,
}

/// One person in the scene.
#[repr(C)]
#[derive(Debug, Clone, Copy, PartialEq, Pod, Zeroable, ZeroCopySend)]
pub struct PersonTruth {
    /// 0 the child, 1 the teacher.
    pub role: u32,
    /// The gesture being performed, a [`crate::task::Gesture`] id.
    pub gesture: u32,
    /// When the current gesture began (`CLOCK_MONOTONIC` ns, on the world's clock).
    pub gesture_started_ns: u64,
    /// The request being answered (its number), 0 for none.
    pub answering: u32,
    /// 1 when the person's answer to `answering` is the gesture asked for, 0 when it is not
    /// (yet), meaningful once `answered_ns` is set.
    pub answer_correct: u32,
    /// When the answer's gesture began, 0 while there is none.
    pub answered_ns: u64,
    /// The joints in the world frame (metres), Kinect SDK order.
    pub joints_world: [[f32; 3]; JOINT_COUNT],
    /// The joints in Kinect skeleton space, without the tracker's jitter.
    pub joints_camera: [[f32; 3]; JOINT_COUNT],
    /// 1 when the whole body is inside the camera's view.
    pub in_view: u32,
    /// 1 when the face is visible to the camera (not behind the hands, not turned away).
    pub face_visible: u32,
    /// The object the person attends to (index into `objects`), or NONE.
    pub attending: u32,
    /// The word being said, a [`crate::task::Word`] id, or NONE.
    pub saying: u32,
}

/// The truth behind one Kinect frame, published right after it with the same `kinect_seq`.
#[repr(C)]
#[derive(Debug, Clone, Copy, PartialEq, Pod, Zeroable, ZeroCopySend)]
#[type_name("bica.WorldTruth")]
pub struct WorldTruth {
    /// The common header.
    pub header: FrameHeader,
    /// `seq` of the Kinect frame this truth belongs to.
    pub kinect_seq: u64,
    /// Simulated time since the world started (ns).
    pub sim_time_ns: u64,
    /// The scene's seed.
    pub seed: u64,
    /// The objects; the first `object_count` are valid.
    pub objects: [ObjectTruth; MAX_TRUTH_OBJECTS],
    /// The people; the first `person_count` are valid.
    pub people: [PersonTruth; MAX_TRUTH_PEOPLE],
    /// Valid entries of `objects`.
    pub object_count: u32,
    /// Valid entries of `people`.
    pub person_count: u32,
    /// The camera's pose in the world: rotation columns (x, y, z axes of skeleton space) then
    /// position, column-major 3x4.
    pub camera_pose: [f32; 12],
    /// 1 when the robot has fallen.
    pub robot_fallen: u32,
    /// The Kinect's tilt angle, degrees.
    pub tilt_deg: f32,
    /// The last of the robot's utterances the room heard (its number; 0: none) ...
    pub heard: u32,
    /// ... and its kind (a `scenario::Say` id).
    pub heard_kind: u32,
}
// Schema 2: `heard`, `heard_kind`.
crate::impl_frame!(WorldTruth, "bica.WorldTruth", 2);
crate::assert_frame_size!(ObjectTruth, 72);
crate::assert_frame_size!(PersonTruth, 32 + 2 * 240 + 16);
crate::assert_frame_size!(WorldTruth, 56 + 8 * 72 + 2 * 528 + 8 + 48 + 8 + 8);

/// The world's status, a few times a second and after each change.
#[repr(C)]
#[derive(Debug, Clone, Copy, PartialEq, Pod, Zeroable, ZeroCopySend)]
#[type_name("bica.WorldStatus")]
pub struct WorldStatus {
    /// The common header.
    pub header: FrameHeader,
    /// The pseudo-terminal the world's servo bus answers on (`/dev/pts/N`).
    pub servo_port: FixedStr<64>,
    /// Simulated time since the world started (ns).
    pub sim_time_ns: u64,
    /// Physics steps so far.
    pub physics_steps: u64,
    /// 1 while the robot lies fallen (its torso more than 60 degrees from upright).
    pub robot_fallen: u32,
    /// Times the robot has fallen since the world started.
    pub falls: u32,
    /// The robot's torso tilt from upright, degrees.
    pub torso_tilt_deg: f32,
    /// Reserved, zero.
    pub reserved: u32,
}
crate::impl_frame!(WorldStatus, "bica.WorldStatus", 1);
crate::assert_frame_size!(WorldStatus, 128);
