//! The Kinect v1 frame: one 1/30 s of everything the sensor on the robot's head delivers.
//!
//! About 1.5 MB. It travels without a copy: the producer writes it into memory loaned from
//! iceoryx2 and the consumers read it where it lies.

use bytemuck::{Pod, Zeroable};
use iceoryx2::prelude::ZeroCopySend;

use crate::header::FrameHeader;

/// Colour camera width and height (Kinect v1, 30 Hz mode).
pub const RGB_WIDTH: usize = 640;
/// Colour camera height.
pub const RGB_HEIGHT: usize = 480;
/// Depth camera width (11-bit values, 30 Hz).
pub const DEPTH_WIDTH: usize = 640;
/// Depth camera height.
pub const DEPTH_HEIGHT: usize = 480;
/// The raw depth value the Kinect reports where it has no reading.
pub const DEPTH_NO_READING: u16 = 2047;
/// The Kinect SDK 1.x tracks at most two skeletons fully.
pub const MAX_SKELETONS: usize = 2;
/// Joints per skeleton in the Kinect SDK 1.x.
pub const JOINT_COUNT: usize = 20;
/// Microphones in the Kinect's array.
pub const AUDIO_CHANNELS: usize = 4;
/// The array's sample rate.
pub const AUDIO_RATE_HZ: usize = 16_000;
/// Samples per channel that one frame can carry: 16 kHz / 30 Hz = 533.3 nominal, with room for
/// the jitter between the audio and video clocks.
pub const AUDIO_CAPACITY: usize = 640;
/// The Kinect's frame period.
pub const FRAME_PERIOD_NS: u64 = 1_000_000_000 / 30;

/// Joint indices in Kinect SDK 1.x order (`NUI_SKELETON_POSITION_INDEX`).
#[repr(u32)]
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[allow(missing_docs)]
pub enum JointId {
    HipCenter = 0,
    Spine,
    ShoulderCenter,
    Head,
    ShoulderLeft,
    ElbowLeft,
    WristLeft,
    HandLeft,
    ShoulderRight,
    ElbowRight,
    WristRight,
    HandRight,
    HipLeft,
    KneeLeft,
    AnkleLeft,
    FootLeft,
    HipRight,
    KneeRight,
    AnkleRight,
    FootRight,
}

impl JointId {
    /// Every joint, in SDK order (index = id).
    pub const ALL: [JointId; JOINT_COUNT] = [
        JointId::HipCenter,
        JointId::Spine,
        JointId::ShoulderCenter,
        JointId::Head,
        JointId::ShoulderLeft,
        JointId::ElbowLeft,
        JointId::WristLeft,
        JointId::HandLeft,
        JointId::ShoulderRight,
        JointId::ElbowRight,
        JointId::WristRight,
        JointId::HandRight,
        JointId::HipLeft,
        JointId::KneeLeft,
        JointId::AnkleLeft,
        JointId::FootLeft,
        JointId::HipRight,
        JointId::KneeRight,
        JointId::AnkleRight,
        JointId::FootRight,
    ];
}

/// How well a joint or skeleton is tracked (the SDK's tracking states).
pub mod tracking {
    /// Not tracked: the position is meaningless.
    pub const NOT_TRACKED: u32 = 0;
    /// Joint: inferred from its neighbours. Skeleton: only its position is known.
    pub const INFERRED: u32 = 1;
    /// Fully tracked.
    pub const TRACKED: u32 = 2;
}

/// One joint in skeleton space (metres, Kinect's right-handed camera frame).
#[repr(C)]
#[derive(Debug, Clone, Copy, PartialEq, Default, Pod, Zeroable, ZeroCopySend)]
pub struct Joint {
    /// x, y, z in metres.
    pub position: [f32; 3],
    /// One of [`tracking`].
    pub state: u32,
}

/// One tracked person.
#[repr(C)]
#[derive(Debug, Clone, Copy, PartialEq, Pod, Zeroable, ZeroCopySend)]
pub struct Skeleton {
    /// The SDK's id for this person, stable while they stay in view.
    pub tracking_id: u32,
    /// One of [`tracking`].
    pub state: u32,
    /// Joints in [`JointId`] order.
    pub joints: [Joint; JOINT_COUNT],
}

impl Skeleton {
    /// The joint with the given id.
    pub fn joint(&self, id: JointId) -> &Joint {
        &self.joints[id as usize]
    }
}

/// The microphone array's samples that arrived during this frame.
#[repr(C)]
#[derive(Debug, Clone, Copy, PartialEq, Pod, Zeroable, ZeroCopySend)]
pub struct KinectAudio {
    /// Raw 32-bit samples per microphone; the first `count` of each row are valid.
    pub samples: [[i32; AUDIO_CAPACITY]; AUDIO_CHANNELS],
    /// Valid samples per channel.
    pub count: u32,
    /// Reserved, zero.
    pub reserved: u32,
    /// Index of the first sample since the audio stream started, to stitch frames together.
    pub first_sample_index: u64,
}

/// Bits of [`KinectFrame::flags`].
pub mod flags {
    /// `rgb` holds a colour image.
    pub const HAS_RGB: u32 = 1 << 0;
    /// `depth` holds a depth image.
    pub const HAS_DEPTH: u32 = 1 << 1;
    /// The frame came from the simulated world, not a device.
    pub const SIMULATED: u32 = 1 << 2;
}

/// One Kinect v1 frame.
#[repr(C)]
#[derive(Debug, Clone, Copy, Pod, Zeroable, ZeroCopySend)]
#[type_name("bica.KinectFrame")]
pub struct KinectFrame {
    /// The common header.
    pub header: FrameHeader,
    /// The device's own timestamp of the colour image.
    pub device_rgb_timestamp: u64,
    /// The device's own timestamp of the depth image.
    pub device_depth_timestamp: u64,
    /// Accelerometer (m/s^2), x, y, z in the device frame.
    pub accel: [f32; 3],
    /// Tilt motor angle, degrees (-27..27).
    pub tilt_deg: f32,
    /// Valid entries of `skeletons`.
    pub skeleton_count: u32,
    /// Bits from [`flags`].
    pub flags: u32,
    /// Tracked people; the first `skeleton_count` are valid.
    pub skeletons: [Skeleton; MAX_SKELETONS],
    /// The audio of this frame's 1/30 s.
    pub audio: KinectAudio,
    /// 640x480 RGB8, row-major.
    pub rgb: [u8; RGB_WIDTH * RGB_HEIGHT * 3],
    /// 640x480 raw 11-bit depth, row-major; [`DEPTH_NO_READING`] where there is none.
    pub depth: [u16; DEPTH_WIDTH * DEPTH_HEIGHT],
}
crate::impl_frame!(KinectFrame, "bica.KinectFrame", 1);
crate::assert_frame_size!(Joint, 16);
crate::assert_frame_size!(Skeleton, 328);
crate::assert_frame_size!(KinectAudio, 10_256);
crate::assert_frame_size!(KinectFrame, 1_546_984);

impl KinectFrame {
    /// The valid skeletons.
    pub fn tracked_skeletons(&self) -> &[Skeleton] {
        let n = (self.skeleton_count as usize).min(MAX_SKELETONS);
        &self.skeletons[..n]
    }

    /// The valid audio samples of one microphone (an empty slice for a channel out of range).
    pub fn audio_channel(&self, channel: usize) -> &[i32] {
        let n = (self.audio.count as usize).min(AUDIO_CAPACITY);
        self.audio
            .samples
            .get(channel)
            .map(|row| &row[..n])
            .unwrap_or(&[])
    }
}

/// What the Kinect is told to do: the tilt motor's angle (the robot's only gaze movement).
#[repr(C)]
#[derive(Debug, Clone, Copy, PartialEq, Pod, Zeroable, ZeroCopySend)]
#[type_name("bica.KinectCommand")]
pub struct KinectCommand {
    /// The common header.
    pub header: FrameHeader,
    /// The tilt angle to go to, degrees; the device clamps it to -27..27.
    pub tilt_deg: f32,
    /// Reserved, zero.
    pub reserved: u32,
}
crate::impl_frame!(KinectCommand, "bica.KinectCommand", 1);
crate::assert_frame_size!(KinectCommand, 40);

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_joint_is_listed_at_its_own_index() {
        for (i, j) in JointId::ALL.iter().enumerate() {
            assert_eq!(*j as usize, i);
        }
    }
}
