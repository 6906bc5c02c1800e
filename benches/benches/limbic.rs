//! The limbic system's tick (`LimbicSystem::step`: three regions' planes, the 1000-neuron
//! tissue, three masses) and a tick with an event (`perceive`, whose map training runs then),
//! on each model. The deadline histogram under load comes from `bica bench limbic`.

use bica_limbic::substrate::{ModelKind, ModelParams};
use bica_limbic::system::{Event, LimbicParams, LimbicSystem};
use criterion::{Criterion, criterion_group, criterion_main};

fn limbic(c: &mut Criterion) {
    for kind in ModelKind::ALL {
        on(c, kind);
    }
}

fn on(c: &mut Criterion, kind: ModelKind) {
    let params = LimbicParams {
        model: ModelParams::of(kind),
        ..LimbicParams::default()
    };
    let mut s = LimbicSystem::new(params).expect("default parameters");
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
    let name = kind.name();
    c.bench_function(&format!("limbic-system/{name}/tick"), |b| {
        b.iter(|| s.step(1.0))
    });
    let mut k = 0;
    c.bench_function(&format!("limbic-system/{name}/tick-with-event"), |b| {
        b.iter(|| {
            k += 1;
            s.perceive(&event(k));
            s.step(1.0)
        })
    });
}

criterion_group!(benches, limbic);
criterion_main!(benches);
