//! `bica-limbic` under the supervisor with real processes: a scripted percept publisher (the
//! fixture standing in for perception) feeds it, action selections come out, `bica limbic watch`
//! shows its state, the loop survives the publisher's death, and a killed limbic daemon comes
//! back with its memories. Frames of another schema, random bytes and invalid events are
//! dropped or refused, counted in the health frame, and never stop it; a kill -9 right after an
//! answer loses none of it, and the memory writer runs off the loop's real-time class.

use std::process::Command;

use bica_runtime::clock::now_ns;
use bica_shm_types::{ActionSelection, Frame, HealthFrame, LimbicState, PerceptFrame};
use bica_tests::{Proc, SOON, System, bin, daemon_in, signal, wait_until};
use iceoryx2::prelude::*;

const CONFIG: &str = "[supervisor]\nstatus_interval_ms = 200\n\
[daemons.kinect]\nenabled = false\n\
[daemons.scenario]\nenabled = false\n\
[daemons.perception]\nbinary = \"@FIXTURE@\"\nperiod_us = 33333\n\
args = [\"--percepts\", \"--answer-every-ms\", \"400\"]\n\
[daemons.limbic]\nafter = [\"perception\"]\nargs = [\"--save-every-s\", \"1\"]\n";

fn pid_in(status: &serde_json::Value, name: &str) -> Option<i32> {
    daemon_in(status, name)
        .filter(|d| d["state"] == "running")
        .and_then(|d| d["pid"].as_i64())
        .map(|p| p as i32)
}

fn restarts_in(status: &serde_json::Value, name: &str) -> u64 {
    daemon_in(status, name).map_or(0, |d| d["restarts"].as_u64().unwrap_or(0))
}

#[test]
fn the_limbic_daemon_chooses_actions_survives_its_input_and_keeps_its_memories() {
    let sys = System::new("limbic", CONFIG);
    let memory = sys.dir.join("state/bica/limbic.mem");
    let ipc = sys.ipc("test");
    let mut states = sys.subscriber::<LimbicState>(&ipc, "limbic_state");
    let mut actions = sys.subscriber::<ActionSelection>(&ipc, "action_selection");
    let mut sup = sys.supervisor();
    let status = sup.wait_json("both running", SOON, |v| {
        v["event"] == "status" && pid_in(v, "limbic").is_some() && pid_in(v, "perception").is_some()
    });
    let (limbic, perception) = (
        pid_in(&status, "limbic").unwrap(),
        pid_in(&status, "perception").unwrap(),
    );

    // answers come in, choices come out; fast accurate answers earn a1 in state 1 by and by
    let mut chosen = Vec::new();
    wait_until("five action selections", SOON, || {
        while let Some(a) = actions.receive().unwrap() {
            chosen.push(*a.payload());
        }
        chosen.len() >= 5
    });
    assert!(chosen.iter().all(|a| (1..=4).contains(&a.action_set)));
    assert!(chosen.windows(2).all(|w| w[1].tick > w[0].tick));
    let mut last = None;
    wait_until("a limbic state with events", SOON, || {
        if let Some(s) = states.latest().unwrap() {
            last = Some(*s.payload());
        }
        last.is_some_and(|s| s.events >= 5 && s.percept_age_ms >= 0.0)
    });
    let before = last.unwrap();
    assert!(before.performance > 0.0, "{before:?}");
    assert!(before.reward_amygdala > 1.0, "{before:?}");

    // `bica limbic watch` shows it: a line of state and the amygdala's peak drawn
    let out = sys
        .bica(&[
            "limbic",
            "watch",
            "--count",
            "1",
            "--interval-ms",
            "100",
            "--map",
        ])
        .output()
        .unwrap();
    let text = String::from_utf8_lossy(&out.stdout);
    assert!(
        out.status.success(),
        "{text}{}",
        String::from_utf8_lossy(&out.stderr)
    );
    assert!(text.contains("events") && text.contains("rew_am"), "{text}");
    assert!(
        text.contains('@') || text.contains('%'),
        "no peak drawn:\n{text}"
    );

    // the percept publisher stalls (stopped, so that nobody restarts it yet): the loop goes
    // on ticking and the state reports the input ageing; then it dies, and still the loop goes on
    signal(perception, libc::SIGSTOP);
    let mut stale = None;
    wait_until("ticks going on with a stale input", SOON, || {
        if let Some(s) = states.latest().unwrap() {
            let s = *s.payload();
            if s.tick > before.tick + 200 && s.percept_age_ms > 300.0 {
                stale = Some(s);
            }
        }
        stale.is_some()
    });
    signal(perception, libc::SIGKILL);
    let after_kill = stale.unwrap().tick;
    wait_until("ticks going on after the publisher's death", SOON, || {
        states
            .latest()
            .unwrap()
            .is_some_and(|s| s.payload().tick > after_kill + 1000)
    });
    let status = sup.wait_json("a status after the kill", SOON, |v| v["event"] == "status");
    assert_eq!(restarts_in(&status, "limbic"), 0, "{status}");
    assert_eq!(pid_in(&status, "limbic"), Some(limbic), "{status}");
    // the good percepts were all read: nothing dropped or refused, as the status says
    let entry = daemon_in(&status, "limbic").unwrap();
    assert_eq!(entry["dropped_frames"], 0, "{status}");
    assert_eq!(entry["refused_inputs"], 0, "{status}");

    // the memories reach the file; killed, the daemon is restarted and loads them
    wait_until("the memories saved", SOON, || memory.exists());
    signal(limbic, libc::SIGKILL);
    sup.wait_json("limbic restarted", SOON, |v| {
        v["event"] == "status" && pid_in(v, "limbic").is_some_and(|p| p != limbic)
    });
    wait_until("the restarted daemon says it loaded them", SOON, || {
        sup.wait_json("a status", SOON, |v| v["event"] == "status");
        sup.transcript().contains("memories loaded")
    });
    sup.signal(libc::SIGTERM);
    assert!(sup.wait_exit(SOON).success(), "{}", sup.transcript());
    // and at shutdown they were saved once more, in one piece
    let saved = bica_limbic::memory::load(&memory).unwrap().unwrap();
    assert!(saved.procedural.iter().flatten().any(|&v| v != 0.0));
}

#[test]
fn bica_limbic_compare_plays_one_session_on_both_models_side_by_side() {
    let sys = System::new("limbic-compare", "");
    let png = sys.dir.join("compare.png");
    let mut cmd = sys.bica(&["limbic", "compare", "--per-phase", "3", "--plot"]);
    cmd.arg(&png);
    let mut p = bica_tests::Proc::spawn(cmd);
    assert!(p.wait_exit(SOON * 4).success(), "{}", p.transcript());
    let out = p.transcript();
    let header = out
        .lines()
        .find(|l| l.contains("field") && l.contains("mass"))
        .unwrap_or_else(|| panic!("no model columns:\n{out}"));
    assert!(header.find("field") < header.find("mass"), "{header}");
    // one decision per answer on each model: 3 phases x 3 answers
    let decisions: Vec<&str> = out
        .lines()
        .find(|l| l.contains("decisions"))
        .unwrap_or_else(|| panic!("no decisions row:\n{out}"))
        .split_whitespace()
        .skip(2)
        .collect();
    assert_eq!(decisions, ["9", "9"], "{out}");
    let image = std::fs::read(&png).expect("the plot");
    assert!(image.starts_with(b"\x89PNG"), "not a PNG");

    let mut bad = bica_tests::Proc::spawn(sys.bica(&["limbic", "compare", "--per-phase", "0"]));
    assert!(!bad.wait_exit(SOON).success());
    assert!(
        bad.transcript().contains("--per-phase"),
        "{}",
        bad.transcript()
    );
}

/// Any bytes of a percept's size and alignment, under its iceoryx2 type name: what a process
/// built from another version, or a broken one, could put on the stream.
#[repr(C)]
#[derive(Debug, Clone, Copy, bytemuck::Pod, bytemuck::Zeroable, ZeroCopySend)]
#[type_name("bica.PerceptFrame")]
struct RawPercept {
    words: [u64; std::mem::size_of::<PerceptFrame>() / 8],
}

/// A publisher of raw bytes on the percept service the limbic daemon created (opened without
/// bica's schema attribute, as a foreign process would).
fn raw_percepts(
    ipc: &bica_runtime::Ipc,
    sys: &System,
) -> iceoryx2::port::publisher::Publisher<bica_runtime::ipc::Svc, RawPercept, ()> {
    let name = ServiceName::new(&sys.config.stream("percept").unwrap().service).unwrap();
    ipc.node()
        .service_builder(&name)
        .publish_subscribe::<RawPercept>()
        .open()
        .expect("the percept service limbic opened")
        .publisher_builder()
        .create()
        .unwrap()
}

/// A percept carrying one answer, stamped as `schema` (fast, accurate and correct, unless the
/// caller spoils it).
fn percept(schema: u32, answer: u32, edit: impl FnOnce(&mut PerceptFrame)) -> RawPercept {
    let mut p: PerceptFrame = bytemuck::Zeroable::zeroed();
    p.header.seq = u64::from(answer);
    p.header.schema = schema;
    p.header.captured_ns = now_ns();
    p.header.published_ns = now_ns();
    p.answer = answer;
    p.response_time_s = 0.5;
    p.gesture_error = 2.0;
    p.tf_event = 1;
    edit(&mut p);
    bytemuck::cast(p)
}

/// `n` bytes from a xorshift generator (deterministic per seed).
fn random_words(seed: u64) -> RawPercept {
    let mut x = seed | 1;
    let mut raw: RawPercept = bytemuck::Zeroable::zeroed();
    for w in &mut raw.words {
        x ^= x << 13;
        x ^= x >> 7;
        x ^= x << 17;
        *w = x;
    }
    raw
}

#[test]
fn frames_of_another_schema_random_bytes_and_invalid_events_never_stop_the_limbic_daemon() {
    let sys = System::new("limbic-bad-frames", "[daemons.kinect]\nenabled = false\n");
    let ipc = sys.ipc("test");
    let mut health = sys.subscriber::<HealthFrame>(&ipc, "health");
    let mut states = sys.subscriber::<LimbicState>(&ipc, "limbic_state");
    let mut limbic = sys.daemon("bica-limbic", "limbic");
    let mut latest: Option<HealthFrame> = None;
    let mut health_of_limbic = |what: &str, cond: &dyn Fn(&HealthFrame) -> bool| {
        wait_until(what, SOON, || {
            while let Some(s) = health.receive().unwrap() {
                if s.payload().name.as_str() == "limbic" {
                    latest = Some(*s.payload());
                }
            }
            latest.as_ref().is_some_and(cond)
        });
        latest.unwrap()
    };
    let start = health_of_limbic("limbic running", &|h| h.ticks > 100);
    assert_eq!(
        (start.dropped_frames, start.refused_inputs),
        (0, 0),
        "{start:?}"
    );

    // one frame at a time, each seen before the next, so that none is overwritten unread
    let raw = raw_percepts(&ipc, &sys);
    // a percept as a build with schema 1 wrote it, three times; and random bytes (whose
    // schema word is, as good as always, not this build's: made sure here)
    for answer in 1..=3 {
        raw.send_copy(percept(1, answer, |_| {})).unwrap();
        health_of_limbic("the old-schema frame dropped", &|h| {
            h.dropped_frames == u64::from(answer)
        });
    }
    let mut noise = random_words(now_ns());
    let schema_word = std::mem::offset_of!(bica_shm_types::FrameHeader, schema) / 8;
    if (noise.words[schema_word] >> 32) as u32 == PerceptFrame::SCHEMA {
        noise.words[schema_word] ^= 1 << 40;
    }
    raw.send_copy(noise).unwrap();
    health_of_limbic("the random bytes dropped", &|h| h.dropped_frames == 4);
    // this build's schema, but an answer that is no number: read, refused, counted
    raw.send_copy(percept(PerceptFrame::SCHEMA, 7, |p| {
        p.response_time_s = f32::NAN
    }))
    .unwrap();
    let h = health_of_limbic("the NaN event refused", &|h| h.refused_inputs == 1);
    assert_eq!(h.dropped_frames, 4, "{h:?}");
    // random bytes under this build's schema: whatever they hold, the daemon carries on
    let mut noise = random_words(now_ns() ^ 0x5eed);
    noise.words[schema_word] =
        (noise.words[schema_word] & 0xffff_ffff) | (u64::from(PerceptFrame::SCHEMA) << 32);
    raw.send_copy(noise).unwrap();

    // still the first process, still ticking, and no event was taken from any of it (the
    // random bytes of the right schema may have made one, or a refusal)
    let after = health_of_limbic("ticking on", &|h| h.ticks > start.ticks + 2000);
    assert_eq!(after.pid, limbic.pid() as u32);
    assert_eq!(
        after.daemon_state(),
        Some(bica_shm_types::DaemonState::Running)
    );
    assert!(limbic.child.try_wait().unwrap().is_none(), "limbic exited");
    let state = states.latest().unwrap().map(|s| *s.payload()).unwrap();
    assert!(state.events <= 1, "{state:?}");
    assert!(state.refused_events >= 1, "{state:?}");

    // each kind said once, plainly, on stderr
    limbic.signal(libc::SIGTERM);
    assert!(limbic.wait_exit(SOON).success(), "{}", limbic.transcript());
    let out = limbic.transcript();
    let dropped: Vec<&str> = out
        .lines()
        .filter(|l| l.contains("dropped an input frame"))
        .collect();
    assert_eq!(dropped.len(), 1, "{out}");
    assert!(
        dropped[0].contains("bica.PerceptFrame")
            && dropped[0].contains("schema 1")
            && dropped[0].contains(&format!("schema {}", PerceptFrame::SCHEMA))
            && !dropped[0].contains("carries schema mismatch"),
        "{out}"
    );
    assert_eq!(
        out.lines()
            .filter(|l| l.contains("refused an input"))
            .count(),
        1,
        "{out}"
    );
}

/// The scheduling policy of each thread of `pid`, by thread name (`/proc/<pid>/task/*/stat`,
/// field 41).
fn thread_policies(pid: i32) -> Vec<(String, i32)> {
    let mut out = Vec::new();
    for task in std::fs::read_dir(format!("/proc/{pid}/task")).unwrap() {
        let dir = task.unwrap().path();
        let (Ok(comm), Ok(stat)) = (
            std::fs::read_to_string(dir.join("comm")),
            std::fs::read_to_string(dir.join("stat")),
        ) else {
            continue;
        };
        // fields from the state (field 3) on follow the parenthesised name
        let rest = stat.rsplit_once(')').unwrap().1;
        let policy: i32 = rest
            .split_whitespace()
            .nth(41 - 3)
            .unwrap()
            .parse()
            .unwrap();
        out.push((comm.trim().to_owned(), policy));
    }
    out
}

#[test]
fn a_kill_right_after_an_answer_loses_none_of_it_and_the_writer_is_not_real_time() {
    let sys = System::new("limbic-kill", CONFIG);
    let memory = sys.dir.join("state/bica/limbic.mem");
    let ipc = sys.ipc("test");
    let mut states = sys.subscriber::<LimbicState>(&ipc, "limbic_state");
    let mut actions = sys.subscriber::<ActionSelection>(&ipc, "action_selection");
    // the default save interval (60 s): only the saves after each change can be in time
    let mut limbic = sys.daemon("bica-limbic", "limbic");
    let mut perception = Command::new(bin("bica-fixture"));
    perception
        .arg("--config")
        .arg(&sys.config_file)
        .args(["--name", "perception", "--", "--percepts"])
        .args(["--answer-every-ms", "400"]);
    let _perception = Proc::spawn(perception);

    let mut chosen: Vec<ActionSelection> = Vec::new();
    wait_until("three choices", SOON, || {
        while let Some(a) = actions.receive().unwrap() {
            chosen.push(*a.payload());
        }
        chosen.len() >= 3
    });

    // the loop runs SCHED_FIFO (the test runs as root, as CI does); the memory writer, which
    // it spawned, must not
    let policies = thread_policies(limbic.pid());
    let policy = |name: &str| {
        policies
            .iter()
            .find(|(n, _)| n == name)
            .unwrap_or_else(|| panic!("no thread {name}: {policies:?}"))
            .1
    };
    assert_eq!(policy("rt-limbic"), libc::SCHED_FIFO, "{policies:?}");
    assert_eq!(
        policy(bica_limbic::daemon::WRITER_THREAD),
        libc::SCHED_OTHER,
        "{policies:?}"
    );

    // the moment the daemon says its file holds every change up to the last choice, kill it
    let (earlier, last) = (chosen[chosen.len() - 2], chosen[chosen.len() - 1]);
    wait_until("the last choice's lesson saved", SOON, || {
        states.latest().unwrap().is_some_and(|s| {
            let s = s.payload();
            s.tick >= last.tick && s.memory_saved == s.memory_changes
        })
    });
    limbic.signal(libc::SIGKILL);
    limbic.wait_exit(SOON);

    // the last choice taught the one before it: its value in the file is no longer the value
    // it was chosen with; and the answers' emotional lessons are there
    let saved = bica_limbic::memory::load(&memory)
        .unwrap()
        .expect("a memory file after the kill");
    let taught = saved.procedural[earlier.bg_state as usize - 1][earlier.gesture as usize];
    assert_ne!(taught, earlier.value, "{earlier:?} {last:?} {saved:?}");
    assert!(saved.emotional.iter().any(|&g| g > 0.0), "{saved:?}");
}
