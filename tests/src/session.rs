//! Helpers for the tests that play sessions: a short plan, the configuration that plays it,
//! and following the scenario daemon's state.

use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

use bica_runtime::FrameSubscriber;
use bica_shm_types::ScenarioState;
use bica_shm_types::scenario::Phase;

/// Writes a plan of `games` (names), `trials` each, to `dir/plan.toml`: a short gap and
/// time-out, so a time-out costs the test little.
pub fn short_plan(dir: &Path, games: &[&str], trials: u32) -> PathBuf {
    let mut text = String::from("participant = \"test-child\"\ngap_ms = 500\n");
    for g in games {
        text.push_str(&format!(
            "[[games]]\ngame = \"{g}\"\ntrials = {trials}\ntimeout_ms = 6000\n"
        ));
    }
    let path = dir.join("plan.toml");
    std::fs::write(&path, text).unwrap();
    path
}

/// The four games' names, in the thesis's order.
pub const ALL_GAMES: [&str; 4] = [
    "peek-a-boo",
    "stand-up-sit-down",
    "just-imitate",
    "learn-our-body",
];

/// The configuration that plays `plan` on the whole default system (world, perception,
/// limbic, motor, scenario), with `args` added to the scenario daemon's.
pub fn config(plan: &Path, args: &str) -> String {
    format!(
        "[supervisor]\nstatus_interval_ms = 200\n\
         [daemons.scenario]\nargs = [\"--session\", \"{}\"{args}]\n",
        plan.display()
    )
}

/// Follows the scenario daemon's state frames.
pub struct Follow {
    /// The subscriber.
    pub states: FrameSubscriber<ScenarioState>,
    /// The newest frame.
    pub last: Option<ScenarioState>,
}

impl Follow {
    /// Takes every frame that came; the newest.
    pub fn poll(&mut self) -> Option<ScenarioState> {
        while let Some(s) = self.states.receive().expect("receive") {
            self.last = Some(*s.payload());
        }
        self.last
    }

    /// Waits until `cond` holds of the newest frame, calling `each` on every frame polled;
    /// panics after `timeout` with the last frame.
    pub fn until(
        &mut self,
        what: &str,
        timeout: Duration,
        mut cond: impl FnMut(&ScenarioState) -> bool,
    ) -> ScenarioState {
        let until = Instant::now() + timeout;
        loop {
            if let Some(s) = self.poll()
                && cond(&s)
            {
                return s;
            }
            assert!(
                Instant::now() < until,
                "timed out after {timeout:?} waiting for {what}; last state {:?}",
                self.last.map(describe)
            );
            std::thread::sleep(Duration::from_millis(10));
        }
    }
}

/// A state frame in a line.
pub fn describe(s: ScenarioState) -> String {
    format!(
        "session {} request {} phase {} game {} trial {}/{} score {}/{}/{} recorded {} backlog {} \
         without limbic {}",
        s.session,
        s.request,
        Phase::from_id(s.phase).map_or("?", |p| p.name()),
        s.game_index,
        s.trial,
        s.game_trials,
        s.correct,
        s.incorrect,
        s.timeouts,
        s.recorded,
        s.backlog,
        s.without_limbic
    )
}
