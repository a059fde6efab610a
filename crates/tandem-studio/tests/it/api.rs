//! The JSON API on an in-process server bound to 127.0.0.1:0: a scripted closest-first
//! client gives exactly `tandem simulate`'s steps, retries are idempotent, a stale `t` is a
//! 409, a participant resumes, other sessions and wrong tokens are refused, bad requests get
//! a 400 with a message, and a restart on the same database resumes every session.

use rand_chacha::ChaCha8Rng;
use rand_chacha::rand_core::SeedableRng;
use serde_json::{Value, json};
use tandem_humans::record::EpisodeRecord;
use tandem_humans::{ClosestFirst, HumanKind};
use tandem_io::{Enumerate, Limits, Model};
use tandem_sim::{DomainWorld, episode_record, run_episode};
use tandem_solvers::{Budget, Settings, SolverSpec, Spelling};
use tandem_studio::store::step_counts;

use crate::common::{Server, domain, join, observed, play_episode, scratch_dir, step};

const PAPER_QMDP: &str = r#"
title = "API test"
episodes = 2
seed = 2009
rate_limit = 1000

[[conditions]]
name = "qmdp"
scenario = "paper"
robot = "qmdp"
show_belief = true
"#;

/// What `tandem simulate paper --policy QMDP --human closest-first --seed 2009 --traces`
/// records for episode 0: the same library calls (the QMDP policy solved through
/// `tandem-io`, episode 0 of the batch seed run over a `DomainWorld`, `episode_record`).
fn simulated_closest_first(seed: u64) -> (EpisodeRecord, f64) {
    let model =
        tandem_io::load_model(Some("paper"), &Limits::default(), Enumerate::Always).unwrap();
    let spec = SolverSpec::from_settings("qmdp", &Settings::default()).unwrap();
    let solved =
        tandem_io::solve_model(&model, &spec, &Budget::unlimited(), Spelling::Flag, |_| {})
            .unwrap();
    let Model::Scenario { domain, momdp, .. } = &model else {
        panic!("paper is a scenario")
    };
    let mut world = DomainWorld::of_kind(domain, momdp, HumanKind::ClosestFirst);
    let horizon = domain.domain().scenario().horizon;
    let (metrics, trace) = run_episode(&mut world, &solved.policy, seed, 0, horizon, true).unwrap();
    let record = episode_record(
        domain.domain(),
        &trace.unwrap(),
        Some(HumanKind::ClosestFirst),
    )
    .unwrap();
    (record, metrics.total_return)
}

#[test]
fn a_scripted_closest_first_client_gives_exactly_the_steps_of_tandem_simulate() {
    let dir = scratch_dir("closest-first");
    let server = Server::start(PAPER_QMDP, &dir);
    let mut c = server.client();
    let (session, joined) = join(&mut c, "cf");
    let d = domain("paper");
    let mut human = ClosestFirst::new(0.0);
    let mut rng = ChaCha8Rng::seed_from_u64(0);
    let responses = play_episode(&mut c, &session, &d, &mut human, &mut rng, &joined["state"]);
    let (reference, total) = simulated_closest_first(2009);
    let exported = server.export();
    assert_eq!(exported.len(), 1, "one finished episode");
    let record: EpisodeRecord = serde_json::from_value(exported[0].clone()).unwrap();
    assert_eq!(
        record.steps, reference.steps,
        "the same x, robot and human at every step"
    );
    assert_eq!(record.end, reference.end);
    assert_eq!(record.scenario, "paper");
    assert_eq!(record.seed, Some(2009));
    assert_eq!(record.study.participant.as_deref(), Some("cf"));
    assert_eq!(record.study.condition.as_deref(), Some("qmdp"));
    assert_eq!(record.study.robot.as_deref(), Some("qmdp"));
    assert_eq!(
        record.study.step_ms.as_ref().map(Vec::len),
        Some(record.steps.len())
    );
    // The rewards the page was told add up to the simulated episode's return.
    let rewards: f64 = responses
        .iter()
        .map(|r| r["reward"].as_f64().unwrap())
        .sum();
    assert!((rewards - total).abs() < 1e-9, "{rewards} against {total}");
    let last = responses.last().unwrap();
    assert!(
        last["events"]
            .as_array()
            .unwrap()
            .contains(&json!("completed"))
    );
    assert_eq!(last["state"]["episode_over"], json!(true));
    // The next episode begins at step 0.
    let next = c.get(&format!("/api/sessions/{session}")).unwrap().json();
    assert_eq!(next["state"]["episode"], json!(1));
    assert_eq!(next["state"]["t"], json!(0));
    assert_eq!(next["state"]["finished"], json!(false));
}

#[test]
fn a_retry_of_a_step_returns_the_stored_result_and_never_steps_twice() {
    let dir = scratch_dir("retry");
    let server = Server::start(PAPER_QMDP, &dir);
    let mut c = server.client();
    let (s, _) = join(&mut c, "retry");
    let first = step(&mut c, &s, "west", 0);
    assert_eq!(first.status, 200);
    // The same `t` again (a lost response, say), even with another action.
    for action in ["west", "east"] {
        let again = step(&mut c, &s, action, 0);
        assert_eq!(again.status, 200);
        assert_eq!(again.body, first.body, "the stored response");
    }
    let second = step(&mut c, &s, "west", 1);
    assert_eq!(second.status, 200);
    assert_eq!(second.json()["state"]["t"], json!(2));
    assert_eq!(step(&mut c, &s, "south", 1).body, second.body);
    let counts = step_counts(&server.db).unwrap();
    assert_eq!(counts.len(), 1);
    assert_eq!(
        counts[0].episodes,
        vec![(0, 2, 2)],
        "two steps stored, t 0 and 1"
    );
}

#[test]
fn a_stale_or_future_t_is_a_409_that_names_the_current_step() {
    let dir = scratch_dir("stale");
    let server = Server::start(PAPER_QMDP, &dir);
    let mut c = server.client();
    let (s, _) = join(&mut c, "stale");
    assert_eq!(step(&mut c, &s, "west", 0).status, 200);
    assert_eq!(step(&mut c, &s, "west", 1).status, 200);
    for t in [0, 3, 100] {
        let r = step(&mut c, &s, "west", t);
        assert_eq!(r.status, 409, "t {t}: {}", r.body);
        assert_eq!(
            r.json()["error"],
            json!(format!(
                "step {t} of episode 0 is not the next one: episode 0 is at step 2"
            ))
        );
    }
    // The last step's retry is not stale.
    assert_eq!(step(&mut c, &s, "west", 1).status, 200);
    let state = c.get(&format!("/api/sessions/{s}")).unwrap().json();
    assert_eq!(state["state"]["t"], json!(2));
}

#[test]
fn the_same_participant_again_resumes_where_they_stopped() {
    let dir = scratch_dir("resume");
    let server = Server::start(PAPER_QMDP, &dir);
    let mut c = server.client();
    let (s, joined) = join(&mut c, "P-01");
    assert_eq!(joined["resumed"], json!(false));
    assert_eq!(joined["episode"], json!(0));
    assert_eq!(joined["condition"], json!("qmdp"));
    for t in 0..3 {
        assert_eq!(step(&mut c, &s, "wait", t).status, 200);
    }
    // A new connection (a reloaded page) and the same id.
    let mut other = server.client();
    let (again, v) = join(&mut other, "P-01");
    assert_eq!(again, s);
    assert_eq!(v["resumed"], json!(true));
    assert_eq!(v["state"]["t"], json!(3));
    assert_eq!(step(&mut other, &s, "wait", 3).status, 200);
    // Another participant gets another session.
    let (b, _) = join(&mut c, "P-02");
    assert_ne!(b, s);
    assert_eq!(b.len(), 32, "128 bits in hex");
    assert!(b.bytes().all(|c| c.is_ascii_hexdigit()));
}

#[test]
fn another_sessions_id_and_a_wrong_token_are_refused() {
    let dir = scratch_dir("refused");
    let server = Server::start(PAPER_QMDP, &dir);
    let mut c = server.client();
    let (a, _) = join(&mut c, "alice");
    let (b, _) = join(&mut c, "bob");
    assert_eq!(step(&mut c, &b, "north", 0).status, 200);
    // Bob's step moved Bob only.
    let alice = c.get(&format!("/api/sessions/{a}")).unwrap().json();
    assert_eq!(alice["state"]["t"], json!(0));
    // Ids that are no session: guessed, malformed, a prefix of a real one.
    let guessed = "0123456789abcdef0123456789abcdef";
    for id in [guessed, "1", "../admin", &a[..31]] {
        let get = c.get(&format!("/api/sessions/{id}")).unwrap();
        assert_eq!(get.status, 404, "{id}");
        if !id.contains('/') {
            assert_eq!(get.json()["error"], json!("no such session"));
        }
        assert_eq!(step(&mut c, id, "north", 0).status, 404, "{id}");
    }
    // The admin routes: no token, a wrong one, a prefix of the right one, the right one.
    let mut anon = server.client();
    for path in [
        "/admin/export",
        "/admin/api/summary",
        "/admin/api/replay/1-0",
    ] {
        assert_eq!(anon.get(path).unwrap().status, 401, "{path}");
        let mut wrong = tandem_studio::client::Client::new(server.addr)
            .unwrap()
            .with_token("0123456789abcdef0123456789abcdef");
        assert_eq!(wrong.get(path).unwrap().status, 401, "{path}");
        let mut prefix = tandem_studio::client::Client::new(server.addr)
            .unwrap()
            .with_token(&server.token[..31]);
        assert_eq!(prefix.get(path).unwrap().status, 401, "{path}");
        assert_eq!(server.admin().get(path).unwrap().status, 200, "{path}");
    }
    assert!(tandem_studio::constant_time_eq(b"abc", b"abc"));
    assert!(!tandem_studio::constant_time_eq(b"abc", b"abd"));
    assert!(!tandem_studio::constant_time_eq(b"abc", b"ab"));
}

#[test]
fn bad_requests_get_a_400_with_a_message_and_big_bodies_a_413() {
    let dir = scratch_dir("bad");
    let server = Server::start(PAPER_QMDP, &dir);
    let mut c = server.client();
    let (s, _) = join(&mut c, "bad");
    let path = format!("/api/sessions/{s}/step");
    let cases: [(&str, &str); 6] = [
        (
            r#"{"action":"up","t":0}"#,
            "unknown action \"up\": the actions are north, south, east, west and wait",
        ),
        (
            r#"{"action":"north""#,
            "the request body is not the JSON this route takes: EOF while parsing an object at line 1 column 17",
        ),
        (
            r#"{"action":"north","t":-1}"#,
            "the request body is not the JSON this route takes: invalid value: integer `-1`, expected u32 at line 1 column 24",
        ),
        (
            r#"{"action":"north"}"#,
            "the request body is not the JSON this route takes: missing field `t` at line 1 column 18",
        ),
        (
            r#"{"action":"north","t":0,"speed":9}"#,
            "the request body is not the JSON this route takes: unknown field `speed`, expected one of `action`, `t`, `episode` at line 1 column 31",
        ),
        (
            "",
            "the request body is not the JSON this route takes: EOF while parsing a value at line 1 column 0",
        ),
    ];
    for (body, message) in cases {
        let r = c.post(&path, body).unwrap();
        assert_eq!(r.status, 400, "{body}");
        assert_eq!(r.json()["error"], json!(message), "{body}");
    }
    for participant in ["", "has space", "<script>", &"x".repeat(65)] {
        let r = c
            .post(
                "/api/sessions",
                &json!({ "participant": participant }).to_string(),
            )
            .unwrap();
        assert_eq!(r.status, 400, "{participant}");
    }
    let big = format!(
        r#"{{"action":"north","t":0,"episode":0{}}}"#,
        " ".repeat(5000)
    );
    assert_eq!(c.post(&path, &big).unwrap().status, 413);
    // Nothing of that made a step.
    assert_eq!(
        c.get(&format!("/api/sessions/{s}")).unwrap().json()["state"]["t"],
        json!(0)
    );
}

#[test]
fn every_response_has_the_security_headers_and_static_files_come_from_the_binary() {
    let dir = scratch_dir("headers");
    let server = Server::start(PAPER_QMDP, &dir);
    let mut c = server.client();
    for path in [
        "/",
        "/admin",
        "/replay/0-0",
        "/static/app.js",
        "/api/study",
        "/nothing",
        "/static/../Cargo.toml",
    ] {
        let r = c.get(path).unwrap();
        assert_eq!(
            r.header("content-security-policy"),
            Some(tandem_studio::CSP),
            "{path}"
        );
        assert_eq!(
            r.header("x-content-type-options"),
            Some("nosniff"),
            "{path}"
        );
        assert_eq!(r.header("x-frame-options"), Some("DENY"), "{path}");
    }
    assert_eq!(
        c.get("/static/app.js").unwrap().header("content-type"),
        Some("text/javascript; charset=utf-8")
    );
    for path in [
        "/static/../Cargo.toml",
        "/static/%2e%2e%2fCargo.toml",
        "/static/index.html",
        "/static/",
        "/etc/passwd",
    ] {
        assert_eq!(c.get(path).unwrap().status, 404, "{path}");
    }
    let page = c.get("/").unwrap();
    assert_eq!(page.status, 200);
    assert!(page.body.contains("<script src=\"/static/app.js\">"));
    assert!(
        !page.body.contains("<script>"),
        "no inline script: the CSP refuses them"
    );
}

#[test]
fn a_sessions_steps_are_rate_limited() {
    let dir = scratch_dir("rate");
    let toml = PAPER_QMDP.replace("rate_limit = 1000", "rate_limit = 2");
    let server = Server::start(&toml, &dir);
    let mut c = server.client();
    let (s, _) = join(&mut c, "fast");
    let mut t = 0;
    let mut limited = None;
    for _ in 0..20 {
        let r = step(&mut c, &s, "wait", t);
        match r.status {
            200 => t += 1,
            429 => {
                limited = Some(r.json()["error"].clone());
                break;
            }
            other => panic!("{other}: {}", r.body),
        }
    }
    assert_eq!(limited, Some(json!("too many steps: at most 2 a second")));
    assert!(t >= 2, "a burst of a few steps passes first ({t})");
    // Another session has its own bucket.
    let (other, _) = join(&mut c, "slow");
    assert_eq!(step(&mut c, &other, "wait", 0).status, 200);
}

#[test]
fn a_restart_on_the_same_database_resumes_every_session_and_its_retries() {
    let dir = scratch_dir("restart");
    let server = Server::start(PAPER_QMDP, &dir);
    let mut c = server.client();
    let (s, _) = join(&mut c, "again");
    let mut last = None;
    for t in 0..5 {
        let r = step(&mut c, &s, ["west", "south", "wait"][t % 3], t as u64);
        assert_eq!(r.status, 200);
        last = Some(r.body);
    }
    let before = c.get(&format!("/api/sessions/{s}")).unwrap().json();
    server.stop();
    let server = Server::start(PAPER_QMDP, &dir);
    let mut c = server.client();
    let after = c.get(&format!("/api/sessions/{s}")).unwrap().json();
    assert_eq!(after, before, "the same state, belief included");
    assert_eq!(
        step(&mut c, &s, "west", 4).body,
        last.unwrap(),
        "the retry's stored result"
    );
    assert_eq!(step(&mut c, &s, "west", 5).status, 200);
}

#[test]
fn a_database_of_another_study_or_of_something_else_is_refused_and_left_alone() {
    let dir = scratch_dir("other-db");
    let server = Server::start(PAPER_QMDP, &dir);
    join(&mut server.client(), "x");
    server.stop();
    let other = PAPER_QMDP.replace("episodes = 2", "episodes = 3");
    std::fs::write(dir.join("study.toml"), &other).unwrap();
    let study = tandem_studio::Study::load(&dir.join("study.toml"), &Limits::default()).unwrap();
    let e = Server::try_start(study, None, &dir).err().unwrap();
    assert!(e.message.contains("holds another study"), "{}", e.message);
    // An SQLite file of another program: refused, and not changed.
    let foreign = scratch_dir("foreign");
    let db = foreign.join("study.db");
    let conn = rusqlite::Connection::open(&db).unwrap();
    conn.execute_batch("CREATE TABLE notes (text TEXT); INSERT INTO notes VALUES ('mine');")
        .unwrap();
    drop(conn);
    let bytes = std::fs::read(&db).unwrap();
    let e = Server::try_start(tandem_studio::Study::default_study(), None, &foreign)
        .err()
        .unwrap();
    assert!(e.message.contains("of something else"), "{}", e.message);
    assert_eq!(std::fs::read(&db).unwrap(), bytes);
}

#[test]
fn the_study_route_gives_the_title_and_the_instructions_as_html() {
    let dir = scratch_dir("study-route");
    let toml = format!("instructions = \"**Hello** <b>there</b>\"\n{PAPER_QMDP}");
    let server = Server::start(&toml, &dir);
    let v: Value = server.client().get("/api/study").unwrap().json();
    assert_eq!(v["title"], json!("API test"));
    assert_eq!(
        v["instructions"],
        json!("<p><strong>Hello</strong> &lt;b&gt;there&lt;/b&gt;</p>\n")
    );
    assert_eq!(v["episodes"], json!(2));
    assert_eq!(v["step"], json!("turn"));
}

#[test]
fn the_state_holds_x_t_episode_condition_finished_and_the_belief_where_shown() {
    let dir = scratch_dir("state");
    let server = Server::start(PAPER_QMDP, &dir);
    let mut c = server.client();
    let (s, v) = join(&mut c, "state");
    let st = &v["state"];
    assert_eq!(
        st["x"],
        json!({ "robot": [4, 4], "human": [2, 0], "objects": "fff" })
    );
    assert_eq!(st["t"], json!(0));
    assert_eq!(st["episode"], json!(0));
    assert_eq!(st["condition"], json!("qmdp"));
    assert_eq!(st["finished"], json!(false));
    let names: Vec<&str> = st["belief"]["intentions"]
        .as_array()
        .unwrap()
        .iter()
        .map(|e| e["name"].as_str().unwrap())
        .collect();
    assert_eq!(names, ["o0", "o1", "o2", "none"]);
    let total: f64 = st["belief"]["intentions"]
        .as_array()
        .unwrap()
        .iter()
        .map(|e| e["p"].as_f64().unwrap())
        .sum();
    assert!((total - 1.0).abs() < 1e-9);
    let r = step(&mut c, &s, "west", 0).json();
    for key in [
        "state",
        "robot_action",
        "events",
        "reward",
        "done",
        "belief",
    ] {
        assert!(r.get(key).is_some(), "{key}: {r}");
    }
    assert_eq!(r["state"]["x"]["human"], json!([1, 0]));
    // Walking west makes object 0 (west of the start) the likelier one.
    let p = |v: &Value, name: &str| {
        v["intentions"]
            .as_array()
            .unwrap()
            .iter()
            .find(|e| e["name"] == name)
            .unwrap()["p"]
            .as_f64()
            .unwrap()
    };
    assert!(p(&r["belief"], "o0") > p(&st["belief"], "o0"));
    let _ = observed(&domain("paper"), &r["state"]);
}

#[test]
fn in_tick_mode_a_step_sooner_than_half_a_tick_after_the_last_is_refused() {
    let dir = scratch_dir("tick");
    let toml = PAPER_QMDP.replace(
        "rate_limit = 1000",
        "rate_limit = 1000\nstep = \"tick\"\ntick_ms = 400",
    );
    let server = Server::start(&toml, &dir);
    let mut c = server.client();
    let (s, v) = join(&mut c, "ticker");
    assert_eq!(v["state"]["step"], json!("tick"));
    assert_eq!(v["state"]["tick_ms"], json!(400));
    assert_eq!(step(&mut c, &s, "wait", 0).status, 200);
    let soon = step(&mut c, &s, "wait", 1);
    assert_eq!(soon.status, 429, "{}", soon.body);
    assert_eq!(
        soon.json()["error"],
        json!("the world steps every 400 ms: this step came too soon after the last")
    );
    std::thread::sleep(std::time::Duration::from_millis(250));
    assert_eq!(step(&mut c, &s, "wait", 1).status, 200);
}

#[test]
fn replays_step_through_a_recorded_episode_and_a_traces_file() {
    let dir = scratch_dir("replay");
    let (record, _) = simulated_closest_first(7);
    let traces = dir.join("traces.jsonl");
    std::fs::write(
        &traces,
        format!("{}\n", serde_json::to_string(&record).unwrap()),
    )
    .unwrap();
    let file = dir.join("study.toml");
    std::fs::write(&file, PAPER_QMDP).unwrap();
    let study = tandem_studio::Study::load(&file, &Limits::default()).unwrap();
    let server = Server::try_start_replaying(study, Some(&file), &dir, Some(traces)).unwrap();
    let mut c = server.client();
    let (s, _) = join(&mut c, "replayed");
    for t in 0..3 {
        assert_eq!(step(&mut c, &s, "west", t).status, 200);
    }
    let mut admin = server.admin();
    let summary = admin.get("/admin/api/summary").unwrap().json();
    assert_eq!(summary["replays"], json!(["file-1"]));
    assert_eq!(summary["episodes"][0]["key"], json!("0-0"));
    assert_eq!(summary["episodes"][0]["steps"], json!(3));
    assert_eq!(summary["participants"][0]["progress"]["qmdp"], json!(0));
    let db = admin.get("/admin/api/replay/0-0").unwrap().json();
    assert_eq!(
        db["frames"].as_array().unwrap().len(),
        4,
        "the start and three steps"
    );
    assert_eq!(db["steps"][0]["human"], json!("west"));
    assert_eq!(db["frames"][0]["human"], json!([2, 0]));
    let f = admin.get("/admin/api/replay/file-1").unwrap().json();
    assert_eq!(
        f["frames"].as_array().unwrap().len(),
        record.steps.len() + 1
    );
    assert_eq!(
        f["frames"][record.steps.len()],
        serde_json::to_value(&record.end).unwrap()
    );
    let last = f["steps"].as_array().unwrap().last().unwrap().clone();
    assert!(
        last["events"]
            .as_array()
            .unwrap()
            .contains(&json!("completed"))
    );
    for missing in [
        "/admin/api/replay/9-9",
        "/admin/api/replay/file-2",
        "/admin/api/replay/x",
    ] {
        assert_eq!(admin.get(missing).unwrap().status, 404, "{missing}");
    }
    assert_eq!(
        c.get("/replay/file-1").unwrap().status,
        200,
        "the page itself"
    );
}

#[test]
fn a_shutdown_during_steps_commits_every_acknowledged_step_and_half_writes_none() {
    let dir = scratch_dir("shutdown");
    let server = Server::start(PAPER_QMDP, &dir);
    let addr = server.addr;
    let stop = std::sync::Arc::new(std::sync::atomic::AtomicBool::new(false));
    let clients: Vec<_> = (0..4)
        .map(|p| {
            let stop = std::sync::Arc::clone(&stop);
            std::thread::spawn(move || {
                let mut c = tandem_studio::client::Client::new(addr).unwrap();
                let (s, _) = join(&mut c, &format!("busy-{p}"));
                let mut acknowledged = 0u32;
                let mut t = 0;
                // Step until the server stops answering (the shutdown), at most 5 s.
                let began = std::time::Instant::now();
                while began.elapsed() < std::time::Duration::from_secs(5) {
                    match c.post(
                        &format!("/api/sessions/{s}/step"),
                        &json!({ "action": "wait", "t": t }).to_string(),
                    ) {
                        Ok(r) if r.status == 200 => {
                            acknowledged += 1;
                            t += 1;
                            if r.json()["done"] == json!(true) {
                                t = 0;
                            }
                        }
                        _ if stop.load(std::sync::atomic::Ordering::SeqCst) => break,
                        Ok(r) => panic!("{}: {}", r.status, r.body),
                        Err(e) => panic!("{e}"),
                    }
                }
                (format!("busy-{p}"), acknowledged)
            })
        })
        .collect();
    std::thread::sleep(std::time::Duration::from_millis(300));
    stop.store(true, std::sync::atomic::Ordering::SeqCst);
    let db = server.db.clone();
    server.stop();
    let acknowledged: Vec<(String, u32)> = clients.into_iter().map(|h| h.join().unwrap()).collect();
    let counts = step_counts(&db).unwrap();
    for (who, n) in acknowledged {
        let c = counts.iter().find(|c| c.participant == who).unwrap();
        let stored: u32 = c.episodes.iter().map(|&(_, rows, _)| rows).sum();
        // Every acknowledged step is stored; at most the one in flight when the server
        // stopped is stored without its answer having arrived (a retry would get it).
        assert!(
            stored == n || stored == n + 1,
            "{who}: {n} acknowledged, {stored} stored"
        );
        assert!(
            c.episodes.iter().all(|&(_, rows, next)| rows == next),
            "{who}: a gap"
        );
        assert!(n > 0, "{who} stepped before the shutdown");
    }
}

/// A client that sends a step and closes its connection before the answer (a reload, a lost
/// network): the step, decided by an online robot on a worker thread, is made once and
/// committed, its retry gets the stored result, and a restart on the same database finds
/// it. (A handler dropped mid-step is `server.rs`'s unit test.)
#[test]
fn a_step_whose_client_went_away_is_committed_and_its_retry_stored() {
    use std::io::Write;
    let dir = scratch_dir("went-away");
    let toml = PAPER_QMDP.replace(
        "robot = \"qmdp\"",
        "robot = { solver = \"belief-tree\", simulations = 2000 }",
    );
    let server = Server::start(&toml, &dir);
    let mut c = server.client();
    let (s, _) = join(&mut c, "gone");
    for t in 0..3u64 {
        let body = json!({ "action": "west", "t": t }).to_string();
        let mut raw = std::net::TcpStream::connect(server.addr).unwrap();
        write!(
            raw,
            "POST /api/sessions/{s}/step HTTP/1.1\r\nHost: {}\r\nContent-Type: \
             application/json\r\nContent-Length: {}\r\n\r\n{body}",
            server.addr,
            body.len()
        )
        .unwrap();
        raw.shutdown(std::net::Shutdown::Both).unwrap();
        drop(raw);
        // The retry waits for the step in flight (the session's lock), then is answered
        // with the stored result: the step was made once.
        let retry = step(&mut c, &s, "west", t);
        assert_eq!(retry.status, 200, "{}", retry.body);
        assert_eq!(retry.json()["state"]["t"], t + 1);
    }
    server.stop();
    let server = Server::start(&toml, &dir);
    let state = server
        .client()
        .get(&format!("/api/sessions/{s}"))
        .unwrap()
        .json();
    assert_eq!(
        state["state"]["t"], 3,
        "every step the retries were told of is stored"
    );
}
