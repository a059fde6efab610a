//! The table of bad inputs: every way a `.pomdp` file, a scenario file, a policy file or a
//! flag can be wrong, each with the exit code and the message a user gets. Nothing may
//! panic, print a backtrace, or leave a file half written.

use std::path::{Path, PathBuf};
use std::process::Command;

use tandem_solvers::policy_file::{FORMAT_VERSION, MAGIC, checksum};

use crate::common;

use common::TIGER;

/// One bad input: the files it needs, the command, and what the user must see.
struct Case {
    name: &'static str,
    files: Vec<(&'static str, Vec<u8>)>,
    args: Vec<String>,
    code: i32,
    message: &'static str,
}

fn case(
    name: &'static str,
    files: Vec<(&'static str, Vec<u8>)>,
    args: &[&str],
    code: i32,
    message: &'static str,
) -> Case {
    Case {
        name,
        files,
        args: args.iter().map(|s| s.to_string()).collect(),
        code,
        message,
    }
}

fn file(name: &'static str, content: impl Into<Vec<u8>>) -> Vec<(&'static str, Vec<u8>)> {
    vec![(name, content.into())]
}

fn scratch(tag: &str) -> PathBuf {
    let dir =
        Path::new(env!("CARGO_TARGET_TMPDIR")).join(format!("bad-{tag}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

fn tandem(dir: &Path, args: &[String]) -> (i32, String) {
    let out = Command::new(env!("CARGO_BIN_EXE_tandem"))
        .current_dir(dir)
        .args(args)
        .env_remove("RUST_BACKTRACE")
        .output()
        .expect("the binary runs");
    (
        out.status.code().unwrap_or(-1),
        String::from_utf8(out.stderr).unwrap(),
    )
}

/// A policy file header (as `policy_file::encode` writes it) around a payload.
fn assemble(version: u32, payload: &[u8]) -> Vec<u8> {
    let mut out = Vec::new();
    out.extend_from_slice(MAGIC);
    out.extend_from_slice(&version.to_le_bytes());
    out.extend_from_slice(&(!version).to_le_bytes());
    out.extend_from_slice(&(payload.len() as u64).to_le_bytes());
    out.extend_from_slice(&checksum(payload).to_le_bytes());
    let header = checksum(&out);
    out.extend_from_slice(&header.to_le_bytes());
    out.extend_from_slice(payload);
    out
}

#[test]
fn every_bad_input_gets_its_exit_code_and_a_clear_message() {
    let dir = scratch("table");
    std::fs::write(dir.join("tiger.pomdp"), TIGER).unwrap();
    // A real policy for Tiger, to damage.
    let (code, err) = tandem(
        &dir,
        &[
            "solve",
            "tiger.pomdp",
            "--solver",
            "qmdp",
            "-o",
            "tiger.policy",
        ]
        .map(String::from),
    );
    assert_eq!(code, 0, "{err}");
    let policy = std::fs::read(dir.join("tiger.policy")).unwrap();
    let mut flipped = policy.clone();
    let mid = flipped.len() * 2 / 3;
    flipped[mid] ^= 0x10;
    let newer = assemble(FORMAT_VERSION + 1, &policy[45..]);
    let older = assemble(FORMAT_VERSION - 1, &policy[45..]);
    let sim = |p: &str| -> Vec<String> {
        [
            "simulate",
            "tiger.pomdp",
            "--policy",
            p,
            "--episodes",
            "5",
            "--seed",
            "1",
        ]
        .map(String::from)
        .to_vec()
    };
    let scenario = String::from_utf8(
        Command::new(env!("CARGO_BIN_EXE_tandem"))
            .args(["scenario", "grid-3"])
            .output()
            .unwrap()
            .stdout,
    )
    .unwrap();
    let tweak = |from: &str, to: &str| scenario.replacen(from, to, 1).into_bytes();

    let mut cases = vec![
        // .pomdp files
        case(
            "empty .pomdp file",
            file("empty.pomdp", ""),
            &["info", "empty.pomdp"],
            1,
            "the file is empty",
        ),
        case(
            "truncated .pomdp file",
            file(
                "cut.pomdp",
                format!("{}tiger-", TIGER.rsplit_once("tiger-right").unwrap().0),
            ),
            &["info", "cut.pomdp"],
            1,
            "unknown state `tiger-`",
        ),
        case(
            "matrix with too few entries",
            file(
                "few.pomdp",
                TIGER.replace("0.85 0.15 0.15 0.85", "0.85 0.15 0.15"),
            ),
            &["info", "few.pomdp"],
            1,
            "needs 4 entries, found 3",
        ),
        case(
            "matrix with too many entries",
            file(
                "many.pomdp",
                TIGER.replace("0.85 0.15 0.15 0.85", "0.85 0.15 0.15 0.85 0.5"),
            ),
            &["info", "many.pomdp"],
            1,
            "found more than 4",
        ),
        case(
            "row not summing to 1",
            file(
                "sum.pomdp",
                TIGER.replace("0.85 0.15 0.15 0.85", "0.85 0.15 0.15 0.8"),
            ),
            &["info", "sum.pomdp"],
            1,
            "sums to 0.95",
        ),
        case(
            "unknown state name",
            file(
                "name.pomdp",
                TIGER.replace("R: listen : * :", "R: listen : tiger-up :"),
            ),
            &["info", "name.pomdp"],
            1,
            "unknown state `tiger-up`",
        ),
        case(
            "duplicate state name",
            file(
                "dup.pomdp",
                TIGER.replace(
                    "states: tiger-left tiger-right",
                    "states: tiger-left tiger-left",
                ),
            ),
            &["info", "dup.pomdp"],
            1,
            "declared twice",
        ),
        case(
            "negative probability",
            file(
                "neg.pomdp",
                TIGER.replace("0.85 0.15 0.15 0.85", "0.85 -0.15 0.15 0.85"),
            ),
            &["info", "neg.pomdp"],
            1,
            "-0.15 is not a probability",
        ),
        case(
            "NaN in a file",
            file(
                "nan.pomdp",
                TIGER.replace("0.85 0.15 0.15 0.85", "0.85 NaN 0.15 0.85"),
            ),
            &["info", "nan.pomdp"],
            1,
            "found name `NaN`",
        ),
        case(
            "infinite number",
            file("inf.pomdp", TIGER.replace("-100", "-1e999")),
            &["info", "inf.pomdp"],
            1,
            "number `1e999` is out of range",
        ),
        case(
            "huge declared size",
            file(
                "huge.pomdp",
                TIGER.replace("states: tiger-left tiger-right", "states: 4000000000"),
            ),
            &["info", "huge.pomdp"],
            1,
            "more than the limit",
        ),
        case(
            "not UTF-8",
            file("bin.pomdp", b"discount: 0.9\n\xff\xfe".to_vec()),
            &["info", "bin.pomdp"],
            1,
            "line 2, column 1: the file is not UTF-8 text",
        ),
        case(
            "an MDP file",
            file(
                "mdp.pomdp",
                "discount: 0.9 states: 2 actions: 1\nT: * identity\n",
            ),
            &["info", "mdp.pomdp"],
            1,
            "this is an MDP file",
        ),
        case(
            "discount out of range",
            file(
                "disc.pomdp",
                TIGER.replace("discount: 0.95", "discount: 1.5"),
            ),
            &["info", "disc.pomdp"],
            1,
            "discount 1.5 is outside [0, 1]",
        ),
        case(
            "an undiscounted model for a discounted solver",
            file("und.pomdp", TIGER.replace("discount: 0.95", "discount: 1")),
            &["solve", "und.pomdp", "--solver", "qmdp", "-o", "und.policy"],
            1,
            "needs a discount below 1",
        ),
        case(
            "rewards too large to compute with",
            file("big.pomdp", TIGER.replace("-100", "-1e307")),
            &["solve", "big.pomdp", "--solver", "qmdp", "-o", "big.policy"],
            1,
            "too large to compute with",
        ),
        case(
            "missing file",
            vec![],
            &["info", "missing.pomdp"],
            1,
            "cannot read missing.pomdp",
        ),
        case(
            "a directory instead of a file",
            vec![],
            &["info", "."],
            1,
            "is a directory",
        ),
        // Scenario files
        case(
            "empty scenario file",
            file("empty.toml", ""),
            &["info", "empty.toml"],
            1,
            "missing field `name`",
        ),
        case(
            "TOML syntax error",
            file("syntax.toml", tweak("width = 3", "width = = 3")),
            &["info", "syntax.toml"],
            1,
            "TOML parse error at line 2",
        ),
        case(
            "unknown scenario key",
            file("key.toml", tweak("horizon", "horizont")),
            &["info", "key.toml"],
            1,
            "unknown field `horizont`",
        ),
        case(
            "wrong type of value",
            file("type.toml", tweak("width = 3", "width = \"three\"")),
            &["info", "type.toml"],
            1,
            "invalid type",
        ),
        case(
            "negative coordinate",
            file("coord.toml", tweak("box = [1, 1]", "box = [-1, 1]")),
            &["info", "coord.toml"],
            1,
            "box",
        ),
        case(
            "object on a wall",
            file("wall.toml", tweak("walls = []", "walls = [[0, 0]]")),
            &["info", "wall.toml"],
            1,
            "objects[0]: [0, 0] is on a wall",
        ),
        case(
            "object unreachable",
            file(
                "reach.toml",
                tweak("walls = []", "walls = [[0, 1], [1, 2]]"),
            ),
            &["info", "reach.toml"],
            1,
            "cannot be reached",
        ),
        case(
            "discount of 1 in a scenario",
            file("one.toml", tweak("discount = 0.95", "discount = 1.0")),
            &["info", "one.toml"],
            1,
            "discount: 1 must be in [0, 1)",
        ),
        case(
            "switch probability above 1",
            file("switch.toml", tweak("switch = 0.05", "switch = 2.0")),
            &["info", "switch.toml"],
            1,
            "human_model.switch",
        ),
        case(
            "model larger than the memory limit",
            vec![],
            &[
                "export",
                "grid-8",
                "--format",
                "pomdp",
                "-o",
                "g.pomdp",
                "--max-memory",
                "1M",
            ],
            1,
            "raise it with --max-memory",
        ),
        // Policy files
        case(
            "empty policy file",
            file("empty.policy", ""),
            &sim("empty.policy")
                .iter()
                .map(String::as_str)
                .collect::<Vec<_>>(),
            1,
            "the policy file is empty",
        ),
        case(
            "truncated policy file",
            file("cut.policy", policy[..policy.len() - 7].to_vec()),
            &sim("cut.policy")
                .iter()
                .map(String::as_str)
                .collect::<Vec<_>>(),
            1,
            "truncated",
        ),
        case(
            "policy with a flipped byte",
            file("flip.policy", flipped),
            &sim("flip.policy")
                .iter()
                .map(String::as_str)
                .collect::<Vec<_>>(),
            1,
            "damaged",
        ),
        case(
            "policy of a newer format version",
            file("new.policy", newer),
            &sim("new.policy")
                .iter()
                .map(String::as_str)
                .collect::<Vec<_>>(),
            1,
            "format version 3 is newer than this tandem",
        ),
        case(
            "policy of an older format version",
            file("old.policy", older),
            &sim("old.policy")
                .iter()
                .map(String::as_str)
                .collect::<Vec<_>>(),
            1,
            "format version 1 is older than this tandem, which reads format version 2 only",
        ),
        case(
            "not a policy file",
            file("not.policy", TIGER),
            &sim("not.policy")
                .iter()
                .map(String::as_str)
                .collect::<Vec<_>>(),
            1,
            "not a tandem policy file",
        ),
        case(
            "policy for another model",
            vec![],
            &[
                "simulate",
                "grid-3",
                "--policy",
                "tiger.policy",
                "--human",
                "random",
                "--episodes",
                "5",
                "--seed",
                "1",
            ],
            1,
            "solved for another model",
        ),
        // Flags
        case(
            "unknown solver",
            vec![],
            &["solve", "--solver", "pomcpp", "-o", "x.policy"],
            2,
            "a similar value exists: 'pomcp'",
        ),
        case(
            "unknown human",
            vec![],
            &[
                "simulate",
                "grid-3",
                "--policy",
                "tiger.policy",
                "--human",
                "closest",
                "--episodes",
                "5",
                "--seed",
                "1",
            ],
            2,
            "unknown human `closest`",
        ),
        case(
            "bad number",
            vec![],
            &[
                "simulate",
                "--policy",
                "tiger.policy",
                "--episodes",
                "ten",
                "--seed",
                "1",
            ],
            2,
            "invalid value 'ten' for '--episodes <N>'",
        ),
        case(
            "negative time limit",
            vec![],
            &[
                "solve",
                "--solver",
                "qmdp",
                "--time-limit",
                "-3",
                "-o",
                "x.policy",
            ],
            2,
            "the time limit must be a positive number",
        ),
        case(
            "zero threads",
            vec![],
            &[
                "solve",
                "tiger.pomdp",
                "--solver",
                "qmdp",
                "--threads",
                "0",
                "-o",
                "x.policy",
            ],
            2,
            "--threads must be at least 1",
        ),
        case(
            "a human for a .pomdp model",
            vec![],
            &[
                "simulate",
                "tiger.pomdp",
                "--policy",
                "tiger.policy",
                "--human",
                "random",
                "--episodes",
                "5",
                "--seed",
                "1",
            ],
            2,
            "--human applies to scenarios only",
        ),
        case(
            "unknown scenario name",
            vec![],
            &["info", "grid-99"],
            2,
            "neither an embedded scenario",
        ),
        case(
            "missing required flag",
            vec![],
            &["simulate", "--episodes", "5", "--seed", "1"],
            2,
            "--policy <POLICY>",
        ),
        case(
            "unknown sweep",
            vec![],
            &[
                "solve", "--solver", "qmdp", "--sweep", "random", "-o", "x.policy",
            ],
            2,
            "[possible values: gauss-seidel, jacobi]",
        ),
    ];
    // A file without read permission: as root the permission is ignored, so there the case
    // is a file the kernel refuses to read whole instead.
    let locked = dir.join("locked.pomdp");
    std::fs::write(&locked, TIGER).unwrap();
    let mut perms = std::fs::metadata(&locked).unwrap().permissions();
    std::os::unix::fs::PermissionsExt::set_mode(&mut perms, 0o000);
    std::fs::set_permissions(&locked, perms).unwrap();
    if std::fs::read(&locked).is_err() {
        cases.push(case(
            "file without read permission",
            vec![],
            &["info", "locked.pomdp"],
            1,
            "Permission denied",
        ));
    } else {
        cases.push(case(
            "unreadable file",
            vec![],
            &["info", "/proc/self/mem"],
            1,
            "cannot read /proc/self/mem",
        ));
    }

    assert!(cases.len() >= 30, "the table has {} cases", cases.len());
    let mut report = String::new();
    for c in &cases {
        for (name, content) in &c.files {
            std::fs::write(dir.join(name), content).unwrap();
        }
        let (code, stderr) = tandem(&dir, &c.args);
        assert_eq!(
            code, c.code,
            "{}: exit code {code}, stderr:\n{stderr}",
            c.name
        );
        assert!(
            stderr.contains(c.message),
            "{}: expected {:?} in:\n{stderr}",
            c.name,
            c.message
        );
        assert!(
            !stderr.contains("panicked") && !stderr.contains("backtrace"),
            "{}: {stderr}",
            c.name
        );
        assert!(stderr.starts_with("error: "), "{}: {stderr}", c.name);
        let first = stderr.lines().next().unwrap_or_default();
        report.push_str(&format!("{} (exit {code}):\n    {first}\n", c.name));
    }
    // Failed commands leave no temporary or partial files behind.
    for entry in std::fs::read_dir(&dir).unwrap() {
        let name = entry.unwrap().file_name().to_string_lossy().into_owned();
        assert!(!name.contains(".tmp-"), "left behind: {name}");
        assert!(
            !["und.policy", "x.policy", "big.policy"].contains(&name.as_str()),
            "a failed solve wrote {name}"
        );
    }
    insta::assert_snapshot!(report);
}
