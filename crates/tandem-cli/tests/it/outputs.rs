//! The output rule as one table (`fixtures/outputs.toml`, which the Python package's tests
//! run too): every kind of output path against every writer of the command line (`solve
//! -o`, `export -o`, `export-policy -o`, `fit -o`, `simulate --traces`). A write replaces
//! only what it was asked to, keeps modes and links, writes into FIFOs and devices without
//! replacing them, and refuses read-only files, directories and its own inputs before any
//! work, leaving them exactly as they were.

use std::os::unix::fs::{FileTypeExt, PermissionsExt};
use std::path::{Path, PathBuf};
use std::process::Command;

use serde::Deserialize;

use crate::common::{self, TIGER};

#[derive(Deserialize)]
struct Table {
    kind: Vec<Kind>,
}

#[derive(Deserialize)]
struct Kind {
    name: String,
    setup: String,
    outcome: String,
    #[serde(default)]
    message: String,
    #[serde(default)]
    keeps: Vec<String>,
}

/// A writer: the command line that writes `OUT`, the input it must never replace, and how
/// its scratch directory is prepared.
struct Writer {
    name: &'static str,
    args: &'static [&'static str],
    input: &'static str,
}

const WRITERS: [Writer; 5] = [
    Writer {
        name: "solve -o",
        args: &["solve", "tiger.pomdp", "--solver", "qmdp", "-o", "OUT"],
        input: "tiger.pomdp",
    },
    Writer {
        name: "export -o",
        args: &["export", "tiger.pomdp", "--format", "pomdp", "-o", "OUT"],
        input: "tiger.pomdp",
    },
    Writer {
        name: "export-policy -o",
        args: &[
            "export-policy",
            "tiger.policy",
            "tiger.pomdp",
            "--format",
            "sarsop",
            "-o",
            "OUT",
        ],
        input: "tiger.policy",
    },
    Writer {
        name: "fit -o",
        args: &["fit", "paper.toml", "paper.jsonl", "-o", "OUT"],
        input: "paper.jsonl",
    },
    Writer {
        name: "simulate --traces",
        args: &[
            "simulate",
            "paper.toml",
            "--baseline",
            "greedy",
            "--human",
            "closest-first",
            "--episodes",
            "3",
            "--seed",
            "1",
            "--traces",
            "OUT",
        ],
        input: "paper.toml",
    },
];

/// Runs the binary in `dir`: its exit code and stderr.
fn tandem_in(dir: &Path, args: &[&str]) -> (i32, String) {
    let run = common::tandem_in(dir, args);
    (run.code, run.stderr)
}

/// A scratch directory with every writer's inputs: Tiger, its QMDP policy, `paper` as a
/// scenario file, and traces of it.
fn inputs(tag: &str) -> PathBuf {
    let dir = common::scratch_dir(tag);
    std::fs::write(dir.join("tiger.pomdp"), TIGER).unwrap();
    let run = |args: &[&str]| {
        let (code, stderr) = tandem_in(&dir, args);
        assert_eq!(code, 0, "{args:?}: {stderr}");
    };
    run(&[
        "solve",
        "tiger.pomdp",
        "--solver",
        "qmdp",
        "-o",
        "tiger.policy",
    ]);
    let paper = Command::new(env!("CARGO_BIN_EXE_tandem"))
        .args(["scenario", "paper"])
        .output()
        .unwrap();
    std::fs::write(dir.join("paper.toml"), paper.stdout).unwrap();
    run(&[
        "simulate",
        "paper.toml",
        "--baseline",
        "greedy",
        "--human",
        "model",
        "--episodes",
        "20",
        "--seed",
        "3",
        "--traces",
        "paper.jsonl",
    ]);
    dir
}

/// What a path is on disk: its kind and mode, where a link points, a regular file's bytes.
fn on_disk(path: &Path) -> String {
    match std::fs::symlink_metadata(path) {
        Err(e) => format!("absent ({})", e.kind()),
        Ok(m) if m.file_type().is_symlink() => {
            format!("link to {}", std::fs::read_link(path).unwrap().display())
        }
        Ok(m) if m.is_file() => format!(
            "file {:o} {:?}",
            m.permissions().mode() & 0o7777,
            std::fs::read(path).unwrap_or_default()
        ),
        Ok(m) => format!("{:?} {:o}", m.file_type(), m.permissions().mode() & 0o7777),
    }
}

fn mode(path: &Path) -> u32 {
    std::fs::metadata(path).unwrap().permissions().mode() & 0o7777
}

fn make_file(path: &Path, mode: u32) {
    std::fs::write(path, "old bytes").unwrap();
    std::fs::set_permissions(path, PermissionsExt::from_mode(mode)).unwrap();
}

fn mkfifo(path: &Path) {
    let made = Command::new("mkfifo").arg(path).status().unwrap();
    assert!(made.success(), "mkfifo {}", path.display());
}

/// Makes a character device node with the numbers `minor` of major 1 (3: the null device,
/// 7: the full device) at `path`, in a scratch directory (never a device of the system), if
/// this user may.
fn mknod(path: &Path, minor: &str) -> bool {
    let made = Command::new("mknod")
        .arg(path)
        .args(["c", "1", minor])
        .status()
        .is_ok_and(|s| s.success());
    made && std::fs::metadata(path).is_ok_and(|m| m.file_type().is_char_device())
}

/// Prepares the output path of `kind` in `dir` for `writer`; returns the path to pass as
/// OUT and the paths whose state a refusal must keep. `None`: the kind cannot be made here.
fn prepare(dir: &Path, kind: &Kind, writer: &Writer) -> Option<(String, Vec<PathBuf>)> {
    let out = dir.join("out");
    Some(match kind.setup.as_str() {
        "none" => ("out".into(), vec![]),
        "file 640" => {
            make_file(&out, 0o640);
            ("out".into(), vec![])
        }
        "file 444" => {
            make_file(&out, 0o444);
            ("out".into(), vec![out])
        }
        "link to file 600" | "link to file 400" => {
            let m = if kind.setup.ends_with("600") {
                0o600
            } else {
                0o400
            };
            make_file(&dir.join("target"), m);
            std::os::unix::fs::symlink("target", &out).unwrap();
            ("out".into(), vec![out, dir.join("target")])
        }
        "dangling link" => {
            std::os::unix::fs::symlink("made", &out).unwrap();
            ("out".into(), vec![])
        }
        "fifo" => {
            mkfifo(&out);
            ("out".into(), vec![])
        }
        "device" | "full device" => {
            if !mknod(&out, if kind.setup == "device" { "3" } else { "7" }) {
                return None;
            }
            ("out".into(), vec![out])
        }
        "directory" => {
            std::fs::create_dir(&out).unwrap();
            ("out".into(), vec![out])
        }
        "trailing slash" => ("out/".into(), vec![out]),
        "missing directory" => ("no-such-dir/out".into(), vec![dir.join("no-such-dir")]),
        "link loop" => {
            std::os::unix::fs::symlink("loop-b", dir.join("loop-a")).unwrap();
            std::os::unix::fs::symlink("loop-a", dir.join("loop-b")).unwrap();
            (
                "loop-a".into(),
                vec![dir.join("loop-a"), dir.join("loop-b")],
            )
        }
        "input" => (writer.input.into(), vec![dir.join(writer.input)]),
        "link to input" => {
            std::os::unix::fs::symlink(writer.input, &out).unwrap();
            ("out".into(), vec![out, dir.join(writer.input)])
        }
        other => panic!("{}: unknown setup `{other}`", kind.name),
    })
}

/// The bytes `writer` writes to a new file.
fn reference(writer: &Writer) -> Vec<u8> {
    let dir = inputs("out-ref");
    let args: Vec<&str> = writer
        .args
        .iter()
        .map(|a| if *a == "OUT" { "fresh" } else { a })
        .collect();
    let (code, stderr) = tandem_in(&dir, &args);
    assert_eq!(code, 0, "{}: {stderr}", writer.name);
    std::fs::read(dir.join("fresh")).unwrap()
}

#[test]
fn every_output_kind_against_every_writer_follows_the_one_rule() {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../fixtures/outputs.toml");
    let table: Table = toml::from_str(&std::fs::read_to_string(&path).unwrap()).unwrap();
    assert!(table.kind.len() >= 14, "{} kinds", table.kind.len());
    for writer in &WRITERS {
        let expected = reference(writer);
        assert!(!expected.is_empty(), "{}", writer.name);
        for kind in &table.kind {
            let case = format!("{} × {}", writer.name, kind.name);
            let dir = inputs("out");
            let Some((out, kept)) = prepare(&dir, kind, writer) else {
                assert!(
                    std::env::var_os("CI").is_none(),
                    "{case}: cannot make a device node here (the tests run as root in CI)"
                );
                // Written past the harness's capture, so that the skip shows in the output.
                use std::io::Write;
                let _ = writeln!(
                    std::io::stderr(),
                    "SKIPPED: {case}: no permission to make a device node here"
                );
                continue;
            };
            let before: Vec<String> = kept.iter().map(|p| on_disk(p)).collect();
            let inputs_before = on_disk(&dir.join(writer.input));
            let args: Vec<&str> = writer
                .args
                .iter()
                .map(|a| if *a == "OUT" { out.as_str() } else { a })
                .collect();
            let reader = (kind.setup == "fifo").then(|| {
                let fifo = dir.join("out");
                std::thread::spawn(move || std::fs::read(fifo).unwrap())
            });
            let (code, stderr) = tandem_in(&dir, &args);
            if code != 0 && reader.is_some() {
                // Release the reader, which waits for a writer to open the FIFO.
                let _ = std::fs::OpenOptions::new()
                    .write(true)
                    .open(dir.join("out"));
            }
            assert!(!stderr.contains("panicked"), "{case}: {stderr}");
            assert_eq!(
                on_disk(&dir.join(writer.input)),
                inputs_before,
                "{case}: the input changed"
            );
            match kind.outcome.as_str() {
                "written" => {
                    assert_eq!(code, 0, "{case}: {stderr}");
                    let target = match kind.setup.as_str() {
                        "link to file 600" => dir.join("target"),
                        "dangling link" => dir.join("made"),
                        _ => dir.join("out"),
                    };
                    match reader {
                        Some(reader) => assert_eq!(reader.join().unwrap(), expected, "{case}"),
                        None if kind.setup != "device" => {
                            assert_eq!(std::fs::read(&target).unwrap(), expected, "{case}")
                        }
                        None => {}
                    }
                    for keep in &kind.keeps {
                        let out = dir.join("out");
                        let meta = std::fs::symlink_metadata(&out).unwrap();
                        match keep.as_str() {
                            "mode" => assert_eq!(
                                mode(&target),
                                if kind.setup == "file 640" {
                                    0o640
                                } else {
                                    0o600
                                },
                                "{case}"
                            ),
                            "link" => assert!(meta.file_type().is_symlink(), "{case}"),
                            "fifo" => assert!(meta.file_type().is_fifo(), "{case}"),
                            "device" => assert!(meta.file_type().is_char_device(), "{case}"),
                            other => panic!("{case}: unknown keep `{other}`"),
                        }
                    }
                }
                "refused" => {
                    assert_ne!(code, 0, "{case}: succeeded");
                    assert!(
                        stderr.contains(&kind.message),
                        "{case}: expected {:?} in {stderr}",
                        kind.message
                    );
                    let after: Vec<String> = kept.iter().map(|p| on_disk(p)).collect();
                    assert_eq!(after, before, "{case}: a refused write changed something");
                }
                other => panic!("{case}: unknown outcome `{other}`"),
            }
            for entry in std::fs::read_dir(&dir).unwrap() {
                let name = entry.unwrap().file_name().to_string_lossy().into_owned();
                assert!(!name.contains(".tmp-"), "{case}: left behind {name}");
            }
        }
    }
}
