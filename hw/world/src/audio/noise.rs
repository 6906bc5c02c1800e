//! The room's noise at each microphone: seeded, and a pure function of (seed, microphone,
//! sample index), so frames stitch, a frame rendered twice is the same, and skipping frames
//! changes nothing after them.
//!
//! Each microphone hears its own noise (a diffuse field is nearly uncorrelated between
//! microphones several centimetres apart above a few hundred Hz): white Gaussian noise drawn
//! per sample from a counter-based generator (SplitMix64 keyed by seed, microphone and index),
//! coloured by a short low-pass FIR (room noise is mostly low: ventilation, traffic, hum), and
//! scaled so its RMS is the level asked for.

use rand::SeedableRng;
use rand_distr::{Distribution, StandardNormal};
use rand_xoshiro::SplitMix64;

/// Taps of the colouring filter.
pub const TAPS: usize = 17;
/// Its cut-off, Hz.
pub const CUTOFF_HZ: f64 = 2_000.0;

/// Room noise of a given RMS, for any microphone and sample.
#[derive(Debug, Clone)]
pub struct RoomNoise {
    seed: u64,
    /// Filter taps scaled so the output's RMS is the level (white input of unit variance).
    taps: [f32; TAPS],
}

impl RoomNoise {
    /// Noise of RMS `level` (relative to full scale). A level that is negative or not finite is
    /// taken as 0: silence.
    pub fn new(seed: u64, level: f32) -> RoomNoise {
        let level = if level.is_finite() {
            level.max(0.0)
        } else {
            0.0
        };
        // Hann-windowed sinc low-pass
        let mut taps = [0f64; TAPS];
        let mid = (TAPS / 2) as f64;
        let wc = CUTOFF_HZ / f64::from(super::RATE_HZ); // cycles per sample
        for (j, t) in taps.iter_mut().enumerate() {
            let k = j as f64 - mid;
            let sinc = if k == 0.0 {
                2.0 * wc
            } else {
                (2.0 * std::f64::consts::PI * wc * k).sin() / (std::f64::consts::PI * k)
            };
            let window = 0.5 * (1.0 + (std::f64::consts::PI * k / (mid + 1.0)).cos());
            *t = sinc * window;
        }
        // unit-variance white noise through the filter has variance sum(h^2)
        let power: f64 = taps.iter().map(|t| t * t).sum();
        let scale = f64::from(level) / power.sqrt();
        RoomNoise {
            seed,
            taps: taps.map(|t| (t * scale) as f32),
        }
    }

    /// The white sample that microphone `mic` draws at `index`.
    fn white(&self, mic: usize, index: u64) -> f32 {
        // distinct keys per (seed, mic, index); SplitMix64 scrambles them
        let key = self
            .seed
            .wrapping_mul(0x9e37_79b9_7f4a_7c15)
            .wrapping_add((mic as u64) << 56)
            ^ index;
        let mut rng = SplitMix64::seed_from_u64(key);
        StandardNormal.sample(&mut rng)
    }

    /// Adds microphone `mic`'s noise for samples `first..first + out.len()` to `out`.
    pub fn add(&self, mic: usize, first: u64, out: &mut [f32]) {
        if self.taps.iter().all(|&t| t == 0.0) {
            return;
        }
        // the taps reversed and zero-padded for a forward dot product in LANES partial sums
        let mut taps = [0f32; PADDED];
        for (k, &t) in self.taps.iter().enumerate() {
            taps[TAPS - 1 - k] = t;
        }
        // white samples for a chunk and the TAPS - 1 before it (indices before the stream
        // wrap around harmlessly: they are just other noise)
        let mut white = [0f32; CHUNK + PADDED];
        for (c, chunk) in out.chunks_mut(CHUNK).enumerate() {
            let at = first.wrapping_add((c * CHUNK) as u64);
            let from = at.wrapping_sub((TAPS - 1) as u64);
            for (k, w) in white[..chunk.len() + TAPS - 1].iter_mut().enumerate() {
                *w = self.white(mic, from.wrapping_add(k as u64));
            }
            for (n, y) in chunk.iter_mut().enumerate() {
                let window = &white[n..n + PADDED];
                let mut acc = [0f32; LANES];
                for (t, w) in taps.chunks_exact(LANES).zip(window.chunks_exact(LANES)) {
                    for l in 0..LANES {
                        acc[l] += t[l] * w[l];
                    }
                }
                *y += ((acc[0] + acc[1]) + (acc[2] + acc[3]))
                    + ((acc[4] + acc[5]) + (acc[6] + acc[7]));
            }
        }
    }
}

/// Output samples made per batch of white samples.
const CHUNK: usize = 256;
/// Partial sums per dot product (fixed order: the same result on every CPU).
const LANES: usize = 8;
/// The taps padded with zeros to a multiple of [`LANES`].
const PADDED: usize = TAPS.div_ceil(LANES) * LANES;

#[cfg(test)]
mod tests {
    use super::*;

    fn noise(seed: u64, level: f32, mic: usize, first: u64, n: usize) -> Vec<f32> {
        let mut out = vec![0.0; n];
        RoomNoise::new(seed, level).add(mic, first, &mut out);
        out
    }

    #[test]
    fn the_noise_has_the_rms_asked_for_and_is_low_heavy() {
        for (seed, level) in [(1, 0.001f32), (2, 0.01), (3, 0.2)] {
            let x = noise(seed, level, 2, 1000, 3 * 16_000);
            let rms = (x.iter().map(|s| f64::from(*s).powi(2)).sum::<f64>() / x.len() as f64).sqrt()
                as f32;
            assert!((rms / level - 1.0).abs() < 0.05, "{level}: {rms}");
            // low-passed: successive samples are strongly correlated (white noise: ~0)
            let lag1: f64 = x.windows(2).map(|w| f64::from(w[0] * w[1])).sum::<f64>()
                / x.iter().map(|s| f64::from(s * s)).sum::<f64>();
            assert!(lag1 > 0.5, "lag-1 correlation {lag1}");
        }
        assert!(noise(1, 0.0, 0, 0, 100).iter().all(|&s| s == 0.0));
        assert!(noise(1, f32::NAN, 0, 0, 100).iter().all(|&s| s == 0.0));
        assert!(noise(1, -1.0, 0, 0, 100).iter().all(|&s| s == 0.0));
    }

    #[test]
    fn the_noise_depends_only_on_seed_mic_and_index() {
        let long = noise(7, 0.01, 1, 500, 2000);
        let late = noise(7, 0.01, 1, 1234, 100);
        assert_eq!(&long[734..834], &late[..]);
        assert_ne!(noise(7, 0.01, 0, 500, 100), long[..100]);
        assert_ne!(noise(8, 0.01, 1, 500, 100), long[..100]);
    }
}
