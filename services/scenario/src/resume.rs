//! Opening the session a daemon plays: a new one, or the one a killed daemon left open.
//!
//! A daemon killed mid-session (a crash, `kill -9`, a power cut) leaves its session open in
//! the history, with every trial it finished committed. The daemon that starts next either
//! continues it where it stopped, on the plan it began with (the history keeps the plan's
//! text), or closes it as abandoned and starts afresh ([`OnOpen`]). Older open sessions (more
//! than one can only come from earlier crashes) are closed as abandoned either way. A session
//! whose every trial is recorded but whose end was not is closed as played.
//!
//! Requests are numbered above every number the history holds and above the last request on
//! the stream, so that perception and the world never take a new request for an old one. The
//! history notes each request when it is asked, through the writer's queue; the numbers that
//! may have been asked and not yet noted when the daemon was killed (at most the queue's
//! records and the one the loop holds, [`UNNOTED`]) are skipped. (The stream's own last
//! request is gone when its publisher was killed: iceoryx2 keeps a publisher's history with
//! the publisher.)

use bica_history::{GameStart, History, HistoryError, SessionStart};

use crate::plan::Plan;

/// How many request numbers can have been asked without being noted in the history: one per
/// record the writer's queue holds, and the one the loop keeps when the queue is full.
pub const UNNOTED: u32 = crate::record::QUEUE as u32 + 1;

/// What a starting daemon does with a session a killed daemon left open.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum OnOpen {
    /// Continue it at the trial after the last one recorded.
    Continue,
    /// Close it as abandoned and start a new session.
    Close,
}

/// The session to play.
#[derive(Debug, Clone, PartialEq)]
pub struct Opened {
    /// Its row.
    pub session: i64,
    /// Its games' rows, in the plan's order.
    pub games: Vec<i64>,
    /// Its plan.
    pub plan: Plan,
    /// Where to start: the game's index and the trial in it.
    pub place: (usize, u32),
    /// The first request's number.
    pub first_request: u32,
    /// Whether it is a session continued.
    pub continued: bool,
    /// Trials already recorded in it, and of those correct, incorrect, timed out.
    pub recorded: [u32; 4],
    /// Sessions closed as abandoned on the way.
    pub abandoned: Vec<i64>,
}

/// Opens the session to play with `plan` (`on_open` says what to do with one left open),
/// numbering requests above `last_seen` (the request stream's last) and the history's.
pub fn open(
    history: &mut History,
    plan: &Plan,
    on_open: OnOpen,
    last_seen: u32,
    now_ns: u64,
) -> Result<Opened, HistoryError> {
    let first_request = match (history.last_request()?, last_seen) {
        (None, 0) => 1,
        (noted, seen) => noted
            .unwrap_or(0)
            .max(seen)
            .wrapping_add(UNNOTED + 1)
            .max(1),
    };
    let mut open = history.open_sessions()?;
    let newest = match on_open {
        OnOpen::Continue => open.pop(),
        OnOpen::Close => None,
    };
    let mut abandoned = Vec::new();
    for s in open {
        history.end_session(s.id, true, now_ns)?;
        abandoned.push(s.id);
    }
    if let Some(s) = newest {
        match continued(history, &s)? {
            Some((plan, place, recorded)) if place.0 < plan.games.len() => {
                return Ok(Opened {
                    session: s.id,
                    games: s.games,
                    plan,
                    place,
                    first_request,
                    continued: true,
                    recorded,
                    abandoned,
                });
            }
            // every trial recorded: it was played to its end
            Some(_) => history.end_session(s.id, false, now_ns)?,
            None => {
                history.end_session(s.id, true, now_ns)?;
                abandoned.push(s.id);
            }
        }
    }
    let start = session_start(plan, now_ns);
    let (session, games) = history.begin_session(&start)?;
    Ok(Opened {
        session,
        games,
        plan: plan.clone(),
        place: (0, 0),
        first_request,
        continued: false,
        recorded: [0; 4],
        abandoned,
    })
}

/// The history's record of a session of `plan` starting at `now_ns`.
pub fn session_start(plan: &Plan, now_ns: u64) -> SessionStart {
    SessionStart {
        participant: plan.participant.clone(),
        group: plan.group.name().to_owned(),
        asker: plan.asker.name().to_owned(),
        plan: plan.to_toml(),
        started_ns: now_ns,
        games: plan
            .games
            .iter()
            .map(|g| GameStart {
                game: g.game.name().to_owned(),
                role: g.role.name().to_owned(),
                trials: g.trials,
                timeout_ms: g.timeout_ms,
            })
            .collect(),
    }
}

/// An open session's plan, the place after its last recorded trial, and its counts; `None`
/// when its plan no longer reads (then it cannot be continued) or its games do not match it.
#[allow(clippy::type_complexity)]
fn continued(
    history: &History,
    s: &bica_history::Session,
) -> Result<Option<(Plan, (usize, u32), [u32; 4])>, HistoryError> {
    let text = history.plan_of(s.id)?;
    let plan = match Plan::from_toml(&format!("session {}'s plan", s.id), &text) {
        Ok(p) => p,
        Err(e) => {
            tracing::warn!("{e}: the session is closed, not continued");
            return Ok(None);
        }
    };
    if plan.games.len() != s.games.len() {
        tracing::warn!(
            session = s.id,
            "its plan has {} games, the history {}: closed, not continued",
            plan.games.len(),
            s.games.len()
        );
        return Ok(None);
    }
    let mut recorded = [0u32; 4];
    let mut place = (plan.games.len(), 0);
    for (k, (&game, g)) in s.games.iter().zip(&plan.games).enumerate() {
        let trials = history.trials(game)?;
        for (t, _) in &trials {
            recorded[0] += 1;
            recorded[1 + t.outcome as usize] += 1;
        }
        let n = trials.len() as u32;
        if n < g.trials && place.0 == plan.games.len() {
            place = (k, n);
        }
    }
    Ok(Some((plan, place, recorded)))
}

#[cfg(test)]
mod tests {
    use super::*;
    use bica_history::{Outcome, Trial};

    fn plan() -> Plan {
        Plan::embedded()
            .over(
                "test",
                "[[games]]\ngame = \"peek-a-boo\"\ntrials = 2\n\
                 [[games]]\ngame = \"learn-our-body\"\ntrials = 2\n",
            )
            .unwrap()
    }

    fn trial(ordinal: u32, request: u32, outcome: Outcome) -> Trial {
        Trial {
            ordinal,
            request,
            asked: "hide-face".into(),
            requested_ns: 1,
            shown: None,
            response_s: None,
            recognised: None,
            gesture_error: None,
            tf: outcome == Outcome::Correct,
            outcome,
        }
    }

    #[test]
    fn a_session_left_open_is_continued_after_its_last_trial_or_closed() {
        let dir = tempfile::tempdir().unwrap();
        let mut h = History::open(&dir.path().join("h.db")).unwrap();
        let first = open(&mut h, &plan(), OnOpen::Continue, 0, 10).unwrap();
        assert!(!first.continued);
        assert_eq!((first.place, first.first_request), ((0, 0), 1));
        h.record_trial(first.games[0], &trial(0, 1, Outcome::Correct), None)
            .unwrap();
        h.record_trial(first.games[0], &trial(1, 2, Outcome::Timeout), None)
            .unwrap();
        h.record_trial(first.games[1], &trial(0, 3, Outcome::Incorrect), None)
            .unwrap();
        // killed here; the next daemon, whose own plan differs, continues on the old one,
        // above the last request on the stream (7) and in the history (3), past the numbers
        // that may not have been noted
        let other = Plan::embedded();
        let again = open(&mut h, &other, OnOpen::Continue, 7, 20).unwrap();
        assert!(again.continued);
        assert_eq!(again.session, first.session);
        assert_eq!(again.plan, plan());
        assert_eq!(
            (again.place, again.first_request),
            ((1, 1), 7 + UNNOTED + 1)
        );
        assert_eq!(again.recorded, [3, 1, 1, 1]);
        // killed again; this time it is closed and a new session of the daemon's plan begun
        let fresh = open(&mut h, &other, OnOpen::Close, 0, 30).unwrap();
        assert!(!fresh.continued);
        assert_ne!(fresh.session, first.session);
        assert_eq!(fresh.plan, other);
        assert_eq!(fresh.abandoned, vec![first.session]);
        let states: Vec<String> = h
            .all_sessions()
            .unwrap()
            .into_iter()
            .map(|s| s.state)
            .collect();
        assert_eq!(states, ["abandoned", "open"]);
    }

    #[test]
    fn a_session_with_every_trial_recorded_is_closed_as_played() {
        let dir = tempfile::tempdir().unwrap();
        let mut h = History::open(&dir.path().join("h.db")).unwrap();
        let s = open(&mut h, &plan(), OnOpen::Continue, 0, 10).unwrap();
        for (k, &g) in s.games.iter().enumerate() {
            for t in 0..2 {
                let n = 1 + 2 * k as u32 + t;
                h.record_trial(g, &trial(t, n, Outcome::Correct), None)
                    .unwrap();
            }
        }
        let next = open(&mut h, &plan(), OnOpen::Continue, 0, 20).unwrap();
        assert!(!next.continued);
        assert_eq!(next.first_request, 4 + UNNOTED + 1);
        // a request noted as asked whose trial never ended counts too
        h.asked(next.session, 300).unwrap();
        let after = open(&mut h, &plan(), OnOpen::Continue, 0, 30).unwrap();
        assert_eq!(after.first_request, 300 + UNNOTED + 1);
        let states: Vec<String> = h
            .all_sessions()
            .unwrap()
            .into_iter()
            .map(|s| s.state)
            .collect();
        assert_eq!(states, ["closed", "open"]);
    }
}
