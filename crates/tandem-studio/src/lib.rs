//! The tandem studio: a web server where a person plays the human beside a tandem robot, in
//! a browser, every step recorded in an SQLite database, and the data exported in the
//! format `tandem fit` reads. `tandem serve` starts it; everything it does is here.
//!
//! - [`study`]: the study file (conditions, their order, episodes, what the page shows);
//!   [`order`]: fixed, random and Latin-square orders of the conditions;
//! - [`condition`]: each condition's scenario loaded and robot solved at start-up, through
//!   `tandem-io` as every front end does;
//! - [`session`]: a participant's session, an episode stepped by a `tandem_sim::Stepper`
//!   whose human is driven by the person's moves;
//! - [`store`]: the database (schema version 1), one writer thread committing every
//!   acknowledged step before its response, the export;
//! - `server`: the routes, the security rules, graceful shutdown; `assets`: the page's
//!   files, embedded; [`markdown`], [`replay`], [`clock`];
//! - [`client`]: a small blocking HTTP client of the API, for tests and the load test.
//!
//! The server listens on loopback unless told otherwise; session ids and the admin token
//! are 128 random bits from the operating system; see `docs/studio.md` for the security
//! notes.
//!
//! **Architecture Invariant:** the studio loads every model, robot and file through
//! `tandem-io` (the rules and messages of every front end); it never prints (start-up
//! reports through an observer); a step's response is sent only after its writes are
//! committed, so an acknowledged step survives a crash.

mod assets;
pub mod client;
pub mod clock;
pub mod condition;
pub mod markdown;
pub mod order;
pub mod replay;
mod server;
pub mod session;
pub mod store;
pub mod study;

use std::net::SocketAddr;
use std::path::{Path, PathBuf};
use std::sync::Arc;
use std::sync::atomic::AtomicBool;
use std::time::Duration;

pub use condition::Startup;
pub use server::{CSP, MAX_BODY, constant_time_eq};
pub use study::Study;
use tandem_io::{Error, Limits, Result, database_to_write};

/// The address `tandem serve` listens on without `--addr`: loopback only.
pub const DEFAULT_ADDR: &str = "127.0.0.1:8080";

/// How long in-flight requests may take to finish once shutdown begins.
pub const GRACE: Duration = Duration::from_secs(5);

/// How a studio is started.
#[derive(Clone, Debug)]
pub struct Options {
    /// Where to listen: `HOST:PORT` (`127.0.0.1:0` picks a free port).
    pub addr: String,
    /// The database file (created if missing).
    pub db: PathBuf,
    /// The admin token (`$TANDEM_ADMIN_TOKEN`), or `None` for a random one.
    pub token: Option<String>,
    /// A traces file to replay beside the database's episodes.
    pub replay: Option<PathBuf>,
    /// The limits of every read and build.
    pub limits: Limits,
    /// Set by Ctrl-C: stops a start-up solve, and then shuts the server down.
    pub interrupt: Arc<AtomicBool>,
}

impl Options {
    /// Loopback on a free port, the database `db`, a random token, the default limits.
    pub fn local(db: impl Into<PathBuf>) -> Options {
        Options {
            addr: "127.0.0.1:0".to_string(),
            db: db.into(),
            token: None,
            replay: None,
            limits: Limits::default(),
            interrupt: Arc::new(AtomicBool::new(false)),
        }
    }
}

/// A studio ready to serve: its conditions solved, its database open (every session
/// resumed), its address bound.
pub struct Studio {
    app: Arc<server::App>,
    listener: std::net::TcpListener,
    addr: SocketAddr,
    stop: Arc<AtomicBool>,
}

/// The files a study reads: the study file, scenario files, policy files, the replayed
/// traces (none of which a database may be).
fn inputs(study: &Study, file: Option<&Path>, replay: Option<&Path>) -> Vec<PathBuf> {
    let mut out: Vec<PathBuf> = file.into_iter().map(Path::to_path_buf).collect();
    for c in &study.conditions {
        out.extend(tandem_io::model_file(Some(&c.scenario)));
        if let study::RobotSpec::PolicyFile(p) = &c.robot {
            out.push(p.clone());
        }
    }
    out.extend(replay.map(Path::to_path_buf));
    out
}

/// A token given by the operator: at least 16 visible ASCII characters.
fn check_token(token: &str) -> Result<()> {
    if token.len() < 16 || !token.bytes().all(|b| b.is_ascii_graphic()) {
        return Err(Error::usage(
            "TANDEM_ADMIN_TOKEN must be at least 16 visible ASCII characters (no spaces); \
             leave it unset for a random token",
        ));
    }
    Ok(())
}

impl Studio {
    /// Prepares `study` (read from `file`, if any): checks the database path against every
    /// input before any work, loads and solves the conditions (reporting to `observer`),
    /// opens the database and resumes its sessions, reads the replayed traces, and binds
    /// the address.
    pub fn start(
        study: Study,
        file: Option<&Path>,
        options: Options,
        observer: &mut dyn FnMut(Startup<'_>),
    ) -> Result<Studio> {
        let db = database_to_write(
            "--db",
            &options.db,
            inputs(&study, file, options.replay.as_deref()),
        )?;
        let token = match &options.token {
            Some(t) => {
                check_token(t)?;
                t.clone()
            }
            None => session::random_id()?,
        };
        let conditions = condition::prepare(&study, &options.limits, &options.interrupt, observer)?;
        let replays = match &options.replay {
            Some(p) => replay::Replays::load(p, &conditions, &options.limits)?,
            None => replay::Replays::none(),
        };
        let (store, saved) =
            store::Store::open(&db, &study.fingerprint(), &study.source, study.sync)?;
        let app = server::App::new(study, conditions, store, saved, token, replays)?;
        let listener = std::net::TcpListener::bind(&options.addr)
            .map_err(|e| Error::failure(format!("cannot listen on {}: {e}", options.addr)))?;
        listener
            .set_nonblocking(true)
            .map_err(|e| Error::failure(format!("cannot listen on {}: {e}", options.addr)))?;
        let addr = listener
            .local_addr()
            .map_err(|e| Error::failure(format!("cannot listen on {}: {e}", options.addr)))?;
        Ok(Studio {
            app: Arc::new(app),
            listener,
            addr,
            stop: options.interrupt,
        })
    }

    /// The address it listens on.
    pub fn addr(&self) -> SocketAddr {
        self.addr
    }

    /// `http://HOST:PORT`.
    pub fn url(&self) -> String {
        format!("http://{}", self.addr)
    }

    /// The admin token.
    pub fn token(&self) -> &str {
        &self.app.token
    }

    /// Participants resumed from the database.
    pub fn participants(&self) -> usize {
        self.app.participant_count()
    }

    /// Serves until the interrupt flag is set, then shuts down gracefully: in-flight steps
    /// finish and are committed (within [`GRACE`]), and the database is closed.
    pub fn run(self) -> Result<()> {
        let runtime = tokio::runtime::Builder::new_multi_thread()
            .enable_io()
            .enable_time()
            .thread_name("studio")
            .build()
            .map_err(|e| Error::failure(format!("cannot start the server's runtime: {e}")))?;
        let Studio {
            app,
            listener,
            addr,
            stop,
        } = self;
        let result = runtime.block_on(async {
            let listener = tokio::net::TcpListener::from_std(listener)?;
            server::serve(listener, server::router(Arc::clone(&app)), stop, GRACE).await
        });
        runtime.shutdown_timeout(GRACE);
        // Every handler is gone: the writer commits what it was given, and the file closes.
        match Arc::try_unwrap(app) {
            Ok(mut app) => app.store.close(),
            Err(app) => drop(app),
        }
        result.map_err(|e| Error::failure(format!("the server on {addr} failed: {e}")))
    }
}
