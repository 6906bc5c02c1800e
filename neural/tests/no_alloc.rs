//! No `step` of the neural substrate allocates, checked with a counting global allocator.

use bica_alloc_count::allocations;
use bica_neural::field::{Border, FieldParams, Method, NeuralField};
use bica_neural::hodgkin_huxley::{HodgkinHuxley, HodgkinHuxleyParams};
use bica_neural::izhikevich::{CellType, Population, Scheme};
use bica_neural::jansen_rit::{JansenRit, JansenRitParams};
use bica_neural::network::{IzhikevichNetwork, NetworkParams};
use bica_neural::synapse::{SynapseParams, Synapses, WienerNoise};

#[global_allocator]
static ALLOC: bica_alloc_count::Counting = bica_alloc_count::Counting;

#[test]
fn field_steps_do_not_allocate() {
    for method in [Method::Separable, Method::Fft, Method::Recursive] {
        for border in [Border::Circular, Border::Zero] {
            for (rows, cols) in [(1, 100), (30, 40)] {
                let mut p = FieldParams {
                    method,
                    border,
                    noise: 1.0,
                    ..FieldParams::detection().in_2d(rows, cols)
                };
                p.kernel.global = -0.1;
                let mut f = NeuralField::new(p).unwrap();
                let input = vec![3.0; rows * cols];
                f.step(1.0, &input);
                let n = allocations(|| {
                    for _ in 0..20 {
                        f.step(1.0, &input);
                    }
                });
                assert_eq!(n, 0, "{method:?} {border:?} {rows}x{cols}");
            }
        }
    }
}

#[test]
fn spiking_mass_and_synapse_steps_do_not_allocate() {
    let mut net = IzhikevichNetwork::new(NetworkParams::default()).unwrap();
    let mut sparse = IzhikevichNetwork::new(NetworkParams {
        connection_probability: 0.1,
        ..Default::default()
    })
    .unwrap();
    let mut pop = Population::uniform(
        10,
        CellType::Chattering.params(),
        Scheme::Euler { substeps: 10 },
    )
    .unwrap();
    let mut fired = Vec::with_capacity(10);
    let mut jr = JansenRit::new(JansenRitParams::default()).unwrap();
    let mut hh = HodgkinHuxley::new(HodgkinHuxleyParams::default()).unwrap();
    let mut syn = Synapses::new(
        SynapseParams {
            pre: 5,
            post: 10,
            tau_ms: 10.0,
        },
        0.0,
    )
    .unwrap();
    let mut noise = WienerNoise::new(1.0, 1).unwrap();
    let mut rng = bica_neural::noise::rng(1);
    let mut current = vec![10.0; 10];
    net.step(&[]);
    let n = allocations(|| {
        for _ in 0..100 {
            net.step(&[]);
            sparse.step(&[]);
            pop.step(1.0, &current, &mut fired);
            jr.step(0.001, 0.0);
            hh.step(0.01, 10.0);
            syn.decay(1.0);
            syn.poisson(&[20.0; 5], 1.0, &mut rng);
            syn.add_current(&pop.v, &mut current);
            noise.add(1.0, &mut current);
        }
    });
    assert_eq!(n, 0);
}
