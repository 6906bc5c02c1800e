//! What the scenario manager publishes about the session it plays (thesis 4.3, Appendix A):
//! where it is, what it waits for, and the score so far. The therapist's view and `bica run`'s
//! progress line read it.

use bytemuck::{Pod, Zeroable};
use iceoryx2::prelude::ZeroCopySend;

use crate::fixed_str::FixedStr;
use crate::header::FrameHeader;

vocabulary! {
    /// Where a trial is (Appendix A's loop).
    Phase {
        /// Not playing yet (the session is being opened).
        Starting = "starting",
        /// The robot shows the gesture (a demonstration).
        Demonstrating = "demonstrating",
        /// The request stands: waiting for the gesture or the time-out.
        Waiting = "waiting",
        /// Scored: waiting for the limbic system's reaction to the answer.
        Reacting = "reacting",
        /// Between trials.
        Gap = "gap",
        /// Played to its end.
        Done = "done",
    }
}

/// The session's state, published every scenario tick.
#[repr(C)]
#[derive(Debug, Clone, Copy, PartialEq, Pod, Zeroable, ZeroCopySend)]
#[type_name("bica.ScenarioState")]
pub struct ScenarioState {
    /// The common header.
    pub header: FrameHeader,
    /// The session's id in the interaction history.
    pub session: u64,
    /// The standing or last `TaskRequest`'s number (0: none yet).
    pub request: u32,
    /// A [`Phase`] id.
    pub phase: u32,
    /// The game being played, a `task::Game` id, and its place in the plan (from 0).
    pub game: u32,
    /// See `game`.
    pub game_index: u32,
    /// The trial within the game (from 0), and the game's trials.
    pub trial: u32,
    /// See `trial`.
    pub game_trials: u32,
    /// The robot's role in the game: 0 demonstrator, 1 observer.
    pub role: u32,
    /// The gesture asked (a `task::Gesture` id).
    pub asked: u32,
    /// Trials scored so far in the session: correct ...
    pub correct: u32,
    /// ... incorrect ...
    pub incorrect: u32,
    /// ... and timed out.
    pub timeouts: u32,
    /// Trials in the whole plan.
    pub session_trials: u32,
    /// Trials the history has committed to disk.
    pub recorded: u32,
    /// Trials waiting to be written (the writer is behind).
    pub backlog: u32,
    /// Trials recorded without the limbic system's snapshot (it did not react in time).
    pub without_limbic: u32,
    /// The last trial's outcome: 0 none yet, 1 correct, 2 incorrect, 3 time-out.
    pub last_outcome: u32,
    /// Trials finished: scored, and the limbic system's reaction taken (or waited for in
    /// vain). A new count is a new trial to report; the `last_*` fields describe it.
    pub trials_done: u32,
    /// The last finished trial's game (a `task::Game` id) ...
    pub last_game: u32,
    /// ... its place in the game (from 0) ...
    pub last_trial: u32,
    /// ... the gesture asked (a `task::Gesture` id) ...
    pub last_asked: u32,
    /// ... the gesture made (an id; `percept::NONE` at a time-out) ...
    pub last_made: u32,
    /// ... the response time (s; 0 at a time-out) ...
    pub last_response_s: f32,
    /// ... the limbic system's emotion after it (empty: no reaction) ...
    pub last_feeling: FixedStr<16>,
    /// ... and the gesture its basal ganglia chose in reply.
    pub last_reaction: FixedStr<16>,
}
crate::impl_frame!(ScenarioState, "bica.ScenarioState", 1);
crate::assert_frame_size!(ScenarioState, 32 + 8 + 22 * 4 + 32);

vocabulary! {
    /// What the robot says (its voice, thesis 4.3 and Appendix A: the prompts and "Correct" /
    /// "Incorrect").
    Say {
        /// A game begins: its name.
        Game = "game",
        /// A trial's request: what to do.
        Prompt = "prompt",
        /// The asked gesture was made.
        Correct = "correct",
        /// Another gesture was made.
        Incorrect = "incorrect",
        /// Nothing was made in time.
        Timeout = "timeout",
        /// The session is over.
        Farewell = "farewell",
    }
}

/// One utterance of the robot. A new utterance has a new `number`; whoever speaks it (the
/// scenario daemon's voice) or hears it (the simulated world) acts once per number.
#[repr(C)]
#[derive(Debug, Clone, Copy, PartialEq, Pod, Zeroable, ZeroCopySend)]
#[type_name("bica.Utterance")]
pub struct Utterance {
    /// The common header.
    pub header: FrameHeader,
    /// Number of the utterance, from 1.
    pub number: u32,
    /// A [`Say`] id.
    pub kind: u32,
    /// The `TaskRequest` it belongs to (0: none).
    pub request: u32,
    /// Reserved, zero.
    pub reserved: u32,
    /// The words.
    pub text: FixedStr<96>,
}
crate::impl_frame!(Utterance, "bica.Utterance", 1);
crate::assert_frame_size!(Utterance, 32 + 16 + 96);
