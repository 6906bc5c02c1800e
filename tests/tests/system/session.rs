//! A short therapy session end to end, through real processes under `bica run`: the world's
//! child, perception, the limbic daemon, the motor daemon on the world's servo bus, and the
//! scenario daemon playing two trials of each of the four games. The robot demonstrates the
//! gestures of the games it shows; every trial lands in the interaction history (SQLite, at
//! the default path under the state directory) with its outcome and the limbic system's
//! snapshot; the file is its owner's alone. `bica run` says each trial as it finishes. The
//! robot's voice (espeak-ng, into WAV files) speaks every prompt and feedback, and the world
//! hears each utterance.

use std::time::Duration;

use bica_history::{History, Outcome};
use bica_shm_types::scenario::Phase;
use bica_shm_types::scenario::Say;
use bica_shm_types::task::{Game, Requester};
use bica_shm_types::{ScenarioState, ServoStates, WorldTruth};
use bica_tests::session::{ALL_GAMES, Follow, config, describe, short_plan};
use bica_tests::{System, as_nobody, running};

/// The world builds its body and scene at start, and a busy 2-core box is slow.
const START: Duration = Duration::from_secs(120);
/// The whole session: 8 trials of at most a demonstration, a 6 s time-out and its grace, the
/// reaction and the gap each; several times what they take on an idle machine.
const SESSION: Duration = Duration::from_secs(480);

#[test]
fn a_short_session_of_the_four_games_is_played_and_every_trial_recorded() {
    let dir = tempfile::Builder::new()
        .prefix("bica-test-session-plan-")
        .tempdir()
        .unwrap();
    let plan = short_plan(dir.path(), &ALL_GAMES, 2);
    let voice = dir.path().join("voice");
    let sys = System::new(
        "session",
        &config(
            &plan,
            &format!(
                ", \"--voice\", \"espeak\", \"--voice-wav\", \"{}\"",
                voice.display()
            ),
        ),
    );
    let ipc = sys.ipc("test");
    let mut follow = Follow {
        states: sys.subscriber::<ScenarioState>(&ipc, "scenario_state"),
        last: None,
    };
    let mut servos = sys.subscriber::<ServoStates>(&ipc, "servo_states");
    let mut truths = sys.subscriber::<WorldTruth>(&ipc, "world_truth");
    let mut sup = sys.supervisor();
    sup.wait_json("every daemon running", START, |v| {
        v["event"] == "status"
            && ["world", "perception", "limbic", "motor", "scenario"]
                .iter()
                .all(|d| running(v, d))
    });

    // follow it to its end, noting what the robot showed and for whom
    let mut shown_for_scenario = std::collections::BTreeSet::<u32>::new();
    let mut phases = std::collections::BTreeSet::new();
    let done = follow.until("the session played to its end", SESSION, |s| {
        while let Some(m) = servos.receive().unwrap() {
            let m = m.payload();
            if m.playing_for == Requester::Scenario.id() as u8 + 1 {
                shown_for_scenario.insert(m.gesture_started);
            }
        }
        phases.insert(s.phase);
        s.phase == Phase::Done as u32 && s.backlog == 0 && s.recorded == 8
    });
    eprintln!("{}", describe(done));
    assert_eq!(done.correct + done.incorrect + done.timeouts, 8, "{done:?}");
    assert_eq!(done.session_trials, 8);
    for p in [Phase::Waiting, Phase::Reacting, Phase::Demonstrating] {
        assert!(phases.contains(&(p as u32)), "never {}", p.name());
    }

    // the world heard every utterance: each game's name, each trial's prompt and its
    // feedback, and the farewell
    let mut heard = (0, 0);
    bica_tests::wait_until("the farewell heard", Duration::from_secs(30), || {
        while let Some(t) = truths.receive().unwrap() {
            heard = (t.payload().heard, t.payload().heard_kind);
        }
        heard.1 == Say::Farewell as u32
    });
    assert_eq!(heard.0, 4 + 2 * 8 + 1, "utterances heard");

    sup.signal(libc::SIGTERM);
    assert!(
        sup.wait_exit(Duration::from_secs(30)).success(),
        "{}",
        sup.transcript()
    );

    // the history, at the default path
    let path = sys.dir.join("state/bica/history.db");
    let history = History::open(&path).unwrap();
    let sessions = history.all_sessions().unwrap();
    assert_eq!(sessions.len(), 1, "{sessions:?}");
    let session = &sessions[0];
    assert_eq!(session.state, "closed");
    assert_eq!(session.participant, "test-child");
    assert_eq!(session.games.len(), 4);
    let mut requests = Vec::new();
    let mut recorded = Vec::new();
    for (&game, name) in session.games.iter().zip(ALL_GAMES) {
        let g = Game::from_name(name).unwrap();
        let trials = history.trials(game).unwrap();
        assert_eq!(trials.len(), 2, "{name}: {trials:?}");
        for (k, (t, limbic)) in trials.iter().enumerate() {
            assert_eq!(t.ordinal, k as u32);
            // stand-up sit-down asks a seated child (as each begins) to stand, a standing
            // one to sit, by the posture perception sees: after a stand-up it recognised,
            // sit down; after anything else, stand up, or sit down where perception saw the
            // child stand though it did not recognise the rising. The other games ask their
            // gestures in turn.
            if g == Game::StandUpSitDown {
                let stood = k > 0 && trials[k - 1].0.recognised.as_deref() == Some("stand-up");
                let allowed: &[&str] = match (k, stood) {
                    (0, _) => &["stand-up"],
                    (_, true) => &["sit-down"],
                    _ => &["stand-up", "sit-down"],
                };
                assert!(
                    allowed.contains(&t.asked.as_str()),
                    "{name} trial {k}: {t:?}"
                );
            } else {
                assert_eq!(t.asked, g.asked()[k].name(), "{name} trial {k}");
            }
            match t.outcome {
                Outcome::Timeout => assert!(t.response_s.is_none() && t.recognised.is_none()),
                o => {
                    let rt = t.response_s.unwrap();
                    assert!(rt > 0.0 && rt <= 6.0, "{name} trial {k}: {rt} s");
                    let made = t.recognised.as_deref().unwrap();
                    assert_eq!(o == Outcome::Correct, made == t.asked, "{t:?}");
                    assert_eq!(t.tf, o == Outcome::Correct);
                }
            }
            let l = limbic
                .as_ref()
                .unwrap_or_else(|| panic!("{name} trial {k} has no limbic snapshot"));
            assert!((1..=4).contains(&l.bg_state), "{l:?}");
            assert!((1..=4).contains(&l.action_set), "{l:?}");
            assert!(l.arousal.is_finite() && l.valence.is_finite(), "{l:?}");
            requests.push(t.request);
            let outcome = match t.outcome {
                Outcome::Correct => "correct",
                Outcome::Incorrect => "incorrect",
                Outcome::Timeout => "time-out",
            };
            recorded.push((name, k + 1, t.asked.clone(), outcome));
            // the robot showed the gestures of the games it demonstrates, as the motor daemon
            // said; and no request of stand-up sit-down was shown
            let demonstrated = g != Game::StandUpSitDown;
            assert_eq!(t.shown, demonstrated.then_some(true), "{name} trial {k}");
            if !demonstrated {
                assert!(!shown_for_scenario.contains(&t.request), "{t:?}");
            }
        }
    }
    assert!(requests.windows(2).all(|w| w[0] < w[1]), "{requests:?}");
    // and espeak-ng spoke each prompt and each feedback into the session's recording
    for (r, (_, _, _, outcome)) in requests.iter().zip(&recorded) {
        let kind = if *outcome == "time-out" {
            "timeout"
        } else {
            outcome
        };
        for k in ["prompt", kind] {
            let wav = voice.join(format!("session-{}-request-{r}-{k}.wav", session.id));
            let bytes = std::fs::read(&wav).unwrap_or_else(|e| panic!("{}: {e}", wav.display()));
            assert!(
                bytes.starts_with(b"RIFF") && bytes.len() > 4_000,
                "{}",
                wav.display()
            );
        }
    }
    // `bica run` said each trial as it finished, as the history has it, and the end
    let said: Vec<serde_json::Value> = sup
        .json_lines()
        .into_iter()
        .filter(|v| v["event"] == "trial")
        .collect();
    assert_eq!(said.len(), 8, "{said:?}");
    for (line, (game, trial, asked, outcome)) in said.iter().zip(&recorded) {
        assert_eq!(
            (
                &line["game"],
                &line["trial"],
                &line["asked"],
                &line["outcome"]
            ),
            (
                &serde_json::json!(game),
                &serde_json::json!(trial),
                &serde_json::json!(asked),
                &serde_json::json!(outcome)
            ),
            "{line}"
        );
        assert!(line["feeling"].is_string(), "{line}");
    }
    assert!(
        sup.json_lines()
            .iter()
            .any(|v| v["event"] == "session_done"),
        "no session_done event"
    );
    // and the motor daemon was seen playing demonstrations for the scenario (the first may
    // be over before the test follows)
    assert!(shown_for_scenario.len() >= 4, "{shown_for_scenario:?}");
    assert_eq!(done.without_limbic, 0);

    // the file is the owner's alone: another user can neither read it nor its directory
    use std::os::unix::fs::PermissionsExt;
    let mode = std::fs::metadata(&path).unwrap().permissions().mode() & 0o777;
    assert_eq!(mode, 0o600);
    let out = as_nobody(
        "cat \"$1\" > /dev/null || exit 3; ls \"$2\" > /dev/null || exit 4",
        &[
            path.to_str().unwrap(),
            path.parent().unwrap().to_str().unwrap(),
        ],
    );
    assert_eq!(out.status.code(), Some(3), "{out:?}");
}
