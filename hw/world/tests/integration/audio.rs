//! The microphones hear words where they are said: the delays between microphones measured by
//! cross-correlation agree with the geometry, frames stitch, the noise is seeded and at the
//! level asked for.

use bica_hw::camera::{MIC_X_M, SPEED_OF_SOUND_M_S};
use bica_shm_types::kinect::{AUDIO_CAPACITY, AUDIO_CHANNELS, KinectAudio};
use bica_shm_types::task::Word;
use bica_world::audio::array::{MAX_WORDS_AT_ONCE, frame_span};
use bica_world::audio::{FULL_SCALE, Microphones, ROOM_NOISE_DEFAULT, WordBank};
use bytemuck::Zeroable;
use glam::Vec3;
use realfft::RealFftPlanner;
use realfft::num_complex::Complex;

const RATE: f64 = 16_000.0;

/// Frames `frames` filled one after another, each microphone's valid samples concatenated (as
/// floats of full scale 1), checking that the frames tile the stream.
fn record(mics: &mut Microphones, frames: std::ops::Range<u64>) -> [Vec<f64>; AUDIO_CHANNELS] {
    let mut audio = KinectAudio::zeroed();
    let mut out: [Vec<f64>; AUDIO_CHANNELS] = Default::default();
    let mut next = None;
    for f in frames {
        mics.fill(f, &mut audio);
        let count = audio.count as usize;
        assert!(count == 533 || count == 534, "frame {f}: {count} samples");
        if let Some(n) = next {
            assert_eq!(audio.first_sample_index, n, "frame {f} does not follow on");
        }
        next = Some(audio.first_sample_index + count as u64);
        for (c, row) in audio.samples.iter().enumerate() {
            assert!(
                row[count..].iter().all(|&s| s == 0),
                "frame {f}: junk past count"
            );
            out[c].extend(row[..count].iter().map(|&s| f64::from(s) / FULL_SCALE));
        }
    }
    out
}

/// How many samples later `b` hears what `a` hears: the peak of their cross-correlation
/// (computed by FFT, interpolated 8x by zero-padding the spectrum, then a parabola through the
/// three highest points), searched within +-`max_lag` samples.
fn lag(a: &[f64], b: &[f64], max_lag: usize) -> f64 {
    const UP: usize = 8;
    let n = (a.len().max(b.len()) + max_lag + 1).next_power_of_two();
    let mut planner = RealFftPlanner::<f64>::new();
    let fft = planner.plan_fft_forward(n);
    let spectrum = |x: &[f64]| {
        let mut buf = vec![0.0; n];
        buf[..x.len()].copy_from_slice(x);
        let mut s = fft.make_output_vec();
        fft.process(&mut buf, &mut s).unwrap();
        s
    };
    let (sa, sb) = (spectrum(a), spectrum(b));
    let mut cross = vec![Complex::new(0.0, 0.0); n * UP / 2 + 1];
    for (k, c) in cross.iter_mut().enumerate().take(n / 2) {
        *c = sb[k] * sa[k].conj();
    }
    cross[0].im = 0.0;
    let ifft = planner.plan_fft_inverse(n * UP);
    let mut corr = ifft.make_output_vec();
    ifft.process(&mut cross, &mut corr).unwrap();
    let m = n * UP;
    let at = |l: i64| corr[l.rem_euclid(m as i64) as usize];
    let reach = (max_lag * UP) as i64;
    let best = (-reach..=reach)
        .max_by(|&x, &y| at(x).total_cmp(&at(y)))
        .unwrap();
    let (l, c, r) = (at(best - 1), at(best), at(best + 1));
    let offset = 0.5 * (l - r) / (l - 2.0 * c + r);
    (best as f64 + offset) / UP as f64
}

/// Where microphone `m` sits, skeleton space.
fn mic(m: usize) -> [f64; 3] {
    [f64::from(MIC_X_M[m]), 0.0, 0.0]
}

fn distance(a: [f64; 3], b: [f64; 3]) -> f64 {
    ((a[0] - b[0]).powi(2) + (a[1] - b[1]).powi(2) + (a[2] - b[2]).powi(2)).sqrt()
}

/// The delay in samples from `mouth` to microphone `m`, by the geometry.
fn geometric_delay(mouth: Vec3, m: usize) -> f64 {
    let p = [mouth.x, mouth.y, mouth.z].map(f64::from);
    distance(p, mic(m)) / f64::from(SPEED_OF_SOUND_M_S) * RATE
}

fn rms(x: &[f64]) -> f64 {
    (x.iter().map(|s| s * s).sum::<f64>() / x.len() as f64).sqrt()
}

/// Tolerance on a measured inter-microphone delay, samples (0.01 sample = 0.6 us = 0.2 mm; the
/// errors measured are below 0.002 sample, a delay rounded to whole samples misses by up to 0.5).
const DELAY_TOLERANCE: f64 = 0.01;

#[test]
fn a_word_from_the_side_reaches_each_microphone_with_the_geometrys_delay() {
    let bank = WordBank::embedded().unwrap();
    // 1.5 m away, 60 degrees off the optical axis toward +x (the side of microphone 1), a
    // little above the sensor
    let angle = 60f32.to_radians();
    let mouth = Vec3::new(1.5 * angle.sin(), 0.2, 1.5 * angle.cos());
    for (word, voice) in [(Word::Cylinder, 0), (Word::Seven, 2), (Word::Yes, 3)] {
        let mut mics = Microphones::new(11, ROOM_NOISE_DEFAULT);
        mics.say(&bank, word, voice, mouth, 1_000);
        let heard = record(&mut mics, 0..40);
        for m in 1..AUDIO_CHANNELS {
            let measured = lag(&heard[0], &heard[m], 30);
            let expected = geometric_delay(mouth, m) - geometric_delay(mouth, 0);
            eprintln!(
                "{word:?} voice {voice}, mic 1 -> mic {}: measured {measured:.4} samples, geometry {expected:.4}",
                m + 1
            );
            assert!(
                (measured - expected).abs() < DELAY_TOLERANCE,
                "{word:?} voice {voice}, mic 1 -> mic {}: measured {measured:.3} samples, geometry {expected:.3}",
                m + 1
            );
        }
        // from this side the far microphone hears it about 9 samples after the near one
        let spread = geometric_delay(mouth, 3) - geometric_delay(mouth, 0);
        assert!(spread > 8.5, "{spread}");
        // and 1/r: the louder the nearer
        for m in 1..AUDIO_CHANNELS {
            let ratio = rms(&heard[m]) / rms(&heard[0]);
            let expected = geometric_delay(mouth, 0) / geometric_delay(mouth, m);
            assert!(
                (ratio / expected - 1.0).abs() < 0.01,
                "mic {m}: {ratio} vs {expected}"
            );
        }
    }
}

#[test]
fn a_word_from_straight_ahead_arrives_together_on_symmetric_microphones() {
    let bank = WordBank::embedded().unwrap();
    let mouth = Vec3::new(0.0, 0.25, 1.2);
    let mut mics = Microphones::new(5, ROOM_NOISE_DEFAULT);
    mics.say(&bank, Word::Blue, 1, mouth, 300);
    let heard = record(&mut mics, 0..30);
    // microphones 1 and 4 sit at +-11.3 cm
    let measured = lag(&heard[0], &heard[3], 30);
    eprintln!("straight ahead, mic 1 -> mic 4: {measured:.4} samples");
    assert!(measured.abs() < DELAY_TOLERANCE, "{measured}");
    // the inner two (-3.6, -7.6 cm) are nearer the axis, so they hear it first, by a little
    for m in [1, 2] {
        let measured = lag(&heard[0], &heard[m], 30);
        let expected = geometric_delay(mouth, m) - geometric_delay(mouth, 0);
        assert!(expected < -0.05, "{expected}");
        assert!(
            (measured - expected).abs() < DELAY_TOLERANCE,
            "mic {m}: {measured} vs {expected}"
        );
    }
}

/// `x` delayed by `delay` samples (any fraction) and scaled by `gain`, by the exact band-limited
/// shift (a phase ramp on its spectrum), `len` samples long.
fn shifted(x: &[f32], delay: f64, gain: f64, len: usize) -> Vec<f64> {
    let n = (len + x.len()).next_power_of_two() * 2;
    let mut planner = RealFftPlanner::<f64>::new();
    let fft = planner.plan_fft_forward(n);
    let ifft = planner.plan_fft_inverse(n);
    let mut buf = vec![0.0; n];
    for (b, &s) in buf.iter_mut().zip(x) {
        *b = f64::from(s);
    }
    let mut s = fft.make_output_vec();
    fft.process(&mut buf, &mut s).unwrap();
    for (k, c) in s.iter_mut().enumerate() {
        let phase = -2.0 * std::f64::consts::PI * k as f64 * delay / n as f64;
        *c *= Complex::from_polar(gain / n as f64, phase);
    }
    s[0].im = 0.0;
    s[n / 2] = Complex::new(0.0, 0.0);
    let mut out = ifft.make_output_vec();
    ifft.process(&mut s, &mut out).unwrap();
    out.truncate(len);
    out
}

#[test]
fn frames_stitch_into_one_rendering_of_the_delayed_word() {
    let bank = WordBank::embedded().unwrap();
    let mouth = Vec3::new(-0.4, 0.1, 1.1);
    // start a word 40 samples before frame 3 ends: it spans frames 3-25
    let (first3, count3) = frame_span(3);
    let start = first3 + count3 as u64 - 40;
    let mut mics = Microphones::new(3, 0.0);
    mics.say(&bank, Word::Purple, 2, mouth, start);
    let heard = record(&mut mics, 0..40);
    let clip = bank.samples(Word::Purple, 2);
    for (m, got) in heard.iter().enumerate() {
        let delay = start as f64 + geometric_delay(mouth, m);
        let p = [mouth.x, mouth.y, mouth.z].map(f64::from);
        let want = shifted(clip, delay, 1.0 / distance(p, mic(m)), got.len());
        let error: Vec<f64> = got.iter().zip(&want).map(|(g, w)| g - w).collect();
        // the interpolating filter's error, relative to the word: below -50 dB (measured:
        // about -66 dB; whole-sample delays give -8 dB)
        let relative = rms(&error) / rms(&want);
        eprintln!(
            "mic {}: error against the exact shift {relative:.2e} of the word's RMS",
            m + 1
        );
        assert!(relative < 0.003, "mic {m}: error {relative}");
        // and nothing before the word arrives
        let arrive = delay.floor() as usize - 17;
        assert!(got[..arrive].iter().all(|&s| s == 0.0), "mic {m}");
        assert!(
            got[arrive..arrive + 400].iter().any(|&s| s != 0.0),
            "mic {m}"
        );
    }

    // with noise: frames concatenated are the same as one long rendering of the span
    let mut mics = Microphones::new(3, 0.01);
    mics.say(&bank, Word::Purple, 2, mouth, start);
    let mut long = vec![0f32; frame_span(40).0 as usize];
    for m in 0..AUDIO_CHANNELS {
        mics.render(m, 0, &mut long);
        let whole: Vec<f64> = long
            .iter()
            .map(|&x| (f64::from(x) * FULL_SCALE).round() / FULL_SCALE)
            .collect();
        let framed = record(&mut mics.clone(), 0..40);
        assert_eq!(framed[m], whole, "mic {m}");
    }
    // filling frames out of order, or again, gives the same frames
    let mut a = KinectAudio::zeroed();
    let mut b = KinectAudio::zeroed();
    let mut fresh = Microphones::new(3, 0.01);
    fresh.say(&bank, Word::Purple, 2, mouth, start);
    mics.fill(4, &mut a);
    fresh.fill(9, &mut b);
    fresh.fill(4, &mut b);
    assert_eq!(a.samples, b.samples);
}

#[test]
fn the_same_seed_gives_the_same_samples_and_another_seed_other_noise() {
    let bank = WordBank::embedded().unwrap();
    let mouth = Vec3::new(0.3, 0.0, 1.4);
    let run = |seed| {
        let mut mics = Microphones::new(seed, ROOM_NOISE_DEFAULT);
        mics.say(&bank, Word::Three, 1, mouth, 100);
        mics.say(&bank, Word::No, 0, mouth + Vec3::X, 2_000);
        let mut audio = KinectAudio::zeroed();
        let mut frames = Vec::new();
        for f in 0..30 {
            mics.fill(f, &mut audio);
            frames.push(audio.samples);
        }
        frames
    };
    let a = run(42);
    assert!(a == run(42));
    let b = run(43);
    // another seed: every frame differs, by noise alone (the words cancel): the difference of
    // two independent noises has sqrt(2) times their RMS
    let mut diff = Vec::new();
    for (fa, fb) in a.iter().zip(&b) {
        assert!(fa != fb);
        for c in 0..AUDIO_CHANNELS {
            diff.extend(
                fa[c][..533]
                    .iter()
                    .zip(&fb[c][..533])
                    .map(|(x, y)| (f64::from(*x) - f64::from(*y)) / FULL_SCALE),
            );
        }
    }
    let level = rms(&diff) / 2f64.sqrt();
    assert!(
        (level / f64::from(ROOM_NOISE_DEFAULT) - 1.0).abs() < 0.05,
        "{level}"
    );
}

#[test]
fn the_room_noise_has_the_level_asked_for() {
    for (seed, level) in [(1, ROOM_NOISE_DEFAULT), (2, 0.02), (3, 0.000_1)] {
        let mut mics = Microphones::new(seed, level);
        // 3 s
        let heard = record(&mut mics, 0..90);
        for (m, x) in heard.iter().enumerate() {
            let got = rms(x);
            assert!(
                (got / f64::from(level) - 1.0).abs() < 0.05,
                "seed {seed} mic {m}: RMS {got}, asked {level}"
            );
        }
        // each microphone its own noise
        let r: f64 = heard[0]
            .iter()
            .zip(&heard[1])
            .map(|(a, b)| a * b)
            .sum::<f64>()
            / (rms(&heard[0]) * rms(&heard[1]) * heard[0].len() as f64);
        assert!(r.abs() < 0.05, "correlation {r}");
    }
    // the default is -60 dBFS of the i32 full scale
    let mut audio = KinectAudio::zeroed();
    Microphones::new(9, ROOM_NOISE_DEFAULT).fill(0, &mut audio);
    let raw: f64 = audio.samples[0][..533]
        .iter()
        .map(|&s| f64::from(s).powi(2))
        .sum::<f64>()
        / 533.0;
    let dbfs = 20.0 * (raw.sqrt() / f64::from(i32::MAX)).log10();
    assert!((-61.0..=-59.0).contains(&dbfs), "{dbfs} dBFS");
}

#[test]
fn a_word_at_one_metre_has_the_banks_level_and_words_mix() {
    let bank = WordBank::embedded().unwrap();
    let clip = bank.samples(Word::Green, 0);
    let clip_rms = rms(&clip.iter().map(|&s| f64::from(s)).collect::<Vec<_>>());
    // 1 m straight ahead of microphone 1
    let mouth = Vec3::new(MIC_X_M[0], 0.0, 1.0);
    let mut mics = Microphones::new(1, 0.0);
    mics.say(&bank, Word::Green, 0, mouth, 0);
    assert_eq!(mics.saying(10), Some(Word::Green));
    assert_eq!(mics.saying(clip.len() as u64), None);
    let heard = record(&mut mics, 0..30);
    let energy: f64 = heard[0].iter().map(|s| s * s).sum();
    let level = (energy / clip.len() as f64).sqrt();
    assert!(
        (level / clip_rms - 1.0).abs() < 0.01,
        "{level} vs {clip_rms}"
    );
    assert!((0.03..=0.11).contains(&level));

    // two people at once: the sum of each alone, to the mixing's f32 rounding (a few ulps of
    // a sample near full scale, 2^-23 of it: 256 raw units)
    let other = Vec3::new(-0.5, 0.3, 2.0);
    let alone = |word, voice, at: Vec3, start| {
        let mut m = Microphones::new(1, 0.0);
        m.say(&bank, word, voice, at, start);
        let mut audio = KinectAudio::zeroed();
        (0..20)
            .map(|f| {
                m.fill(f, &mut audio);
                audio.samples
            })
            .collect::<Vec<_>>()
    };
    let a = alone(Word::Red, 0, mouth, 200);
    let b = alone(Word::Nine, 3, other, 900);
    let mut both = Microphones::new(1, 0.0);
    both.say(&bank, Word::Red, 0, mouth, 200);
    both.say(&bank, Word::Nine, 3, other, 900);
    assert_eq!(both.sounding(), 2);
    assert_eq!(both.saying(950), Some(Word::Nine));
    let mut audio = KinectAudio::zeroed();
    let mut overlapping = 0;
    for f in 0..20 {
        both.fill(f, &mut audio);
        overlapping += (0..AUDIO_CAPACITY)
            .filter(|&k| a[f as usize][0][k] != 0 && b[f as usize][0][k] != 0)
            .count();
        for c in 0..AUDIO_CHANNELS {
            for k in 0..AUDIO_CAPACITY {
                let sum = i64::from(a[f as usize][c][k]) + i64::from(b[f as usize][c][k]);
                let got = i64::from(audio.samples[c][k]);
                assert!(
                    (got - sum).abs() <= 256,
                    "frame {f} mic {c} sample {k}: {got} vs {sum}"
                );
            }
        }
    }
    assert!(
        overlapping > 1_000,
        "the words overlap for {overlapping} samples"
    );
}

#[test]
fn more_words_than_the_slots_displace_the_one_ending_first_and_bad_input_says_nothing() {
    let bank = WordBank::embedded().unwrap();
    let mut mics = Microphones::new(1, 0.0);
    let mouth = Vec3::new(0.0, 0.0, 1.0);
    for i in 0..MAX_WORDS_AT_ONCE as u64 {
        mics.say(&bank, Word::Four, 0, mouth, 100 * i);
    }
    assert_eq!((mics.sounding(), mics.displaced()), (MAX_WORDS_AT_ONCE, 0));
    mics.say(&bank, Word::Five, 0, mouth, 5_000);
    assert_eq!((mics.sounding(), mics.displaced()), (MAX_WORDS_AT_ONCE, 1));
    assert_eq!(mics.saying(50), None, "the first word gave way");
    assert_eq!(mics.saying(5_010), Some(Word::Five));

    // once rendered past, words free their slots
    let mut audio = KinectAudio::zeroed();
    for f in 0..30 {
        mics.fill(f, &mut audio);
    }
    assert_eq!(mics.sounding(), 0);

    let mut quiet = Microphones::new(1, 0.0);
    quiet.say(&bank, Word::One, bank.voices(), mouth, 0);
    quiet.say(&bank, Word::One, 0, Vec3::new(f32::NAN, 0.0, 1.0), 0);
    quiet.say(&bank, Word::One, 0, Vec3::INFINITY, 0);
    assert_eq!(quiet.sounding(), 0);
    // a mouth on a microphone is loud but finite
    quiet.say(&bank, Word::One, 0, Vec3::new(MIC_X_M[2], 0.0, 0.0), 0);
    quiet.fill(1, &mut audio);
    assert!(audio.samples.iter().flatten().any(|&s| s != 0));
    // a frame far in the future is empty, not a panic
    quiet.fill(u64::MAX, &mut audio);
    quiet.fill(u64::MAX / 1000, &mut audio);
}
