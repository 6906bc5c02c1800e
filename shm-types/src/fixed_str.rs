//! A fixed-capacity UTF-8 string that can live in shared memory.

use bytemuck::{Pod, Zeroable};
use iceoryx2::prelude::ZeroCopySend;

/// Up to `N` bytes of UTF-8 text, zero-padded. Text longer than `N` is cut at a character
/// boundary, so reading it back always gives valid UTF-8.
#[repr(C)]
#[derive(Clone, Copy, PartialEq, Eq, Zeroable, ZeroCopySend)]
pub struct FixedStr<const N: usize> {
    bytes: [u8; N],
}

// SAFETY: the only field is a byte array: no padding, every bit pattern valid, `Copy`, `'static`.
// (bytemuck cannot derive `Pod` for a generic `repr(C)` struct, and iceoryx2's derive needs
// `repr(C)`, so the one-line proof is written by hand.)
unsafe impl<const N: usize> Pod for FixedStr<N> {}

impl<const N: usize> FixedStr<N> {
    /// The empty string.
    pub const fn empty() -> Self {
        Self { bytes: [0; N] }
    }

    /// Builds from `text`, cutting it to the capacity at a character boundary.
    pub fn new(text: &str) -> Self {
        let mut s = Self::empty();
        s.set(text);
        s
    }

    /// Replaces the content with `text`, cut to the capacity at a character boundary.
    pub fn set(&mut self, text: &str) {
        let mut len = text.len().min(N);
        while !text.is_char_boundary(len) {
            len -= 1;
        }
        self.bytes = [0; N];
        self.bytes[..len].copy_from_slice(&text.as_bytes()[..len]);
    }

    /// The text up to the first zero byte. Bytes that are not UTF-8 (only possible if a foreign
    /// writer put them there) end the text at the last valid character.
    pub fn as_str(&self) -> &str {
        let len = self.bytes.iter().position(|&b| b == 0).unwrap_or(N);
        match core::str::from_utf8(&self.bytes[..len]) {
            Ok(s) => s,
            Err(e) => {
                // The prefix up to `valid_up_to` is valid UTF-8 by definition.
                core::str::from_utf8(&self.bytes[..e.valid_up_to()]).unwrap_or_default()
            }
        }
    }

    /// True when no text is stored.
    pub fn is_empty(&self) -> bool {
        self.bytes[0] == 0
    }
}

impl<const N: usize> Default for FixedStr<N> {
    fn default() -> Self {
        Self::empty()
    }
}

impl<const N: usize> core::fmt::Debug for FixedStr<N> {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        write!(f, "{:?}", self.as_str())
    }
}

impl<const N: usize> core::fmt::Display for FixedStr<N> {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        f.write_str(self.as_str())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn round_trips_short_text() {
        let s = FixedStr::<8>::new("kinect");
        assert_eq!(s.as_str(), "kinect");
        assert!(!s.is_empty());
    }

    #[test]
    fn cuts_long_text_at_a_char_boundary() {
        // "é" is two bytes: a cut at 5 bytes would split the third "é".
        let s = FixedStr::<5>::new("ééé");
        assert_eq!(s.as_str(), "éé");
    }

    #[test]
    fn invalid_bytes_end_the_text() {
        let mut s: FixedStr<6> = bytemuck::Zeroable::zeroed();
        bytemuck::bytes_of_mut(&mut s).copy_from_slice(&[b'o', b'k', 0xff, b'x', 0, 0]);
        assert_eq!(s.as_str(), "ok");
    }
}
