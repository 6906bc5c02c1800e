//! Where Kinect frames come from.
//!
//! [`KinectSource`] is what the Kinect daemon reads; [`SimulatedKinect`] stands in for the device:
//! a deterministic scene (a moving colour gradient, a depth plane with a person-sized disc, one
//! tracked skeleton waving its right hand, a 440 Hz tone on the microphones). Because every byte
//! is a function of the frame index, a consumer can check that a frame arrived intact with
//! [`SimulatedKinect::verify`].

use bica_shm_types::kinect::{
    self, AUDIO_CAPACITY, AUDIO_CHANNELS, AUDIO_RATE_HZ, DEPTH_HEIGHT, DEPTH_WIDTH, JOINT_COUNT,
    KinectFrame, RGB_HEIGHT, RGB_WIDTH, flags, tracking,
};

/// Why a frame could not be captured.
#[derive(Debug, thiserror::Error)]
pub enum KinectError {
    /// The device stopped delivering frames.
    #[error("Kinect device error: {0}")]
    Device(String),
}

/// A source of Kinect frames, written in place into (shared) memory.
pub trait KinectSource {
    /// Fills `frame` with the next capture. The header is the caller's.
    fn capture(&mut self, frame: &mut KinectFrame) -> Result<(), KinectError>;
}

/// Where a simulated frame differs from what the simulation wrote.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("frame {index}: {field} differs at element {at}")]
pub struct Corruption {
    /// Frame index the frame claims.
    pub index: u64,
    /// The field that differs.
    pub field: &'static str,
    /// The first differing element.
    pub at: usize,
}

/// The simulated Kinect: a deterministic scene that changes every frame.
#[derive(Debug, Default)]
pub struct SimulatedKinect {
    index: u64,
}

impl SimulatedKinect {
    /// A simulation starting at frame 0.
    pub fn new() -> Self {
        Self::default()
    }

    /// Audio samples in frame `index` (16 kHz over 30 Hz: 533 or 534 per frame).
    fn audio_span(index: u64) -> (u64, usize) {
        let first = index * AUDIO_RATE_HZ as u64 / 30;
        let next = (index + 1) * AUDIO_RATE_HZ as u64 / 30;
        (first, (next - first) as usize)
    }

    /// Row `y` of the colour image: a diagonal gradient per channel that moves with the frame.
    fn rgb_row(index: u64, y: usize, row: &mut [u8]) {
        let shift = (index * 4) as usize;
        for (x, px) in row.chunks_exact_mut(3).enumerate() {
            let base = x + y + shift;
            px[0] = base as u8;
            px[1] = (base + 85) as u8;
            px[2] = (base + 170) as u8;
        }
    }

    /// Row `y` of the depth image: a plane with a person-sized disc that sweeps left and right.
    fn depth_row(index: u64, y: usize, row: &mut [u16]) {
        let cx = 320 + ((index % 120) as i64 - 60) * 2;
        let dy = y as i64 - 260;
        let far = 1000 + (y as u16 & 0x1ff);
        for (x, d) in row.iter_mut().enumerate() {
            let dx = x as i64 - cx;
            *d = if dx * dx + dy * dy < 90 * 90 {
                700
            } else {
                far
            };
        }
    }

    fn sample(n: u64, channel: usize) -> i32 {
        // 440 Hz, the microphones 1 sample apart (a source off to one side)
        let t = (n + channel as u64) as f64 / AUDIO_RATE_HZ as f64;
        ((t * 440.0 * std::f64::consts::TAU).sin() * 1.0e6) as i32
    }

    fn wave(index: u64) -> f32 {
        ((index as f32) * 0.2).sin()
    }

    /// Writes frame `index` of the scene into `frame` (the header is left alone).
    pub fn render(index: u64, frame: &mut KinectFrame) {
        frame.device_rgb_timestamp = index * 1_000_000 / 30;
        frame.device_depth_timestamp = frame.device_rgb_timestamp;
        frame.accel = [0.0, -9.81, 0.0];
        frame.tilt_deg = 0.0;
        frame.flags = flags::HAS_RGB | flags::HAS_DEPTH | flags::SIMULATED;
        for (y, row) in frame.rgb.chunks_exact_mut(RGB_WIDTH * 3).enumerate() {
            Self::rgb_row(index, y, row);
        }
        for (y, row) in frame.depth.chunks_exact_mut(DEPTH_WIDTH).enumerate() {
            Self::depth_row(index, y, row);
        }
        frame.skeleton_count = 1;
        let person = &mut frame.skeletons[0];
        person.tracking_id = 1;
        person.state = tracking::TRACKED;
        for (j, joint) in person.joints.iter_mut().enumerate() {
            joint.position = [0.0, 1.0 - j as f32 * 0.05, 2.0];
            joint.state = tracking::TRACKED;
        }
        let hand = &mut person.joints[kinect::JointId::HandRight as usize];
        hand.position = [0.3 + 0.1 * Self::wave(index), 1.3, 2.0];
        let (first, count) = Self::audio_span(index);
        frame.audio.first_sample_index = first;
        frame.audio.count = count as u32;
        for (c, row) in frame.audio.samples.iter_mut().enumerate() {
            for (k, s) in row.iter_mut().take(count).enumerate() {
                *s = Self::sample(first + k as u64, c);
            }
        }
    }

    /// Checks that `frame` holds exactly what [`Self::render`] wrote for frame `index`.
    pub fn verify(index: u64, frame: &KinectFrame) -> Result<(), Corruption> {
        let bad = |field, at| Err(Corruption { index, field, at });
        let mut rgb = [0u8; RGB_WIDTH * 3];
        for (y, row) in frame.rgb.chunks_exact(RGB_WIDTH * 3).enumerate() {
            Self::rgb_row(index, y, &mut rgb);
            if let Some(x) = row.iter().zip(&rgb).position(|(a, b)| a != b) {
                return bad("rgb", y * RGB_WIDTH * 3 + x);
            }
        }
        let mut depth = [0u16; DEPTH_WIDTH];
        for (y, row) in frame.depth.chunks_exact(DEPTH_WIDTH).enumerate() {
            Self::depth_row(index, y, &mut depth);
            if let Some(x) = row.iter().zip(&depth).position(|(a, b)| a != b) {
                return bad("depth", y * DEPTH_WIDTH + x);
            }
        }
        if frame.skeleton_count != 1 || frame.skeletons[0].state != tracking::TRACKED {
            return bad("skeletons", 0);
        }
        let hand = frame.skeletons[0].joints[kinect::JointId::HandRight as usize].position;
        if hand != [0.3 + 0.1 * Self::wave(index), 1.3, 2.0] {
            return bad("skeletons", kinect::JointId::HandRight as usize);
        }
        let (first, count) = Self::audio_span(index);
        if frame.audio.first_sample_index != first || frame.audio.count as usize != count {
            return bad("audio", 0);
        }
        for c in 0..AUDIO_CHANNELS {
            if let Some(k) =
                (0..count).find(|&k| frame.audio.samples[c][k] != Self::sample(first + k as u64, c))
            {
                return bad("audio", c * AUDIO_CAPACITY + k);
            }
        }
        Ok(())
    }
}

impl KinectSource for SimulatedKinect {
    fn capture(&mut self, frame: &mut KinectFrame) -> Result<(), KinectError> {
        Self::render(self.index, frame);
        self.index += 1;
        Ok(())
    }
}

const _: () = assert!(JOINT_COUNT == 20 && RGB_HEIGHT == 480 && DEPTH_HEIGHT == 480);

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_rendered_frame_verifies_and_a_flipped_byte_does_not() {
        let mut frame = bytemuck::zeroed_box::<KinectFrame>();
        SimulatedKinect::render(7, &mut frame);
        assert_eq!(SimulatedKinect::verify(7, &frame), Ok(()));
        assert!(
            SimulatedKinect::verify(8, &frame).is_err(),
            "another index must not verify"
        );
        frame.depth[1234] ^= 1;
        assert_eq!(
            SimulatedKinect::verify(7, &frame).unwrap_err().field,
            "depth"
        );
    }

    #[test]
    fn counts_from_a_foreign_writer_cannot_index_out_of_bounds() {
        let mut frame = bytemuck::zeroed_box::<KinectFrame>();
        SimulatedKinect::render(0, &mut frame);
        frame.skeleton_count = 99;
        frame.audio.count = 99_999;
        assert_eq!(
            frame.tracked_skeletons().len(),
            bica_shm_types::kinect::MAX_SKELETONS
        );
        assert_eq!(frame.audio_channel(0).len(), AUDIO_CAPACITY);
        assert!(frame.audio_channel(AUDIO_CHANNELS).is_empty());
    }

    #[test]
    fn audio_spans_tile_the_stream_without_gaps() {
        let mut expected = 0;
        for i in 0..90 {
            let (first, count) = SimulatedKinect::audio_span(i);
            assert_eq!(first, expected);
            assert!((533..=534).contains(&count) && count <= AUDIO_CAPACITY);
            expected = first + count as u64;
        }
        assert_eq!(expected, 3 * AUDIO_RATE_HZ as u64);
    }
}
