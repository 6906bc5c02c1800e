//! The word bank: every [`Word`] in several synthetic voices, 16 kHz mono.
//!
//! The committed bank (`hw/world/words/bank.bin`) is made by `hw/world/words/make-word-bank`
//! with espeak-ng; the build embeds it, so neither the build nor CI needs espeak-ng.
//!
//! File format (little-endian):
//!
//! | bytes | field |
//! |---|---|
//! | 8 | magic `BICAWORD` |
//! | 4 | version, 1 |
//! | 4 | sample rate, 16000 |
//! | 2 | voices V (at least 1) |
//! | 2 | words W (must be [`Word::ALL`]'s length) |
//! | V x (1 + n) | each voice's label: a length byte and UTF-8 |
//! | W x (1 + n) | each word's name, in [`Word`] id order |
//! | W x V x 4 | each clip's sample count, word-major (word 0 voice 0, word 0 voice 1, ...) |
//! | 2 per sample | the clips' i16 samples in the same order |
//! | 4 | CRC-32 (IEEE, as zlib and crc32fast compute it) of everything before it |

use std::path::Path;

use bica_shm_types::task::Word;

use super::{AudioError, MAX_WORD_SAMPLES, RATE_HZ};

const MAGIC: &[u8; 8] = b"BICAWORD";
const VERSION: u32 = 1;
/// The committed bank.
const EMBEDDED: &[u8] = include_bytes!("../../words/bank.bin");

/// Every [`Word`] in every voice, as 16 kHz mono samples in -1..1.
#[derive(Debug, Clone)]
pub struct WordBank {
    voices: Vec<String>,
    /// Word-major: clip `word * voices + voice`.
    clips: Vec<Vec<f32>>,
}

/// Reads the bank's fields in order, naming what is missing when it runs out.
struct Reader<'a> {
    origin: &'a str,
    bytes: &'a [u8],
    at: usize,
}

impl<'a> Reader<'a> {
    fn take(&mut self, n: usize, what: &'static str) -> Result<&'a [u8], AudioError> {
        let available = self.bytes.len() - self.at;
        if n > available {
            return Err(AudioError::Truncated {
                origin: self.origin.to_owned(),
                what,
                at: self.at,
                needed: n - available,
                len: self.bytes.len(),
            });
        }
        let part = &self.bytes[self.at..self.at + n];
        self.at += n;
        Ok(part)
    }

    fn u8(&mut self, what: &'static str) -> Result<u8, AudioError> {
        Ok(self.take(1, what)?[0])
    }

    fn u16(&mut self, what: &'static str) -> Result<u16, AudioError> {
        let b = self.take(2, what)?;
        Ok(u16::from_le_bytes([b[0], b[1]]))
    }

    fn u32(&mut self, what: &'static str) -> Result<u32, AudioError> {
        let b = self.take(4, what)?;
        Ok(u32::from_le_bytes([b[0], b[1], b[2], b[3]]))
    }

    /// A length byte and that many bytes of UTF-8.
    fn name(&mut self, what: &'static str) -> Result<String, AudioError> {
        let n = self.u8(what)? as usize;
        let at = self.at;
        let b = self.take(n, what)?;
        String::from_utf8(b.to_vec()).map_err(|_| AudioError::Header {
            origin: self.origin.to_owned(),
            field: what,
            value: format!("not UTF-8 at byte {at}"),
            expected: "UTF-8 text".to_owned(),
        })
    }
}

impl WordBank {
    /// The bank committed with the source (`hw/world/words/bank.bin`).
    pub fn embedded() -> Result<WordBank, AudioError> {
        Self::from_bytes("(embedded) hw/world/words/bank.bin", EMBEDDED)
    }

    /// A bank from a file.
    pub fn from_file(path: &Path) -> Result<WordBank, AudioError> {
        let origin = path.display().to_string();
        let bytes = bica_os::fs::read_input(
            path,
            bica_os::fs::Input {
                what: "a word bank",
                max_bytes: 64 * 1024 * 1024,
            },
        )
        .map_err(|source| AudioError::Io {
            origin: origin.clone(),
            error: source,
        })?;
        Self::from_bytes(&origin, &bytes)
    }

    /// A bank from its bytes; `origin` names it in errors. A damaged, truncated or foreign bank,
    /// or one whose words are not [`Word::ALL`] in order, is refused.
    pub fn from_bytes(origin: &str, bytes: &[u8]) -> Result<WordBank, AudioError> {
        let header = |field: &'static str, value: String, expected: String| AudioError::Header {
            origin: origin.to_owned(),
            field,
            value,
            expected,
        };
        let mut r = Reader {
            origin,
            bytes,
            at: 0,
        };
        if r.take(MAGIC.len(), "the magic")? != MAGIC {
            return Err(AudioError::NotABank {
                origin: origin.to_owned(),
            });
        }
        let version = r.u32("the version")?;
        if version != VERSION {
            return Err(header(
                "the version",
                version.to_string(),
                VERSION.to_string(),
            ));
        }
        let rate = r.u32("the sample rate")?;
        if rate != RATE_HZ {
            return Err(header(
                "the sample rate",
                format!("{rate} Hz"),
                format!("{RATE_HZ} Hz"),
            ));
        }
        let voices = r.u16("the voice count")? as usize;
        if voices == 0 {
            return Err(header("the voice count", "0".into(), "1 or more".into()));
        }
        let words = r.u16("the word count")? as usize;
        if words != Word::ALL.len() {
            return Err(header(
                "the word count",
                words.to_string(),
                Word::ALL.len().to_string(),
            ));
        }
        let mut labels = Vec::with_capacity(voices);
        for _ in 0..voices {
            labels.push(r.name("a voice's label")?);
        }
        for (index, word) in Word::ALL.iter().enumerate() {
            let found = r.name("a word's name")?;
            if found != word.name() {
                return Err(AudioError::WordList {
                    origin: origin.to_owned(),
                    index,
                    found,
                    expected: word.name().to_owned(),
                });
            }
        }
        let mut lengths = Vec::with_capacity(words * voices);
        for i in 0..words * voices {
            let n = r.u32("a clip's sample count")? as usize;
            if n == 0 || n > MAX_WORD_SAMPLES {
                return Err(AudioError::ClipLength {
                    origin: origin.to_owned(),
                    word: Word::ALL[i / voices].name().to_owned(),
                    voice: i % voices,
                    samples: n,
                    max: MAX_WORD_SAMPLES,
                });
            }
            lengths.push(n);
        }
        let mut clips = Vec::with_capacity(words * voices);
        for n in lengths {
            let raw = r.take(2 * n, "a clip's samples")?;
            let clip = raw
                .chunks_exact(2)
                .map(|b| f32::from(i16::from_le_bytes([b[0], b[1]])) / 32_768.0)
                .collect();
            clips.push(clip);
        }
        let covered = r.at;
        let stored = r.u32("the checksum")?;
        if r.at != bytes.len() {
            return Err(AudioError::TrailingBytes {
                origin: origin.to_owned(),
                extra: bytes.len() - r.at,
            });
        }
        let computed = crc32fast::hash(&bytes[..covered]);
        if computed != stored {
            return Err(AudioError::Checksum {
                origin: origin.to_owned(),
                stored,
                computed,
            });
        }
        Ok(WordBank {
            voices: labels,
            clips,
        })
    }

    /// How many voices the bank holds.
    pub fn voices(&self) -> usize {
        self.voices.len()
    }

    /// A voice's label (who it is meant to be and how espeak-ng made it), or `None` beyond
    /// [`voices`](Self::voices).
    pub fn voice_label(&self, voice: usize) -> Option<&str> {
        self.voices.get(voice).map(String::as_str)
    }

    /// `word` said in `voice`: 16 kHz mono samples in -1..1, trimmed of silence. Empty for a
    /// voice beyond [`voices`](Self::voices).
    pub fn samples(&self, word: Word, voice: usize) -> &[f32] {
        if voice >= self.voices.len() {
            return &[];
        }
        self.clips
            .get(word as usize * self.voices.len() + voice)
            .map(Vec::as_slice)
            .unwrap_or(&[])
    }

    /// The longest clip's length in samples.
    pub fn longest(&self) -> usize {
        self.clips.iter().map(Vec::len).max().unwrap_or(0)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn rms(x: &[f32]) -> f32 {
        (x.iter().map(|s| s * s).sum::<f32>() / x.len() as f32).sqrt()
    }

    #[test]
    fn every_word_is_in_every_voice_plausibly_long_and_audible() {
        let bank = WordBank::embedded().unwrap();
        assert!(bank.voices() >= 3, "{} voices", bank.voices());
        for v in 0..bank.voices() {
            assert!(!bank.voice_label(v).unwrap().is_empty());
        }
        assert_eq!(bank.voice_label(bank.voices()), None);
        for &word in Word::ALL {
            for v in 0..bank.voices() {
                let s = bank.samples(word, v);
                let secs = s.len() as f32 / RATE_HZ as f32;
                assert!((0.2..=1.5).contains(&secs), "{word:?} voice {v}: {secs} s");
                assert!(s.iter().all(|x| (-1.0..1.0).contains(x)));
                // the script scales each word to -20 dBFS RMS (less if its peak would clip)
                let level = rms(s);
                assert!(
                    (0.03..=0.11).contains(&level),
                    "{word:?} voice {v}: RMS {level}"
                );
                // speech, not a constant or a cut: it varies by more than 12 dB over 10 ms
                // chunks, and starts and ends near silence (trimmed with a margin)
                let chunks = s.chunks_exact(160).map(rms);
                let loudest = chunks.clone().fold(0.0, f32::max);
                let quietest = chunks.fold(1.0, f32::min);
                assert!(quietest < loudest / 4.0, "{word:?} voice {v}: flat");
                let ends = [s[0], s[1], s[s.len() - 2], s[s.len() - 1]];
                assert!(
                    ends.iter().all(|e| e.abs() < 0.01),
                    "{word:?} voice {v}: {ends:?}"
                );
            }
            assert!(bank.samples(word, bank.voices()).is_empty());
        }
        // the voices differ: the same word is not the same clip
        for v in 1..bank.voices() {
            assert_ne!(bank.samples(Word::Yes, 0), bank.samples(Word::Yes, v));
        }
    }

    #[test]
    fn a_damaged_truncated_or_foreign_bank_is_refused_with_what_is_wrong() {
        let good = EMBEDDED.to_vec();
        assert!(WordBank::from_bytes("good", &good).is_ok());

        // one flipped bit in the samples: the checksum catches it
        let mut flipped = good.clone();
        let middle = flipped.len() / 2;
        flipped[middle] ^= 0x10;
        let e = WordBank::from_bytes("flipped", &flipped).unwrap_err();
        assert!(matches!(e, AudioError::Checksum { .. }), "{e}");
        assert!(e.to_string().contains("flipped") && e.to_string().contains("damaged"));

        // cut anywhere: refused, never a panic
        for cut in (0..good.len()).step_by(997).chain([good.len() - 1, 8, 20]) {
            let e = WordBank::from_bytes("cut", &good[..cut]).unwrap_err();
            assert!(
                matches!(
                    e,
                    AudioError::Truncated { .. } | AudioError::NotABank { .. }
                ),
                "cut at {cut}: {e}"
            );
        }
        let e = WordBank::from_bytes("cut", &good[..good.len() - 1]).unwrap_err();
        assert!(e.to_string().contains("the checksum"), "{e}");

        let mut longer = good.clone();
        longer.push(0);
        let e = WordBank::from_bytes("longer", &longer).unwrap_err();
        assert!(
            matches!(e, AudioError::TrailingBytes { extra: 1, .. }),
            "{e}"
        );

        let mut foreign = good.clone();
        foreign[0] = b'X';
        let e = WordBank::from_bytes("foreign", &foreign).unwrap_err();
        assert!(matches!(e, AudioError::NotABank { .. }), "{e}");

        // a wrong sample rate in the header (offset 12) is named
        let mut rate = good.clone();
        rate[12..16].copy_from_slice(&22_050u32.to_le_bytes());
        let e = WordBank::from_bytes("rate", &rate).unwrap_err();
        assert!(e.to_string().contains("22050 Hz"), "{e}");

        // a renamed word ("red" -> "rod"): the list must be bica's, in order
        let at = good.windows(4).position(|w| w == b"\x03red").unwrap();
        let mut renamed = good.clone();
        renamed[at + 2] = b'o';
        let e = WordBank::from_bytes("renamed", &renamed).unwrap_err();
        assert!(e.to_string().contains("\"rod\""), "{e}");

        // random damage anywhere is refused, never a panic
        let mut state = 0x2545_f491_4f6c_dd1du64;
        for _ in 0..200 {
            state ^= state << 13;
            state ^= state >> 7;
            state ^= state << 17;
            let mut bad = good.clone();
            let i = (state % bad.len() as u64) as usize;
            bad[i] ^= 1 << (state >> 61);
            assert!(WordBank::from_bytes("random", &bad).is_err(), "byte {i}");
        }
    }

    #[test]
    fn a_bank_reads_from_a_file_and_a_missing_file_is_named() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("bank.bin");
        std::fs::write(&path, EMBEDDED).unwrap();
        let bank = WordBank::from_file(&path).unwrap();
        assert_eq!(
            bank.samples(Word::Nine, 1),
            WordBank::embedded().unwrap().samples(Word::Nine, 1)
        );
        let e = WordBank::from_file(&dir.path().join("missing.bin")).unwrap_err();
        assert!(e.to_string().contains("missing.bin"), "{e}");
    }
}
