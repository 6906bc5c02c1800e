//! The header every frame starts with, and the trait that ties a frame type to its schema.

use bytemuck::{Pod, Zeroable};
use iceoryx2::prelude::ZeroCopySend;

/// The first 32 bytes of every frame.
#[repr(C)]
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Pod, Zeroable, ZeroCopySend)]
pub struct FrameHeader {
    /// Counts up by one per published frame of a producer, starting at 1 (0 = never written).
    pub seq: u64,
    /// `CLOCK_MONOTONIC` time (ns) at which the frame's content was captured or computed.
    pub captured_ns: u64,
    /// `CLOCK_MONOTONIC` time (ns) just before the frame was handed to iceoryx2.
    pub published_ns: u64,
    /// [`producer_id`] of the publishing daemon's name.
    pub producer: u32,
    /// The frame type's [`Frame::SCHEMA`] at the time the producer was built.
    pub schema: u32,
}
crate::assert_frame_size!(FrameHeader, 32);

/// What is wrong with a received frame's header.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum HeaderError {
    /// The producer was built with another layout of this frame: its bytes must not be read.
    #[error(
        "schema mismatch for {frame}: this binary reads schema {expected}, the frame was written with schema {found}; rebuild both sides from the same bica version"
    )]
    SchemaMismatch {
        /// The frame type's name.
        frame: &'static str,
        /// The schema this binary was built with.
        expected: u32,
        /// The schema found in the frame.
        found: u32,
    },
}

/// A type that crosses a process boundary: plain old data, fixed size, starting with a header.
///
/// Frame structs also carry `#[type_name("<NAME>")]` for iceoryx2, so its payload-type check
/// compares stable names rather than Rust module paths.
pub trait Frame: Pod + ZeroCopySend + core::fmt::Debug + 'static {
    /// A stable, human-readable type name, used in error messages and service attributes.
    const NAME: &'static str;
    /// Bumped whenever the layout or meaning of a field changes.
    const SCHEMA: u32;

    /// The frame's header.
    fn header(&self) -> &FrameHeader;
    /// The frame's header, for the producer to fill.
    fn header_mut(&mut self) -> &mut FrameHeader;

    /// Refuses a frame that was written with another schema.
    fn check_schema(&self) -> Result<(), HeaderError> {
        let found = self.header().schema;
        if found == Self::SCHEMA {
            Ok(())
        } else {
            Err(HeaderError::SchemaMismatch {
                frame: Self::NAME,
                expected: Self::SCHEMA,
                found,
            })
        }
    }
}

/// Implements [`Frame`] for a struct whose first field is `header: FrameHeader`.
#[macro_export]
macro_rules! impl_frame {
    ($ty:ty, $name:literal, $schema:expr) => {
        impl $crate::header::Frame for $ty {
            const NAME: &'static str = $name;
            const SCHEMA: u32 = $schema;
            fn header(&self) -> &$crate::header::FrameHeader {
                &self.header
            }
            fn header_mut(&mut self) -> &mut $crate::header::FrameHeader {
                &mut self.header
            }
        }
        const _: () = assert!(::core::mem::offset_of!($ty, header) == 0);
    };
}

/// A stable 32-bit id for a daemon name (FNV-1a), so that a frame says who wrote it without
/// carrying a string.
pub const fn producer_id(name: &str) -> u32 {
    let bytes = name.as_bytes();
    let mut hash: u32 = 0x811c_9dc5;
    let mut i = 0;
    while i < bytes.len() {
        hash ^= bytes[i] as u32;
        hash = hash.wrapping_mul(0x0100_0193);
        i += 1;
    }
    hash
}

#[cfg(test)]
mod tests {
    use super::*;

    #[repr(C)]
    #[derive(Debug, Clone, Copy, bytemuck::Pod, bytemuck::Zeroable, ZeroCopySend)]
    struct Probe {
        header: FrameHeader,
    }
    crate::impl_frame!(Probe, "bica.Probe", 3);

    #[test]
    fn a_frame_of_another_schema_is_refused() {
        let mut p = Probe {
            header: FrameHeader {
                schema: 3,
                ..Default::default()
            },
        };
        assert_eq!(p.check_schema(), Ok(()));
        p.header.schema = 2;
        let e = p.check_schema().unwrap_err();
        assert_eq!(
            e,
            HeaderError::SchemaMismatch {
                frame: "bica.Probe",
                expected: 3,
                found: 2
            }
        );
        assert!(
            e.to_string().contains("schema 3") && e.to_string().contains("schema 2"),
            "{e}"
        );
    }

    #[test]
    fn producer_ids_differ_for_different_names() {
        assert_ne!(producer_id("kinect"), producer_id("limbic"));
        assert_eq!(producer_id("kinect"), producer_id("kinect"));
    }
}
