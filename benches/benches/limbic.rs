//! The limbic system's tick (`LimbicSystem::step`: three regions' fields, the 1000-neuron
//! tissue, three masses) and a tick with an event (`perceive`, whose map training runs then).
//! The daemon's deadline histogram under load comes from the daemon itself.

use bica_limbic::system::{Event, LimbicParams, LimbicSystem};
use criterion::{Criterion, criterion_group, criterion_main};

fn limbic(c: &mut Criterion) {
    let mut s = LimbicSystem::new(LimbicParams::default()).expect("default parameters");
    let event = |k: u32| Event {
        response_time_s: 0.5 + (k % 4) as f32,
        gesture_error: 2.0 + 10.0 * (k % 3) as f32,
        correct: !k.is_multiple_of(3),
    };
    // a session under way: memories and peaks formed
    for k in 0..20 {
        s.perceive(&event(k));
        for _ in 0..500 {
            s.step(1.0);
        }
    }
    c.bench_function("limbic-system/tick", |b| b.iter(|| s.step(1.0)));
    let mut k = 0;
    c.bench_function("limbic-system/tick-with-event", |b| {
        b.iter(|| {
            k += 1;
            s.perceive(&event(k));
            s.step(1.0)
        })
    });
}

criterion_group!(benches, limbic);
criterion_main!(benches);
