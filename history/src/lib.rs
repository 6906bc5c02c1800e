//! The interaction history (issue 15, thesis 4.4): every session, its participant, its games,
//! each trial's request and outcome, and the limbic system's state the trial left, in one
//! SQLite database.
//!
//! - **Private and direct.** The database's directory is created 0700, the file 0600 and never
//!   through a symbolic link; its WAL and shared-memory files inherit the file's mode.
//! - **Durable per trial.** WAL with `synchronous = FULL`: a trial is one transaction, so a
//!   writer killed at any moment loses at most the trial it was writing.
//! - **Versioned.** `PRAGMA user_version` is the schema's version; opening applies the
//!   migrations it lacks, in order, each in a transaction, and refuses a database written by a
//!   newer build.
//! - **Off the loops.** Nothing here runs on a real-time loop: the scenario daemon writes from a
//!   thread of its own.

#![forbid(unsafe_code)]
#![warn(missing_docs)]

use std::os::unix::fs::OpenOptionsExt;
use std::path::{Path, PathBuf};

use rusqlite::{Connection, OpenFlags, OptionalExtension, params};

/// The schema, one migration a version: `MIGRATIONS[k]` takes version k to k + 1.
const MIGRATIONS: &[&str] = &[
    // 1: the first schema
    "CREATE TABLE participants (
         id TEXT PRIMARY KEY,
         grp TEXT NOT NULL
     );
     CREATE TABLE sessions (
         id INTEGER PRIMARY KEY,
         participant TEXT NOT NULL REFERENCES participants(id),
         asker TEXT NOT NULL,
         plan TEXT NOT NULL,
         started_ns INTEGER NOT NULL,
         ended_ns INTEGER,
         state TEXT NOT NULL CHECK (state IN ('open', 'closed', 'abandoned'))
     );
     CREATE TABLE games (
         id INTEGER PRIMARY KEY,
         session INTEGER NOT NULL REFERENCES sessions(id),
         ordinal INTEGER NOT NULL,
         game TEXT NOT NULL,
         role TEXT NOT NULL,
         trials INTEGER NOT NULL,
         timeout_ms INTEGER NOT NULL,
         UNIQUE (session, ordinal)
     );
     CREATE TABLE trials (
         id INTEGER PRIMARY KEY,
         game INTEGER NOT NULL REFERENCES games(id),
         ordinal INTEGER NOT NULL,
         request INTEGER NOT NULL,
         asked TEXT NOT NULL,
         requested_ns INTEGER NOT NULL,
         response_s REAL,
         recognised TEXT,
         gesture_error REAL,
         tf INTEGER NOT NULL CHECK (tf IN (0, 1)),
         outcome TEXT NOT NULL CHECK (outcome IN ('correct', 'incorrect', 'timeout')),
         UNIQUE (game, ordinal)
     );
     CREATE TABLE limbic (
         trial INTEGER PRIMARY KEY REFERENCES trials(id),
         arousal REAL NOT NULL,
         valence REAL NOT NULL,
         emotion TEXT NOT NULL,
         rew_am REAL NOT NULL,
         performance REAL NOT NULL,
         epi_resp REAL NOT NULL,
         cost_j REAL NOT NULL,
         bg_state INTEGER NOT NULL,
         action_set INTEGER NOT NULL,
         gesture TEXT NOT NULL,
         rew_bg REAL NOT NULL
     );",
    // 2: whether the robot demonstrated the gesture before asking (NULL: it does not in that
    // game or role; 0: it was asked to and did not); the last request number a session asked,
    // recorded when asked (a trial is recorded only when it ends)
    "ALTER TABLE trials ADD COLUMN shown INTEGER CHECK (shown IN (0, 1));
     ALTER TABLE sessions ADD COLUMN last_request INTEGER;",
];

/// The schema version this build writes.
pub const SCHEMA_VERSION: u32 = MIGRATIONS.len() as u32;

/// Why the history could not be opened or written.
#[derive(Debug, thiserror::Error)]
pub enum HistoryError {
    /// The file or its directory could not be made or opened.
    #[error("history {path}: {error}")]
    File {
        /// The database.
        path: PathBuf,
        /// What the system said.
        error: std::io::Error,
    },
    /// The path is a symbolic link (bica never follows one to a database).
    #[error("history {0}: a symbolic link, which bica does not follow")]
    Link(PathBuf),
    /// The file, or its directory, is not its owner's alone: another user could read it or
    /// change it under bica.
    #[error("history {path}: {why}; bica keeps the history private to its owner")]
    Exposed {
        /// The file or directory.
        path: PathBuf,
        /// What is wrong.
        why: String,
    },
    /// Written by a newer build.
    #[error("history {path}: schema version {found}, this build reads up to {SCHEMA_VERSION}")]
    Newer {
        /// The database.
        path: PathBuf,
        /// Its version.
        found: u32,
    },
    /// SQLite's own error.
    #[error("history: {0}")]
    Sql(#[from] rusqlite::Error),
    /// A reference to a session or game that is not in the database.
    #[error("history: no {what} {id}")]
    Missing {
        /// "session" or "game".
        what: &'static str,
        /// Its id.
        id: i64,
    },
}

/// Refuses a file (or directory) that is not the effective user's, or that others may read or
/// write (a directory: write).
fn private(path: &Path, m: &std::fs::Metadata, dir: bool) -> Result<(), HistoryError> {
    use std::os::unix::fs::MetadataExt;
    let exposed = |why: String| HistoryError::Exposed {
        path: path.to_owned(),
        why,
    };
    let me = bica_os::process::effective_uid();
    if m.uid() != me && !(dir && m.uid() == 0) {
        return Err(exposed(format!(
            "owned by uid {}, not by uid {me}",
            m.uid()
        )));
    }
    let open_to = if dir { 0o022 } else { 0o077 };
    if m.mode() & open_to != 0 {
        return Err(exposed(format!(
            "mode {:o} lets other users {}",
            m.mode() & 0o777,
            if dir { "write in it" } else { "in" }
        )));
    }
    Ok(())
}

/// A session as it starts.
#[derive(Debug, Clone, PartialEq)]
pub struct SessionStart {
    /// The participant's pseudonymous id.
    pub participant: String,
    /// Their group ("normal", "adhd").
    pub group: String,
    /// Who gives the commands ("robot", "teacher").
    pub asker: String,
    /// The plan, as the TOML it was read from, so the session can be read back whole.
    pub plan: String,
    /// When it started (ns, the system's monotonic clock).
    pub started_ns: u64,
    /// Its games, in order.
    pub games: Vec<GameStart>,
}

/// One game of a session.
#[derive(Debug, Clone, PartialEq)]
pub struct GameStart {
    /// The game's name.
    pub game: String,
    /// The robot's role.
    pub role: String,
    /// Trials planned.
    pub trials: u32,
    /// A trial's time-out (ms).
    pub timeout_ms: u32,
}

/// A trial's outcome.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Outcome {
    /// The asked gesture, made.
    Correct,
    /// Another gesture.
    Incorrect,
    /// No gesture before the time-out.
    Timeout,
}

impl Outcome {
    fn name(self) -> &'static str {
        match self {
            Outcome::Correct => "correct",
            Outcome::Incorrect => "incorrect",
            Outcome::Timeout => "timeout",
        }
    }

    fn from_name(s: &str) -> Option<Self> {
        [Outcome::Correct, Outcome::Incorrect, Outcome::Timeout]
            .into_iter()
            .find(|o| o.name() == s)
    }
}

/// One finished trial.
#[derive(Debug, Clone, PartialEq)]
pub struct Trial {
    /// Its place in its game, from 0.
    pub ordinal: u32,
    /// The `TaskRequest`'s number.
    pub request: u32,
    /// The gesture asked.
    pub asked: String,
    /// When it was asked (ns).
    pub requested_ns: u64,
    /// Whether the robot showed the gesture first (`None`: it does not in that game or role).
    pub shown: Option<bool>,
    /// The response time (s), `None` at a time-out.
    pub response_s: Option<f64>,
    /// The gesture recognised, `None` at a time-out.
    pub recognised: Option<String>,
    /// The gesture error, `None` at a time-out.
    pub gesture_error: Option<f64>,
    /// The TF bit.
    pub tf: bool,
    /// Its outcome.
    pub outcome: Outcome,
}

/// The limbic system's state after a trial's event (thesis 4.4's quantities).
#[derive(Debug, Clone, PartialEq)]
pub struct LimbicSnapshot {
    /// The amygdala's arousal A.
    pub arousal: f64,
    /// Its valence V.
    pub valence: f64,
    /// The emotion's name.
    pub emotion: String,
    /// The amygdala's reward.
    pub rew_am: f64,
    /// The windowed performance p.
    pub performance: f64,
    /// The hippocampus's episodic response.
    pub epi_resp: f64,
    /// The hippocampus's cost J.
    pub cost_j: f64,
    /// The basal ganglia's state (1-4).
    pub bg_state: u32,
    /// The action set chosen.
    pub action_set: u32,
    /// The gesture chosen.
    pub gesture: String,
    /// The basal ganglia's reward.
    pub rew_bg: f64,
}

/// A trial with the session, participant and game it belongs to: what a report reads.
#[derive(Debug, Clone, PartialEq)]
pub struct TrialRow {
    /// The session's id.
    pub session: i64,
    /// The participant's pseudonymous id ...
    pub participant: String,
    /// ... and group.
    pub group: String,
    /// Who asked ("robot", "teacher").
    pub asker: String,
    /// The game's name.
    pub game: String,
    /// The trial.
    pub trial: Trial,
    /// Its limbic snapshot, if one was recorded.
    pub limbic: Option<LimbicSnapshot>,
}

/// A session in the database.
#[derive(Debug, Clone, PartialEq)]
pub struct Session {
    /// Its id.
    pub id: i64,
    /// The participant.
    pub participant: String,
    /// "open", "closed" or "abandoned".
    pub state: String,
    /// Its games' ids, in order.
    pub games: Vec<i64>,
}

/// An open history database.
pub struct History {
    db: Connection,
}

impl History {
    /// Opens (creating if need be) the history at `path`, private to its owner, migrated to
    /// this build's schema.
    pub fn open(path: &Path) -> Result<Self, HistoryError> {
        let file = |error| HistoryError::File {
            path: path.to_owned(),
            error,
        };
        // the directory is checked before anything is made in it: a directory another user owns
        // or may write in gets no file of bica's (not even an empty one)
        if let Some(dir) = path.parent().filter(|d| !d.as_os_str().is_empty()) {
            bica_os::fs::create_private_dir_all(dir).map_err(file)?;
            let m = std::fs::metadata(dir).map_err(|error| HistoryError::File {
                path: dir.to_owned(),
                error,
            })?;
            private(dir, &m, true)?;
        }
        if std::fs::symlink_metadata(path).is_ok_and(|m| m.file_type().is_symlink()) {
            return Err(HistoryError::Link(path.to_owned()));
        }
        // made here, 0600 and not through a link, before SQLite opens it by name; one that was
        // there already must be ours alone, in a directory no one else can write to
        let f = std::fs::OpenOptions::new()
            .read(true)
            .write(true)
            .create(true)
            .truncate(false)
            .mode(0o600)
            .custom_flags(bica_os::fs::NO_FOLLOW | bica_os::fs::CLOSE_ON_EXEC)
            .open(path)
            .map_err(file)?;
        private(path, &f.metadata().map_err(file)?, false)?;
        // and SQLite too refuses a link put there since (the database's own name; its WAL
        // and shared-memory files sit beside it in the private directory)
        let flags = OpenFlags::SQLITE_OPEN_READ_WRITE
            | OpenFlags::SQLITE_OPEN_CREATE
            | OpenFlags::SQLITE_OPEN_NOFOLLOW
            | OpenFlags::SQLITE_OPEN_NO_MUTEX;
        let db = Connection::open_with_flags(path, flags)?;
        db.pragma_update(None, "journal_mode", "WAL")?;
        db.pragma_update(None, "synchronous", "FULL")?;
        db.pragma_update(None, "foreign_keys", "ON")?;
        let mut h = Self { db };
        h.migrate(path)?;
        Ok(h)
    }

    /// The database's schema version.
    pub fn version(&self) -> Result<u32, HistoryError> {
        Ok(self
            .db
            .pragma_query_value(None, "user_version", |r| r.get(0))?)
    }

    fn migrate(&mut self, path: &Path) -> Result<(), HistoryError> {
        let found = self.version()?;
        if found > SCHEMA_VERSION {
            return Err(HistoryError::Newer {
                path: path.to_owned(),
                found,
            });
        }
        for (k, sql) in MIGRATIONS.iter().enumerate().skip(found as usize) {
            let tx = self.db.transaction()?;
            tx.execute_batch(sql)?;
            tx.pragma_update(None, "user_version", k as u32 + 1)?;
            tx.commit()?;
        }
        Ok(())
    }

    /// Records a session's start and its games, in one transaction: its id and its games'.
    pub fn begin_session(&mut self, s: &SessionStart) -> Result<(i64, Vec<i64>), HistoryError> {
        let tx = self.db.transaction()?;
        tx.execute(
            "INSERT INTO participants (id, grp) VALUES (?1, ?2)
             ON CONFLICT (id) DO UPDATE SET grp = excluded.grp",
            params![s.participant, s.group],
        )?;
        tx.execute(
            "INSERT INTO sessions (participant, asker, plan, started_ns, state)
             VALUES (?1, ?2, ?3, ?4, 'open')",
            params![s.participant, s.asker, s.plan, s.started_ns as i64],
        )?;
        let session = tx.last_insert_rowid();
        let mut games = Vec::with_capacity(s.games.len());
        for (k, g) in s.games.iter().enumerate() {
            tx.execute(
                "INSERT INTO games (session, ordinal, game, role, trials, timeout_ms)
                 VALUES (?1, ?2, ?3, ?4, ?5, ?6)",
                params![session, k as i64, g.game, g.role, g.trials, g.timeout_ms],
            )?;
            games.push(tx.last_insert_rowid());
        }
        tx.commit()?;
        Ok((session, games))
    }

    /// Records a finished trial of `game` with the limbic state it left, in one transaction.
    pub fn record_trial(
        &mut self,
        game: i64,
        t: &Trial,
        limbic: Option<&LimbicSnapshot>,
    ) -> Result<i64, HistoryError> {
        let tx = self.db.transaction()?;
        let known: Option<i64> = tx
            .query_row("SELECT id FROM games WHERE id = ?1", [game], |r| r.get(0))
            .optional()?;
        if known.is_none() {
            return Err(HistoryError::Missing {
                what: "game",
                id: game,
            });
        }
        tx.execute(
            "INSERT INTO trials (game, ordinal, request, asked, requested_ns, response_s,
                                 recognised, gesture_error, tf, outcome, shown)
             VALUES (?1, ?2, ?3, ?4, ?5, ?6, ?7, ?8, ?9, ?10, ?11)",
            params![
                game,
                t.ordinal,
                t.request,
                t.asked,
                t.requested_ns as i64,
                t.response_s,
                t.recognised,
                t.gesture_error,
                t.tf,
                t.outcome.name(),
                t.shown
            ],
        )?;
        let trial = tx.last_insert_rowid();
        if let Some(l) = limbic {
            tx.execute(
                "INSERT INTO limbic (trial, arousal, valence, emotion, rew_am, performance,
                                     epi_resp, cost_j, bg_state, action_set, gesture, rew_bg)
                 VALUES (?1, ?2, ?3, ?4, ?5, ?6, ?7, ?8, ?9, ?10, ?11, ?12)",
                params![
                    trial,
                    l.arousal,
                    l.valence,
                    l.emotion,
                    l.rew_am,
                    l.performance,
                    l.epi_resp,
                    l.cost_j,
                    l.bg_state,
                    l.action_set,
                    l.gesture,
                    l.rew_bg
                ],
            )?;
        }
        tx.commit()?;
        Ok(trial)
    }

    /// Marks a session closed (played to its end) or abandoned (stopped early), at `ended_ns`.
    pub fn end_session(
        &mut self,
        id: i64,
        abandoned: bool,
        ended_ns: u64,
    ) -> Result<(), HistoryError> {
        let state = if abandoned { "abandoned" } else { "closed" };
        let n = self.db.execute(
            "UPDATE sessions SET state = ?2, ended_ns = ?3 WHERE id = ?1",
            params![id, state, ended_ns as i64],
        )?;
        if n == 0 {
            return Err(HistoryError::Missing {
                what: "session",
                id,
            });
        }
        Ok(())
    }

    /// SQLite's integrity check of the whole file: `ok`, or what is damaged.
    pub fn integrity(&self) -> Result<String, HistoryError> {
        Ok(self
            .db
            .query_row("PRAGMA integrity_check", [], |r| r.get(0))?)
    }

    /// The plan a session was started with (its TOML).
    pub fn plan_of(&self, session: i64) -> Result<String, HistoryError> {
        self.db
            .query_row("SELECT plan FROM sessions WHERE id = ?1", [session], |r| {
                r.get(0)
            })
            .optional()?
            .ok_or(HistoryError::Missing {
                what: "session",
                id: session,
            })
    }

    /// The highest `TaskRequest` number any trial or session recorded (a restarted daemon
    /// asks above it).
    pub fn last_request(&self) -> Result<Option<u32>, HistoryError> {
        Ok(self.db.query_row(
            "SELECT MAX(n) FROM (SELECT MAX(request) AS n FROM trials
                                 UNION ALL SELECT MAX(last_request) FROM sessions)",
            [],
            |r| r.get(0),
        )?)
    }

    /// Notes that `session` asked request `request` (before its trial ends and is recorded).
    pub fn asked(&mut self, session: i64, request: u32) -> Result<(), HistoryError> {
        let n = self.db.execute(
            "UPDATE sessions SET last_request = MAX(COALESCE(last_request, 0), ?2)
             WHERE id = ?1",
            params![session, request],
        )?;
        if n == 0 {
            return Err(HistoryError::Missing {
                what: "session",
                id: session,
            });
        }
        Ok(())
    }

    /// How many trials of `game` are recorded.
    pub fn trial_count(&self, game: i64) -> Result<u32, HistoryError> {
        Ok(self
            .db
            .query_row("SELECT COUNT(*) FROM trials WHERE game = ?1", [game], |r| {
                r.get(0)
            })?)
    }

    /// The sessions still open (a daemon that restarts continues or closes them).
    pub fn open_sessions(&self) -> Result<Vec<Session>, HistoryError> {
        self.sessions("WHERE state = 'open'")
    }

    /// Every session, oldest first.
    pub fn all_sessions(&self) -> Result<Vec<Session>, HistoryError> {
        self.sessions("")
    }

    fn sessions(&self, filter: &str) -> Result<Vec<Session>, HistoryError> {
        let mut q = self.db.prepare(&format!(
            "SELECT id, participant, state FROM sessions {filter} ORDER BY id"
        ))?;
        let rows = q.query_map([], |r| {
            Ok(Session {
                id: r.get(0)?,
                participant: r.get(1)?,
                state: r.get(2)?,
                games: Vec::new(),
            })
        })?;
        let mut out = rows.collect::<Result<Vec<_>, _>>()?;
        let mut g = self
            .db
            .prepare("SELECT id FROM games WHERE session = ?1 ORDER BY ordinal")?;
        for s in &mut out {
            s.games = g
                .query_map([s.id], |r| r.get(0))?
                .collect::<Result<Vec<i64>, _>>()?;
        }
        Ok(out)
    }

    /// Every trial of `sessions` (all sessions when `None`), in session, game and trial order.
    pub fn rows(&self, sessions: Option<&[i64]>) -> Result<Vec<TrialRow>, HistoryError> {
        let mut q = self.db.prepare(
            "SELECT s.id, s.participant, p.grp, s.asker, g.game, g.id
             FROM games g JOIN sessions s ON g.session = s.id
                          JOIN participants p ON p.id = s.participant
             ORDER BY s.id, g.ordinal",
        )?;
        let games = q
            .query_map([], |r| {
                Ok((
                    r.get::<_, i64>(0)?,
                    r.get::<_, String>(1)?,
                    r.get::<_, String>(2)?,
                    r.get::<_, String>(3)?,
                    r.get::<_, String>(4)?,
                    r.get::<_, i64>(5)?,
                ))
            })?
            .collect::<Result<Vec<_>, _>>()?;
        let mut out = Vec::new();
        for (session, participant, group, asker, game, id) in games {
            if sessions.is_some_and(|s| !s.contains(&session)) {
                continue;
            }
            for (trial, limbic) in self.trials(id)? {
                out.push(TrialRow {
                    session,
                    participant: participant.clone(),
                    group: group.clone(),
                    asker: asker.clone(),
                    game: game.clone(),
                    trial,
                    limbic,
                });
            }
        }
        Ok(out)
    }

    /// A game's trials, in order, each with its limbic snapshot if one was recorded.
    pub fn trials(&self, game: i64) -> Result<Vec<(Trial, Option<LimbicSnapshot>)>, HistoryError> {
        let mut q = self.db.prepare(
            "SELECT t.ordinal, t.request, t.asked, t.requested_ns, t.response_s, t.recognised,
                    t.gesture_error, t.tf, t.outcome,
                    l.arousal, l.valence, l.emotion, l.rew_am, l.performance, l.epi_resp,
                    l.cost_j, l.bg_state, l.action_set, l.gesture, l.rew_bg, t.shown
             FROM trials t LEFT JOIN limbic l ON l.trial = t.id
             WHERE t.game = ?1 ORDER BY t.ordinal",
        )?;
        let rows = q.query_map([game], |r| {
            let outcome: String = r.get(8)?;
            // the schema's CHECK admits only the three names; anything else is a damaged file
            let outcome = Outcome::from_name(&outcome).ok_or_else(|| {
                rusqlite::Error::FromSqlConversionFailure(
                    8,
                    rusqlite::types::Type::Text,
                    format!("outcome {outcome:?}").into(),
                )
            })?;
            let trial = Trial {
                ordinal: r.get(0)?,
                request: r.get(1)?,
                asked: r.get(2)?,
                requested_ns: r.get::<_, i64>(3)? as u64,
                shown: r.get(20)?,
                response_s: r.get(4)?,
                recognised: r.get(5)?,
                gesture_error: r.get(6)?,
                tf: r.get(7)?,
                outcome,
            };
            let limbic = match r.get::<_, Option<f64>>(9)? {
                None => None,
                Some(arousal) => Some(LimbicSnapshot {
                    arousal,
                    valence: r.get(10)?,
                    emotion: r.get(11)?,
                    rew_am: r.get(12)?,
                    performance: r.get(13)?,
                    epi_resp: r.get(14)?,
                    cost_j: r.get(15)?,
                    bg_state: r.get(16)?,
                    action_set: r.get(17)?,
                    gesture: r.get(18)?,
                    rew_bg: r.get(19)?,
                }),
            };
            Ok((trial, limbic))
        })?;
        Ok(rows.collect::<Result<Vec<_>, _>>()?)
    }
}

#[cfg(test)]
mod tests;
