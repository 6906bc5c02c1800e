//! The words people say, on the Kinect's four microphones.
//!
//! - [`bank`]: the word bank, every [`Word`](bica_shm_types::task::Word) in several synthetic
//!   voices (espeak-ng, made by `hw/world/words/make-word-bank`, committed).
//! - [`array`]: [`Microphones`], which places words said at a mouth's position on the four
//!   microphones (each delayed by its distance, attenuated by 1/r) and fills the Kinect frame's
//!   audio.
//! - [`noise`]: the room's noise, a seeded function of the sample index.
//!
//! **Scale.** Samples inside the world are floats where 1.0 is the Kinect's raw 32-bit full
//! scale ([`FULL_SCALE`], `i32::MAX`). The bank's words are each scaled to an RMS of 0.1
//! (-20 dBFS) over the word, and a word reaches a microphone 1 m from the mouth at that level
//! (1/r beyond or within). Room noise has the RMS asked for in [`Microphones::new`]; the
//! default, [`ROOM_NOISE_DEFAULT`], is -60 dBFS. Sums beyond full scale saturate.

pub mod array;
pub mod bank;
pub mod noise;

pub use array::Microphones;
pub use bank::WordBank;

/// The raw sample value of 1.0 in the world's float samples: the Kinect's i32 full scale.
pub const FULL_SCALE: f64 = i32::MAX as f64;
/// The room noise's RMS by default, relative to full scale: -60 dBFS.
pub const ROOM_NOISE_DEFAULT: f32 = 0.001;
/// The RMS of every word in the bank, relative to full scale (-20 dBFS): the level a word
/// reaches a microphone 1 m from the mouth.
pub const WORD_RMS_AT_1M: f32 = 0.1;
/// The audio's sample rate, Hz.
pub const RATE_HZ: u32 = bica_shm_types::kinect::AUDIO_RATE_HZ as u32;
/// The longest clip the bank may hold, samples (2 s): the microphones keep room for this much
/// per word being said.
pub const MAX_WORD_SAMPLES: usize = 2 * RATE_HZ as usize;

/// A word bank that cannot be used.
#[derive(Debug, thiserror::Error)]
pub enum AudioError {
    /// The bank's file could not be read.
    #[error("word bank {origin}: {error}")]
    Io {
        /// The file.
        origin: String,
        /// Why.
        error: std::io::Error,
    },
    /// It does not start as a word bank does.
    #[error("word bank {origin}: not a word bank (its first 8 bytes are not \"BICAWORD\")")]
    NotABank {
        /// Where it came from.
        origin: String,
    },
    /// It ends before `what` (at byte `at`, `needed` bytes more than the file holds).
    #[error(
        "word bank {origin}: truncated: {what} at byte {at} needs {needed} bytes more than the {len} the file holds"
    )]
    Truncated {
        /// Where it came from.
        origin: String,
        /// The part that is missing.
        what: &'static str,
        /// Its byte offset.
        at: usize,
        /// Bytes missing.
        needed: usize,
        /// The file's length.
        len: usize,
    },
    /// Bytes follow the checksum.
    #[error("word bank {origin}: {extra} unexpected bytes after the checksum")]
    TrailingBytes {
        /// Where it came from.
        origin: String,
        /// How many.
        extra: usize,
    },
    /// A header field has a value this loader does not accept.
    #[error("word bank {origin}: {field} is {value}, expected {expected}")]
    Header {
        /// Where it came from.
        origin: String,
        /// The field.
        field: &'static str,
        /// Its value.
        value: String,
        /// What it must be.
        expected: String,
    },
    /// The words are not bica's words in id order.
    #[error(
        "word bank {origin}: word {index} is {found:?}, expected {expected:?} (the bank must hold bica_shm_types::task::Word in id order)"
    )]
    WordList {
        /// Where it came from.
        origin: String,
        /// The word's index.
        index: usize,
        /// What the bank has there.
        found: String,
        /// What it should be.
        expected: String,
    },
    /// A clip is empty or longer than [`MAX_WORD_SAMPLES`].
    #[error(
        "word bank {origin}: {word:?} in voice {voice} has {samples} samples, expected 1..={max}"
    )]
    ClipLength {
        /// Where it came from.
        origin: String,
        /// The word.
        word: String,
        /// The voice's index.
        voice: usize,
        /// Its length.
        samples: usize,
        /// The longest allowed.
        max: usize,
    },
    /// The checksum does not match: the bank is damaged.
    #[error(
        "word bank {origin}: damaged: CRC-32 {computed:#010x} of its contents does not match the stored {stored:#010x}"
    )]
    Checksum {
        /// Where it came from.
        origin: String,
        /// The stored checksum.
        stored: u32,
        /// The checksum of what is there.
        computed: u32,
    },
}
