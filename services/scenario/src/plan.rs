//! The session plan (issue 15): who plays, who asks, and the games in turn with their trials,
//! time-outs and the robot's role. TOML, with an embedded default (`plan.toml`, the thesis's
//! study session: the four games, ten trials each); a file is read over it.
//!
//! Everything is checked when the plan is read, each problem named by its key, so a session
//! never starts on a plan it cannot finish.

use std::path::Path;

use serde::Deserialize;

use bica_shm_types::task::{Asker, Game};

/// The embedded default plan.
pub const EMBEDDED: &str = include_str!("../plan.toml");

/// Trials a game may have.
pub const TRIALS: std::ops::RangeInclusive<u32> = 1..=100;
/// How long a trial may wait for the gesture (ms): at least a second, at most a minute.
pub const TIMEOUT_MS: std::ops::RangeInclusive<u32> = 1_000..=60_000;
/// The gap after an answer (ms).
pub const GAP_MS: std::ops::RangeInclusive<u32> = 0..=60_000;
/// The longest participant id.
pub const MAX_ID_LEN: usize = 32;

/// The participant's group (the thesis's study: 10 normal children and 6 with ADHD).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Group {
    /// Typically developing.
    Normal,
    /// With ADHD.
    Adhd,
}

impl Group {
    /// Its name in plans and reports.
    pub fn name(self) -> &'static str {
        match self {
            Group::Normal => "normal",
            Group::Adhd => "adhd",
        }
    }
}

/// The robot's role in a game (thesis 4.3.1).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Role {
    /// The robot demonstrates each gesture; the child copies it.
    Demonstrator,
    /// The teacher demonstrates while the robot observes and records.
    Observer,
}

impl Role {
    /// Its name in plans and reports.
    pub fn name(self) -> &'static str {
        match self {
            Role::Demonstrator => "demonstrator",
            Role::Observer => "observer",
        }
    }
}

/// One game of the session.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct GamePlan {
    /// Which game.
    pub game: Game,
    /// Its trials (requests).
    pub trials: u32,
    /// How long a trial waits for the gesture before it counts as no answer (ms).
    pub timeout_ms: u32,
    /// The robot's role.
    pub role: Role,
}

/// A checked session plan.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Plan {
    /// The participant's pseudonymous id.
    pub participant: String,
    /// Their group.
    pub group: Group,
    /// Who gives the commands.
    pub asker: Asker,
    /// From an answer or a time-out to the next request (ms).
    pub gap_ms: u32,
    /// The games in the order they are played.
    pub games: Vec<GamePlan>,
}

/// Why a plan was not read.
#[derive(Debug, thiserror::Error)]
pub enum PlanError {
    /// The file could not be read.
    #[error("session plan {path}: {error}")]
    Read {
        /// The file.
        path: std::path::PathBuf,
        /// What the system said.
        error: std::io::Error,
    },
    /// Not TOML, an unknown key, or a value of the wrong type.
    #[error("session plan {origin}: {why}")]
    Parse {
        /// Where the text came from.
        origin: String,
        /// What is wrong, with the key's path.
        why: String,
    },
    /// A value outside what a session can play.
    #[error("session plan {origin}: {key}: {why}")]
    Invalid {
        /// Where the text came from.
        origin: String,
        /// The key, as a path (`games[2].trials`).
        key: String,
        /// What is wrong and what is allowed.
        why: String,
    },
}

/// The file's layout: every key optional, read over the embedded default.
#[derive(Debug, Default, Deserialize)]
#[serde(deny_unknown_fields)]
struct PlanFile {
    participant: Option<String>,
    group: Option<String>,
    asker: Option<String>,
    gap_ms: Option<u32>,
    games: Option<Vec<GameFile>>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct GameFile {
    game: String,
    trials: Option<u32>,
    timeout_ms: Option<u32>,
    role: Option<String>,
}

/// A game's settings where a file leaves them out.
const DEFAULT_TRIALS: u32 = 10;
const DEFAULT_TIMEOUT_MS: u32 = 8_000;

impl Plan {
    /// The embedded default.
    pub fn embedded() -> Self {
        Self::from_toml("embedded plan.toml", EMBEDDED)
            .expect("the embedded plan is tested to be valid")
    }

    /// A plan file, read over the embedded default.
    pub fn from_file(path: &Path) -> Result<Self, PlanError> {
        let text = bica_os::fs::read_input_text(
            path,
            bica_os::fs::Input {
                what: "a session plan",
                max_bytes: 1024 * 1024,
            },
        )
        .map_err(|error| PlanError::Read {
            path: path.to_owned(),
            error,
        })?;
        Self::embedded().over(&path.display().to_string(), &text)
    }

    /// A whole plan from TOML (every key given or defaulted as a file's); `origin` names it in
    /// errors.
    pub fn from_toml(origin: &str, text: &str) -> Result<Self, PlanError> {
        let empty = Plan {
            participant: String::new(),
            group: Group::Normal,
            asker: Asker::Robot,
            gap_ms: 1_500,
            games: Vec::new(),
        };
        empty.over(origin, text)
    }

    /// This plan with `text`'s keys over it.
    pub(crate) fn over(mut self, origin: &str, text: &str) -> Result<Self, PlanError> {
        let parse = |why: String| PlanError::Parse {
            origin: origin.to_owned(),
            why,
        };
        let invalid = |key: &str, why: String| PlanError::Invalid {
            origin: origin.to_owned(),
            key: key.to_owned(),
            why,
        };
        let value: toml::Value = toml::from_str(text).map_err(|e| parse(e.to_string()))?;
        let file: PlanFile =
            serde_path_to_error::deserialize(value).map_err(|e| parse(e.to_string()))?;
        if let Some(id) = file.participant {
            self.participant = id;
        }
        check_participant(&self.participant).map_err(|why| invalid("participant", why))?;
        if let Some(g) = file.group {
            self.group = match g.as_str() {
                "normal" => Group::Normal,
                "adhd" => Group::Adhd,
                _ => return Err(invalid("group", format!("{g:?}, not normal or adhd"))),
            };
        }
        if let Some(a) = file.asker {
            self.asker = Asker::from_name(&a)
                .ok_or_else(|| invalid("asker", format!("{a:?}, not robot or teacher")))?;
        }
        if let Some(gap) = file.gap_ms {
            self.gap_ms = gap;
        }
        in_range(self.gap_ms, &GAP_MS).map_err(|why| invalid("gap_ms", why))?;
        if let Some(games) = file.games {
            self.games.clear();
            for (k, g) in games.iter().enumerate() {
                let key = |name: &str| format!("games[{k}].{name}");
                let game = Game::from_name(&g.game).ok_or_else(|| {
                    let names: Vec<&str> = Game::ALL.iter().map(|g| g.name()).collect();
                    invalid(
                        &key("game"),
                        format!("{:?}, not one of {}", g.game, names.join(", ")),
                    )
                })?;
                let role = match g.role.as_deref() {
                    None | Some("demonstrator") => Role::Demonstrator,
                    Some("observer") => Role::Observer,
                    Some(r) => {
                        return Err(invalid(
                            &key("role"),
                            format!("{r:?}, not demonstrator or observer"),
                        ));
                    }
                };
                let plan = GamePlan {
                    game,
                    trials: g.trials.unwrap_or(DEFAULT_TRIALS),
                    timeout_ms: g.timeout_ms.unwrap_or(DEFAULT_TIMEOUT_MS),
                    role,
                };
                in_range(plan.trials, &TRIALS).map_err(|why| invalid(&key("trials"), why))?;
                in_range(plan.timeout_ms, &TIMEOUT_MS)
                    .map_err(|why| invalid(&key("timeout_ms"), why))?;
                self.games.push(plan);
            }
        }
        if self.games.is_empty() {
            return Err(invalid("games", "no game to play".into()));
        }
        Ok(self)
    }

    /// The session's trials, all games.
    pub fn trials(&self) -> u32 {
        self.games.iter().map(|g| g.trials).sum()
    }

    /// The whole plan as TOML, every key written: what the history keeps with a session, so
    /// a restarted daemon continues it on the plan it began with, whatever the files say now.
    pub fn to_toml(&self) -> String {
        let mut out = format!(
            "participant = \"{}\"\ngroup = \"{}\"\nasker = \"{}\"\ngap_ms = {}\n",
            self.participant,
            self.group.name(),
            self.asker.name(),
            self.gap_ms
        );
        for g in &self.games {
            out.push_str(&format!(
                "\n[[games]]\ngame = \"{}\"\ntrials = {}\ntimeout_ms = {}\nrole = \"{}\"\n",
                g.game.name(),
                g.trials,
                g.timeout_ms,
                g.role.name()
            ));
        }
        out
    }
}

fn in_range(v: u32, r: &std::ops::RangeInclusive<u32>) -> Result<(), String> {
    if r.contains(&v) {
        Ok(())
    } else {
        Err(format!("{v}, not within {}..={}", r.start(), r.end()))
    }
}

/// A pseudonymous id: 1 to [`MAX_ID_LEN`] letters, digits, '-' or '_'. Names with spaces
/// cannot be given, and the id goes into file names and reports unescaped.
fn check_participant(id: &str) -> Result<(), String> {
    if id.is_empty() || id.len() > MAX_ID_LEN {
        return Err(format!(
            "{id:?}: an id of 1 to {MAX_ID_LEN} characters is needed"
        ));
    }
    if let Some(c) = id
        .chars()
        .find(|c| !(c.is_ascii_alphanumeric() || *c == '-' || *c == '_'))
    {
        return Err(format!(
            "{id:?} holds {c:?}: a pseudonymous id is letters, digits, '-' and '_'"
        ));
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn invalid_key(r: Result<Plan, PlanError>) -> String {
        match r {
            Err(PlanError::Invalid { key, .. }) => key,
            other => panic!("not an invalid value: {other:?}"),
        }
    }

    #[test]
    fn the_embedded_plan_is_the_thesis_session() {
        let p = Plan::embedded();
        let games: Vec<Game> = p.games.iter().map(|g| g.game).collect();
        assert_eq!(games, Game::ALL);
        assert!(
            p.games
                .iter()
                .all(|g| g.trials == 10 && g.timeout_ms == 8_000 && g.role == Role::Demonstrator)
        );
        assert_eq!(p.trials(), 40);
        assert_eq!(
            (p.group, p.asker, p.gap_ms),
            (Group::Normal, Asker::Robot, 1_500)
        );
        assert_eq!(p.participant, "participant-01");
    }

    #[test]
    fn a_file_needs_only_what_it_changes() {
        let p = Plan::embedded()
            .over(
                "test.toml",
                "participant = \"c07\"\ngroup = \"adhd\"\nasker = \"teacher\"\n\
                 [[games]]\ngame = \"just-imitate\"\ntrials = 2\nrole = \"observer\"\n\
                 [[games]]\ngame = \"just-imitate\"\ntrials = 2\n",
            )
            .unwrap();
        assert_eq!((p.participant.as_str(), p.group), ("c07", Group::Adhd));
        assert_eq!((p.asker, p.gap_ms), (Asker::Teacher, 1_500));
        // its games replace the default's; what a game leaves out is the default
        assert_eq!(
            p.games,
            [
                GamePlan {
                    game: Game::JustImitate,
                    trials: 2,
                    timeout_ms: 8_000,
                    role: Role::Observer
                },
                GamePlan {
                    game: Game::JustImitate,
                    trials: 2,
                    timeout_ms: 8_000,
                    role: Role::Demonstrator
                },
            ]
        );
        // no games given: the default's four stay
        let p = Plan::embedded().over("t", "gap_ms = 0\n").unwrap();
        assert_eq!((p.games.len(), p.gap_ms), (4, 0));
    }

    #[test]
    fn bad_values_are_refused_by_their_key() {
        let e = Plan::embedded();
        let g = |body: &str| format!("[[games]]\ngame = \"peek-a-boo\"\n{body}\n");
        assert_eq!(
            invalid_key(e.clone().over("t", &g("trials = 0"))),
            "games[0].trials"
        );
        assert_eq!(
            invalid_key(e.clone().over("t", &g("trials = 101"))),
            "games[0].trials"
        );
        assert_eq!(
            invalid_key(e.clone().over("t", &g("timeout_ms = 999"))),
            "games[0].timeout_ms"
        );
        assert_eq!(
            invalid_key(e.clone().over("t", &g("role = \"boss\""))),
            "games[0].role"
        );
        assert_eq!(
            invalid_key(e.clone().over("t", "[[games]]\ngame = \"chess\"\n")),
            "games[0].game"
        );
        assert_eq!(invalid_key(e.clone().over("t", "games = []\n")), "games");
        assert_eq!(
            invalid_key(e.clone().over("t", "group = \"adults\"\n")),
            "group"
        );
        assert_eq!(
            invalid_key(e.clone().over("t", "asker = \"parent\"\n")),
            "asker"
        );
        assert_eq!(
            invalid_key(e.clone().over("t", "gap_ms = 60001\n")),
            "gap_ms"
        );
        for id in ["", "Anna Smith", "a/b", "../x", &"x".repeat(33)] {
            let text = format!("participant = {id:?}\n");
            assert_eq!(
                invalid_key(e.clone().over("t", &text)),
                "participant",
                "{id:?}"
            );
        }
        // the message says what is allowed
        let msg = e
            .clone()
            .over("t", &g("trials = 0"))
            .unwrap_err()
            .to_string();
        assert!(
            msg.contains("t: games[0].trials: 0, not within 1..=100"),
            "{msg}"
        );
    }

    #[test]
    fn unknown_keys_and_wrong_types_are_refused_with_their_path() {
        let e = Plan::embedded();
        let parse = |r: Result<Plan, PlanError>| match r {
            Err(PlanError::Parse { why, .. }) => why,
            other => panic!("not a parse error: {other:?}"),
        };
        let why = parse(
            e.clone()
                .over("t", "[[games]]\ngame = \"peek-a-boo\"\ntrails = 3\n"),
        );
        assert!(why.contains("trails"), "{why}");
        let why = parse(e.clone().over("t", "gap_ms = \"soon\"\n"));
        assert!(why.contains("gap_ms"), "{why}");
        let why = parse(e.clone().over("t", "gap_ms = -5\n"));
        assert!(why.contains("gap_ms"), "{why}");
        parse(e.clone().over("t", "not toml at all = = \n"));
    }

    #[test]
    fn a_plan_written_out_reads_back_the_same() {
        let plan = Plan::embedded()
            .over(
                "test",
                "participant = \"kid_7\"\ngroup = \"adhd\"\nasker = \"teacher\"\ngap_ms = 0\n\
                 [[games]]\ngame = \"just-imitate\"\ntrials = 3\nrole = \"observer\"\n",
            )
            .unwrap();
        let text = plan.to_toml();
        assert_eq!(Plan::from_toml("written", &text).unwrap(), plan, "{text}");
        assert_eq!(
            Plan::from_toml("written", &Plan::embedded().to_toml()).unwrap(),
            Plan::embedded()
        );
    }

    #[test]
    fn a_missing_file_is_an_error_that_names_it() {
        let err = Plan::from_file(Path::new("/nonexistent/plan.toml")).unwrap_err();
        assert!(matches!(err, PlanError::Read { .. }));
        assert!(err.to_string().contains("/nonexistent/plan.toml"), "{err}");
    }
}
