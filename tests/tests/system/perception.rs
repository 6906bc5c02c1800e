//! `bica-perception` between the world and the limbic daemon, through real processes under
//! `bica run`: the world's child answers the requests of a stand-in scenario manager (the
//! fixture, which asks on a fixed rhythm), perception sees the answers in the Kinect frames and
//! publishes them, and the limbic daemon takes each as an event. The child is scripted to
//! answer right and then wrong: the amygdala's emotion moves from the pleasant side to the sad
//! side.
//!
//! The motor daemon is left out: the fixture does not wait for the robot's feedback gesture
//! to end before its next request, and a gesture moves the robot's torso and with it the
//! Kinect, whose moving view perception reads as the child moving. The scenario daemon waits
//! for the robot to be still before it asks (`tests/session.rs` plays with the motor daemon).

use std::time::{Duration, Instant};

use bica_limbic::emotion::Emotion;
use bica_shm_types::percept::NONE;
use bica_shm_types::task::Gesture;
use bica_shm_types::{LimbicState, PerceptFrame};
use bica_tests::{System, running};

/// The world builds its body and scene at start, and a busy 2-core box is slow.
const START: Duration = Duration::from_secs(90);
/// Right answers the child gives before the wrong ones.
const RIGHT: usize = 5;
/// Up to how long an answer may take on a loaded machine: the child's response time (2-5 s),
/// the held gesture, the fixture's gap and rendering that falls behind.
const PER_ANSWER: Duration = Duration::from_secs(20);

fn scene() -> String {
    let script: Vec<&str> = std::iter::repeat_n("\"right\"", RIGHT)
        .chain(["\"wrong\""])
        .collect();
    format!(
        "[[people]]\nrole = \"child\"\nprofile = \"normal\"\nposition = [1.80, 0.0]\n\
         seated = true\nanswers = [{}]\n",
        script.join(", ")
    )
}

/// The watch's picture: the camera's size, private, with the objects' rings drawn in pure cyan
/// (a colour the world's lit, shaded scene does not produce).
fn assert_annotated(path: &std::path::Path) {
    use std::os::unix::fs::PermissionsExt;
    let meta = std::fs::metadata(path).unwrap();
    assert_eq!(
        meta.permissions().mode() & 0o077,
        0,
        "the picture is not private"
    );
    let decoder = png::Decoder::new(std::io::BufReader::new(std::fs::File::open(path).unwrap()));
    let mut reader = decoder.read_info().unwrap();
    let mut buf = vec![0; reader.output_buffer_size()];
    let info = reader.next_frame(&mut buf).unwrap();
    assert_eq!((info.width, info.height), (640, 480));
    let cyan = buf[..info.buffer_size()]
        .chunks_exact(3)
        .filter(|p| p == &[0, 255, 255])
        .count();
    assert!(cyan > 100, "only {cyan} ring pixels: no objects drawn");
}

/// What the test follows of both frames.
#[derive(Default)]
struct Seen {
    percept: Option<PerceptFrame>,
    limbic: Option<LimbicState>,
    /// Each answer number's (asked, answered with, TF) as the percepts carried it.
    answers: Vec<(u32, u32, u32)>,
}

#[test]
fn the_childs_answers_move_the_amygdala_from_pleased_to_sad() {
    let dir_scene = tempfile::Builder::new()
        .prefix("bica-test-perception-scene-")
        .tempdir()
        .unwrap();
    let scene_file = dir_scene.path().join("scene.toml");
    std::fs::write(&scene_file, scene()).unwrap();
    let config = format!(
        "[supervisor]\nstatus_interval_ms = 200\n\
         [daemons.world]\nargs = [\"--scene\", \"{}\", \"--seed\", \"41\"]\n\
         [daemons.motor]\nenabled = false\n\
         [daemons.scenario]\nbinary = \"@FIXTURE@\"\nperiod_us = 20000\nafter = [\"perception\"]\n\
         args = [\"--requests\", \"just-imitate:arms-up,show-head,clapping\", \
         \"--timeout-ms\", \"9000\", \"--gap-ms\", \"2500\"]\n",
        scene_file.display()
    );
    let sys = System::new("perception", &config);
    let ipc = sys.ipc("test");
    let mut percepts = sys.subscriber::<PerceptFrame>(&ipc, "percept");
    let mut states = sys.subscriber::<LimbicState>(&ipc, "limbic_state");
    let mut sup = sys.supervisor();
    sup.wait_json("the daemons running", START, |v| {
        v["event"] == "status"
            && ["world", "perception", "limbic", "scenario"]
                .iter()
                .all(|d| running(v, d))
    });

    let mut seen = Seen::default();
    let mut follow = |seen: &mut Seen| {
        while let Some(p) = percepts.receive().expect("percepts") {
            let p = *p.payload();
            if p.answer as usize > seen.answers.len() {
                seen.answers
                    .push((p.answer_asked, p.answer_gesture, p.tf_event));
            }
            seen.percept = Some(p);
        }
        while let Some(s) = states.receive().expect("limbic states") {
            seen.limbic = Some(*s.payload());
        }
    };
    let mut wait =
        |seen: &mut Seen, what: &str, timeout: Duration, cond: &dyn Fn(&Seen) -> bool| {
            let until = Instant::now() + timeout;
            loop {
                follow(seen);
                if cond(seen) {
                    return;
                }
                assert!(
                    Instant::now() < until,
                    "timed out after {timeout:?} waiting for {what}; answers {:?}, limbic {:?}",
                    seen.answers,
                    seen.limbic.map(|s| (s.events, s.emotion, s.amygdala_peak))
                );
                std::thread::sleep(Duration::from_millis(20));
            }
        };
    let emotion = |s: &Seen| s.limbic.and_then(|l| Emotion::from_number(l.emotion));

    // perception sees the world: the table's blocks and the child
    wait(
        &mut seen,
        "percepts with objects and the child",
        START,
        &|s| {
            s.percept
                .is_some_and(|p| p.object_count >= 3 && p.gesture != NONE && p.face_present == 1)
        },
    );

    // `bica perception watch` shows it: a line per percept and the annotated view
    let view = sys.dir.join("view.png");
    let watched = sys
        .bica(&[
            "perception",
            "watch",
            "--count",
            "2",
            "--interval-ms",
            "300",
            "--plot",
        ])
        .arg(&view)
        .output()
        .unwrap();
    let text = String::from_utf8_lossy(&watched.stdout);
    assert!(
        watched.status.success(),
        "{text}{}",
        String::from_utf8_lossy(&watched.stderr)
    );
    assert_eq!(text.lines().count(), 2, "{text}");
    assert!(
        text.contains("object(s) [") && text.contains("face "),
        "{text}"
    );
    assert_annotated(&view);

    // right answers: recognised as asked, taken by the limbic daemon, a pleased amygdala
    wait(
        &mut seen,
        "the right answers and a pleased amygdala",
        PER_ANSWER * RIGHT as u32,
        &|s| {
            s.answers.len() >= RIGHT - 1
                && s.limbic
                    .is_some_and(|l| l.events as usize >= RIGHT - 1 && l.amygdala_peak[1] > 0.0)
                && matches!(
                    emotion(s),
                    Some(Emotion::Happy | Emotion::Excited | Emotion::Relaxed)
                )
        },
    );
    let right = seen.answers.len().min(RIGHT);
    let correct = seen.answers[..right].iter().filter(|a| a.2 == 1).count();
    assert!(
        correct + 1 >= right,
        "the right answers were not seen as right: {:?}",
        seen.answers
    );
    let pleased = emotion(&seen);

    // wrong answers from then on: the amygdala turns sad
    wait(
        &mut seen,
        "wrong answers and a sad amygdala",
        PER_ANSWER * 8,
        &|s| {
            s.answers.len() > RIGHT + 1
                && s.answers[RIGHT..].iter().all(|a| a.2 == 0)
                && s.limbic.is_some_and(|l| l.amygdala_peak[1] < 0.0)
                && matches!(emotion(s), Some(Emotion::Sad | Emotion::Depressed))
        },
    );
    for (k, &(asked, made, tf)) in seen.answers[RIGHT..].iter().enumerate() {
        assert_ne!(asked, made, "wrong answer {k} was the asked gesture");
        assert_eq!(tf, 0);
        assert!(Gesture::from_id(asked).is_some());
    }
    // every answer perception published is one event in the limbic state
    wait(
        &mut seen,
        "the limbic daemon's events to match",
        START,
        &|s| {
            s.limbic
                .zip(s.percept)
                .is_some_and(|(l, p)| l.events == u64::from(p.answer) && l.refused_events == 0)
        },
    );
    eprintln!(
        "pleased {pleased:?}, then {:?}; answers {:?}",
        emotion(&seen),
        seen.answers
    );

    sup.signal(bica_os::process::SIGTERM);
    assert!(
        sup.wait_exit(Duration::from_secs(30)).success(),
        "{}",
        sup.transcript()
    );
}
