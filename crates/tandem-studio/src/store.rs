//! The study's database: SQLite (compiled in), in WAL mode. With the study's `sync =
//! "full"` (the default) a transaction that returned is on the disk (it survives a power
//! cut); with `sync = "normal"` it is in the operating system's hands (it survives a crash
//! or a SIGKILL of the server, not a power cut), which is several times faster on a slow
//! disk. Checkpoints (moving the log into the file) run on a thread of their own, so
//! that no commit waits for one. One writer thread owns the connection
//! that writes: each request's writes are one job, the jobs waiting are committed together
//! in one transaction (group commit: one fsync for all of them), each in its own savepoint
//! so that one failing job fails alone, and every job is answered only after the commit.
//! Reads (start-up, the export, the admin page) open their own connections.
//!
//! Schema, version 1 (`meta.schema_version`):
//!
//! - `meta(key, value)`: `schema_version`, `study_fingerprint`, `study` (the study file's
//!   text), `created_ms`.
//! - `participants(number, participant, session, created_ms, plan)`: `number` is the order
//!   of arrival from 0 (the counterbalancing row), `session` the 128-bit id in hex, `plan`
//!   the JSON array of the conditions of the participant's episodes.
//! - `episodes(number, episode, condition, robot, scenario, seed, seed_index, started_ms,
//!   finished_ms, completed, steps, total_return, end_x)`: one row per episode begun,
//!   keyed by (number, episode); `finished_ms` is null while it is played.
//! - `steps(number, episode, t, x, human, robot, events, reward, received_ms, response)`:
//!   one row per acknowledged step, keyed by (number, episode, t): `x` the observed part
//!   before it (as traces record it), the two actions, the events (a JSON array), the
//!   reward, when the move came in, and the JSON response the participant was sent (so that
//!   a retry gets it again, even after a restart).

use std::path::{Path, PathBuf};
use std::sync::mpsc;
use std::thread::JoinHandle;

use rusqlite::{Connection, OpenFlags, OptionalExtension, params};
use serde_json::Value;
use tandem_humans::record::{EpisodeRecord, RecordedStep, RecordedX, StudyFields};
use tandem_io::{Error, Result};
use tandem_model::Action;

/// The schema's version: a database of a newer one is refused.
pub const SCHEMA_VERSION: i64 = 1;

const SCHEMA: &str = "
CREATE TABLE meta (key TEXT PRIMARY KEY, value TEXT NOT NULL) STRICT;
CREATE TABLE participants (
    number INTEGER PRIMARY KEY,
    participant TEXT NOT NULL UNIQUE,
    session TEXT NOT NULL UNIQUE,
    created_ms INTEGER NOT NULL,
    plan TEXT NOT NULL
) STRICT;
CREATE TABLE episodes (
    number INTEGER NOT NULL REFERENCES participants(number),
    episode INTEGER NOT NULL,
    condition TEXT NOT NULL,
    robot TEXT NOT NULL,
    scenario TEXT NOT NULL,
    seed INTEGER NOT NULL,
    seed_index INTEGER NOT NULL,
    started_ms INTEGER NOT NULL,
    finished_ms INTEGER,
    completed INTEGER,
    steps INTEGER,
    total_return REAL,
    end_x TEXT,
    PRIMARY KEY (number, episode)
) STRICT;
CREATE TABLE steps (
    number INTEGER NOT NULL,
    episode INTEGER NOT NULL,
    t INTEGER NOT NULL,
    x TEXT NOT NULL,
    human TEXT NOT NULL,
    robot TEXT NOT NULL,
    events TEXT NOT NULL,
    reward REAL NOT NULL,
    received_ms INTEGER NOT NULL,
    response TEXT NOT NULL,
    PRIMARY KEY (number, episode, t),
    FOREIGN KEY (number, episode) REFERENCES episodes(number, episode)
) STRICT;
";

/// One write.
#[derive(Clone, Debug)]
pub enum Op {
    /// A new participant.
    Participant {
        /// Order of arrival, from 0.
        number: u64,
        /// Their id.
        participant: String,
        /// The session id.
        session: String,
        /// When.
        created_ms: u64,
        /// The conditions of their episodes.
        plan: Vec<String>,
    },
    /// An episode begins.
    Episode {
        /// The participant's number.
        number: u64,
        /// The episode, from 0 over the participant's plan.
        episode: u64,
        /// Its condition.
        condition: String,
        /// Its robot.
        robot: String,
        /// Its scenario's name.
        scenario: String,
        /// The study's seed.
        seed: u64,
        /// The episode's index in the seed's streams.
        seed_index: u64,
        /// When.
        started_ms: u64,
    },
    /// A step was taken.
    Step(StepRow),
    /// An episode ended (complete, or cut off at the horizon).
    Finish {
        /// The participant's number.
        number: u64,
        /// The episode.
        episode: u64,
        /// When.
        finished_ms: u64,
        /// Whether every object was boxed.
        completed: bool,
        /// Steps taken.
        steps: u32,
        /// The sum of the rewards.
        total_return: f64,
        /// The observed part after the last step.
        end_x: RecordedX,
    },
}

/// A step as stored.
#[derive(Clone, Debug)]
pub struct StepRow {
    /// The participant's number.
    pub number: u64,
    /// The episode.
    pub episode: u64,
    /// The step, from 0.
    pub t: u32,
    /// The observed part before the step.
    pub x: RecordedX,
    /// The human's action.
    pub human: Action,
    /// The robot's action.
    pub robot: Action,
    /// The events' names.
    pub events: Vec<&'static str>,
    /// The reward.
    pub reward: f64,
    /// When the move came in.
    pub received_ms: u64,
    /// The response sent.
    pub response: String,
}

/// A job for the writer: writes that succeed or fail together, and where to say which.
struct Job {
    ops: Vec<Op>,
    reply: tokio::sync::oneshot::Sender<std::result::Result<(), String>>,
}

/// The database of a running studio: its path and its writer thread.
pub struct Store {
    path: PathBuf,
    jobs: Option<mpsc::Sender<Job>>,
    writer: Option<JoinHandle<()>>,
}

/// `cannot use the database P: E`.
fn db_error(path: &Path, e: impl std::fmt::Display) -> Error {
    Error::failure(format!("cannot use the database {}: {e}", path.display()))
        .in_file(path.display())
}

/// Opens a connection for writing (changing nothing yet).
fn open_rw(path: &Path) -> Result<Connection> {
    let conn = Connection::open_with_flags(
        path,
        OpenFlags::SQLITE_OPEN_READ_WRITE
            | OpenFlags::SQLITE_OPEN_CREATE
            | OpenFlags::SQLITE_OPEN_NO_MUTEX,
    )
    .map_err(|e| db_error(path, e))?;
    conn.busy_timeout(std::time::Duration::from_secs(5))
        .map_err(|e| db_error(path, e))?;
    Ok(conn)
}

/// How far a commit goes before it returns.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Sync {
    /// To the disk (`PRAGMA synchronous = FULL`): survives a power cut.
    Full,
    /// To the operating system (`NORMAL`): survives a crash of the server, not a power cut.
    Normal,
}

impl Sync {
    /// SQLite's name.
    pub fn name(self) -> &'static str {
        match self {
            Sync::Full => "full",
            Sync::Normal => "normal",
        }
    }
}

/// Puts a studio database in WAL mode (kept in the file) with `sync`; the writer leaves
/// checkpoints to the checkpointer.
fn durable(conn: &Connection, path: &Path) -> Result<()> {
    let mode: String = conn
        .query_row("PRAGMA journal_mode = WAL", [], |r| r.get(0))
        .map_err(|e| db_error(path, e))?;
    if !mode.eq_ignore_ascii_case("wal") {
        return Err(db_error(
            path,
            format!("SQLite would not use its write-ahead log (journal mode {mode})"),
        ));
    }
    conn.execute_batch("PRAGMA foreign_keys = ON;")
        .map_err(|e| db_error(path, e))
}

/// Sets how far the connection's commits go.
fn set_sync(conn: &Connection, path: &Path, sync: Sync) -> Result<()> {
    conn.execute_batch(&format!("PRAGMA synchronous = {};", sync.name()))
        .map_err(|e| db_error(path, e))
}

/// Opens a connection for reading only.
pub fn open_read(path: &Path) -> Result<Connection> {
    let conn = Connection::open_with_flags(
        path,
        OpenFlags::SQLITE_OPEN_READ_ONLY | OpenFlags::SQLITE_OPEN_NO_MUTEX,
    )
    .map_err(|e| db_error(path, e))?;
    conn.busy_timeout(std::time::Duration::from_secs(5))
        .map_err(|e| db_error(path, e))?;
    check_schema(&conn, path)?;
    Ok(conn)
}

/// The version of a tandem studio database, or why it is none.
fn check_schema(conn: &Connection, path: &Path) -> Result<()> {
    let tables: i64 = conn
        .query_row(
            "SELECT count(*) FROM sqlite_master WHERE type = 'table'",
            [],
            |r| r.get(0),
        )
        .map_err(|e| db_error(path, e))?;
    let has_meta: bool = conn
        .query_row(
            "SELECT count(*) FROM sqlite_master WHERE type = 'table' AND name = 'meta'",
            [],
            |r| r.get::<_, i64>(0),
        )
        .map_err(|e| db_error(path, e))?
        > 0;
    if tables == 0 {
        return Err(db_error(path, "it is empty (no study was run on it)"));
    }
    if !has_meta {
        return Err(db_error(
            path,
            "it is an SQLite database of something else (it has no tandem studio tables); \
             it was left as it was: give another file",
        ));
    }
    let version: Option<String> = conn
        .query_row(
            "SELECT value FROM meta WHERE key = 'schema_version'",
            [],
            |r| r.get(0),
        )
        .optional()
        .map_err(|e| db_error(path, e))?;
    match version.and_then(|v| v.parse::<i64>().ok()) {
        Some(SCHEMA_VERSION) => Ok(()),
        Some(v) if v > SCHEMA_VERSION => Err(db_error(
            path,
            format!(
                "its schema is version {v}, newer than this tandem's ({SCHEMA_VERSION}): use \
                 a newer tandem"
            ),
        )),
        _ => Err(db_error(
            path,
            "it has a meta table but no tandem studio schema version",
        )),
    }
}

/// What a database holds, read at start-up to resume every session.
#[derive(Debug, Default)]
pub struct Saved {
    /// Every participant, by number.
    pub participants: Vec<SavedParticipant>,
}

/// A participant as stored.
#[derive(Debug)]
pub struct SavedParticipant {
    /// Order of arrival.
    pub number: u64,
    /// Their id.
    pub participant: String,
    /// The session id.
    pub session: String,
    /// The conditions of their episodes.
    pub plan: Vec<String>,
    /// Their episodes begun, in order, with their steps.
    pub episodes: Vec<SavedEpisode>,
}

/// An episode as stored.
#[derive(Debug)]
pub struct SavedEpisode {
    /// The episode.
    pub episode: u64,
    /// When it began.
    pub started_ms: u64,
    /// Whether it ended.
    pub finished: bool,
    /// Its steps in order.
    pub steps: Vec<SavedStep>,
}

/// A step as stored.
#[derive(Debug)]
pub struct SavedStep {
    /// The step.
    pub t: u32,
    /// The observed part before it.
    pub x: RecordedX,
    /// The human's action.
    pub human: Action,
    /// The robot's action.
    pub robot: Action,
    /// The response sent.
    pub response: String,
}

impl Store {
    /// Opens (or creates) the database at `path` for `study` (its fingerprint and text): a
    /// new file gets the schema; an existing one must be a tandem studio database of the
    /// same study (a database of another study, or of something else, is left untouched
    /// and refused). Returns the store and what it holds.
    pub fn open(path: &Path, fingerprint: &str, study: &str, sync: Sync) -> Result<(Store, Saved)> {
        let mut conn = open_rw(path)?;
        let tables: i64 = conn
            .query_row(
                "SELECT count(*) FROM sqlite_master WHERE type = 'table'",
                [],
                |r| r.get(0),
            )
            .map_err(|e| db_error(path, e))?;
        if tables == 0 {
            durable(&conn, path)?;
            let tx = conn.transaction().map_err(|e| db_error(path, e))?;
            tx.execute_batch(SCHEMA).map_err(|e| db_error(path, e))?;
            let now = crate::clock::now_ms();
            for (k, v) in [
                ("schema_version", SCHEMA_VERSION.to_string()),
                ("study_fingerprint", fingerprint.to_string()),
                ("study", study.to_string()),
                ("created_ms", now.to_string()),
            ] {
                tx.execute(
                    "INSERT INTO meta (key, value) VALUES (?1, ?2)",
                    params![k, v],
                )
                .map_err(|e| db_error(path, e))?;
            }
            tx.commit().map_err(|e| db_error(path, e))?;
        } else {
            check_schema(&conn, path)?;
            let theirs: String = conn
                .query_row(
                    "SELECT value FROM meta WHERE key = 'study_fingerprint'",
                    [],
                    |r| r.get(0),
                )
                .map_err(|e| db_error(path, e))?;
            if theirs != fingerprint {
                return Err(Error::usage(format!(
                    "the database {} holds another study (fingerprint {theirs}, this one's is \
                     {fingerprint}): a study file changed after participants played would \
                     mix two studies in one database; give the study it was made with, or \
                     another --db",
                    path.display()
                ))
                .in_file(path.display()));
            }
            durable(&conn, path)?;
        }
        let saved = load(&conn, path)?;
        set_sync(&conn, path, sync)?;
        // No checkpoint in the writer: the checkpointer's connection does them.
        conn.execute_batch("PRAGMA wal_autocheckpoint = 0;")
            .map_err(|e| db_error(path, e))?;
        let checkpoints = open_rw(path)?;
        set_sync(&checkpoints, path, sync)?;
        let (tx, rx) = mpsc::channel();
        let (stop_checkpoints, stopped) = mpsc::channel::<()>();
        let shown = path.to_path_buf();
        let checkpointer = std::thread::Builder::new()
            .name("studio-checkpoint".into())
            .spawn(move || checkpoint_loop(checkpoints, stopped))
            .map_err(|e| Error::failure(format!("cannot start the database thread: {e}")))?;
        let writer = std::thread::Builder::new()
            .name("studio-db".into())
            .spawn(move || {
                write_loop(conn, rx, &shown);
                drop(stop_checkpoints);
                let _ = checkpointer.join();
            })
            .map_err(|e| Error::failure(format!("cannot start the database thread: {e}")))?;
        Ok((
            Store {
                path: path.to_path_buf(),
                jobs: Some(tx),
                writer: Some(writer),
            },
            saved,
        ))
    }

    /// The database file.
    pub fn path(&self) -> &Path {
        &self.path
    }

    /// Commits `ops` together; the future resolves once they are committed (on the disk
    /// with `sync = "full"`; safe from a crash of the server with `normal`), or failed.
    pub async fn commit(&self, ops: Vec<Op>) -> Result<()> {
        let (reply, answer) = tokio::sync::oneshot::channel();
        let sent = self
            .jobs
            .as_ref()
            .map(|jobs| jobs.send(Job { ops, reply }).is_ok())
            .unwrap_or(false);
        if !sent {
            return Err(db_error(
                &self.path,
                "the database is closed (shutting down)",
            ));
        }
        match answer.await {
            Ok(Ok(())) => Ok(()),
            Ok(Err(e)) => Err(db_error(&self.path, e)),
            Err(_) => Err(db_error(&self.path, "the database thread stopped")),
        }
    }

    /// Stops taking jobs and waits for the writer to commit those it has.
    pub fn close(&mut self) {
        self.jobs = None;
        if let Some(w) = self.writer.take() {
            let _ = w.join();
        }
    }
}

impl Drop for Store {
    fn drop(&mut self) {
        self.close();
    }
}

/// Every 200 ms, a passive checkpoint (it never blocks the writer, and stops short of
/// pages a reader still needs); the last one, when the writer is done, truncates the log.
fn checkpoint_loop(conn: Connection, stop: mpsc::Receiver<()>) {
    let run = |mode: &str| {
        let _ = conn.query_row(&format!("PRAGMA wal_checkpoint({mode})"), [], |_| Ok(()));
    };
    while let Err(mpsc::RecvTimeoutError::Timeout) =
        stop.recv_timeout(std::time::Duration::from_millis(200))
    {
        run("PASSIVE");
    }
    run("TRUNCATE");
}

/// The most jobs one transaction takes.
const MAX_GROUP: usize = 512;

/// The writer: takes the jobs waiting, applies each in a savepoint, commits, answers.
fn write_loop(mut conn: Connection, jobs: mpsc::Receiver<Job>, path: &Path) {
    while let Ok(first) = jobs.recv() {
        let mut group = vec![first];
        while group.len() < MAX_GROUP {
            match jobs.try_recv() {
                Ok(j) => group.push(j),
                Err(_) => break,
            }
        }
        let mut results: Vec<std::result::Result<(), String>> = Vec::with_capacity(group.len());
        let committed = (|| -> rusqlite::Result<()> {
            let mut tx = conn.transaction()?;
            for job in &group {
                let mut sp = tx.savepoint()?;
                match job.ops.iter().try_for_each(|op| apply(&sp, op)) {
                    Ok(()) => {
                        sp.commit()?;
                        results.push(Ok(()));
                    }
                    Err(e) => {
                        sp.rollback()?;
                        results.push(Err(e.to_string()));
                    }
                }
            }
            tx.commit()
        })();
        match committed {
            Ok(()) => {
                for (job, r) in group.into_iter().zip(results) {
                    let _ = job.reply.send(r);
                }
            }
            Err(e) => {
                let why = format!("the commit failed: {e}");
                for job in group {
                    let _ = job.reply.send(Err(why.clone()));
                }
            }
        }
    }
    // Every sender is gone: the writer's connection closes (the checkpointer's thread
    // truncates the log).
    if let Err((_, e)) = conn.close() {
        let _ = (path, e);
    }
}

fn json_of<T: serde::Serialize>(v: &T) -> String {
    serde_json::to_string(v).expect("records serialise")
}

/// One write.
fn apply(conn: &Connection, op: &Op) -> rusqlite::Result<()> {
    match op {
        Op::Participant {
            number,
            participant,
            session,
            created_ms,
            plan,
        } => conn
            .prepare_cached(
                "INSERT INTO participants (number, participant, session, created_ms, plan) \
                 VALUES (?1, ?2, ?3, ?4, ?5)",
            )?
            .execute(params![
                *number as i64,
                participant,
                session,
                *created_ms as i64,
                json_of(plan)
            ])
            .map(drop),
        Op::Episode {
            number,
            episode,
            condition,
            robot,
            scenario,
            seed,
            seed_index,
            started_ms,
        } => conn
            .prepare_cached(
                "INSERT INTO episodes (number, episode, condition, robot, scenario, seed, \
                 seed_index, started_ms) VALUES (?1, ?2, ?3, ?4, ?5, ?6, ?7, ?8)",
            )?
            .execute(params![
                *number as i64,
                *episode as i64,
                condition,
                robot,
                scenario,
                // SQLite integers are signed: the seed's bits are kept as they are.
                *seed as i64,
                *seed_index as i64,
                *started_ms as i64
            ])
            .map(drop),
        Op::Step(s) => conn
            .prepare_cached(
                "INSERT INTO steps (number, episode, t, x, human, robot, events, reward, \
                 received_ms, response) VALUES (?1, ?2, ?3, ?4, ?5, ?6, ?7, ?8, ?9, ?10)",
            )?
            .execute(params![
                s.number as i64,
                s.episode as i64,
                s.t,
                json_of(&s.x),
                s.human.name(),
                s.robot.name(),
                json_of(&s.events),
                s.reward,
                s.received_ms as i64,
                s.response
            ])
            .map(drop),
        Op::Finish {
            number,
            episode,
            finished_ms,
            completed,
            steps,
            total_return,
            end_x,
        } => {
            let n = conn
                .prepare_cached(
                    "UPDATE episodes SET finished_ms = ?3, completed = ?4, steps = ?5, \
                     total_return = ?6, end_x = ?7 \
                     WHERE number = ?1 AND episode = ?2 AND finished_ms IS NULL",
                )?
                .execute(params![
                    *number as i64,
                    *episode as i64,
                    *finished_ms as i64,
                    *completed,
                    steps,
                    total_return,
                    json_of(end_x)
                ])?;
            if n == 1 {
                Ok(())
            } else {
                Err(rusqlite::Error::QueryReturnedNoRows)
            }
        }
    }
}

fn action_of(name: &str) -> rusqlite::Result<Action> {
    Action::from_name(name).ok_or_else(|| {
        rusqlite::Error::InvalidColumnType(0, name.to_string(), rusqlite::types::Type::Text)
    })
}

fn x_of(text: &str) -> rusqlite::Result<RecordedX> {
    serde_json::from_str(text).map_err(|e| {
        rusqlite::Error::FromSqlConversionFailure(0, rusqlite::types::Type::Text, Box::new(e))
    })
}

/// Everything needed to resume the sessions.
fn load(conn: &Connection, path: &Path) -> Result<Saved> {
    let fail = |e: rusqlite::Error| db_error(path, e);
    let mut participants = Vec::new();
    let mut q = conn
        .prepare("SELECT number, participant, session, plan FROM participants ORDER BY number")
        .map_err(fail)?;
    let rows = q
        .query_map([], |r| {
            Ok((
                r.get::<_, i64>(0)? as u64,
                r.get::<_, String>(1)?,
                r.get::<_, String>(2)?,
                r.get::<_, String>(3)?,
            ))
        })
        .map_err(fail)?;
    for row in rows {
        let (number, participant, session, plan) = row.map_err(fail)?;
        let plan: Vec<String> = serde_json::from_str(&plan)
            .map_err(|e| db_error(path, format!("participant {participant}'s plan: {e}")))?;
        participants.push(SavedParticipant {
            number,
            participant,
            session,
            plan,
            episodes: Vec::new(),
        });
    }
    let mut q = conn
        .prepare(
            "SELECT number, episode, started_ms, finished_ms IS NOT NULL FROM episodes \
             ORDER BY number, episode",
        )
        .map_err(fail)?;
    let rows = q
        .query_map([], |r| {
            Ok((
                r.get::<_, i64>(0)? as u64,
                SavedEpisode {
                    episode: r.get::<_, i64>(1)? as u64,
                    started_ms: r.get::<_, i64>(2)? as u64,
                    finished: r.get(3)?,
                    steps: Vec::new(),
                },
            ))
        })
        .map_err(fail)?;
    for row in rows {
        let (number, ep) = row.map_err(fail)?;
        let p = participants
            .iter_mut()
            .find(|p| p.number == number)
            .ok_or_else(|| db_error(path, format!("an episode of no participant ({number})")))?;
        p.episodes.push(ep);
    }
    let mut q = conn
        .prepare(
            "SELECT number, episode, t, x, human, robot, response FROM steps \
             ORDER BY number, episode, t",
        )
        .map_err(fail)?;
    let rows = q
        .query_map([], |r| {
            Ok((
                r.get::<_, i64>(0)? as u64,
                r.get::<_, i64>(1)? as u64,
                SavedStep {
                    t: r.get(2)?,
                    x: x_of(&r.get::<_, String>(3)?)?,
                    human: action_of(&r.get::<_, String>(4)?)?,
                    robot: action_of(&r.get::<_, String>(5)?)?,
                    response: r.get(6)?,
                },
            ))
        })
        .map_err(fail)?;
    for row in rows {
        let (number, episode, step) = row.map_err(fail)?;
        let ep = participants
            .iter_mut()
            .find(|p| p.number == number)
            .and_then(|p| p.episodes.iter_mut().find(|e| e.episode == episode))
            .ok_or_else(|| db_error(path, format!("a step of no episode ({number}, {episode})")))?;
        ep.steps.push(step);
    }
    Ok(Saved { participants })
}

/// An episode as the export and the replays give it.
#[derive(Clone, Debug)]
pub struct StoredEpisode {
    /// The participant's number.
    pub number: u64,
    /// The episode.
    pub episode: u64,
    /// The record (`simulate --traces`'s format with the study's fields).
    pub record: EpisodeRecord,
    /// Each step's events.
    pub events: Vec<Vec<String>>,
    /// Each step's reward.
    pub rewards: Vec<f64>,
    /// Whether it ended.
    pub finished: bool,
}

/// The episodes in the database at `path` (finished ones only, unless `all`), in order
/// of participant and episode; with `only`, that one episode.
pub fn episodes(path: &Path, all: bool, only: Option<(u64, u64)>) -> Result<Vec<StoredEpisode>> {
    let conn = open_read(path)?;
    let fail = |e: rusqlite::Error| db_error(path, e);
    let mut q = conn
        .prepare(
            "SELECT e.number, e.episode, p.participant, e.condition, e.robot, e.scenario, \
                    e.seed, e.seed_index, e.started_ms, e.finished_ms, e.end_x \
             FROM episodes e JOIN participants p ON p.number = e.number \
             WHERE (?1 OR e.finished_ms IS NOT NULL) \
               AND (?2 IS NULL OR (e.number = ?2 AND e.episode = ?3)) \
             ORDER BY e.number, e.episode",
        )
        .map_err(fail)?;
    let (n, e) = only.map_or((None, None), |(n, e)| (Some(n as i64), Some(e as i64)));
    let heads = q
        .query_map(params![all, n, e], |r| {
            Ok((
                r.get::<_, i64>(0)? as u64,
                r.get::<_, i64>(1)? as u64,
                r.get::<_, String>(2)?,
                r.get::<_, String>(3)?,
                r.get::<_, String>(4)?,
                r.get::<_, String>(5)?,
                r.get::<_, i64>(6)? as u64,
                r.get::<_, i64>(7)? as u64,
                r.get::<_, i64>(8)? as u64,
                r.get::<_, Option<i64>>(9)?.map(|v| v as u64),
                r.get::<_, Option<String>>(10)?,
            ))
        })
        .map_err(fail)?
        .collect::<rusqlite::Result<Vec<_>>>()
        .map_err(fail)?;
    let mut steps_q = conn
        .prepare(
            "SELECT x, human, robot, events, reward, received_ms, response FROM steps \
             WHERE number = ?1 AND episode = ?2 ORDER BY t",
        )
        .map_err(fail)?;
    let mut out = Vec::with_capacity(heads.len());
    for (
        number,
        episode,
        participant,
        condition,
        robot,
        scenario,
        seed,
        index,
        started,
        finished,
        end_x,
    ) in heads
    {
        let rows = steps_q
            .query_map(params![number as i64, episode as i64], |r| {
                Ok((
                    x_of(&r.get::<_, String>(0)?)?,
                    action_of(&r.get::<_, String>(1)?)?,
                    action_of(&r.get::<_, String>(2)?)?,
                    r.get::<_, String>(3)?,
                    r.get::<_, f64>(4)?,
                    r.get::<_, i64>(5)? as u64,
                    r.get::<_, String>(6)?,
                ))
            })
            .map_err(fail)?
            .collect::<rusqlite::Result<Vec<_>>>()
            .map_err(fail)?;
        let mut steps = Vec::with_capacity(rows.len());
        let mut events = Vec::with_capacity(rows.len());
        let mut rewards = Vec::with_capacity(rows.len());
        let mut step_ms = Vec::with_capacity(rows.len());
        let mut last_x = None;
        for (x, human, robot, ev, reward, received, response) in rows {
            steps.push(RecordedStep { x, human, robot });
            events.push(serde_json::from_str::<Vec<String>>(&ev).unwrap_or_default());
            rewards.push(reward);
            step_ms.push(received.saturating_sub(started));
            last_x = Some(response);
        }
        // The end: stored when the episode finished; for one still played, the x of the
        // last response (or the start, before any step).
        let end = match (end_x, last_x) {
            (Some(x), _) => x_of(&x).map_err(fail)?,
            (None, Some(response)) => serde_json::from_str::<Value>(&response)
                .ok()
                .and_then(|v| serde_json::from_value(v["state"]["x"].clone()).ok())
                .ok_or_else(|| db_error(path, "a step's stored response has no state"))?,
            (None, None) => continue,
        };
        out.push(StoredEpisode {
            number,
            episode,
            finished: finished.is_some(),
            events,
            rewards,
            record: EpisodeRecord {
                scenario,
                seed: Some(seed),
                episode: Some(episode),
                human: None,
                human_model: None,
                study: StudyFields {
                    participant: Some(participant),
                    condition: Some(condition),
                    robot: Some(robot),
                    started_at: Some(crate::clock::rfc3339(started)),
                    finished_at: finished.map(crate::clock::rfc3339),
                    step_ms: Some(step_ms),
                },
                steps,
                end,
            },
        });
        let _ = index;
    }
    Ok(out)
}

/// The export: every finished episode as a JSON line, in the format `tandem simulate
/// --traces` writes with the study's fields (`participant`, `condition`, `robot`,
/// `started_at`, `finished_at`, `step_ms`), which `tandem fit` reads as it is.
pub fn export(path: &Path) -> Result<String> {
    let mut out = String::new();
    for e in episodes(path, false, None)? {
        out.push_str(&json_of(&e.record));
        out.push('\n');
    }
    Ok(out)
}

/// The steps a participant has stored, episode by episode.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct StepCount {
    /// The participant's number.
    pub number: u64,
    /// Their id.
    pub participant: String,
    /// Per episode begun: (episode, rows of steps, one past the largest t), so that a
    /// gap or a duplicate shows as rows != next t.
    pub episodes: Vec<(u64, u32, u32)>,
}

/// The steps stored per participant and episode (for the load test's check that no step was
/// lost or duplicated).
pub fn step_counts(path: &Path) -> Result<Vec<StepCount>> {
    let conn = open_read(path)?;
    let fail = |e: rusqlite::Error| db_error(path, e);
    let mut q = conn
        .prepare(
            "SELECT p.number, p.participant, e.episode, count(s.t), coalesce(max(s.t) + 1, 0) \
             FROM participants p LEFT JOIN episodes e ON e.number = p.number \
             LEFT JOIN steps s ON s.number = e.number AND s.episode = e.episode \
             GROUP BY p.number, e.episode ORDER BY p.number, e.episode",
        )
        .map_err(fail)?;
    let rows = q
        .query_map([], |r| {
            Ok((
                r.get::<_, i64>(0)? as u64,
                r.get::<_, String>(1)?,
                r.get::<_, Option<i64>>(2)?,
                r.get::<_, i64>(3)? as u32,
                r.get::<_, i64>(4)? as u32,
            ))
        })
        .map_err(fail)?;
    let mut out: Vec<StepCount> = Vec::new();
    for row in rows {
        let (number, participant, episode, count, next_t) = row.map_err(fail)?;
        if out.last().is_none_or(|c| c.number != number) {
            out.push(StepCount {
                number,
                participant,
                episodes: Vec::new(),
            });
        }
        if let Some(e) = episode {
            out.last_mut()
                .expect("pushed above")
                .episodes
                .push((e as u64, count, next_t));
        }
    }
    Ok(out)
}

/// An episode as the admin page lists it.
#[derive(Clone, Debug)]
pub struct Listed {
    /// The participant's number.
    pub number: u64,
    /// Their id.
    pub participant: String,
    /// The episode.
    pub episode: u64,
    /// Its condition.
    pub condition: String,
    /// Its robot.
    pub robot: String,
    /// Whether it ended.
    pub finished: bool,
    /// Whether every object was boxed.
    pub completed: bool,
    /// Steps stored.
    pub steps: u32,
    /// The sum of the rewards, once it ended.
    pub total_return: Option<f64>,
}

/// Every episode begun, for the admin page.
pub fn episode_list(path: &Path) -> Result<Vec<Listed>> {
    let conn = open_read(path)?;
    let fail = |e: rusqlite::Error| db_error(path, e);
    let mut q = conn
        .prepare(
            "SELECT e.number, p.participant, e.episode, e.condition, e.robot, \
                    e.finished_ms IS NOT NULL, coalesce(e.completed, 0), \
                    (SELECT count(*) FROM steps s WHERE s.number = e.number AND s.episode = e.episode), \
                    e.total_return \
             FROM episodes e JOIN participants p ON p.number = e.number \
             ORDER BY e.number, e.episode",
        )
        .map_err(fail)?;
    let rows = q
        .query_map([], |r| {
            Ok(Listed {
                number: r.get::<_, i64>(0)? as u64,
                participant: r.get(1)?,
                episode: r.get::<_, i64>(2)? as u64,
                condition: r.get(3)?,
                robot: r.get(4)?,
                finished: r.get(5)?,
                completed: r.get(6)?,
                steps: r.get(7)?,
                total_return: r.get(8)?,
            })
        })
        .map_err(fail)?
        .collect::<rusqlite::Result<Vec<_>>>()
        .map_err(fail)?;
    Ok(rows)
}
