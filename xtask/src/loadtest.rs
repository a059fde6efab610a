//! `cargo xtask loadtest`: the studio under load, on loopback only and bounded in count and
//! time. For each robot (QMDP, and `online` at its default budget) an in-process studio on
//! `127.0.0.1:0` with its own database serves N participants (default 50), each a thread
//! that steps as fast as the server answers (the model human's moves, episode after
//! episode) for S seconds (default 10) or until 200,000 steps in all; with `--pace P`,
//! each steps at most P times a second instead (a person's pace). It reports the
//! server-side step latency (from the request's arrival to its response, the commit
//! included: `step_latency` of the admin summary) at p50 and p99, the robot's decision
//! alone (`step_compute`), the client's round trips, and steps per second; then checks the
//! database: every acknowledged step is stored once (no step lost, none duplicated, no gap
//! in any episode's t).

use std::path::Path;
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};
use std::time::{Duration, Instant};

use rand_chacha::ChaCha8Rng;
use rand_chacha::rand_core::SeedableRng;
use serde_json::{Value, json};
use tandem_humans::HumanKind;
use tandem_humans::record::RecordedX;
use tandem_model::{Domain, Scenario};
use tandem_studio::client::Client;
use tandem_studio::{Options, Studio, Study};

/// The most steps of one run, across participants.
const MAX_STEPS: u64 = 200_000;

/// What one robot's run measured.
struct Measured {
    robot: String,
    steps: u64,
    seconds: f64,
    server: Value,
    compute: Value,
    client_p50: f64,
    client_p99: f64,
}

fn quantile(sorted: &[f64], p: f64) -> f64 {
    if sorted.is_empty() {
        return f64::NAN;
    }
    let i = ((p * sorted.len() as f64).ceil() as usize).clamp(1, sorted.len()) - 1;
    sorted[i]
}

/// One participant: joins, then plays the model human's moves until `stop`; returns the
/// steps acknowledged and the round trips (ms).
fn participant(
    addr: std::net::SocketAddr,
    p: usize,
    pace: f64,
    stop: &AtomicBool,
    total: &AtomicU64,
) -> Result<(u64, Vec<f64>), String> {
    let began = Instant::now();
    let domain =
        Domain::new(Scenario::embedded("paper").expect("paper")).map_err(|e| e.to_string())?;
    let mut c = Client::new(addr).map_err(|e| e.to_string())?;
    // New participants are rate-limited server-wide: wait for a turn as a page would.
    let body = json!({ "participant": format!("load-{p}") }).to_string();
    let mut joined = c.post("/api/sessions", &body).map_err(|e| e.to_string())?;
    for _ in 0..50 {
        if joined.status != 429 {
            break;
        }
        std::thread::sleep(Duration::from_millis(200));
        joined = c.post("/api/sessions", &body).map_err(|e| e.to_string())?;
    }
    if joined.status != 200 {
        return Err(format!("join: {} {}", joined.status, joined.body));
    }
    let joined = joined.json();
    let session = joined["session"].as_str().unwrap_or_default().to_string();
    let mut state = joined["state"].clone();
    let mut rng = ChaCha8Rng::seed_from_u64(p as u64);
    let x_of = |state: &Value| -> Result<tandem_model::Observed, String> {
        let x: RecordedX = serde_json::from_value(state["x"].clone()).map_err(|e| e.to_string())?;
        x.observed(&domain)
    };
    let mut acknowledged = 0;
    let mut trips = Vec::new();
    'episodes: while !stop.load(Ordering::Relaxed) {
        if state["finished"] == json!(true) {
            break;
        }
        let mut human = HumanKind::Model.build();
        let mut x = x_of(&state)?;
        human.reset(&domain, x, &mut rng);
        let mut t = state["t"].as_u64().unwrap_or(0);
        loop {
            if stop.load(Ordering::Relaxed) || total.load(Ordering::Relaxed) >= MAX_STEPS {
                break 'episodes;
            }
            let a = human.act(&domain, x, &mut rng);
            if pace > 0.0 {
                // A person's pace: step k no sooner than k / pace seconds in.
                let due = began + Duration::from_secs_f64(acknowledged as f64 / pace);
                if let Some(wait) = due.checked_duration_since(Instant::now()) {
                    std::thread::sleep(wait);
                }
            }
            let sent = Instant::now();
            let r = c
                .post(
                    &format!("/api/sessions/{session}/step"),
                    &json!({ "action": a.name(), "t": t }).to_string(),
                )
                .map_err(|e| e.to_string())?;
            trips.push(sent.elapsed().as_secs_f64() * 1e3);
            if r.status != 200 {
                return Err(format!("step {t}: {} {}", r.status, r.body));
            }
            acknowledged += 1;
            total.fetch_add(1, Ordering::Relaxed);
            let v = r.json();
            x = x_of(&v["state"])?;
            human.observe(&domain, x, &mut rng);
            t += 1;
            if v["done"] == json!(true) {
                break;
            }
        }
        let g = c
            .get(&format!("/api/sessions/{session}"))
            .map_err(|e| e.to_string())?;
        state = g.json()["state"].clone();
    }
    Ok((acknowledged, trips))
}

/// One robot's run.
fn run(
    robot: &str,
    sync: &str,
    pace: f64,
    participants: usize,
    seconds: u64,
    dir: &Path,
) -> Result<Measured, String> {
    let _ = std::fs::remove_dir_all(dir);
    std::fs::create_dir_all(dir).map_err(|e| e.to_string())?;
    let text = format!(
        "title = \"load test\"\nepisodes = 1000\nrate_limit = 10000\nsync = \"{sync}\"\n\n\
         [[conditions]]\nname = \"load\"\nscenario = \"paper\"\nrobot = \"{robot}\"\n\
         show_belief = true\n"
    );
    let study = Study::parse(&text, "loadtest.toml", dir).map_err(|e| e.message)?;
    let options = Options::local(dir.join("load.db"));
    let shutdown = Arc::clone(&options.interrupt);
    let studio = Studio::start(study, None, options, &mut |_| {}).map_err(|e| e.message)?;
    let addr = studio.addr();
    let token = studio.token().to_string();
    let db = dir.join("load.db");
    let server = std::thread::spawn(move || studio.run());
    let stop = AtomicBool::new(false);
    let total = AtomicU64::new(0);
    let started = Instant::now();
    let results: Vec<Result<(u64, Vec<f64>), String>> = std::thread::scope(|scope| {
        let handles: Vec<_> = (0..participants)
            .map(|p| {
                let (stop, total) = (&stop, &total);
                scope.spawn(move || participant(addr, p, pace, stop, total))
            })
            .collect();
        while started.elapsed() < Duration::from_secs(seconds)
            && total.load(Ordering::Relaxed) < MAX_STEPS
        {
            std::thread::sleep(Duration::from_millis(50));
        }
        stop.store(true, Ordering::Relaxed);
        handles
            .into_iter()
            .map(|h| {
                h.join()
                    .unwrap_or_else(|_| Err("a participant panicked".into()))
            })
            .collect()
    });
    let elapsed = started.elapsed().as_secs_f64();
    let summary = Client::new(addr)
        .map_err(|e| e.to_string())?
        .with_token(&token)
        .get("/admin/api/summary")
        .map_err(|e| e.to_string())?
        .json();
    shutdown.store(true, Ordering::SeqCst);
    server
        .join()
        .map_err(|_| "the server panicked".to_string())?
        .map_err(|e| e.message)?;
    let mut acknowledged = vec![0u64; participants];
    let mut trips = Vec::new();
    for (p, r) in results.into_iter().enumerate() {
        let (n, t) = r?;
        acknowledged[p] = n;
        trips.extend(t);
    }
    // Against the database: every acknowledged step stored once, no gap in any episode.
    let counts = tandem_studio::store::step_counts(&db).map_err(|e| e.message)?;
    if counts.len() != participants {
        return Err(format!(
            "{} participants stored, {participants} joined",
            counts.len()
        ));
    }
    for c in &counts {
        let p: usize = c
            .participant
            .strip_prefix("load-")
            .and_then(|n| n.parse().ok())
            .ok_or_else(|| format!("an unknown participant {}", c.participant))?;
        let stored: u64 = c.episodes.iter().map(|&(_, rows, _)| u64::from(rows)).sum();
        if stored != acknowledged[p] {
            return Err(format!(
                "participant {}: {} steps acknowledged, {stored} stored",
                c.participant, acknowledged[p]
            ));
        }
        if let Some((e, rows, next)) = c.episodes.iter().find(|(_, rows, next)| rows != next) {
            return Err(format!(
                "participant {}, episode {e}: {rows} rows for t 0..{next}",
                c.participant
            ));
        }
    }
    trips.sort_by(f64::total_cmp);
    let steps: u64 = acknowledged.iter().sum();
    Ok(Measured {
        robot: format!("{robot}, sync {sync}"),
        steps,
        seconds: elapsed,
        server: summary["step_latency"].clone(),
        compute: summary["step_compute"].clone(),
        client_p50: quantile(&trips, 0.50),
        client_p99: quantile(&trips, 0.99),
    })
}

/// Runs the load test: `participants` at once for `seconds` per robot, databases under
/// `dir`. Prints one line per robot; fails if a step was lost or duplicated.
pub fn loadtest(participants: usize, seconds: u64, pace: f64, dir: &Path) -> Result<(), String> {
    let how = if pace > 0.0 {
        format!("at {pace} steps a second each")
    } else {
        "as fast as the server answers".to_string()
    };
    eprintln!(
        "load test: {participants} participants on 127.0.0.1 stepping {how}, {seconds} s per \
         robot (at most {MAX_STEPS} steps), paper, the belief shown"
    );
    // QMDP decides in microseconds, so its figures are the server's and the disk's: with
    // every commit synced (the default) and with commits left to the operating system.
    for (robot, sync) in [("qmdp", "full"), ("qmdp", "normal"), ("online", "full")] {
        let m = run(
            robot,
            sync,
            pace,
            participants,
            seconds,
            &dir.join(format!("{robot}-{sync}")),
        )?;
        let ms = |v: &Value, k: &str| v[k].as_f64().unwrap_or(f64::NAN);
        println!(
            "{:<18} {:>7} steps in {:>5.1} s = {:>7.1} steps/s; server-side step latency p50 \
             {:.2} ms, p99 {:.2} ms (decision alone p50 {:.2} ms, p99 {:.2} ms); client round \
             trip p50 {:.2} ms, p99 {:.2} ms; every acknowledged step stored once",
            m.robot,
            m.steps,
            m.seconds,
            m.steps as f64 / m.seconds,
            ms(&m.server, "p50_ms"),
            ms(&m.server, "p99_ms"),
            ms(&m.compute, "p50_ms"),
            ms(&m.compute, "p99_ms"),
            m.client_p50,
            m.client_p99
        );
    }
    Ok(())
}
