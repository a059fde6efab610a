//! Every fuzz seed (`fuzz/seeds/<target>/`) and every corpus file the fuzzers kept
//! (`fuzz/corpus/<target>/`, where a `cargo xtask fuzz` run left one) replayed through its
//! target's own code: the functions of `fuzz/src/lib.rs`, which the libFuzzer targets call,
//! included here so that `cargo test` runs them without libFuzzer.

#[allow(dead_code, missing_docs)]
#[path = "../../../fuzz/src/lib.rs"]
mod targets;

use std::path::{Path, PathBuf};

/// The files of `fuzz/<kind>/<target>/`, sorted; none when the directory is absent.
fn inputs(kind: &str, target: &str) -> Vec<PathBuf> {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../fuzz")
        .join(kind)
        .join(target);
    let Ok(entries) = std::fs::read_dir(&dir) else {
        return Vec::new();
    };
    let mut files: Vec<PathBuf> = entries
        .map(|e| e.unwrap().path())
        .filter(|p| p.is_file())
        .collect();
    files.sort();
    files
}

/// Runs every seed and corpus file of `target` through `check`, naming the file that fails.
fn replay(target: &str, check: fn(&[u8])) -> usize {
    let seeds = inputs("seeds", target);
    assert!(!seeds.is_empty(), "fuzz/seeds/{target} has no seed");
    let all: Vec<PathBuf> = seeds.into_iter().chain(inputs("corpus", target)).collect();
    for path in &all {
        // A fuzzer running meanwhile may remove corpus files it has superseded.
        let data = match std::fs::read(path) {
            Ok(data) => data,
            Err(e) if e.kind() == std::io::ErrorKind::NotFound => continue,
            Err(e) => panic!("{}: {e}", path.display()),
        };
        let outcome = std::panic::catch_unwind(|| check(&data));
        assert!(outcome.is_ok(), "{target} fails on {}", path.display());
    }
    all.len()
}

#[test]
fn every_pomdp_parser_seed_and_corpus_file_replays_cleanly() {
    let n = replay("pomdp_parser", targets::pomdp_parser);
    assert!(n >= 4, "{n}");
}

#[test]
fn every_scenario_loader_seed_and_corpus_file_replays_cleanly() {
    let n = replay("scenario_loader", targets::scenario_loader);
    assert!(n >= 3, "{n}");
}

#[test]
fn every_policy_decoder_seed_and_corpus_file_replays_cleanly() {
    let n = replay("policy_decoder", targets::policy_decoder);
    assert!(n >= 4, "{n}");
}

#[test]
fn every_pomdpx_parser_seed_and_corpus_file_replays_cleanly() {
    let n = replay("pomdpx_parser", targets::pomdpx_parser);
    assert!(n >= 3, "{n}");
}

#[test]
fn every_policy_reader_seed_and_corpus_file_replays_cleanly() {
    let n = replay("policy_reader", targets::policy_reader);
    assert!(n >= 3, "{n}");
}

#[test]
fn every_traces_reader_seed_and_corpus_file_replays_cleanly() {
    let n = replay("traces_reader", targets::traces_reader);
    assert!(n >= 2, "{n}");
}

/// The seeds are real inputs that reach deep code, not bytes refused at the first check: a
/// seed that stopped parsing would make the fuzzers start from nothing.
#[test]
fn the_seeds_are_accepted_inputs() {
    for path in inputs("seeds", "pomdp_parser") {
        let data = std::fs::read(&path).unwrap();
        let parsed = tandem_pomdp::format::parse_pomdp_bytes(&data, &Default::default());
        assert!(parsed.is_ok(), "{}: {parsed:?}", path.display());
    }
    for path in inputs("seeds", "scenario_loader") {
        let text = std::fs::read_to_string(&path).unwrap();
        let parsed = tandem_model::Scenario::from_toml(&text);
        assert!(parsed.is_ok(), "{}: {parsed:?}", path.display());
    }
    for path in inputs("seeds", "pomdpx_parser") {
        let text = std::fs::read_to_string(&path).unwrap();
        let parsed = tandem_pomdp::parse_pomdpx(&text);
        assert!(parsed.is_ok(), "{}: {parsed:?}", path.display());
    }
    for path in inputs("seeds", "policy_reader") {
        let data = std::fs::read(&path).unwrap();
        let tiger = tandem_testkit::tiger();
        let read = [&tiger, &*targets::CORRIDOR].iter().any(|m| {
            tandem_pomdp::format::sarsop_policy::read_sarsop_policy_bytes(
                &data,
                m,
                &Default::default(),
            )
            .is_ok()
        });
        assert!(read, "{} reads against neither model", path.display());
    }
    let paper =
        tandem_model::Domain::new(tandem_model::Scenario::embedded("paper").unwrap()).unwrap();
    for path in inputs("seeds", "traces_reader") {
        let data = std::fs::read(&path).unwrap();
        let read = tandem_humans::record::parse_episodes_bytes(&data, &paper);
        assert!(read.is_ok(), "{}: {read:?}", path.display());
    }
}
