//! Measurements of simulated activity: spectra of population signals and band powers.

use rustfft::FftPlanner;
use rustfft::num_complex::Complex;

/// Power spectrum of `signal` sampled at `rate_hz`, averaged over consecutive segments of
/// `segment` samples (Bartlett's method, mean removed per segment). Entry k is the power at
/// `k * rate_hz / segment` Hz, for k in 0..segment/2.
pub fn power_spectrum(signal: &[f64], segment: usize) -> Vec<f64> {
    let segment = segment.max(2);
    let mut power = vec![0.0; segment / 2];
    let fft = FftPlanner::new().plan_fft_forward(segment);
    let mut buf = vec![Complex::new(0.0, 0.0); segment];
    for chunk in signal.chunks_exact(segment) {
        let mean = chunk.iter().sum::<f64>() / segment as f64;
        for (b, &x) in buf.iter_mut().zip(chunk) {
            *b = Complex::new(x - mean, 0.0);
        }
        fft.process(&mut buf);
        for (p, b) in power.iter_mut().zip(&buf) {
            *p += b.norm_sqr();
        }
    }
    power
}

/// Mean power between `lo_hz` and `hi_hz` (inclusive) of a spectrum from [`power_spectrum`].
pub fn band_power(spectrum: &[f64], rate_hz: f64, segment: usize, lo_hz: f64, hi_hz: f64) -> f64 {
    let bin = rate_hz / segment as f64;
    let (lo, hi) = (
        (lo_hz / bin).ceil() as usize,
        ((hi_hz / bin).floor() as usize).min(spectrum.len() - 1),
    );
    if lo > hi {
        return 0.0;
    }
    spectrum[lo..=hi].iter().sum::<f64>() / (hi - lo + 1) as f64
}

/// The frequency (Hz) of the largest power above `min_hz`.
pub fn peak_frequency(spectrum: &[f64], rate_hz: f64, segment: usize, min_hz: f64) -> f64 {
    let bin = rate_hz / segment as f64;
    let start = (min_hz / bin).ceil() as usize;
    let k = (start..spectrum.len())
        .max_by(|&a, &b| spectrum[a].total_cmp(&spectrum[b]))
        .unwrap_or(0);
    k as f64 * bin
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_sine_peaks_at_its_frequency() {
        let signal: Vec<f64> = (0..4000)
            .map(|t| (t as f64 * 0.001 * 10.0 * std::f64::consts::TAU).sin())
            .collect();
        let s = power_spectrum(&signal, 1000);
        assert_eq!(peak_frequency(&s, 1000.0, 1000, 1.0), 10.0);
        assert!(
            band_power(&s, 1000.0, 1000, 8.0, 12.0)
                > 100.0 * band_power(&s, 1000.0, 1000, 30.0, 60.0)
        );
    }
}
