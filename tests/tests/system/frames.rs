//! Frames over real iceoryx2 between real processes: intact, in order, schema-checked.

use bytemuck::{Pod, Zeroable};
use iceoryx2::prelude::ZeroCopySend;

use bica_hw::kinect::SimulatedKinect;
use bica_runtime::IpcError;
use bica_runtime::clock::now_ns;
use bica_shm_types::header::producer_id;
use bica_shm_types::{Frame, FrameHeader, KinectFrame};
use bica_tests::{SOON, System, wait_until};

/// The Kinect frame as a binary built from a later schema would see it: same name, same size,
/// another schema number.
#[repr(C)]
#[derive(Debug, Clone, Copy, Pod, Zeroable, ZeroCopySend)]
#[type_name("bica.KinectFrame")]
struct KinectFrameV2 {
    header: FrameHeader,
    rest: [u8; std::mem::size_of::<KinectFrame>() - std::mem::size_of::<FrameHeader>()],
}
bica_shm_types::impl_frame!(KinectFrameV2, "bica.KinectFrame", 2);

#[test]
fn kinect_frames_arrive_intact_and_in_order() {
    // Room for eight frames: the test thread polls, and on a loaded 2-core machine it may be
    // descheduled for longer than two periods; the daemon must not be blamed for that.
    let sys = System::new("frames", "[streams.kinect]\nsubscriber_buffer = 8\n");
    let ipc = sys.ipc("test-reader");
    let mut frames = sys.subscriber::<KinectFrame>(&ipc, "kinect");
    let _kinect = sys.daemon("bica-kinect", "kinect");

    let mut seqs = Vec::new();
    wait_until("30 Kinect frames", SOON, || {
        while let Some(sample) = frames.receive().unwrap() {
            let f = sample.payload();
            let h = f.header;
            assert_eq!(h.producer, producer_id("kinect"));
            assert_eq!(h.schema, KinectFrame::SCHEMA);
            assert!(
                h.captured_ns <= h.published_ns && h.published_ns <= now_ns(),
                "{h:?}"
            );
            // the simulation renders frame index seq-1: every byte must be what it wrote
            SimulatedKinect::verify(h.seq - 1, f).unwrap();
            seqs.push(h.seq);
        }
        seqs.len() >= 30
    });
    assert!(
        seqs.windows(2).all(|w| w[1] > w[0]),
        "out of order: {seqs:?}"
    );
    // with an 8-frame buffer a polling reader loses nothing at 30 Hz
    let gaps = seqs.windows(2).filter(|w| w[1] != w[0] + 1).count();
    assert_eq!(gaps, 0, "frames lost: {seqs:?}");
}

#[test]
fn a_reader_built_with_another_schema_is_refused() {
    let sys = System::new("schema-reader", "");
    let stream = sys.config.stream("kinect").unwrap().clone();
    let ipc = sys.ipc("test");
    let mut v1 = ipc.subscriber::<KinectFrame>(&stream).unwrap();
    let _kinect = sys.daemon("bica-kinect", "kinect");
    wait_until("the Kinect service", SOON, || {
        v1.receive().unwrap().is_some()
    });

    let err = match ipc.subscriber::<KinectFrameV2>(&stream) {
        Ok(_) => panic!("a v2 reader must be refused by a v1 service"),
        Err(e) => e,
    };
    match &err {
        IpcError::SchemaMismatch { ours, theirs, .. } => {
            assert_eq!(ours, "bica.KinectFrame v2");
            assert_eq!(theirs, "bica.KinectFrame v1");
        }
        other => panic!("expected a schema mismatch, got {other}"),
    }
    let text = err.to_string();
    assert!(
        text.contains("schema mismatch") && text.contains("bica/kinect/frame"),
        "{text}"
    );
}

#[test]
fn a_daemon_built_with_another_schema_refuses_to_start() {
    let sys = System::new("schema-daemon", "");
    let ipc = sys.ipc("test");
    // A "newer" producer holds the service with schema 2.
    let _v2 = ipc
        .publisher::<KinectFrameV2>(sys.config.stream("kinect").unwrap())
        .unwrap();

    let mut kinect = sys.daemon("bica-kinect", "kinect");
    let status = kinect.wait_exit(SOON);
    assert!(
        !status.success(),
        "bica-kinect must refuse a service of another schema"
    );
    let out = kinect.transcript();
    assert!(out.contains("schema mismatch"), "{out}");
    assert!(
        out.contains("bica.KinectFrame v1") && out.contains("bica.KinectFrame v2"),
        "{out}"
    );
}

#[test]
fn a_silent_stream_is_reported_in_health_and_clears_when_it_resumes() {
    let sys = System::new(
        "silence",
        "[daemons.perception]\nbinary = \"@FIXTURE@\"\nperiod_us = 10000\nsched = \"other\"\n",
    );
    let ipc = sys.ipc("test");
    let mut health = ipc
        .subscriber::<bica_shm_types::HealthFrame>(sys.config.stream("health").unwrap())
        .unwrap();
    let kinect = sys.daemon("bica-kinect", "kinect");
    let _perception = sys.daemon("bica-fixture", "perception");

    let mut latest = None;
    let mut next = |cond: &dyn Fn(&bica_shm_types::HealthFrame) -> bool, what: &str| {
        wait_until(what, SOON, || {
            while let Some(s) = health.receive().unwrap() {
                let h = *s.payload();
                if h.name.as_str() == "perception" {
                    latest = Some(h);
                }
            }
            latest.as_ref().is_some_and(cond)
        });
    };
    next(
        &|h| h.ticks > 10 && h.silent_streams == 0,
        "perception running with Kinect frames flowing",
    );
    kinect.signal(libc::SIGSTOP);
    next(
        &|h| h.silent_streams & 1 == 1 && h.silences >= 1,
        "the Kinect stream reported silent",
    );
    kinect.signal(libc::SIGCONT);
    next(
        &|h| h.silent_streams == 0,
        "the Kinect stream reported back",
    );
}
