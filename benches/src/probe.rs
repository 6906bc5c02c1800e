//! The 64-byte transport probe frame.

use bytemuck::{Pod, Zeroable};
use iceoryx2::prelude::ZeroCopySend;

use bica_shm_types::FrameHeader;

/// A 64 B frame: the header and 32 bytes of payload.
#[repr(C)]
#[derive(Debug, Clone, Copy, Pod, Zeroable, ZeroCopySend)]
pub struct SmallProbe {
    /// The common header.
    pub header: FrameHeader,
    /// Payload (the sequence number repeated, so a consumer can check it).
    pub payload: [u64; 4],
}
bica_shm_types::impl_frame!(SmallProbe, "bica.SmallProbe", 1);
bica_shm_types::assert_frame_size!(SmallProbe, 64);
