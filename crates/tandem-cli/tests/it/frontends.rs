//! The same mistakes through every front end (`fixtures/frontends.toml`, which the Python
//! package's tests run too): each bad name, file or setting gets exactly the table's
//! message, with its settings spelled as flags, and the exit code of its kind.

use std::collections::BTreeMap;
use std::path::Path;
use std::process::Command;

use serde::Deserialize;

use crate::common::{self, TIGER};

#[derive(Deserialize)]
struct Table {
    case: Vec<Case>,
}

#[derive(Deserialize)]
struct Case {
    name: String,
    op: String,
    model: String,
    #[serde(default)]
    solver: Option<String>,
    #[serde(default)]
    settings: BTreeMap<String, toml::Value>,
    #[serde(default)]
    policy: Option<String>,
    #[serde(default)]
    max_memory: Option<String>,
    #[serde(default)]
    files: BTreeMap<String, String>,
    #[serde(default)]
    filler: BTreeMap<String, (String, usize)>,
    kind: String,
    message: String,
}

/// The table's message with its settings spelled as flags: `{max-memory}` is
/// `--max-memory`, `{epsilon=NaN}` is `--epsilon NaN`.
fn spelled(message: &str) -> String {
    let mut out = String::new();
    let mut rest = message;
    while let Some(open) = rest.find('{') {
        let Some(close) = rest[open..].find('}') else {
            break;
        };
        out.push_str(&rest[..open]);
        let inner = &rest[open + 1..open + close];
        match inner.split_once('=') {
            Some((name, value)) => out.push_str(&format!("--{name} {value}")),
            None if inner.chars().all(|c| c.is_ascii_lowercase() || c == '-') => {
                out.push_str(&format!("--{inner}"))
            }
            None => out.push_str(&rest[open..=open + close]),
        }
        rest = &rest[open + close + 1..];
    }
    out.push_str(rest);
    out
}

/// A setting's value as a flag's argument.
fn flag_value(v: &toml::Value) -> String {
    match v {
        toml::Value::Float(f) if f.is_nan() => "nan".to_string(),
        toml::Value::Float(f) => f.to_string(),
        toml::Value::Integer(i) => i.to_string(),
        toml::Value::String(s) => s.clone(),
        toml::Value::Boolean(b) => b.to_string(),
        other => panic!("a setting of unexpected type: {other}"),
    }
}

fn args(case: &Case) -> Vec<String> {
    let mut args: Vec<String> = match case.op.as_str() {
        "load" => [
            "export",
            &case.model,
            "--format",
            "pomdp",
            "-o",
            "out.pomdp",
        ]
        .map(String::from)
        .to_vec(),
        "solve" => {
            let mut a: Vec<String> = ["solve", &case.model, "-o", "out.policy", "--solver"]
                .map(String::from)
                .to_vec();
            a.push(case.solver.clone().expect("a solve case names its solver"));
            for (name, value) in &case.settings {
                a.push(format!("--{}", name.replace('_', "-")));
                a.push(flag_value(value));
            }
            a
        }
        "policy" => [
            "simulate",
            &case.model,
            "--policy",
            case.policy
                .as_deref()
                .expect("a policy case names its policy"),
            "--episodes",
            "1",
        ]
        .map(String::from)
        .to_vec(),
        other => panic!("{}: unknown op {other}", case.name),
    };
    if let Some(m) = &case.max_memory {
        args.push("--max-memory".into());
        args.push(m.clone());
    }
    args
}

#[test]
fn every_front_end_refuses_the_same_mistake_with_the_same_words() {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../fixtures/frontends.toml");
    let table: Table = toml::from_str(&std::fs::read_to_string(&path).unwrap()).unwrap();
    assert!(table.case.len() >= 25, "{} cases", table.case.len());
    for case in &table.case {
        let dir = common::scratch_dir("frontends");
        std::fs::write(dir.join("tiger.pomdp"), TIGER).unwrap();
        for (name, text) in &case.files {
            std::fs::write(dir.join(name), text).unwrap();
        }
        for (name, (text, times)) in &case.filler {
            std::fs::write(dir.join(name), text.repeat(*times)).unwrap();
        }
        let out = Command::new(env!("CARGO_BIN_EXE_tandem"))
            .args(args(case))
            .current_dir(&dir)
            .env_remove("RUST_BACKTRACE")
            .output()
            .unwrap();
        let stderr = String::from_utf8_lossy(&out.stderr);
        let code = out.status.code().unwrap_or(-1);
        let want_code = match case.kind.as_str() {
            "usage" => 2,
            "failure" => 1,
            other => panic!("{}: unknown kind {other}", case.name),
        };
        assert_eq!(
            stderr.trim_end(),
            format!("error: {}", spelled(&case.message)),
            "{}",
            case.name
        );
        assert_eq!(code, want_code, "{}: {stderr}", case.name);
    }
}
