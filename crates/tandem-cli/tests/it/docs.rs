//! The docs as tests: every `console` block of README.md and `docs/*.md` is run by trycmd
//! (as clap and cargo test their docs) and must print what the block shows (`[..]` elides
//! part of a line, `...` whole lines); every `sh` block holds only commands this project has
//! (set-up and CI commands, `cargo xtask` subcommands, `cargo bench` targets that exist), so
//! that a stale example fails here. (The `python` blocks and `toml sweep` files are run by
//! the Python package's tests; `toml` scenarios and `toml study` files are read below.)
//!
//! Each file's commands run in a directory of their own holding `tiger.pomdp` (Tiger), one
//! after the other, so a block may use what an earlier one wrote.

use std::path::{Path, PathBuf};

use crate::common::{self, TIGER};

/// The repository's root.
fn root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../..")
}

/// README.md and every `docs/*.md`.
fn documents() -> Vec<PathBuf> {
    let mut docs = vec![root().join("README.md")];
    let mut guide: Vec<PathBuf> = std::fs::read_dir(root().join("docs"))
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|e| e == "md"))
        .collect();
    guide.sort();
    docs.extend(guide);
    docs
}

/// The fenced blocks of a Markdown text: (info string, body, line of the fence).
fn blocks(text: &str) -> Vec<(String, String, usize)> {
    let mut out = Vec::new();
    let mut open: Option<(String, String, usize, String)> = None;
    for (i, line) in text.lines().enumerate() {
        let trimmed = line.trim_start();
        match &mut open {
            None => {
                for fence in ["```", "~~~"] {
                    if let Some(info) = trimmed.strip_prefix(fence) {
                        open = Some((info.trim().to_string(), String::new(), i + 1, fence.into()));
                        break;
                    }
                }
            }
            Some((info, body, at, fence)) => {
                if trimmed.starts_with(fence.as_str()) {
                    out.push((info.clone(), std::mem::take(body), *at));
                    open = None;
                } else {
                    body.push_str(line);
                    body.push('\n');
                }
            }
        }
    }
    out
}

#[test]
fn every_command_in_the_docs_runs_and_prints_what_the_docs_show() {
    let cases = common::scratch_dir("docs");
    for doc in documents() {
        let text = std::fs::read_to_string(&doc).unwrap();
        if !blocks(&text).iter().any(|(info, _, _)| info == "console") {
            continue;
        }
        let name = doc.file_stem().unwrap().to_string_lossy().into_owned();
        std::fs::write(cases.join(format!("{name}.md")), &text).unwrap();
        let input = cases.join(format!("{name}.in"));
        std::fs::create_dir_all(&input).unwrap();
        std::fs::write(input.join("tiger.pomdp"), TIGER).unwrap();
        // An `.out` directory makes trycmd run in a copy of `.in` (what the commands write
        // stays there); it compares the files it holds, here none.
        let out = cases.join(format!("{name}.out"));
        std::fs::create_dir_all(&out).unwrap();
        std::fs::write(out.join(".keep"), "").unwrap();
    }
    trycmd::TestCases::new()
        .register_bin("tandem", Path::new(env!("CARGO_BIN_EXE_tandem")))
        .env("COLUMNS", "100")
        .case(cases.join("*.md"));
}

/// The commands a `sh` block may hold, by their first words.
fn known_sh_command(line: &str) -> Result<(), String> {
    let words: Vec<&str> = line.split_whitespace().collect();
    let xtask_subcommands = [
        "reproduce",
        "compare-online",
        "fuzz",
        "bench-search",
        "loadtest",
    ];
    match words.as_slice() {
        [] => Ok(()),
        ["cargo", "xtask", sub, ..] if xtask_subcommands.contains(sub) => Ok(()),
        ["cargo", "test", ..] | ["cargo", "install", "--path", "crates/tandem-cli"] => Ok(()),
        ["cargo", "run", "--release", "-p", _, ..] => Ok(()),
        ["cargo", "bench", "-p", krate, "--bench", bench, ..] => {
            let file = root().join(format!("crates/{krate}/benches/{bench}.rs"));
            let tests = root().join(format!("tests/benches/{bench}.rs"));
            if file.exists() || (*krate == "tandem-tests" && tests.exists()) {
                Ok(())
            } else {
                Err(format!("no bench `{bench}` in {krate}"))
            }
        }
        ["python3" | "python", ..] | ["pip" | "pip3", "install", ..] => Ok(()),
        [venv, ..] if venv.starts_with("target/ci-venv/bin/") => Ok(()),
        ["tandem", ..] | ["TANDEM_SEARCH_BENCH=long", "cargo", "bench", ..] => Ok(()),
        // SARSOP's own commands, for the comparisons the docs describe.
        ["pomdpsol" | "pomdpsim" | "pomdpeval", ..] => Ok(()),
        ["time", rest @ ..] => known_sh_command(&rest.join(" ")),
        _ => Err("not a command of this project".into()),
    }
}

#[test]
fn every_sh_block_in_the_docs_holds_commands_this_project_has() {
    for doc in documents() {
        let text = std::fs::read_to_string(&doc).unwrap();
        for (info, body, at) in blocks(&text) {
            if info != "sh" {
                continue;
            }
            for line in body.lines() {
                let command = line.split(" #").next().unwrap_or_default().trim();
                if let Err(why) = known_sh_command(command) {
                    panic!("{}:{at}: `{command}`: {why}", doc.display());
                }
            }
        }
    }
}

#[test]
fn every_scenario_and_study_in_the_docs_is_valid() {
    for doc in documents() {
        let text = std::fs::read_to_string(&doc).unwrap();
        for (info, body, at) in blocks(&text) {
            match info.as_str() {
                // A scenario, or `[[human_types]]` to add to `paper`.
                "toml" => {
                    let whole = if body.contains("width =") {
                        body.clone()
                    } else {
                        format!(
                            "{}\n{body}",
                            tandem_model::Scenario::embedded("paper").unwrap().to_toml()
                        )
                    };
                    if let Err(e) = tandem_model::Scenario::from_toml(&whole) {
                        panic!("{}:{at}: not a valid scenario: {e}", doc.display());
                    }
                }
                "toml study" => {
                    if let Err(e) = tandem_studio::Study::parse(&body, "docs", &root()) {
                        panic!("{}:{at}: not a valid study file: {e}", doc.display());
                    }
                }
                // Sweep files are checked by the Python package's docs test.
                _ => {}
            }
        }
    }
}
