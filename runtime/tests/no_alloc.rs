//! The hot path never allocates: the periodic loop with its statistics hand-over, and publishing
//! and receiving frames, checked with a counting global allocator.

use bica_alloc_count::allocations;
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};

use bica_rt_config::OverrunPolicy;
use bica_runtime::clock::now_ns;
use bica_runtime::periodic::{LiveCounters, PeriodicLoop};
use bica_runtime::stats::{TickStats, stats_channel};
use iceoryx2::prelude::ZeroCopySend;

#[global_allocator]
static ALLOC: bica_alloc_count::Counting = bica_alloc_count::Counting;

/// Allocations (and frees) made by this thread while `f` runs.

#[test]
fn the_periodic_loop_does_not_allocate() {
    let (tx, rx) = stats_channel();
    let (etx, _erx) = crossbeam_channel::bounded(64);
    let stop = Arc::new(AtomicBool::new(false));
    // flush every 5 ticks so the hand-over runs many times
    let mut l = PeriodicLoop::new(
        500_000,
        500_000,
        OverrunPolicy::Skip,
        2_500_000,
        tx,
        etx,
        Arc::new(LiveCounters::default()),
        stop.clone(),
    );
    let housekeeping = {
        let stop = stop.clone();
        std::thread::spawn(move || {
            let mut totals = TickStats::new();
            while !stop.load(Ordering::Relaxed) {
                rx.drain_into(&mut totals);
                std::thread::sleep(std::time::Duration::from_millis(1));
            }
            rx.drain_into(&mut totals);
            totals.ticks
        })
    };
    let mut ticks = 0;
    let n = allocations(|| {
        ticks = l
            .run::<()>(now_ns(), |t| {
                if t.index == 199 {
                    stop.store(true, Ordering::Relaxed);
                }
                Ok(())
            })
            .unwrap();
    });
    assert_eq!(ticks, 200);
    assert_eq!(n, 0, "the loop allocated {n} times");
    assert!(housekeeping.join().unwrap() > 0);
}

/// iceoryx2 0.10 puts the shared state of each loaned sample in a reference-counted box (its
/// issue #101 tracks a custom allocator for it): one small allocation and its free per publish,
/// served from the allocator's per-thread cache. This test pins that bound, so any further
/// allocation on the send or receive path fails it, and receiving allocates nothing at all.
#[test]
fn publishing_allocates_one_small_object_per_frame_and_receiving_none() {
    let config = bica_rt_config::load_str(
        "t",
        &format!("[ipc]\nprefix = \"na{}_\"\n", std::process::id()),
    )
    .unwrap();
    let ipc = bica_runtime::Ipc::new(&config.ipc, "no-alloc").unwrap();
    let stream = config.stream("health").unwrap();
    let mut publisher = ipc
        .publisher::<bica_shm_types::HealthFrame>(stream)
        .unwrap();
    let mut subscriber = ipc
        .subscriber::<bica_shm_types::HealthFrame>(stream)
        .unwrap();
    // the first send connects the subscriber: set-up work, not the steady state
    publisher.publish(now_ns(), |_| {}).unwrap();
    while subscriber.receive().unwrap().is_some() {}

    const FRAMES: u64 = 100;
    let sent = allocations(|| {
        for i in 0..FRAMES {
            publisher.publish(now_ns(), |h| h.ticks = i).unwrap();
        }
    });
    let mut received = 0;
    let got = allocations(|| {
        while let Some(s) = subscriber.receive().unwrap() {
            assert!(s.payload().ticks < FRAMES);
            received += 1;
        }
    });
    assert_eq!(
        received,
        (FRAMES as usize).min(stream.subscriber_buffer),
        "the subscriber buffer holds the newest frames"
    );
    assert!(
        sent <= 2 * FRAMES,
        "publishing {FRAMES} frames made {sent} allocations and frees"
    );
    assert_eq!(got, 0, "receiving allocated {got} times");
}

/// A health frame as a build with another schema writes it: same iceoryx2 type name and size.
#[repr(C)]
#[derive(Debug, Clone, Copy, bytemuck::Pod, bytemuck::Zeroable, ZeroCopySend)]
#[type_name("bica.HealthFrame")]
struct ForeignHealth {
    header: bica_shm_types::FrameHeader,
    rest: [u8; std::mem::size_of::<bica_shm_types::HealthFrame>() - 32],
}

/// Frames of another schema are dropped and counted without an allocation, and never end a
/// read: the good frames around them still arrive.
#[test]
fn dropping_frames_of_another_schema_allocates_nothing_and_stops_nothing() {
    use bica_shm_types::Frame;
    use iceoryx2::prelude::ServiceName;

    let config = bica_rt_config::load_str(
        "t",
        &format!(
            "[ipc]\nprefix = \"nb{}_\"\n[streams.health]\nsubscriber_buffer = 64\nmax_publishers = 2\n",
            std::process::id()
        ),
    )
    .unwrap();
    let ipc = bica_runtime::Ipc::new(&config.ipc, "no-alloc-bad").unwrap();
    let stream = config.stream("health").unwrap();
    let mut good = ipc
        .publisher::<bica_shm_types::HealthFrame>(stream)
        .unwrap();
    let mut subscriber = ipc
        .subscriber::<bica_shm_types::HealthFrame>(stream)
        .unwrap();
    let foreign = ipc
        .node()
        .service_builder(&ServiceName::new(&stream.service).unwrap())
        .publish_subscribe::<ForeignHealth>()
        .open()
        .unwrap()
        .publisher_builder()
        .create()
        .unwrap();
    let bad = |k: u32| {
        let mut f: ForeignHealth = bytemuck::Zeroable::zeroed();
        f.header.schema = bica_shm_types::HealthFrame::SCHEMA + 1 + k;
        f
    };
    // connect both publishers first: set-up work
    good.publish(now_ns(), |_| {}).unwrap();
    foreign.send_copy(bad(0)).unwrap();
    while subscriber.receive().unwrap().is_some() {}
    let rejected = subscriber.rejected();
    let dropped = bica_runtime::faults::faults().counts().dropped_frames;

    for i in 0..10u64 {
        foreign.send_copy(bad(i as u32)).unwrap();
        good.publish(now_ns(), |h| h.ticks = i).unwrap();
        foreign.send_copy(bad(7)).unwrap();
    }
    let mut ticks = Vec::with_capacity(64);
    let got = allocations(|| {
        while let Some(s) = subscriber.receive().unwrap() {
            ticks.push(s.payload().ticks);
        }
    });
    assert_eq!(ticks, (0..10).collect::<Vec<u64>>());
    assert_eq!(subscriber.rejected() - rejected, 20);
    assert!(bica_runtime::faults::faults().counts().dropped_frames - dropped >= 20);
    assert_eq!(got, 0, "receiving past bad frames allocated {got} times");
}
