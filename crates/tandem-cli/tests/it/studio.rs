//! `tandem serve` as a user runs it: the first two lines on stdout, every acknowledged step
//! surviving a SIGKILL (a restart on the same database resumes the session at the next
//! step), `tandem study export` read by `tandem fit` as it is, a graceful stop on Ctrl-C,
//! and the database and export files held to the output rule.

use std::io::{BufRead, BufReader};
use std::path::Path;
use std::process::{Child, ChildStdout, Command, Stdio};
use std::sync::mpsc;
use std::time::{Duration, Instant};

use serde_json::json;
use tandem_studio::client::Client;

use crate::common::{scratch_dir, tandem};

/// A running `tandem serve`: the process, its address and its admin token.
struct Served {
    child: Child,
    addr: std::net::SocketAddr,
    token: String,
    _stdout: BufReader<ChildStdout>,
}

/// Starts `tandem serve args` and reads its first two lines (within a minute).
fn serve(args: &[&str]) -> Served {
    let mut child = Command::new(env!("CARGO_BIN_EXE_tandem"))
        .arg("serve")
        .args(args)
        .args(["--progress", "none"])
        .env_remove("TANDEM_ADMIN_TOKEN")
        .stdout(Stdio::piped())
        // Its stderr goes to a file of a scratch directory (never a device).
        .stderr(std::fs::File::create(scratch_dir("serve-stderr").join("stderr")).unwrap())
        .spawn()
        .expect("the binary runs");
    let stdout = child.stdout.take().unwrap();
    let (tx, rx) = mpsc::channel();
    std::thread::spawn(move || {
        let mut out = BufReader::new(stdout);
        let mut lines = Vec::new();
        for _ in 0..2 {
            let mut line = String::new();
            out.read_line(&mut line).unwrap();
            lines.push(line);
        }
        let _ = tx.send((lines, out));
    });
    let Ok((lines, stdout)) = rx.recv_timeout(Duration::from_secs(60)) else {
        let _ = child.kill();
        panic!("tandem serve {args:?} printed no address within a minute");
    };
    let url = lines[0]
        .strip_prefix("listening on http://")
        .unwrap_or_else(|| panic!("the first line: {:?}", lines[0]))
        .trim_end();
    let token = lines[1]
        .strip_prefix("admin token: ")
        .unwrap_or_else(|| panic!("the second line: {:?}", lines[1]))
        .trim_end()
        .to_string();
    assert_eq!(token.len(), 32, "128 random bits in hex");
    Served {
        child,
        addr: url.parse().unwrap(),
        token,
        _stdout: stdout,
    }
}

/// A copy of `paper` cut off after 10 steps, as a scenario file, and a study of 3 episodes
/// of it with a QMDP robot.
fn short_study(dir: &Path) -> std::path::PathBuf {
    let mut s = tandem_model::Scenario::embedded("paper").unwrap();
    s.name = "short".to_string();
    s.horizon = 10;
    std::fs::write(dir.join("short.toml"), s.to_toml()).unwrap();
    let study = dir.join("study.toml");
    std::fs::write(
        &study,
        "title = \"durability\"\nepisodes = 3\nrate_limit = 1000\n\n[[conditions]]\n\
         name = \"qmdp\"\nscenario = \"short.toml\"\nrobot = \"qmdp\"\nshow_belief = true\n",
    )
    .unwrap();
    study
}

fn step(c: &mut Client, session: &str, action: &str, t: u64) -> serde_json::Value {
    let r = c
        .post(
            &format!("/api/sessions/{session}/step"),
            &json!({ "action": action, "t": t }).to_string(),
        )
        .unwrap();
    assert_eq!(r.status, 200, "{}", r.body);
    r.json()
}

#[test]
fn twenty_acknowledged_steps_survive_a_sigkill_and_the_session_goes_on_at_step_21() {
    let dir = scratch_dir("serve-kill");
    let study = short_study(&dir);
    let db = dir.join("study.db");
    let (study_arg, db_arg) = (study.to_str().unwrap(), db.to_str().unwrap());
    let args = [study_arg, "--addr", "127.0.0.1:0", "--db", db_arg];
    let mut served = serve(&args);
    let mut c = Client::new(served.addr).unwrap();
    let joined = c
        .post(
            "/api/sessions",
            &json!({ "participant": "durable" }).to_string(),
        )
        .unwrap()
        .json();
    let session = joined["session"].as_str().unwrap().to_string();
    // Two episodes of 10 steps, the person pacing west and east: each step acknowledged.
    let mut acknowledged = 0;
    for episode in 0..2 {
        for t in 0..10 {
            let r = step(&mut c, &session, ["west", "east"][t % 2], t as u64);
            acknowledged += 1;
            assert_eq!(r["state"]["episode"], json!(episode));
            assert_eq!(r["done"], json!(t == 9), "the horizon ends the episode");
        }
    }
    assert_eq!(acknowledged, 20);
    served.child.kill().unwrap();
    served.child.wait().unwrap();
    // The same database, a new process.
    let mut served = serve(&args);
    let mut c = Client::new(served.addr).unwrap();
    let state = c.get(&format!("/api/sessions/{session}")).unwrap().json();
    assert_eq!(state["state"]["episode"], json!(2), "the third episode");
    assert_eq!(state["state"]["t"], json!(0));
    let export = Client::new(served.addr)
        .unwrap()
        .with_token(&served.token)
        .get("/admin/export")
        .unwrap();
    assert_eq!(export.status, 200);
    let steps: usize = export
        .body
        .lines()
        .map(|l| {
            serde_json::from_str::<serde_json::Value>(l).unwrap()["steps"]
                .as_array()
                .unwrap()
                .len()
        })
        .sum();
    assert_eq!(steps, 20, "every acknowledged step is in the export");
    // Step 21.
    let r = step(&mut c, &session, "west", 0);
    assert_eq!(r["state"]["t"], json!(1));
    // The export from the command line, while the server runs, read by `tandem fit`.
    let out = dir.join("study.jsonl");
    let run = tandem(&["study", "export", db_arg, "-o", out.to_str().unwrap()]);
    assert_eq!(run.code, 0, "{}", run.stderr);
    assert_eq!(std::fs::read_to_string(&out).unwrap(), export.body);
    let fitted = dir.join("fitted.toml");
    let short = dir.join("short.toml");
    let run = tandem(&[
        "fit",
        short.to_str().unwrap(),
        out.to_str().unwrap(),
        "-o",
        fitted.to_str().unwrap(),
    ]);
    assert_eq!(
        run.code, 0,
        "tandem fit reads the export as it is: {}",
        run.stderr
    );
    assert!(
        run.stdout.contains("2 episodes, 20 human moves"),
        "{}",
        run.stdout
    );
    // Ctrl-C: a graceful stop, within a second or so.
    let pid = served.child.id().to_string();
    assert!(
        Command::new("kill")
            .args(["-INT", &pid])
            .status()
            .unwrap()
            .success()
    );
    let asked = Instant::now();
    loop {
        if let Some(status) = served.child.try_wait().unwrap() {
            assert!(status.success(), "{status:?}");
            break;
        }
        assert!(
            asked.elapsed() < Duration::from_secs(10),
            "still serving after SIGINT"
        );
        std::thread::sleep(Duration::from_millis(20));
    }
}

#[test]
fn the_database_and_the_export_follow_the_output_rule() {
    let dir = scratch_dir("serve-files");
    let study = short_study(&dir);
    let fifo = dir.join("fifo");
    assert!(
        Command::new("mkfifo")
            .arg(&fifo)
            .status()
            .unwrap()
            .success()
    );
    // A FIFO as the database: refused before any work (exit 2), nothing opened.
    let run = tandem(&[
        "serve",
        study.to_str().unwrap(),
        "--addr",
        "127.0.0.1:0",
        "--db",
        fifo.to_str().unwrap(),
    ]);
    assert_eq!(run.code, 2, "{}", run.stderr);
    assert!(
        run.stderr.contains("is a device, FIFO or socket"),
        "{}",
        run.stderr
    );
    // The study file as the database: refused, the study untouched.
    let before = std::fs::read(&study).unwrap();
    let run = tandem(&[
        "serve",
        study.to_str().unwrap(),
        "--db",
        study.to_str().unwrap(),
    ]);
    assert_eq!(run.code, 2, "{}", run.stderr);
    assert!(run.stderr.contains("is the input"), "{}", run.stderr);
    assert_eq!(std::fs::read(&study).unwrap(), before);
    // The export onto its own database, or from a file that is no database.
    let run = tandem(&[
        "study",
        "export",
        study.to_str().unwrap(),
        "-o",
        study.to_str().unwrap(),
    ]);
    assert_eq!(run.code, 2, "{}", run.stderr);
    let out = dir.join("out.jsonl");
    let run = tandem(&[
        "study",
        "export",
        study.to_str().unwrap(),
        "-o",
        out.to_str().unwrap(),
    ]);
    assert_eq!(run.code, 1, "{}", run.stderr);
    assert!(
        run.stderr.contains("cannot use the database"),
        "{}",
        run.stderr
    );
    assert!(!out.exists());
    // A bad study file: its message, exit 2.
    let bad = dir.join("bad.toml");
    std::fs::write(
        &bad,
        "[[conditions]]\nname = \"a\"\nshow_belief = \"yes\"\n",
    )
    .unwrap();
    let run = tandem(&["serve", bad.to_str().unwrap(), "--addr", "127.0.0.1:0"]);
    assert_eq!(run.code, 2, "{}", run.stderr);
    assert!(
        run.stderr
            .contains("line 3, column 15: conditions[0].show_belief: expected true or false"),
        "{}",
        run.stderr
    );
}
