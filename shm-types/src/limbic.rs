//! What the limbic daemon publishes: its state (amygdala, hippocampus, basal ganglia; thesis
//! chapter 4) and the actions it selects.

use bytemuck::{Pod, Zeroable};
use iceoryx2::prelude::ZeroCopySend;

use crate::header::FrameHeader;

/// The limbic system's state after one tick.
#[repr(C)]
#[derive(Debug, Clone, Copy, PartialEq, Pod, Zeroable, ZeroCopySend)]
#[type_name("bica.LimbicState")]
pub struct LimbicState {
    /// The common header.
    pub header: FrameHeader,
    /// Ticks of the 1 ms loop since start.
    pub tick: u64,
    /// Arousal A in [-1, 1] (eq 4.1).
    pub arousal: f32,
    /// Valence V in [-1, 1] (eq 4.2).
    pub valence: f32,
    /// Emotion label index (Table 4.1).
    pub emotion: u32,
    /// Amygdala reward rew_am.
    pub reward_amygdala: f32,
    /// Working-memory performance p(t) (eq 4.4).
    pub performance: f32,
    /// Episodic recall (eq 4.9).
    pub recall: f32,
    /// Episodic response epi_resp (eq 4.10).
    pub episodic_response: f32,
    /// Basal-ganglia state (one of four, eq 4.12).
    pub bg_state: u32,
    /// Basal-ganglia reward rew_bg.
    pub reward_bg: f32,
    /// Peak activation of the amygdala, hippocampus and basal-ganglia fields.
    pub field_peaks: [f32; 3],
}
crate::impl_frame!(LimbicState, "bica.LimbicState", 1);
crate::assert_frame_size!(LimbicState, 32 + 8 + 48);

/// An action chosen by the basal ganglia for the motor daemon.
#[repr(C)]
#[derive(Debug, Clone, Copy, PartialEq, Pod, Zeroable, ZeroCopySend)]
#[type_name("bica.ActionSelection")]
pub struct ActionSelection {
    /// The common header.
    pub header: FrameHeader,
    /// `seq` of the limbic state this selection came from.
    pub source_seq: u64,
    /// Action set a1..a4 (eq 4.13), 1-based; 0 = none.
    pub action_set: u32,
    /// Gesture primitive within the set.
    pub gesture: u32,
    /// Value of the chosen action under the learned policy.
    pub value: f32,
    /// Reserved, zero.
    pub reserved: u32,
}
crate::impl_frame!(ActionSelection, "bica.ActionSelection", 1);
crate::assert_frame_size!(ActionSelection, 32 + 8 + 16);
