//! Words said at a mouth's position, as the Kinect's four microphones hear them.
//!
//! Each microphone m at (`MIC_X_M[m]`, 0, 0) in skeleton space hears a word said from `mouth`
//! at `start` as `s(n - start - d_m) / r_m`: r_m the mouth's distance to it in metres (at least
//! [`MIN_DISTANCE_M`]), d_m = r_m / 343 m/s in samples. The fractional part of d_m is made by a
//! windowed-sinc interpolating filter of [`INTERP_TAPS`] taps (Hann window over +-17 samples,
//! the taps normalised to a DC gain of 1). Computed from its taps (worst fractions 0.25, 0.5):
//! gain within 0.03 dB and delay within 0.001 sample up to 6.5 kHz, 0.1 dB at 7 kHz, -1.5 dB at
//! 7.5 kHz; speech has little energy that high. The mouth does not move
//! during a word. Every output sample is a function of its absolute index alone, so frames
//! stitch exactly, whatever the order they are filled in.

use bica_hw::camera::{MIC_X_M, SPEED_OF_SOUND_M_S};
use bica_shm_types::kinect::{AUDIO_CAPACITY, AUDIO_CHANNELS, KinectAudio};
use bica_shm_types::task::Word;
use glam::Vec3;

use super::bank::WordBank;
use super::noise::RoomNoise;
use super::{FULL_SCALE, MAX_WORD_SAMPLES, RATE_HZ};

/// Words that can sound at once (overlapping speakers, or a word and its echo of a repeat).
pub const MAX_WORDS_AT_ONCE: usize = 8;
/// Half the interpolating filter's length.
const HALF: usize = 16;
/// Taps of the fractional-delay filter.
pub const INTERP_TAPS: usize = 2 * HALF + 1;
/// The taps as stored: padded with zeros to a multiple of [`LANES`].
const PADDED_TAPS: usize = INTERP_TAPS.div_ceil(LANES) * LANES;
/// Partial sums per dot product: independent chains the compiler keeps in one vector register
/// (the order of the additions is fixed by the code, so results do not depend on the CPU).
const LANES: usize = 8;
/// Zeros kept before and after each clip in its slot, so every window of [`PADDED_TAPS`] that
/// touches the clip lies inside the slot's buffer.
const PAD: usize = PADDED_TAPS;
/// The nearest a mouth counts as to a microphone, metres (keeps 1/r finite).
pub const MIN_DISTANCE_M: f32 = 0.05;

/// The samples of 30 Hz frame `frame`: its first absolute sample index and how many.
pub fn frame_span(frame: u64) -> (u64, usize) {
    let rate = u128::from(RATE_HZ);
    // saturating: a frame number beyond 2^64 samples has none
    let at = |f: u128| u64::try_from(f * rate / 30).unwrap_or(u64::MAX);
    let first = at(u128::from(frame));
    let next = at(u128::from(frame) + 1);
    (first, (next - first) as usize)
}

/// One word being said, and how it reaches each microphone.
#[derive(Debug, Clone)]
struct Sounding {
    word: Word,
    /// [`PAD`] zeros, the word's `len` samples (copied in at `say`), zeros.
    samples: Vec<f32>,
    len: usize,
    /// Absolute index of the word's first sample at the mouth.
    start: u64,
    /// Per microphone: whole samples of delay, 1/r and the fractional-delay taps.
    delay: [u64; AUDIO_CHANNELS],
    gain: [f32; AUDIO_CHANNELS],
    /// Reversed and zero-padded: `taps[m][i]` weighs the i-th sample of a window starting
    /// HALF before the filter's centre.
    taps: [[f32; PADDED_TAPS]; AUDIO_CHANNELS],
    /// The first absolute index no microphone hears it at.
    end: u64,
    in_use: bool,
}

/// The Kinect's microphone array in the world: words said at mouths, plus room noise.
#[derive(Debug, Clone)]
pub struct Microphones {
    noise: RoomNoise,
    slots: Vec<Sounding>,
    /// Every sample before this has been rendered (slots ending before it may be reused).
    rendered_until: u64,
    /// Words that displaced one still sounding because all slots were busy.
    displaced: u64,
}

/// The taps that delay by `frac` (0..1) of a sample, reversed for a forward dot product: entry
/// i weighs `s[t - HALF + i]` in the output at centre t; entries past [`INTERP_TAPS`] are 0.
fn fractional_delay(frac: f64) -> [f32; PADDED_TAPS] {
    use std::f64::consts::PI;
    let mut taps = [0f64; INTERP_TAPS];
    for (j, t) in taps.iter_mut().enumerate() {
        let x = j as f64 - HALF as f64 - frac;
        let sinc = if x == 0.0 {
            1.0
        } else {
            (PI * x).sin() / (PI * x)
        };
        let window = 0.5 * (1.0 + (PI * x / (HALF as f64 + 1.0)).cos());
        *t = sinc * window;
    }
    let sum: f64 = taps.iter().sum();
    // tap j weighs s[t - (j - HALF)], which is window entry 2 HALF - j
    let mut reversed = [0f32; PADDED_TAPS];
    for (j, t) in taps.iter().enumerate() {
        reversed[2 * HALF - j] = (t / sum) as f32;
    }
    reversed
}

/// A dot product of [`PADDED_TAPS`] in [`LANES`] partial sums, added in a fixed order.
#[inline]
fn dot(taps: &[f32; PADDED_TAPS], window: &[f32; PADDED_TAPS]) -> f32 {
    let mut acc = [0f32; LANES];
    for (t, w) in taps.chunks_exact(LANES).zip(window.chunks_exact(LANES)) {
        for l in 0..LANES {
            acc[l] += t[l] * w[l];
        }
    }
    ((acc[0] + acc[1]) + (acc[2] + acc[3])) + ((acc[4] + acc[5]) + (acc[6] + acc[7]))
}

impl Microphones {
    /// An array with room noise of RMS `room_noise_level` (relative to full scale:
    /// [`super::ROOM_NOISE_DEFAULT`] is -60 dBFS; negative or not finite is silence) seeded by
    /// `seed`. Allocates all it will use.
    pub fn new(seed: u64, room_noise_level: f32) -> Microphones {
        let idle = Sounding {
            word: Word::ALL[0],
            samples: vec![0.0; PAD + MAX_WORD_SAMPLES + PAD],
            len: 0,
            start: 0,
            delay: [0; AUDIO_CHANNELS],
            gain: [0.0; AUDIO_CHANNELS],
            taps: [[0.0; PADDED_TAPS]; AUDIO_CHANNELS],
            end: 0,
            in_use: false,
        };
        Microphones {
            noise: RoomNoise::new(seed, room_noise_level),
            slots: vec![idle; MAX_WORDS_AT_ONCE],
            rendered_until: 0,
            displaced: 0,
        }
    }

    /// Starts `word` in `voice` from `mouth` (skeleton-space position, metres) at absolute
    /// sample index `start_sample` (16 kHz since the stream began); overlapping words mix.
    ///
    /// A voice beyond the bank's, or a mouth that is not finite, says nothing. With
    /// [`MAX_WORDS_AT_ONCE`] words still sounding, the one that would end first gives way
    /// (counted in [`displaced`](Self::displaced)).
    pub fn say(
        &mut self,
        bank: &WordBank,
        word: Word,
        voice: usize,
        mouth: Vec3,
        start_sample: u64,
    ) {
        let clip = bank.samples(word, voice);
        if clip.is_empty() || !mouth.is_finite() {
            return;
        }
        let done = self.rendered_until;
        let free = self.slots.iter().position(|s| !s.in_use || s.end <= done);
        let i = match free {
            Some(i) => i,
            None => {
                self.displaced += 1;
                (0..self.slots.len())
                    .min_by_key(|&i| self.slots[i].end)
                    .unwrap_or(0)
            }
        };
        let slot = &mut self.slots[i];
        let len = clip.len().min(MAX_WORD_SAMPLES);
        slot.samples[PAD..PAD + len].copy_from_slice(&clip[..len]);
        slot.samples[PAD + len..].fill(0.0);
        slot.word = word;
        slot.len = len;
        slot.start = start_sample;
        let mut longest = 0u64;
        for (m, &x) in MIC_X_M.iter().enumerate() {
            let r = mouth.distance(Vec3::new(x, 0.0, 0.0)).max(MIN_DISTANCE_M);
            let d = f64::from(r) / f64::from(SPEED_OF_SOUND_M_S) * f64::from(RATE_HZ);
            let whole = d.floor();
            slot.delay[m] = whole as u64;
            slot.gain[m] = 1.0 / r;
            slot.taps[m] = fractional_delay(d - whole);
            longest = longest.max(whole as u64);
        }
        slot.end = start_sample
            .saturating_add(longest)
            .saturating_add((len + HALF + 1) as u64);
        slot.in_use = true;
    }

    /// How many words are still sounding after what has been rendered.
    pub fn sounding(&self) -> usize {
        self.slots
            .iter()
            .filter(|s| s.in_use && s.end > self.rendered_until)
            .count()
    }

    /// Words cut short by a new one when [`MAX_WORDS_AT_ONCE`] were sounding.
    pub fn displaced(&self) -> u64 {
        self.displaced
    }

    /// The word being said at the mouth at absolute sample `sample` (the latest started, if
    /// words overlap), for the world's truth frame.
    pub fn saying(&self, sample: u64) -> Option<Word> {
        self.slots
            .iter()
            .filter(|s| {
                s.in_use && s.start <= sample && sample < s.start.saturating_add(s.len as u64)
            })
            .max_by_key(|s| s.start)
            .map(|s| s.word)
    }

    /// Fills `audio` with the samples of frame `frame` (30 Hz frames: samples
    /// [frame*16000/30, (frame+1)*16000/30)), each microphone delayed by its distance to the
    /// mouth and attenuated by 1/r, plus seeded room noise; sets `count` and
    /// `first_sample_index`, and zeroes the rest of each row. No allocation.
    pub fn fill(&mut self, frame: u64, audio: &mut KinectAudio) {
        let (first, count) = frame_span(frame);
        let count = count.min(AUDIO_CAPACITY);
        let mut mixed = [0f32; AUDIO_CAPACITY];
        for (m, row) in audio.samples.iter_mut().enumerate() {
            self.render(m, first, &mut mixed[..count]);
            for (out, &x) in row.iter_mut().zip(&mixed[..count]) {
                *out = to_raw(x);
            }
            row[count..].fill(0);
        }
        audio.count = count as u32;
        audio.reserved = 0;
        audio.first_sample_index = first;
        self.rendered_until = self.rendered_until.max(first.saturating_add(count as u64));
    }

    /// Microphone `mic`'s samples `first..first + out.len()` (absolute indices) as floats of
    /// full scale 1, before the conversion to raw samples: what [`fill`](Self::fill) puts in a
    /// frame, for any span. A microphone beyond the array's four hears nothing.
    pub fn render(&self, mic: usize, first: u64, out: &mut [f32]) {
        out.fill(0.0);
        if mic >= AUDIO_CHANNELS {
            return;
        }
        self.noise.add(mic, first, out);
        let end = first.saturating_add(out.len() as u64);
        for s in self.slots.iter().filter(|s| s.in_use) {
            // the word's sample t arrives at the microphone at start + delay + t, smeared over
            // +-HALF by the interpolating filter
            let arrive = s.start.saturating_add(s.delay[mic]);
            if arrive.saturating_add((s.len + HALF + 1) as u64) <= first
                || arrive >= end.saturating_add(HALF as u64)
            {
                continue;
            }
            let taps = &s.taps[mic];
            let gain = s.gain[mic];
            // output i has the filter centred on word sample t = first + i - arrive; it hears
            // the word for t in -HALF..len + HALF
            let offset = first as i128 - arrive as i128;
            let lo = (-(HALF as i128) - offset).clamp(0, out.len() as i128) as usize;
            let hi = ((s.len + HALF) as i128 - offset).clamp(0, out.len() as i128) as usize;
            if lo >= hi {
                continue;
            }
            // output lo's window starts HALF before its t, in the padded buffer (PAD >= 2 HALF
            // before the word and PADDED_TAPS after it, so no window leaves the buffer)
            let start = (PAD as i128 + lo as i128 + offset - HALF as i128) as usize;
            let windows = s.samples[start..].windows(PADDED_TAPS);
            for (y, window) in out[lo..hi].iter_mut().zip(windows) {
                if let Ok(window) = <&[f32; PADDED_TAPS]>::try_from(window) {
                    *y += gain * dot(taps, window);
                }
            }
        }
    }
}

/// A float sample (full scale 1) as the Kinect's raw i32, rounded and saturating.
fn to_raw(x: f32) -> i32 {
    // `as` saturates and maps NaN to 0
    (f64::from(x) * FULL_SCALE).round() as i32
}
