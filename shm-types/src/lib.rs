//! The frames that bica's processes publish to each other.
//!
//! Every type here crosses a process boundary through iceoryx2 shared memory, so each one is
//! `#[repr(C)]`, `Copy`, pointer-free, free of padding (checked by `bytemuck::Pod`), of a fixed
//! size (checked at compile time), and starts with a [`FrameHeader`]. Variable-length content is an
//! array with a count next to it.

#[macro_use]
mod vocabulary;

pub mod fixed_str;
pub mod header;
pub mod health;
pub mod kinect;
pub mod limbic;
pub mod percept;
pub mod pointing;
pub mod scenario;
pub mod services;
pub mod servo;
pub mod task;
pub mod world;

pub use fixed_str::FixedStr;
pub use header::{Frame, FrameHeader, HeaderError};
pub use health::{DaemonState, HealthFrame, LatencySummary};
pub use kinect::KinectFrame;
pub use limbic::{ActionSelection, LINE_SNAPSHOT, LimbicState, PLANE_SNAPSHOT};
pub use percept::PerceptFrame;
pub use pointing::{GestureRequest, PointRequest};
pub use scenario::{ScenarioState, Utterance};
pub use servo::ServoStates;
pub use task::TaskRequest;
pub use world::{WorldStatus, WorldTruth};

/// Asserts at compile time that a frame has exactly the documented size, so that a field change
/// that silently grows or shrinks a frame breaks the build instead of the wire format.
#[macro_export]
macro_rules! assert_frame_size {
    ($ty:ty, $size:expr) => {
        const _: () = assert!(::core::mem::size_of::<$ty>() == $size);
    };
}
