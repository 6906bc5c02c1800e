//! The limbic tick, the handling of an event and the copy of the memories for saving never
//! allocate (a counting global allocator), on either model.

use bica_alloc_count::allocations;
use bica_limbic::substrate::{ModelKind, ModelParams};
use bica_limbic::system::{Event, LimbicParams, LimbicSystem};

#[global_allocator]
static ALLOC: bica_alloc_count::Counting = bica_alloc_count::Counting;

#[test]
fn events_and_ticks_do_not_allocate() {
    for kind in ModelKind::ALL {
        let mut s = LimbicSystem::new(LimbicParams {
            model: ModelParams::of(kind),
            ..LimbicParams::default()
        })
        .unwrap();
        let event = |k: usize| Event {
            response_time_s: 0.5 + (k % 4) as f32,
            gesture_error: 2.0 + 10.0 * (k % 3) as f32,
            correct: k.is_multiple_of(2),
        };
        // warm up: the first events and a choice
        s.perceive(&event(0));
        for _ in 0..400 {
            s.step(1.0);
        }
        let mut decided = 0;
        let mut memories = s.empty_memories();
        let n = allocations(|| {
            for k in 1..40 {
                s.perceive(&event(k));
                for _ in 0..350 {
                    decided += usize::from(s.step(1.0).decided_now);
                }
                s.copy_memories(&mut memories);
            }
        });
        assert_eq!(
            n, 0,
            "{kind:?}: allocations in 39 events, their ticks and memory copies"
        );
        assert_eq!(decided, 39, "every event led to a choice");
    }
}
