//! What filling one Kinect frame's audio costs: `cargo bench -p bica-world --bench audio`.
//! The baseline is a frame of room noise alone; then one new word every 8 frames ("cylinder",
//! 21 frames long: 2-3 words sounding), and 8 new words every 8 frames (always
//! `MAX_WORDS_AT_ONCE` sounding, the most there can be), each from its own mouth.

use criterion::{Criterion, criterion_group, criterion_main};

use bica_shm_types::kinect::KinectAudio;
use bica_shm_types::task::Word;
use bica_world::audio::array::MAX_WORDS_AT_ONCE;
use bica_world::audio::{Microphones, ROOM_NOISE_DEFAULT, WordBank};
use bytemuck::Zeroable;
use glam::Vec3;

fn fill(c: &mut Criterion) {
    let bank = WordBank::embedded().expect("the committed bank loads");
    let mut audio = Box::new(KinectAudio::zeroed());
    let mut g = c.benchmark_group("audio-fill");
    for words in [0, 1, MAX_WORDS_AT_ONCE] {
        let mut mics = Microphones::new(1, ROOM_NOISE_DEFAULT);
        let mut frame = 0u64;
        g.bench_function(format!("{words}-new-words-every-8-frames"), |b| {
            b.iter(|| {
                if frame.is_multiple_of(8) {
                    let start = frame * 16_000 / 30;
                    for i in 0..words {
                        let mouth = Vec3::new(i as f32 * 0.2 - 0.8, 0.1, 1.5);
                        mics.say(&bank, Word::Cylinder, i % bank.voices(), mouth, start);
                    }
                }
                mics.fill(frame, &mut audio);
                frame += 1;
            })
        });
    }
    g.finish();
}

criterion_group!(benches, fill);
criterion_main!(benches);
