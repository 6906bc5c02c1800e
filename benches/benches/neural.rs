//! Speed of the neural substrate, single thread: `cargo bench -p bica-bench --bench neural`.
//! Targets (issue 3): 1-D 100-cell field >= 1,000,000 steps/s; 2-D 100x100 <= 25 us/step;
//! the 1000-neuron network >= 200x real time (1 s in <= 5 ms); one limbic tick <= 150 us.

use std::time::Duration;

use criterion::{Criterion, criterion_group, criterion_main};

use bica_neural::field::{Border, FieldParams, Method, NeuralField, add_gaussian};
use bica_neural::jansen_rit::{JansenRit, JansenRitParams};
use bica_neural::network::{IzhikevichNetwork, NetworkParams};

fn field_with_bump(params: FieldParams) -> (NeuralField, Vec<f32>) {
    let mut input = vec![0.0; params.rows * params.cols];
    add_gaussian(
        &mut input,
        params.rows,
        params.cols,
        params.border,
        params.rows as f32 / 2.0,
        params.cols as f32 / 2.0,
        8.0,
        5.0,
    );
    let mut f = NeuralField::new(params).expect("valid preset");
    for _ in 0..200 {
        f.step(1.0, &input); // a formed peak: the realistic working state
    }
    (f, input)
}

fn fields(c: &mut Criterion) {
    let mut g = c.benchmark_group("field");
    for (name, method) in [
        ("fft", Method::Fft),
        ("separable", Method::Separable),
        ("recursive", Method::Recursive),
    ] {
        let (mut f, input) = field_with_bump(FieldParams {
            method,
            ..FieldParams::detection()
        });
        g.bench_function(format!("1d-100-{name}"), |b| b.iter(|| f.step(1.0, &input)));
        let (mut f, input) = field_with_bump(FieldParams {
            method,
            ..FieldParams::detection().in_2d(100, 100)
        });
        g.bench_function(format!("2d-100x100-{name}"), |b| {
            b.iter(|| f.step(1.0, &input))
        });
        for n in [100, 101] {
            let (mut f, input) = field_with_bump(FieldParams {
                method,
                border: Border::Zero,
                ..FieldParams::detection().in_2d(n, n)
            });
            g.bench_function(format!("2d-{n}x{n}-zero-border-{name}"), |b| {
                b.iter(|| f.step(1.0, &input))
            });
        }
    }
    g.finish();
}

fn network(c: &mut Criterion) {
    let mut net = IzhikevichNetwork::new(NetworkParams::default()).expect("paper parameters");
    for _ in 0..1000 {
        net.step(&[]);
    }
    c.bench_function("network-1000/1s-of-network", |b| {
        b.iter(|| {
            for _ in 0..1000 {
                net.step(&[]);
            }
        })
    });
}

fn limbic_tick(c: &mut Criterion) {
    // The limbic planes (arousal x valence, performance x reward) are not periodic: zero borders.
    // (Zero borders also let the FFT pad 101, a prime, to a fast size.)
    let zero = |p: FieldParams| FieldParams {
        border: Border::Zero,
        ..p
    };
    let (mut a2, in_a2) = field_with_bump(zero(FieldParams::detection().in_2d(101, 101)));
    let (mut b2, in_b2) = field_with_bump(zero(FieldParams::memory().in_2d(101, 101)));
    let (mut a1, in_a1) = field_with_bump(zero(FieldParams {
        cols: 101,
        ..FieldParams::detection()
    }));
    let (mut b1, in_b1) = field_with_bump(zero(FieldParams {
        cols: 101,
        ..FieldParams::memory()
    }));
    let mut net = IzhikevichNetwork::new(NetworkParams::default()).expect("paper parameters");
    let mut masses: Vec<JansenRit> = (0..3)
        .map(|_| JansenRit::new(JansenRitParams::default()).expect("defaults"))
        .collect();
    c.bench_function("limbic-tick", |b| {
        b.iter(|| {
            a2.step(1.0, &in_a2);
            b2.step(1.0, &in_b2);
            a1.step(1.0, &in_a1);
            b1.step(1.0, &in_b1);
            net.step(&[]);
            for m in &mut masses {
                m.step(0.001, 0.0);
            }
        })
    });
}

criterion_group! {
    name = benches;
    config = Criterion::default().measurement_time(Duration::from_secs(3)).warm_up_time(Duration::from_secs(1)).sample_size(30);
    targets = fields, network, limbic_tick
}
criterion_main!(benches);
