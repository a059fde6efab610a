//! What the test files share: an in-process studio on a free loopback port, scratch
//! directories, and scripted participants.

#![allow(dead_code)] // each test file uses its own part

use std::path::{Path, PathBuf};
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};
use std::thread::JoinHandle;

use rand_chacha::ChaCha8Rng;
use serde_json::{Value, json};
use tandem_humans::Human;
use tandem_humans::record::RecordedX;
use tandem_model::{Domain, Observed, Scenario};
use tandem_studio::client::{Client, Reply};
use tandem_studio::{Options, Studio, Study};

/// A fresh, empty directory named after `tag`, this process and a counter.
pub fn scratch_dir(tag: &str) -> PathBuf {
    static N: AtomicUsize = AtomicUsize::new(0);
    let dir = Path::new(env!("CARGO_TARGET_TMPDIR")).join(format!(
        "studio-{tag}-{}-{}",
        std::process::id(),
        N.fetch_add(1, Ordering::Relaxed)
    ));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

/// A studio serving in this process until dropped.
pub struct Server {
    pub addr: std::net::SocketAddr,
    pub token: String,
    pub db: PathBuf,
    pub dir: PathBuf,
    stop: Arc<AtomicBool>,
    thread: Option<JoinHandle<tandem_io::Result<()>>>,
}

impl Server {
    /// Serves the study `toml` (written to `dir/study.toml`) with the database
    /// `dir/study.db`.
    pub fn start(toml: &str, dir: &Path) -> Server {
        let file = dir.join("study.toml");
        std::fs::write(&file, toml).unwrap();
        let study = Study::load(&file, &tandem_io::Limits::default()).unwrap();
        Server::start_study(study, Some(&file), dir)
    }

    /// Serves `study` with the database `dir/study.db`.
    pub fn start_study(study: Study, file: Option<&Path>, dir: &Path) -> Server {
        Server::try_start(study, file, dir).unwrap_or_else(|e| panic!("{}", e.message))
    }

    /// Starts, or says why not.
    pub fn try_start(study: Study, file: Option<&Path>, dir: &Path) -> tandem_io::Result<Server> {
        Server::try_start_replaying(study, file, dir, None)
    }

    /// Starts with a traces file to replay, or says why not.
    pub fn try_start_replaying(
        study: Study,
        file: Option<&Path>,
        dir: &Path,
        replay: Option<PathBuf>,
    ) -> tandem_io::Result<Server> {
        let db = dir.join("study.db");
        let mut options = Options::local(&db);
        options.replay = replay;
        let stop = Arc::clone(&options.interrupt);
        let studio = Studio::start(study, file, options, &mut |_| {})?;
        let addr = studio.addr();
        let token = studio.token().to_string();
        let thread = std::thread::spawn(move || studio.run());
        Ok(Server {
            addr,
            token,
            db,
            dir: dir.to_path_buf(),
            stop,
            thread: Some(thread),
        })
    }

    /// A participant's client.
    pub fn client(&self) -> Client {
        Client::new(self.addr).unwrap()
    }

    /// The admin's client (with the token).
    pub fn admin(&self) -> Client {
        Client::new(self.addr).unwrap().with_token(&self.token)
    }

    /// Shuts down gracefully and waits.
    pub fn stop(mut self) {
        self.shutdown();
    }

    fn shutdown(&mut self) {
        self.stop.store(true, Ordering::SeqCst);
        if let Some(t) = self.thread.take() {
            t.join().unwrap().unwrap();
        }
    }

    /// The export's records, parsed.
    pub fn export(&self) -> Vec<Value> {
        let r = self.admin().get("/admin/export").unwrap();
        assert_eq!(r.status, 200, "{}", r.body);
        r.body
            .lines()
            .map(|l| serde_json::from_str(l).unwrap())
            .collect()
    }
}

impl Drop for Server {
    fn drop(&mut self) {
        if !std::thread::panicking() {
            self.shutdown();
        } else {
            self.stop.store(true, Ordering::SeqCst);
        }
    }
}

/// Joins as `participant`: (session id, the whole reply).
pub fn join(c: &mut Client, participant: &str) -> (String, Value) {
    let r = c
        .post(
            "/api/sessions",
            &json!({ "participant": participant }).to_string(),
        )
        .unwrap();
    assert_eq!(r.status, 200, "{}", r.body);
    let v = r.json();
    (v["session"].as_str().unwrap().to_string(), v)
}

/// Posts a step.
pub fn step(c: &mut Client, session: &str, action: &str, t: u64) -> Reply {
    c.post(
        &format!("/api/sessions/{session}/step"),
        &json!({ "action": action, "t": t }).to_string(),
    )
    .unwrap()
}

/// The observed part of a state.
pub fn observed(domain: &Domain, state: &Value) -> Observed {
    let x: RecordedX = serde_json::from_value(state["x"].clone()).unwrap();
    x.observed(domain).unwrap()
}

/// The domain of an embedded scenario.
pub fn domain(name: &str) -> Domain {
    Domain::new(Scenario::embedded(name).unwrap()).unwrap()
}

/// Plays the current episode of `session` to its end as `human` (a scripted agent that
/// sees x and acts), from `state`; returns every step's response.
pub fn play_episode(
    c: &mut Client,
    session: &str,
    domain: &Domain,
    human: &mut dyn Human,
    rng: &mut ChaCha8Rng,
    state: &Value,
) -> Vec<Value> {
    let mut x = observed(domain, state);
    let mut t = state["t"].as_u64().unwrap();
    human.reset(domain, x, rng);
    let mut responses = Vec::new();
    loop {
        let a = human.act(domain, x, rng);
        let r = step(c, session, a.name(), t);
        assert_eq!(r.status, 200, "{}", r.body);
        let v = r.json();
        x = observed(domain, &v["state"]);
        human.observe(domain, x, rng);
        t += 1;
        let done = v["done"].as_bool().unwrap();
        responses.push(v);
        if done {
            return responses;
        }
    }
}
