//! The robot's voice (thesis 4.3, Appendix A): what it says at each step of a trial, and a
//! thread off the loop that speaks it.
//!
//! The words are fixed per game and gesture ([`prompt`], [`game_intro`], [`feedback`]), so the
//! loop picks a `&'static str` and never formats. Each utterance is published as an
//! `Utterance` frame (the world hears it; a therapist's view can show it) and handed to the
//! [`Voice`] thread, which speaks it with `espeak-ng` where it is installed (the robot's host)
//! and otherwise logs it; one utterance after the other, never on the loop.

use std::path::{Path, PathBuf};
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};
use std::thread::{JoinHandle, Thread};
use std::time::Duration;

use bica_shm_types::FixedStr;
use bica_shm_types::scenario::Say;
use bica_shm_types::task::{Game, Gesture};
use crossbeam_queue::ArrayQueue;

/// The name of the voice thread.
pub const VOICE_THREAD: &str = "scenario-voice";

/// How the robot speaks.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum Speech {
    /// With espeak-ng if it is on the PATH, else into the log.
    Auto,
    /// With espeak-ng (refused at start if it is not installed).
    Espeak,
    /// Into the log only.
    Log,
}

/// What the robot says to ask for `gesture` in `game`.
pub fn prompt(game: Game, gesture: Gesture) -> &'static str {
    use Gesture as G;
    match (game, gesture) {
        (Game::JustImitate, G::ArmsUp) => "Do as I do: arms up!",
        (Game::JustImitate, G::Clapping) => "Do as I do: clap your hands!",
        (Game::JustImitate, G::Salute) => "Do as I do: salute!",
        (Game::JustImitate, G::ShowChest) => "Do as I do: hands on your chest!",
        (Game::JustImitate, G::ShowHead) => "Do as I do: hands on your head!",
        (_, G::HideFace) => "Peek-a-boo! Hide your face!",
        (_, G::ShowFace) => "Where are you? Show me your face!",
        (_, G::StandUp) => "Stand up!",
        (_, G::SitDown) => "Sit down!",
        (_, G::ShowChest) => "Show me your chest!",
        (_, G::ShowHead) => "Show me your head!",
        (_, G::ShowLeg) => "Show me your leg!",
        (_, G::ArmsUp) => "Arms up!",
        (_, G::Clapping) => "Clap your hands!",
        (_, G::Salute) => "Salute!",
        (_, G::Pointing) => "Point at it!",
        (_, G::Looking) => "Look at it!",
        (_, G::Idle | G::Distracted) => "Look at me!",
    }
}

/// What the robot says as `game` begins.
pub fn game_intro(game: Game) -> &'static str {
    match game {
        Game::PeekABoo => "Let's play peek-a-boo!",
        Game::StandUpSitDown => "Let's play stand up, sit down!",
        Game::JustImitate => "Let's play just imitate!",
        Game::LearnOurBody => "Let's learn our body!",
    }
}

/// What the robot says after a trial.
pub fn feedback(kind: Say) -> &'static str {
    match kind {
        Say::Correct => "Correct!",
        Say::Incorrect => "Incorrect.",
        Say::Timeout => "Time is up.",
        Say::Farewell => "Well done! That's all for today.",
        Say::Game | Say::Prompt => "",
    }
}

/// Finds `espeak-ng` on the PATH.
pub fn find_espeak() -> Option<PathBuf> {
    std::env::var_os("PATH").and_then(|paths| {
        std::env::split_paths(&paths)
            .map(|d| d.join("espeak-ng"))
            .find(|p| p.is_file())
    })
}

/// Where the voice speaks.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum Out {
    /// Into the log only.
    Log,
    /// With espeak-ng (its path) to the speakers.
    Speakers(PathBuf),
    /// With espeak-ng (its path) into a WAV file per utterance in a private directory (a
    /// session's recording; what the tests listen to).
    Wav(PathBuf, PathBuf),
}

/// One utterance for the voice thread: its session, request and kind name its file.
#[derive(Debug, Clone, Copy)]
struct Words {
    session: i64,
    request: u32,
    kind: Say,
    text: FixedStr<96>,
}

/// The loop's end of the voice thread.
pub struct Voice {
    queue: Arc<ArrayQueue<Words>>,
    stop: Arc<AtomicBool>,
    wake: Thread,
    thread: Option<JoinHandle<()>>,
    /// Utterances the queue had no room for (a voice far behind the session).
    pub dropped: u64,
}

impl Voice {
    /// Starts the voice speaking to `out`.
    pub fn start(out: Out) -> std::io::Result<Self> {
        let queue = Arc::new(ArrayQueue::<Words>::new(16));
        let stop = Arc::new(AtomicBool::new(false));
        let thread = {
            let (queue, stop) = (queue.clone(), stop.clone());
            bica_runtime::daemon::spawn_off_loop(VOICE_THREAD, move || {
                let mut failed = false;
                loop {
                    let Some(w) = queue.pop() else {
                        if stop.load(Ordering::Acquire) {
                            return;
                        }
                        std::thread::park_timeout(Duration::from_millis(200));
                        continue;
                    };
                    let text = w.text.as_str();
                    tracing::info!(target: "bica_scenario::voice", "the robot says: {text}");
                    let spoken = match &out {
                        Out::Log => Ok(()),
                        Out::Speakers(espeak) => speak(espeak, text, None),
                        Out::Wav(espeak, dir) => {
                            let file = dir.join(format!(
                                "session-{}-request-{}-{}.wav",
                                w.session,
                                w.request,
                                w.kind.name()
                            ));
                            speak(espeak, text, Some(&file))
                        }
                    };
                    if let Err(e) = spoken
                        && !failed
                    {
                        failed = true;
                        tracing::warn!("espeak-ng did not speak ({e}); the words are logged");
                    }
                }
            })?
        };
        Ok(Self {
            queue,
            stop,
            wake: thread.thread().clone(),
            thread: Some(thread),
            dropped: 0,
        })
    }

    /// From the loop: says `text`, of `kind`, for `request` of `session` (never blocks, never
    /// allocates).
    pub fn say(&mut self, session: i64, request: u32, kind: Say, text: &str) {
        let w = Words {
            session,
            request,
            kind,
            text: FixedStr::new(text),
        };
        if self.queue.push(w).is_err() {
            self.dropped += 1;
        }
        self.wake.unpark();
    }

    /// Says what is queued, then stops (at shutdown).
    pub fn finish(&mut self) {
        self.stop.store(true, Ordering::Release);
        self.wake.unpark();
        if let Some(t) = self.thread.take() {
            let _ = t.join();
        }
    }
}

impl Drop for Voice {
    fn drop(&mut self) {
        self.finish();
    }
}

/// Speaks `text` with espeak-ng (into `wav` if given) and waits for it to finish.
fn speak(espeak: &Path, text: &str, wav: Option<&Path>) -> std::io::Result<()> {
    let mut c = std::process::Command::new(espeak);
    c.args(["-v", "en", "-s", "140"]);
    if let Some(f) = wav {
        c.arg("-w").arg(f);
    }
    let status = c
        .arg("--")
        .arg(text)
        .stdin(std::process::Stdio::null())
        .stdout(std::process::Stdio::null())
        .stderr(std::process::Stdio::null())
        .status()?;
    if status.success() {
        Ok(())
    } else {
        Err(std::io::Error::other(format!("exit status {status}")))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_asked_gesture_of_every_game_has_words_that_fit_a_frame() {
        for &g in Game::ALL {
            assert!(game_intro(g).len() <= 96);
            for &x in g.asked() {
                let p = prompt(g, x);
                assert!(!p.is_empty() && p.len() <= 96, "{g:?} {x:?}");
            }
        }
        assert_eq!(
            prompt(Game::JustImitate, Gesture::ArmsUp),
            "Do as I do: arms up!"
        );
        assert_eq!(
            prompt(Game::LearnOurBody, Gesture::ShowLeg),
            "Show me your leg!"
        );
        assert_eq!(feedback(Say::Correct), "Correct!");
        assert_eq!(feedback(Say::Incorrect), "Incorrect.");
    }

    #[test]
    fn espeak_ng_speaks_each_utterance_into_its_own_wav_in_a_private_directory() {
        let espeak = find_espeak().expect("espeak-ng on the PATH (`.ci/run` installs it)");
        let tmp = tempfile::tempdir().unwrap();
        let dir = tmp.path().join("voice");
        bica_os::fs::private_output_dir(&dir).unwrap();
        let mut v = Voice::start(Out::Wav(espeak, dir.clone())).unwrap();
        v.say(3, 7, Say::Prompt, prompt(Game::PeekABoo, Gesture::HideFace));
        v.say(3, 7, Say::Correct, feedback(Say::Correct));
        v.finish();
        for name in [
            "session-3-request-7-prompt.wav",
            "session-3-request-7-correct.wav",
        ] {
            let bytes = std::fs::read(dir.join(name)).unwrap();
            assert!(
                bytes.starts_with(b"RIFF") && &bytes[8..12] == b"WAVE",
                "{name}"
            );
            // 22.05 kHz 16-bit mono: the prompt is over a second of speech
            assert!(bytes.len() > 10_000, "{name}: {} bytes", bytes.len());
        }
        let prompt_len = std::fs::metadata(dir.join("session-3-request-7-prompt.wav")).unwrap();
        let correct_len = std::fs::metadata(dir.join("session-3-request-7-correct.wav")).unwrap();
        assert!(
            prompt_len.len() > correct_len.len(),
            "the longer words take longer"
        );
    }

    #[test]
    fn a_recording_directory_others_may_enter_is_refused() {
        use std::os::unix::fs::PermissionsExt;
        let tmp = tempfile::tempdir().unwrap();
        let open = tmp.path().join("open");
        std::fs::create_dir(&open).unwrap();
        std::fs::set_permissions(&open, std::fs::Permissions::from_mode(0o755)).unwrap();
        let e = bica_os::fs::private_output_dir(&open)
            .unwrap_err()
            .to_string();
        assert!(
            e.contains("lets other users in") && e.contains("755"),
            "{e}"
        );
        let link = tmp.path().join("link");
        std::os::unix::fs::symlink(tmp.path().join("elsewhere"), &link).unwrap();
        assert!(
            bica_os::fs::private_output_dir(&link).is_err(),
            "a link is not followed"
        );
        // issue 25's probe: a parent another user may write in lets them swap the directory
        // for a link (and plant links where the recordings go)
        let shared = tmp.path().join("shared");
        std::fs::create_dir(&shared).unwrap();
        std::fs::set_permissions(&shared, std::fs::Permissions::from_mode(0o777)).unwrap();
        let e = bica_os::fs::private_output_dir(&shared.join("wav"))
            .unwrap_err()
            .to_string();
        assert!(e.contains("lets other users replace"), "{e}");
    }
}
