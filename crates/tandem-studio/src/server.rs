//! The HTTP server: the page, its JSON API and the admin routes (axum on tokio). Every
//! request is checked before it reaches a session: bodies are limited, JSON is parsed
//! strictly (400 with a message), sessions are found by their 128-bit id alone, admin routes
//! need the token (compared in constant time), a session's steps are rate-limited, and
//! every response carries a content security policy and `nosniff`.
//!
//! A step runs under its session's lock: the robot decides on a worker (at most one per
//! core at a time), the writes go to the database's writer, and the response is sent only
//! once they are committed.

use std::collections::HashMap;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};

use axum::Router;
use axum::body::Bytes;
use axum::extract::{DefaultBodyLimit, Path, Request, State};
use axum::http::{HeaderMap, HeaderValue, StatusCode, header};
use axum::middleware::{self, Next};
use axum::response::{IntoResponse, Response};
use axum::routing::{get, post};
use serde::Deserialize;
use serde_json::{Value, json};
use tandem_model::Action;
use tokio::sync::Semaphore;

use crate::assets;
use crate::condition::Condition;
use crate::replay::Replays;
use crate::session::{Bucket, Context, Refused, Session, StepRequest, Stepped, random_id};
use crate::store::{self, Store};
use crate::study::{StepMode, Study};

/// The most bytes of a request's body.
pub const MAX_BODY: usize = 4096;
/// The longest participant id, in characters.
pub const MAX_PARTICIPANT: usize = 64;
/// New participants a second, across the server (bursts of twice as many).
pub const NEW_PARTICIPANTS_PER_SECOND: f64 = 10.0;

/// The content security policy of every response: scripts, styles and everything else
/// from this server only, no inline script, no framing.
pub const CSP: &str = "default-src 'self'; script-src 'self'; style-src 'self'; \
                       img-src 'self' data:; connect-src 'self'; object-src 'none'; \
                       base-uri 'none'; form-action 'self'; frame-ancestors 'none'";

/// A session and whether its last commit failed (then its memory is ahead of the
/// database, and it takes no more steps).
pub(crate) struct Slot {
    pub(crate) session: Session,
    broken: bool,
}

/// Server-side latencies of new steps, in microseconds (the last 2^20).
#[derive(Default)]
pub(crate) struct Latencies {
    samples: Vec<u32>,
    next: usize,
    total: u64,
}

const LATENCY_WINDOW: usize = 1 << 20;

impl Latencies {
    fn record(&mut self, d: Duration) {
        let us = d.as_micros().min(u128::from(u32::MAX)) as u32;
        if self.samples.len() < LATENCY_WINDOW {
            self.samples.push(us);
        } else {
            self.samples[self.next] = us;
            self.next = (self.next + 1) % LATENCY_WINDOW;
        }
        self.total += 1;
    }

    /// The quantiles of the window, sorted from a copy taken under the lock and released
    /// before the sort (every step records into it).
    fn summary(latencies: &Mutex<Latencies>) -> Value {
        let (mut s, total) = {
            let l = lock(latencies);
            (l.samples.clone(), l.total)
        };
        s.sort_unstable();
        let q = |p: f64| -> Value {
            if s.is_empty() {
                return Value::Null;
            }
            let i = ((p * s.len() as f64).ceil() as usize).clamp(1, s.len()) - 1;
            json!(f64::from(s[i]) / 1000.0)
        };
        json!({
            "steps": total,
            "window": s.len(),
            "p50_ms": q(0.50),
            "p90_ms": q(0.90),
            "p99_ms": q(0.99),
            "max_ms": s.last().map(|&m| f64::from(m) / 1000.0),
        })
    }
}

/// Everything the handlers share.
pub(crate) struct App {
    pub(crate) study: Study,
    pub(crate) conditions: Vec<Condition>,
    pub(crate) store: Store,
    pub(crate) token: String,
    pub(crate) replays: Replays,
    instructions_html: String,
    sessions: Mutex<HashMap<String, Arc<tokio::sync::Mutex<Slot>>>>,
    participants: Mutex<HashMap<String, String>>,
    /// The next participant's number; held while a participant is created.
    next_number: tokio::sync::Mutex<u64>,
    new_participants: Mutex<Bucket>,
    cpu: Arc<Semaphore>,
    /// From a step's request to its response, commit included.
    latencies: Mutex<Latencies>,
    /// The robot's decision and the world's step alone.
    compute: Mutex<Latencies>,
}

impl App {
    pub(crate) fn new(
        study: Study,
        conditions: Vec<Condition>,
        store: Store,
        saved: store::Saved,
        token: String,
        replays: Replays,
    ) -> tandem_io::Result<App> {
        let mut sessions = HashMap::new();
        let mut participants = HashMap::new();
        let mut next = 0;
        {
            let ctx = Context {
                study: &study,
                conditions: &conditions,
            };
            for p in &saved.participants {
                let s = Session::resume(p, &ctx)?;
                next = next.max(p.number + 1);
                participants.insert(s.participant.clone(), s.id.clone());
                sessions.insert(
                    s.id.clone(),
                    Arc::new(tokio::sync::Mutex::new(Slot {
                        session: s,
                        broken: false,
                    })),
                );
            }
        }
        let cores = std::thread::available_parallelism().map_or(1, |n| n.get());
        Ok(App {
            instructions_html: crate::markdown::to_html(&study.instructions),
            study,
            conditions,
            store,
            token,
            replays,
            sessions: Mutex::new(sessions),
            participants: Mutex::new(participants),
            next_number: tokio::sync::Mutex::new(next),
            new_participants: Mutex::new(Bucket::with_burst(
                NEW_PARTICIPANTS_PER_SECOND,
                2.0 * NEW_PARTICIPANTS_PER_SECOND,
                Instant::now(),
            )),
            cpu: Arc::new(Semaphore::new(cores)),
            latencies: Mutex::new(Latencies::default()),
            compute: Mutex::new(Latencies::default()),
        })
    }

    fn ctx(&self) -> Context<'_> {
        Context {
            study: &self.study,
            conditions: &self.conditions,
        }
    }

    fn slot(&self, id: &str) -> Option<Arc<tokio::sync::Mutex<Slot>>> {
        lock(&self.sessions).get(id).cloned()
    }

    /// The number of participants so far.
    pub(crate) fn participant_count(&self) -> usize {
        lock(&self.participants).len()
    }
}

/// A std mutex's guard, poisoned or not (a panic in a handler must not stop the server).
fn lock<T>(m: &Mutex<T>) -> std::sync::MutexGuard<'_, T> {
    m.lock().unwrap_or_else(|e| e.into_inner())
}

/// A JSON response.
fn json_response(status: StatusCode, body: String) -> Response {
    (
        status,
        [(header::CONTENT_TYPE, "application/json; charset=utf-8")],
        body,
    )
        .into_response()
}

/// `{"error": message}` with `status`.
fn error(status: StatusCode, message: impl Into<String>) -> Response {
    json_response(status, json!({ "error": message.into() }).to_string())
}

/// The router of the whole server.
pub(crate) fn router(app: Arc<App>) -> Router {
    Router::new()
        .route("/", get(|| async { assets::page("index.html") }))
        .route("/admin", get(|| async { assets::page("admin.html") }))
        .route(
            "/replay/{episode}",
            get(|| async { assets::page("replay.html") }),
        )
        .route("/static/{file}", get(static_file))
        .route("/api/study", get(study_info))
        .route("/api/sessions", post(create_session))
        .route("/api/sessions/{id}", get(get_session))
        .route("/api/sessions/{id}/step", post(step))
        .route("/admin/export", get(export))
        .route("/admin/api/summary", get(summary))
        .route("/admin/api/replay/{episode}", get(replay))
        .fallback(|| async { error(StatusCode::NOT_FOUND, "no such page") })
        .layer(DefaultBodyLimit::max(MAX_BODY))
        .layer(middleware::from_fn(security_headers))
        .with_state(app)
}

/// Adds the security headers to every response.
async fn security_headers(request: Request, next: Next) -> Response {
    let mut response = next.run(request).await;
    let h = response.headers_mut();
    h.insert(
        header::CONTENT_SECURITY_POLICY,
        HeaderValue::from_static(CSP),
    );
    h.insert(
        header::X_CONTENT_TYPE_OPTIONS,
        HeaderValue::from_static("nosniff"),
    );
    h.insert(header::X_FRAME_OPTIONS, HeaderValue::from_static("DENY"));
    h.insert(
        header::REFERRER_POLICY,
        HeaderValue::from_static("no-referrer"),
    );
    h.entry(header::CACHE_CONTROL)
        .or_insert(HeaderValue::from_static("no-store"));
    response
}

async fn static_file(Path(file): Path<String>) -> Response {
    assets::file(&file)
        .unwrap_or_else(|| error(StatusCode::NOT_FOUND, format!("no static file {file}")))
}

async fn study_info(State(app): State<Arc<App>>) -> Response {
    let s = &app.study;
    json_response(
        StatusCode::OK,
        json!({
            "title": s.title,
            "instructions": app.instructions_html,
            "episodes": s.episodes_per_participant(),
            "step": match s.step { StepMode::Turn => "turn", StepMode::Tick { .. } => "tick" },
            "tick_ms": match s.step { StepMode::Turn => None, StepMode::Tick { tick_ms } => Some(tick_ms) },
        })
        .to_string(),
    )
}

/// A body parsed as `T` (unknown fields refused), or a 400 that says what is wrong.
fn parse_body<T: for<'de> Deserialize<'de>>(body: &[u8]) -> Result<T, Response> {
    serde_json::from_slice(body).map_err(|e| {
        error(
            StatusCode::BAD_REQUEST,
            format!("the request body is not the JSON this route takes: {e}"),
        )
    })
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct NewSession {
    participant: String,
}

/// Whether a participant id is acceptable: 1 to 64 letters, digits or `-_.@+`.
fn valid_participant(p: &str) -> bool {
    !p.is_empty()
        && p.chars().count() <= MAX_PARTICIPANT
        && p.chars()
            .all(|c| c.is_ascii_alphanumeric() || "-_.@+".contains(c))
}

fn session_body(slot: &Slot, app: &App, resumed: bool) -> String {
    let ctx = app.ctx();
    let s = &slot.session;
    json!({
        "session": s.id,
        "participant": s.participant,
        "condition": s.condition(&ctx),
        "episode": s.episode(),
        "state": s.state(&ctx),
        "resumed": resumed,
    })
    .to_string()
}

async fn create_session(State(app): State<Arc<App>>, body: Bytes) -> Response {
    let req: NewSession = match parse_body(&body) {
        Ok(r) => r,
        Err(e) => return e,
    };
    if !valid_participant(&req.participant) {
        return error(
            StatusCode::BAD_REQUEST,
            format!("a participant id has 1 to {MAX_PARTICIPANT} letters, digits or - _ . @ +"),
        );
    }
    let existing = lock(&app.participants).get(&req.participant).cloned();
    if let Some(id) = existing
        && let Some(slot) = app.slot(&id)
    {
        let slot = slot.lock().await;
        return json_response(StatusCode::OK, session_body(&slot, &app, true));
    }
    if !lock(&app.new_participants).take(Instant::now()) {
        return error(
            StatusCode::TOO_MANY_REQUESTS,
            "too many new participants at once: try again in a second",
        );
    }
    // As a task of its own, for the reason a step is (see [`step`]): a participant's rows
    // committed but the number not taken would make every later join reuse the number.
    match tokio::spawn(join(app, req.participant)).await {
        Ok(response) => response,
        Err(_) => error(StatusCode::INTERNAL_SERVER_ERROR, "the join failed"),
    }
}

/// A new participant's session, to its commit (see [`create_session`]).
async fn join(app: Arc<App>, participant: String) -> Response {
    let mut next = app.next_number.lock().await;
    // Created by a concurrent request while this one waited.
    let existing = lock(&app.participants).get(&participant).cloned();
    if let Some(id) = existing
        && let Some(slot) = app.slot(&id)
    {
        drop(next);
        let slot = slot.lock().await;
        return json_response(StatusCode::OK, session_body(&slot, &app, true));
    }
    let id = match random_id() {
        Ok(id) => id,
        Err(e) => return error(StatusCode::INTERNAL_SERVER_ERROR, e.message),
    };
    let number = *next;
    let started = Session::start(
        number,
        participant.clone(),
        id.clone(),
        &app.ctx(),
        crate::clock::now_ms(),
    );
    let (session, ops) = match started {
        Ok(s) => s,
        Err(e) => return error(StatusCode::INTERNAL_SERVER_ERROR, e.message),
    };
    if let Err(e) = app.store.commit(ops).await {
        return error(StatusCode::SERVICE_UNAVAILABLE, e.message);
    }
    *next += 1;
    drop(next);
    let slot = Slot {
        session,
        broken: false,
    };
    let body = session_body(&slot, &app, false);
    lock(&app.sessions).insert(id.clone(), Arc::new(tokio::sync::Mutex::new(slot)));
    lock(&app.participants).insert(participant, id);
    json_response(StatusCode::OK, body)
}

/// A 404 for a session id that is not one: the same for a malformed id and an unknown one,
/// so that nothing is learnt from probing.
fn no_session() -> Response {
    error(StatusCode::NOT_FOUND, "no such session")
}

async fn get_session(State(app): State<Arc<App>>, Path(id): Path<String>) -> Response {
    let Some(slot) = app.slot(&id) else {
        return no_session();
    };
    let slot = slot.lock().await;
    json_response(
        StatusCode::OK,
        json!({ "session": slot.session.id, "state": slot.session.state(&app.ctx()) }).to_string(),
    )
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct StepBody {
    action: String,
    t: u32,
    #[serde(default)]
    episode: Option<usize>,
}

async fn step(State(app): State<Arc<App>>, Path(id): Path<String>, body: Bytes) -> Response {
    let started = Instant::now();
    let body: StepBody = match parse_body(&body) {
        Ok(b) => b,
        Err(e) => return e,
    };
    let Some(action) = Action::from_name(&body.action) else {
        return error(
            StatusCode::BAD_REQUEST,
            format!(
                "unknown action \"{}\": the actions are north, south, east, west and wait",
                tandem_io::shown(&body.action)
            ),
        );
    };
    let Some(slot) = app.slot(&id) else {
        return no_session();
    };
    let request = StepRequest {
        action,
        t: body.t,
        episode: body.episode,
    };
    // The step, its commit and its bookkeeping run as a task of their own, which the
    // request only awaits: a client that goes away mid-step (which drops this handler's
    // future) cannot leave a step decided but never committed, which a retry of the same
    // `t` would then be told was stored.
    match tokio::spawn(step_session(app, slot, request, started)).await {
        Ok(response) => response,
        Err(_) => error(StatusCode::INTERNAL_SERVER_ERROR, "the step failed"),
    }
}

/// A step of one session, to its commit (see [`step`]).
async fn step_session(
    app: Arc<App>,
    slot: Arc<tokio::sync::Mutex<Slot>>,
    request: StepRequest,
    started: Instant,
) -> Response {
    let slot = slot.lock_owned().await;
    if slot.broken {
        return error(
            StatusCode::SERVICE_UNAVAILABLE,
            "this session's last step could not be saved; the server must be restarted",
        );
    }
    let compute = move |mut slot: tokio::sync::OwnedMutexGuard<Slot>, app: &App| {
        let computing = Instant::now();
        let r = slot
            .session
            .step(request, &app.ctx(), Instant::now(), crate::clock::now_ms());
        (slot, r, computing.elapsed())
    };
    // A robot that plans at every step decides on a worker thread, one per core at a time;
    // the others (a table look-up, microseconds) decide where the request is.
    let (mut slot, result, computed) = if slot.session.plans_online(&app.ctx()) {
        let Ok(permit) = Arc::clone(&app.cpu).acquire_owned().await else {
            return error(StatusCode::SERVICE_UNAVAILABLE, "shutting down");
        };
        let worker = Arc::clone(&app);
        let joined = tokio::task::spawn_blocking(move || compute(slot, &worker)).await;
        drop(permit);
        match joined {
            Ok(done) => done,
            Err(_) => return error(StatusCode::INTERNAL_SERVER_ERROR, "the step failed"),
        }
    } else {
        compute(slot, &app)
    };
    match result {
        Ok(Stepped::Stored(response)) => json_response(StatusCode::OK, response),
        Ok(Stepped::New { response, ops }) => match app.store.commit(ops).await {
            Ok(()) => {
                lock(&app.latencies).record(started.elapsed());
                lock(&app.compute).record(computed);
                json_response(StatusCode::OK, response)
            }
            Err(e) => {
                slot.broken = true;
                error(StatusCode::SERVICE_UNAVAILABLE, e.message)
            }
        },
        Err(Refused::Conflict(m)) => error(StatusCode::CONFLICT, m),
        Err(Refused::TooFast(m)) => error(StatusCode::TOO_MANY_REQUESTS, m),
        Err(Refused::Failed(m)) => {
            slot.broken = true;
            error(StatusCode::INTERNAL_SERVER_ERROR, m)
        }
    }
}

/// Compares two byte strings in time that depends on their lengths only.
pub fn constant_time_eq(a: &[u8], b: &[u8]) -> bool {
    if a.len() != b.len() {
        return false;
    }
    let diff = a
        .iter()
        .zip(b)
        .fold(0u8, |acc, (x, y)| acc | std::hint::black_box(x ^ y));
    std::hint::black_box(diff) == 0
}

/// Whether the request carries `Authorization: Bearer TOKEN`.
fn authorized(app: &App, headers: &HeaderMap) -> bool {
    let Some(value) = headers.get(header::AUTHORIZATION) else {
        return false;
    };
    let Some(given) = value.as_bytes().strip_prefix(b"Bearer ") else {
        return false;
    };
    constant_time_eq(given, app.token.as_bytes())
}

fn unauthorized() -> Response {
    let mut r = error(
        StatusCode::UNAUTHORIZED,
        "the admin routes need the header Authorization: Bearer TOKEN, with the token \
         `tandem serve` printed",
    );
    r.headers_mut().insert(
        header::WWW_AUTHENTICATE,
        HeaderValue::from_static("Bearer realm=\"tandem studio admin\""),
    );
    r
}

/// Runs `f` (a database read) off the async workers.
async fn read<T: Send + 'static>(
    f: impl FnOnce() -> tandem_io::Result<T> + Send + 'static,
) -> Result<T, Response> {
    match tokio::task::spawn_blocking(f).await {
        Ok(Ok(v)) => Ok(v),
        Ok(Err(e)) => Err(error(StatusCode::INTERNAL_SERVER_ERROR, e.message)),
        Err(_) => Err(error(StatusCode::INTERNAL_SERVER_ERROR, "the read failed")),
    }
}

async fn export(State(app): State<Arc<App>>, headers: HeaderMap) -> Response {
    if !authorized(&app, &headers) {
        return unauthorized();
    }
    let path = app.store.path().to_path_buf();
    match read(move || store::export(&path)).await {
        Ok(lines) => (
            StatusCode::OK,
            [
                (header::CONTENT_TYPE, "application/x-ndjson; charset=utf-8"),
                (
                    header::CONTENT_DISPOSITION,
                    "attachment; filename=\"study.jsonl\"",
                ),
            ],
            lines,
        )
            .into_response(),
        Err(e) => e,
    }
}

async fn summary(State(app): State<Arc<App>>, headers: HeaderMap) -> Response {
    if !authorized(&app, &headers) {
        return unauthorized();
    }
    let path = app.store.path().to_path_buf();
    let listed = match read(move || store::episode_list(&path)).await {
        Ok(l) => l,
        Err(e) => return e,
    };
    let names: Vec<&str> = app
        .conditions
        .iter()
        .map(|c| c.spec.name.as_str())
        .collect();
    let slots: Vec<Arc<tokio::sync::Mutex<Slot>>> = lock(&app.sessions).values().cloned().collect();
    let mut participants = Vec::with_capacity(slots.len());
    for slot in slots {
        let slot = slot.lock().await;
        let s = &slot.session;
        let progress: serde_json::Map<String, Value> = names
            .iter()
            .zip(s.progress(names.len()))
            .map(|(n, done)| (n.to_string(), json!(done)))
            .collect();
        participants.push(json!({
            "number": s.number,
            "participant": s.participant,
            "episode": s.episode(),
            "episodes": s.plan.len(),
            "finished": s.finished(),
            "progress": progress,
        }));
    }
    participants.sort_by_key(|p| p["number"].as_u64());
    let episodes: Vec<Value> = listed
        .into_iter()
        .map(|e| {
            json!({
                "key": format!("{}-{}", e.number, e.episode),
                "participant": e.participant,
                "episode": e.episode,
                "condition": e.condition,
                "robot": e.robot,
                "finished": e.finished,
                "completed": e.completed,
                "steps": e.steps,
                "total_return": e.total_return,
            })
        })
        .collect();
    json_response(
        StatusCode::OK,
        json!({
            "title": app.study.title,
            "conditions": names,
            "episodes_per_condition": app.study.episodes,
            "order": app.study.order.name(),
            "participants": participants,
            "episodes": episodes,
            "replays": app.replays.keys(),
            "step_latency": Latencies::summary(&app.latencies),
            "step_compute": Latencies::summary(&app.compute),
        })
        .to_string(),
    )
}

async fn replay(
    State(app): State<Arc<App>>,
    Path(episode): Path<String>,
    headers: HeaderMap,
) -> Response {
    if !authorized(&app, &headers) {
        return unauthorized();
    }
    if let Some(r) = app.replays.get(&episode) {
        return json_response(StatusCode::OK, r.to_string());
    }
    let Some((n, e)) = episode
        .split_once('-')
        .and_then(|(n, e)| Some((n.parse::<u64>().ok()?, e.parse::<u64>().ok()?)))
    else {
        return error(StatusCode::NOT_FOUND, "no such episode");
    };
    let path = app.store.path().to_path_buf();
    let found = match read(move || store::episodes(&path, true, Some((n, e)))).await {
        Ok(f) => f,
        Err(e) => return e,
    };
    let Some(stored) = found.into_iter().next() else {
        return error(StatusCode::NOT_FOUND, "no such episode");
    };
    let Some(c) = app
        .conditions
        .iter()
        .find(|c| Some(&c.spec.name) == stored.record.study.condition.as_ref())
    else {
        return error(
            StatusCode::NOT_FOUND,
            "the episode's condition is not in the study",
        );
    };
    json_response(
        StatusCode::OK,
        crate::replay::of_stored(&stored, &c.layout).to_string(),
    )
}

/// Serves `router` on `listener` until `stop` is set; in-flight requests finish (their
/// steps committed) before this returns, within `grace`.
pub(crate) async fn serve(
    listener: tokio::net::TcpListener,
    router: Router,
    stop: Arc<AtomicBool>,
    grace: Duration,
) -> std::io::Result<()> {
    let (tx, rx) = tokio::sync::watch::channel(false);
    let watcher = tokio::spawn(async move {
        while !stop.load(Ordering::Relaxed) {
            tokio::time::sleep(Duration::from_millis(50)).await;
        }
        let _ = tx.send(true);
    });
    let mut shutdown = rx.clone();
    let server = axum::serve(listener, router).with_graceful_shutdown(async move {
        let _ = shutdown.wait_for(|s| *s).await;
    });
    let mut forced = rx;
    let result = tokio::select! {
        r = server => r,
        // A connection that never closes does not hold the shutdown past the grace period.
        () = async move {
            let _ = forced.wait_for(|s| *s).await;
            tokio::time::sleep(grace).await;
        } => Ok(()),
    };
    watcher.abort();
    result
}

#[cfg(test)]
mod tests {
    use super::*;

    const ONLINE: &str = r#"
title = "dropped"
episodes = 1
rate_limit = 1000

[[conditions]]
name = "online"
scenario = "paper"
robot = { solver = "belief-tree", simulations = 5000 }
"#;

    async fn body_json(response: Response) -> Value {
        let bytes = axum::body::to_bytes(response.into_body(), 1 << 20)
            .await
            .unwrap();
        serde_json::from_slice(&bytes).unwrap()
    }

    /// A step's handler dropped while the online robot decides (a client gone, a shutdown
    /// past its grace period): the step is committed all the same, and the retry of its `t`,
    /// answered with the stored result, tells the truth.
    #[test]
    fn a_step_dropped_mid_decision_is_committed_before_its_retry_is_answered() {
        let dir = std::env::temp_dir().join(format!("tandem-studio-drop-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        std::fs::create_dir_all(&dir).unwrap();
        let db = dir.join("study.db");
        let study = Study::parse(ONLINE, "study.toml", &dir).unwrap();
        let studio =
            crate::Studio::start(study, None, crate::Options::local(&db), &mut |_| {}).unwrap();
        let app = Arc::clone(&studio.app);
        let runtime = tokio::runtime::Builder::new_multi_thread()
            .enable_all()
            .build()
            .unwrap();
        runtime.block_on(async {
            let joined = create_session(
                State(Arc::clone(&app)),
                Bytes::from(r#"{"participant": "gone"}"#),
            )
            .await;
            let id = body_json(joined).await["session"]
                .as_str()
                .unwrap()
                .to_string();
            for t in 0..3 {
                let body = Bytes::from(json!({ "action": "west", "t": t }).to_string());
                let request = step(State(Arc::clone(&app)), Path(id.clone()), body.clone());
                let dropped = tokio::time::timeout(Duration::from_millis(1), request).await;
                assert!(dropped.is_err(), "the decision took under a millisecond");
                let retry = step(State(Arc::clone(&app)), Path(id.clone()), body).await;
                assert_eq!(retry.status(), StatusCode::OK);
                assert_eq!(body_json(retry).await["state"]["t"], t + 1);
                let stored = store::step_counts(&db).unwrap();
                assert_eq!(stored[0].episodes, [(0, t + 1, t + 1)], "after step {t}");
            }
        });
    }
}
