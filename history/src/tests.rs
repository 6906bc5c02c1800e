use super::*;
use std::os::unix::fs::PermissionsExt;

fn start() -> SessionStart {
    SessionStart {
        participant: "c07".into(),
        group: "adhd".into(),
        asker: "robot".into(),
        plan: "participant = \"c07\"\n".into(),
        started_ns: 1_000,
        games: vec![
            GameStart {
                game: "peek-a-boo".into(),
                role: "demonstrator".into(),
                trials: 2,
                timeout_ms: 8000,
            },
            GameStart {
                game: "just-imitate".into(),
                role: "observer".into(),
                trials: 2,
                timeout_ms: 6000,
            },
        ],
    }
}

fn trial(ordinal: u32, outcome: Outcome) -> Trial {
    let answered = outcome != Outcome::Timeout;
    Trial {
        ordinal,
        request: ordinal + 1,
        asked: "hide-face".into(),
        requested_ns: 5_000 + u64::from(ordinal),
        shown: (!ordinal.is_multiple_of(3)).then_some(ordinal % 2 == 1),
        response_s: answered.then_some(2.25),
        recognised: answered.then(|| {
            if outcome == Outcome::Correct {
                "hide-face".into()
            } else {
                "clapping".into()
            }
        }),
        gesture_error: answered.then_some(12.5),
        tf: outcome == Outcome::Correct,
        outcome,
    }
}

fn snapshot() -> LimbicSnapshot {
    LimbicSnapshot {
        arousal: -0.1,
        valence: 0.6,
        emotion: "happy".into(),
        rew_am: 0.8,
        performance: 0.7,
        epi_resp: 0.5,
        cost_j: 0.25,
        bg_state: 2,
        action_set: 1,
        gesture: "clapping".into(),
        rew_bg: 0.3,
    }
}

#[test]
fn a_session_is_written_and_read_back_whole_across_reopening() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("state/history.db");
    let mut h = History::open(&path).unwrap();
    assert_eq!(h.version().unwrap(), SCHEMA_VERSION);
    let (session, games) = h.begin_session(&start()).unwrap();
    assert_eq!(games.len(), 2);
    h.record_trial(games[0], &trial(0, Outcome::Correct), Some(&snapshot()))
        .unwrap();
    h.record_trial(games[0], &trial(1, Outcome::Timeout), None)
        .unwrap();
    drop(h);

    let mut h = History::open(&path).unwrap();
    let open = h.open_sessions().unwrap();
    assert_eq!(
        open,
        [Session {
            id: session,
            participant: "c07".into(),
            state: "open".into(),
            games: games.clone()
        }]
    );
    let got = h.trials(games[0]).unwrap();
    assert_eq!(got.len(), 2);
    assert_eq!(got[0], (trial(0, Outcome::Correct), Some(snapshot())));
    assert_eq!(got[1], (trial(1, Outcome::Timeout), None));
    assert!(h.trials(games[1]).unwrap().is_empty());
    h.end_session(session, false, 9_000).unwrap();
    assert!(h.open_sessions().unwrap().is_empty());
    assert_eq!(h.all_sessions().unwrap()[0].state, "closed");
}

#[test]
fn what_it_refuses() {
    let dir = tempfile::tempdir().unwrap();
    let mut h = History::open(&dir.path().join("h.db")).unwrap();
    let (session, games) = h.begin_session(&start()).unwrap();
    // a game that does not exist
    assert!(matches!(
        h.record_trial(999, &trial(0, Outcome::Correct), None),
        Err(HistoryError::Missing { what: "game", .. })
    ));
    // the same trial twice
    h.record_trial(games[1], &trial(0, Outcome::Incorrect), None)
        .unwrap();
    assert!(matches!(
        h.record_trial(games[1], &trial(0, Outcome::Incorrect), None),
        Err(HistoryError::Sql(_))
    ));
    // a failed trial leaves nothing half-written: the one before stands alone
    assert_eq!(h.trials(games[1]).unwrap().len(), 1);
    assert!(matches!(
        h.end_session(session + 7, true, 1),
        Err(HistoryError::Missing {
            what: "session",
            ..
        })
    ));
}

#[test]
fn the_files_are_private_and_a_planted_link_is_refused() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("new/dir/history.db");
    let mut h = History::open(&path).unwrap();
    h.begin_session(&start()).unwrap();
    let mode = |p: &Path| std::fs::metadata(p).unwrap().permissions().mode() & 0o777;
    assert_eq!(mode(&path), 0o600);
    assert_eq!(mode(&dir.path().join("new/dir")), 0o700);
    // SQLite gives the WAL the database's own mode
    let wal = dir.path().join("new/dir/history.db-wal");
    assert_eq!(mode(&wal), 0o600);
    drop(h);

    let victim = dir.path().join("victim");
    std::fs::write(&victim, "keep me").unwrap();
    let link = dir.path().join("linked.db");
    std::os::unix::fs::symlink(&victim, &link).unwrap();
    assert!(matches!(History::open(&link), Err(HistoryError::Link(_))));
    assert_eq!(std::fs::read_to_string(&victim).unwrap(), "keep me");
}

#[test]
fn a_database_others_may_reach_is_refused_and_left_as_it_is() {
    use std::os::unix::fs::PermissionsExt;
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("history.db");
    drop(History::open(&path).unwrap());
    std::fs::set_permissions(&path, std::fs::Permissions::from_mode(0o644)).unwrap();
    let e = History::open(&path).err().unwrap();
    assert!(matches!(e, HistoryError::Exposed { .. }), "{e}");
    assert!(e.to_string().contains("mode 644"), "{e}");
    assert_eq!(
        std::fs::metadata(&path).unwrap().permissions().mode() & 0o777,
        0o644,
        "not changed behind the owner's back"
    );
    std::fs::set_permissions(&path, std::fs::Permissions::from_mode(0o600)).unwrap();
    std::fs::set_permissions(dir.path(), std::fs::Permissions::from_mode(0o777)).unwrap();
    let e = History::open(&path).err().unwrap();
    assert!(e.to_string().contains("write in it"), "{e}");
    std::fs::set_permissions(dir.path(), std::fs::Permissions::from_mode(0o700)).unwrap();
    let mut h = History::open(&path).unwrap();
    assert_eq!(h.last_request().unwrap(), None);
    // a request asked and not yet ended counts, as well as the trials'
    let (session, games) = h.begin_session(&start()).unwrap();
    h.asked(session, 12).unwrap();
    assert_eq!(h.last_request().unwrap(), Some(12));
    h.record_trial(
        games[0],
        &Trial {
            request: 40,
            ..trial(0, Outcome::Correct)
        },
        None,
    )
    .unwrap();
    assert_eq!(h.last_request().unwrap(), Some(40));
    h.asked(session, 3).unwrap();
    assert_eq!(h.last_request().unwrap(), Some(40));
    assert!(matches!(h.asked(99, 1), Err(HistoryError::Missing { .. })));
}

/// Issue 25's probe: `--history` in another user's directory was refused, but only after an
/// empty root-owned `history.db` had been made there.
#[test]
fn a_directory_of_another_users_gets_no_file() {
    use std::os::unix::fs::PermissionsExt;
    let dir = tempfile::tempdir().unwrap();
    let theirs = dir.path().join("theirs");
    std::fs::create_dir(&theirs).unwrap();
    // writable by others (as another user's own 0777 directory would be to us)
    std::fs::set_permissions(&theirs, std::fs::Permissions::from_mode(0o777)).unwrap();
    let e = History::open(&theirs.join("history.db")).err().unwrap();
    assert!(matches!(e, HistoryError::Exposed { .. }), "{e}");
    if bica_os::process::effective_uid() == 0 {
        std::fs::set_permissions(&theirs, std::fs::Permissions::from_mode(0o755)).unwrap();
        std::os::unix::fs::chown(&theirs, Some(65534), Some(65534)).unwrap();
        let e = History::open(&theirs.join("history.db")).err().unwrap();
        assert!(e.to_string().contains("owned by uid 65534"), "{e}");
    }
    assert_eq!(
        std::fs::read_dir(&theirs).unwrap().count(),
        0,
        "nothing made there"
    );
}

#[test]
fn a_database_from_a_newer_build_is_refused_and_an_old_one_migrated() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("h.db");
    // an empty database of version 0 (as a fresh file is) gets every migration
    {
        let db = Connection::open(&path).unwrap();
        db.pragma_update(None, "user_version", 0).unwrap();
    }
    owner_only(&path);
    let h = History::open(&path).unwrap();
    assert_eq!(h.version().unwrap(), SCHEMA_VERSION);
    drop(h);
    {
        let db = Connection::open(&path).unwrap();
        db.pragma_update(None, "user_version", SCHEMA_VERSION + 1)
            .unwrap();
    }
    let err = History::open(&path).err().expect("a newer schema");
    assert!(
        matches!(err, HistoryError::Newer { found, .. } if found == SCHEMA_VERSION + 1),
        "{err}"
    );
    assert!(err.to_string().contains("schema version"), "{err}");
}

#[test]
fn a_version_1_history_keeps_its_trials_through_the_migration_to_2() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("h.db");
    {
        // the schema as version 1 wrote it, with a session and a trial
        let db = Connection::open(&path).unwrap();
        db.execute_batch(MIGRATIONS[0]).unwrap();
        db.pragma_update(None, "user_version", 1).unwrap();
        db.execute_batch(
            "INSERT INTO participants VALUES ('p1', 'normal');
             INSERT INTO sessions VALUES (1, 'p1', 'robot', '', 5, NULL, 'open');
             INSERT INTO games VALUES (1, 1, 0, 'peek-a-boo', 'demonstrator', 2, 8000);
             INSERT INTO trials VALUES (1, 1, 0, 7, 'hide-face', 9, 2.5, 'hide-face', 4.0, 1,
                                        'correct');",
        )
        .unwrap();
    }
    owner_only(&path);
    let h = History::open(&path).unwrap();
    assert_eq!(h.version().unwrap(), 2);
    let trials = h.trials(1).unwrap();
    assert_eq!(trials.len(), 1);
    let t = &trials[0].0;
    assert_eq!((t.request, t.outcome, t.shown), (7, Outcome::Correct, None));
    assert_eq!(t.response_s, Some(2.5));
}

#[test]
fn a_file_that_is_not_a_database_is_an_error() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("h.db");
    std::fs::write(
        &path,
        b"this is not an SQLite file, just some text of some length",
    )
    .unwrap();
    owner_only(&path);
    assert!(matches!(History::open(&path), Err(HistoryError::Sql(_))));
}

/// Makes a file written by the test its owner's alone, as the history requires.
fn owner_only(path: &Path) {
    use std::os::unix::fs::PermissionsExt;
    std::fs::set_permissions(path, std::fs::Permissions::from_mode(0o600)).unwrap();
}

/// The environment variable that turns [`writer_child`] into a writer.
const WRITER: &str = "BICA_HISTORY_TEST_WRITER";

/// Not a test by itself: run by the kill test below as a child process, it writes trials with
/// their snapshots as fast as it can, printing each ordinal once its transaction is committed.
#[test]
fn writer_child() {
    let Some(path) = std::env::var_os(WRITER) else {
        return;
    };
    use std::io::Write;
    let mut h = History::open(Path::new(&path)).unwrap();
    let (_, games) = h.begin_session(&start()).unwrap();
    let mut out = std::io::stdout().lock();
    for k in 0.. {
        h.record_trial(games[0], &trial(k, Outcome::Correct), Some(&snapshot()))
            .unwrap();
        writeln!(out, "committed {k}").unwrap();
        out.flush().unwrap();
    }
}

#[test]
fn a_writer_killed_mid_session_loses_at_most_its_trial_in_progress() {
    use std::io::BufRead;
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("h.db");
    let mut child = std::process::Command::new(std::env::current_exe().unwrap())
        .args([
            "--exact",
            "tests::writer_child",
            "--nocapture",
            "--test-threads=1",
        ])
        .env(WRITER, &path)
        .stdout(std::process::Stdio::piped())
        .stderr(std::process::Stdio::null())
        .spawn()
        .unwrap();
    let mut lines = std::io::BufReader::new(child.stdout.take().unwrap()).lines();
    // wait for some trials, then kill -9 in the middle of whatever it is doing
    let mut last = None;
    for line in lines.by_ref() {
        let line = line.unwrap();
        if let Some(k) = line.strip_prefix("committed ") {
            last = Some(k.parse::<u32>().unwrap());
            if last >= Some(40) {
                break;
            }
        }
    }
    child.kill().unwrap();
    child.wait().unwrap();
    let last = last.expect("the writer committed trials");

    let h = History::open(&path).unwrap();
    assert_eq!(h.integrity().unwrap(), "ok");
    let session = &h.open_sessions().unwrap()[0];
    let trials = h.trials(session.games[0]).unwrap();
    // every trial it said was committed is there, and every trial there is whole (with its
    // snapshot) and in order: the one it was writing when killed is absent, not half-written
    assert!(
        trials.len() as u32 > last,
        "{} trials, {last} said",
        trials.len()
    );
    for (k, (t, l)) in trials.iter().enumerate() {
        assert_eq!(*t, trial(k as u32, Outcome::Correct));
        assert_eq!(
            l.as_ref(),
            Some(&snapshot()),
            "trial {k} without its snapshot"
        );
    }
}
