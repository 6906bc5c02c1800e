//! The limbic tick, the handling of an event and the copy of the memories for saving never
//! allocate (a counting global allocator), on either model and at each tick length the tissue
//! handles differently: 1 ms, several network steps a tick (2 ms), one every few ticks (0.5 ms).

use bica_alloc_count::allocations;
use bica_limbic::substrate::{ModelKind, ModelParams};
use bica_limbic::system::{Event, LimbicParams, LimbicSystem};

#[test]
fn events_and_ticks_do_not_allocate() {
    // (period, events): fewer at the other periods, whose ticks share the 1 ms code but the
    // tissue's stepping
    for (period_us, events) in [(1000, 40), (2000, 8), (500, 8)] {
        for kind in ModelKind::ALL {
            let params = LimbicParams {
                model: ModelParams::of(kind),
                ..LimbicParams::default()
            };
            let mut s = LimbicSystem::with_period(params, period_us).unwrap();
            let dt = s.period_ms();
            let ticks = |ms: u64| ms * 1000 / period_us;
            let event = |k: usize| Event {
                response_time_s: 0.5 + (k % 4) as f32,
                gesture_error: 2.0 + 10.0 * (k % 3) as f32,
                correct: k.is_multiple_of(2),
            };
            // warm up: the first events and a choice
            s.perceive(&event(0));
            for _ in 0..ticks(400) {
                s.step(dt);
            }
            let mut decided = 0;
            let mut memories = s.empty_memories();
            let n = allocations(|| {
                for k in 1..events {
                    s.perceive(&event(k));
                    for _ in 0..ticks(350) {
                        decided += usize::from(s.step(dt).decided_now);
                    }
                    s.copy_memories(&mut memories);
                }
            });
            assert_eq!(
                n,
                0,
                "{kind:?} at {period_us} us: allocations in {} events, their ticks and memory \
                 copies",
                events - 1
            );
            assert_eq!(decided, events - 1, "every event led to a choice");
        }
    }
}
