//! Saying words and filling frames allocate nothing after construction.

use bica_alloc_count::allocations;
use bica_shm_types::kinect::KinectAudio;
use bica_shm_types::task::Word;
use bica_world::audio::{Microphones, ROOM_NOISE_DEFAULT, WordBank};
use bytemuck::Zeroable;
use glam::Vec3;

#[test]
fn saying_and_filling_do_not_allocate() {
    let bank = WordBank::embedded().unwrap();
    let mut mics = Microphones::new(4, ROOM_NOISE_DEFAULT);
    let mut audio = Box::new(KinectAudio::zeroed());
    let n = allocations(|| {
        for f in 0..60u64 {
            if f % 7 == 0 {
                // more than the slots hold over the run: words displace each other too
                let word = Word::ALL[f as usize % Word::ALL.len()];
                let mouth = Vec3::new(0.1 * f as f32 - 3.0, 0.2, 1.5);
                mics.say(
                    &bank,
                    word,
                    f as usize % bank.voices(),
                    mouth,
                    f * 533 + 100,
                );
                mics.say(&bank, word, 0, -mouth, f * 533);
            }
            mics.fill(f, &mut audio);
        }
    });
    assert_eq!(n, 0);
    // the run did render words
    assert!(
        audio.samples[0][..audio.count as usize]
            .iter()
            .any(|&s| s.unsigned_abs() > 1 << 24)
    );
}
