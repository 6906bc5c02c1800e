//! The session's progress beside the daemons' status: `bica run` follows the scenario daemon's
//! `ScenarioState` frames and reports each finished trial once, and the session's end.

use bica_shm_types::ScenarioState;
use bica_shm_types::percept::NONE;
use bica_shm_types::scenario::Phase;
use bica_shm_types::task::{Game, Gesture};

/// What a followed frame gives to report.
#[derive(Debug, Clone, PartialEq)]
pub enum News {
    /// A trial finished.
    Trial(TrialLine),
    /// The session is played to its end.
    Done {
        /// The session's id.
        session: u64,
        /// Correct, incorrect, timed out.
        score: [u32; 3],
    },
}

/// A finished trial, as a person reads it.
#[derive(Debug, Clone, PartialEq)]
pub struct TrialLine {
    /// The session's id.
    pub session: u64,
    /// Trials finished in the session, and planned.
    pub done: u32,
    /// See `done`.
    pub planned: u32,
    /// The game's name.
    pub game: &'static str,
    /// The trial within its game, from 1.
    pub trial: u32,
    /// The gesture asked.
    pub asked: &'static str,
    /// "correct", "incorrect" or "time-out".
    pub outcome: &'static str,
    /// The gesture made and the response time (s), unless it timed out.
    pub made: Option<(&'static str, f32)>,
    /// The limbic system's emotion and chosen gesture, if it reacted.
    pub reaction: Option<(String, String)>,
    /// Correct, incorrect, timed out so far.
    pub score: [u32; 3],
}

impl TrialLine {
    /// The line `bica run` prints.
    pub fn text(&self) -> String {
        let made = match self.made {
            Some((g, rt)) if g == self.asked => format!(" in {rt:.1} s"),
            Some((g, rt)) => format!(" ({g} in {rt:.1} s)"),
            None => String::new(),
        };
        let reaction = self.reaction.as_ref().map_or_else(
            || " · no limbic reaction".to_owned(),
            |(feeling, chose)| format!(" · the robot feels {feeling}, answers with {chose}"),
        );
        format!(
            "trial {}/{}  {} {}: {} → {}{made}{reaction} · score {} correct, {} incorrect, {} \
             time-outs",
            self.done,
            self.planned,
            self.game,
            self.trial,
            self.asked,
            self.outcome,
            self.score[0],
            self.score[1],
            self.score[2]
        )
    }

    /// The line as `--json` gives it.
    pub fn json(&self) -> serde_json::Value {
        serde_json::json!({
            "event": "trial",
            "session": self.session,
            "done": self.done,
            "planned": self.planned,
            "game": self.game,
            "trial": self.trial,
            "asked": self.asked,
            "outcome": self.outcome,
            "made": self.made.map(|m| m.0),
            "response_s": self.made.map(|m| m.1),
            "feeling": self.reaction.as_ref().map(|r| r.0.clone()),
            "reaction": self.reaction.as_ref().map(|r| r.1.clone()),
            "score": self.score,
        })
    }
}

/// Follows the state frames; each trial and the end are reported once.
#[derive(Debug, Default)]
pub struct Progress {
    /// (session, trials finished) last reported.
    seen: Option<(u64, u32)>,
    done_reported: Option<u64>,
}

impl Progress {
    /// What `s` brings that was not reported yet. A frame from a continued session (a
    /// restarted daemon) reports its trials from where it goes on.
    pub fn follow(&mut self, s: &ScenarioState) -> Vec<News> {
        let mut news = Vec::new();
        let score = [s.correct, s.incorrect, s.timeouts];
        let fresh = match self.seen {
            Some((session, done)) => session != s.session || s.trials_done > done,
            None => s.trials_done > 0,
        };
        if fresh && s.trials_done > 0 {
            let name = |id: u32| Gesture::from_id(id).map_or("?", |g| g.name());
            let outcome = match s.last_outcome {
                1 => "correct",
                2 => "incorrect",
                _ => "time-out",
            };
            let made = (s.last_made != NONE).then(|| (name(s.last_made), s.last_response_s));
            let feeling = s.last_feeling.as_str();
            news.push(News::Trial(TrialLine {
                session: s.session,
                done: s.correct + s.incorrect + s.timeouts,
                planned: s.session_trials,
                game: Game::from_id(s.last_game).map_or("?", |g| g.name()),
                trial: s.last_trial + 1,
                asked: name(s.last_asked),
                outcome,
                made,
                reaction: (!feeling.is_empty())
                    .then(|| (feeling.to_owned(), s.last_reaction.as_str().to_owned())),
                score,
            }));
        }
        self.seen = Some((s.session, s.trials_done));
        if s.phase == Phase::Done as u32 && self.done_reported != Some(s.session) {
            self.done_reported = Some(s.session);
            news.push(News::Done {
                session: s.session,
                score,
            });
        }
        news
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use bica_shm_types::FixedStr;
    use bytemuck::Zeroable;

    fn state(done: u32, outcome: u32) -> ScenarioState {
        let mut s = ScenarioState::zeroed();
        s.session = 4;
        s.session_trials = 8;
        s.trials_done = done;
        (s.correct, s.incorrect, s.timeouts) = (done.min(1), done.saturating_sub(1), 0);
        s.last_outcome = outcome;
        s.last_game = Game::PeekABoo.id();
        s.last_trial = done - 1;
        s.last_asked = Gesture::HideFace.id();
        s.last_made = if outcome == 1 {
            Gesture::HideFace.id()
        } else {
            Gesture::Clapping.id()
        };
        s.last_response_s = 2.31;
        s.last_feeling = FixedStr::new("happy");
        s.last_reaction = FixedStr::new("salute");
        s.phase = Phase::Gap as u32;
        s
    }

    #[test]
    fn each_trial_is_reported_once_with_what_happened_and_the_end_once() {
        let mut p = Progress::default();
        let first = p.follow(&state(1, 1));
        assert_eq!(first.len(), 1);
        let News::Trial(t) = &first[0] else {
            panic!("{first:?}")
        };
        assert_eq!(
            t.text(),
            "trial 1/8  peek-a-boo 1: hide-face → correct in 2.3 s · the robot feels happy, \
             answers with salute · score 1 correct, 0 incorrect, 0 time-outs"
        );
        assert_eq!(p.follow(&state(1, 1)), vec![], "the same trial again");
        let second = p.follow(&state(2, 2));
        let News::Trial(t) = &second[0] else {
            panic!("{second:?}")
        };
        assert!(
            t.text()
                .contains("hide-face → incorrect (clapping in 2.3 s)"),
            "{}",
            t.text()
        );
        assert_eq!(t.json()["made"], "clapping");
        let mut end = state(2, 2);
        end.phase = Phase::Done as u32;
        assert_eq!(
            p.follow(&end),
            vec![News::Done {
                session: 4,
                score: [1, 1, 0]
            }]
        );
        assert_eq!(p.follow(&end), vec![]);
        // nothing finished yet: nothing to say
        let mut q = Progress::default();
        let mut none = ScenarioState::zeroed();
        none.session = 1;
        assert_eq!(q.follow(&none), vec![]);
    }
}
