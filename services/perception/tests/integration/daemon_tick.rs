//! The daemon's task in-process over real iceoryx2: world frames published on the Kinect stream
//! come out as percepts with the child's answer to a standing request, a tick without a new
//! frame publishes nothing, a frame without images is dropped and counted, and a warm tick allocates only
//! what iceoryx2 allocates per published sample (one small object and its free; its issue #101,
//! pinned by `bica-runtime`'s `no_alloc` test).

use bica_alloc_count::allocations;
use bica_perception_lab::play::{ChildProfile, scene};
use bica_runtime::clock::now_ns;
use bica_runtime::daemon::Setup;
use bica_runtime::faults::{FaultKind, faults};
use bica_runtime::{Task, Tick};
use bica_shm_types::percept::NONE;
use bica_shm_types::task::{Asker, Game, Gesture};
use bica_shm_types::{KinectFrame, PerceptFrame, TaskRequest, WorldTruth};
use bica_world::world::World;

fn tick(k: u64) -> Tick {
    let t = now_ns();
    Tick {
        index: k,
        planned_ns: t,
        woke_ns: t,
    }
}

#[test]
fn the_tick_turns_kinect_frames_into_percepts_without_allocating() {
    let config = bica_rt_config::load_str(
        "t",
        &format!("[ipc]\nprefix = \"pt{}_\"\n", std::process::id()),
    )
    .unwrap();
    let ipc = bica_runtime::Ipc::new(&config.ipc, "perception-test").unwrap();
    let daemon = &config.daemons["perception"];
    let args = vec!["--performance-window".to_owned(), "4".to_owned()];
    let mut task = bica_perception::daemon::build(&Setup {
        name: "perception",
        config: &config,
        daemon,
        ipc: &ipc,
        args: &args,
    })
    .unwrap();
    let mut kinect = ipc
        .publisher::<KinectFrame>(config.stream("kinect").unwrap())
        .unwrap();
    let mut requests = ipc
        .publisher::<TaskRequest>(config.stream("task_request").unwrap())
        .unwrap();
    let mut percepts = ipc
        .subscriber::<PerceptFrame>(config.stream("percept").unwrap())
        .unwrap();

    // a bad option is refused by name
    let bad = vec!["--performance-window".to_owned(), "0".to_owned()];
    let e = bica_perception::daemon::build(&Setup {
        name: "perception",
        config: &config,
        daemon,
        ipc: &ipc,
        args: &bad,
    })
    .err()
    .expect("a window of 0 is refused");
    assert!(format!("{e:#}").contains("performance-window"), "{e:#}");

    // the world's child, asked to show their head once they have settled
    let mut world = World::new(scene(7100, ChildProfile::Normal).unwrap()).unwrap();
    let mut frame: Box<KinectFrame> = bytemuck::zeroed_box();
    let mut truth: Box<WorldTruth> = bytemuck::zeroed_box();
    let mut request = TaskRequest::none();
    let mut answered = None;
    let (mut ticks, mut published, mut allocs) = (0u64, 0u64, 0u64);
    for k in 0..360u64 {
        // the frames' clock: 30 Hz from 1 ns
        let t_ns = k * bica_shm_types::kinect::FRAME_PERIOD_NS + 1;
        if k == 60 {
            // stamped on the frames' clock, as a scenario manager would; the child and
            // perception both see it
            request = TaskRequest {
                request: 1,
                game: Game::LearnOurBody.id(),
                gesture: Gesture::ShowHead.id(),
                asker: Asker::Robot.id(),
                timeout_ms: 9000,
                requested_ns: t_ns,
                ..TaskRequest::none()
            };
            requests
                .publish(t_ns, |r| {
                    *r = TaskRequest {
                        header: r.header,
                        ..request
                    }
                })
                .unwrap();
        }
        let asked = (request.request > 0).then_some(&request);
        world.next_frame(asked, &mut frame, &mut truth);
        kinect
            .publish(t_ns, |out| {
                bytemuck::bytes_of_mut(out).copy_from_slice(bytemuck::bytes_of(&*frame))
            })
            .unwrap();
        // warm after the first frames: the pipeline, the ports and the loans
        let n = allocations(|| task.tick(&tick(k)).unwrap());
        if k >= 10 {
            allocs += n;
            ticks += 1;
        }
        while let Some(p) = percepts.receive().unwrap() {
            let p = *p.payload();
            published += 1;
            if p.answer == 1 && answered.is_none() {
                answered = Some(p);
            }
        }
        // a tick without a new frame publishes nothing
        if k == 200 {
            task.tick(&tick(k)).unwrap();
            assert!(
                percepts.receive().unwrap().is_none(),
                "a percept without a new frame"
            );
        }
    }
    assert_eq!(published, 360, "one percept per new frame");
    assert!(
        allocs <= 2 * ticks,
        "{ticks} warm ticks made {allocs} allocations and frees (iceoryx2's publish: 2 a tick)"
    );
    let p = answered.expect("the child's answer in a percept");
    assert_eq!(
        (p.answer_request, p.answer_asked),
        (1, Gesture::ShowHead.id())
    );
    assert_ne!(p.answer_gesture, NONE, "a gesture, not a time-out: {p:?}");
    assert!(p.response_time_s > 0.0 && p.response_time_s < 9.0, "{p:?}");
    assert!(p.object_count >= 3, "the table's blocks: {p:?}");

    // a frame without its images is dropped and counted, and nothing is published for it
    let before = faults().counts().of(FaultKind::RefusedInput);
    kinect.publish(now_ns(), |out| out.flags = 0).unwrap();
    task.tick(&tick(1000)).unwrap();
    assert!(percepts.receive().unwrap().is_none());
    assert_eq!(faults().counts().of(FaultKind::RefusedInput), before + 1);
}
