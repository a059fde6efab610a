//! The table of bad inputs: every way a `.pomdp` file, a scenario file, a policy file or a
//! flag can be wrong, each with the exit code and the message a user gets. Nothing may
//! panic, print a backtrace, or leave a file half written.

use std::path::Path;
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
    /// Prepares what plain files cannot say (links, modes), in the scratch directory.
    setup: fn(&Path),
    /// Paths that must be exactly as they were (kind, mode, bytes) after the command.
    keeps: &'static [&'static str],
}

impl Case {
    fn setup(mut self, setup: fn(&Path)) -> Case {
        self.setup = setup;
        self
    }

    fn keeps(mut self, keeps: &'static [&'static str]) -> Case {
        self.keeps = keeps;
        self
    }
}

/// What a path is on disk: its kind and mode, where a link points, a regular file's bytes.
fn on_disk(path: &Path) -> String {
    use std::os::unix::fs::PermissionsExt;
    match std::fs::symlink_metadata(path) {
        Err(e) => format!("absent ({e})"),
        Ok(m) if m.file_type().is_symlink() => {
            format!("link to {}", std::fs::read_link(path).unwrap().display())
        }
        Ok(m) if m.is_file() => format!(
            "file {:o} {:?}",
            m.permissions().mode(),
            std::fs::read(path).unwrap_or_default()
        ),
        Ok(m) => format!("{:?} {:o}", m.file_type(), m.permissions().mode()),
    }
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
        setup: |_| {},
        keeps: &[],
    }
}

fn file(name: &'static str, content: impl Into<Vec<u8>>) -> Vec<(&'static str, Vec<u8>)> {
    vec![(name, content.into())]
}

fn tandem(dir: &Path, args: &[String]) -> (i32, String) {
    let args: Vec<&str> = args.iter().map(String::as_str).collect();
    let run = common::tandem_in(dir, &args);
    (run.code, run.stderr)
}

/// A symbolic link at `at` to `target`.
fn link(target: &str, at: &Path) {
    let _ = std::fs::remove_file(at);
    std::os::unix::fs::symlink(target, at).unwrap();
}

fn chmod(path: &Path, mode: u32) {
    use std::os::unix::fs::PermissionsExt;
    std::fs::set_permissions(path, std::fs::Permissions::from_mode(mode)).unwrap();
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
    let dir = common::scratch_dir("bad-table");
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
            "a size beyond what an index can number",
            file(
                "trillion.pomdp",
                TIGER.replace("states: tiger-left tiger-right", "states: 1000000000000"),
            ),
            &["info", "trillion.pomdp"],
            1,
            "cannot load trillion.pomdp: line 3, column 9: the declared sizes are too large: \
             1000000000000 states are more than tandem can number (at most 4294967294), and \
             would need at least 16.0 TB",
        ),
        case(
            "a byte-order mark before a bad discount",
            file(
                "bom.pomdp",
                format!(
                    "\u{feff}{}",
                    TIGER.replace("discount: 0.95", "discount: 0x10")
                ),
            ),
            &["info", "bom.pomdp"],
            1,
            "line 1, column 12: expected a preamble item",
        ),
        case(
            "a number among the state names",
            file(
                "names.pomdp",
                TIGER.replace("states: tiger-left tiger-right", "states: a 7 b"),
            ),
            &["info", "names.pomdp"],
            1,
            "line 3, column 11: expected another name (names start with a letter)",
        ),
        case(
            "a leading NUL byte",
            file("nul.pomdp", format!("\0{TIGER}")),
            &["info", "nul.pomdp"],
            1,
            "line 1, column 1: expected a preamble item",
        ),
        case(
            "a scenario TOML file named .pomdp",
            file("scenario.pomdp", scenario.clone()),
            &["info", "scenario.pomdp"],
            1,
            "scenario.pomdp is not a valid .pomdp file (it looks like a scenario TOML file: \
             scenario files end in .toml): line 1, column 1: expected a preamble item",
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
            "a cell with a third element",
            file("cell3.toml", tweak("box = [1, 1]", "box = [1, 1, \"x\"]")),
            &["info", "cell3.toml"],
            1,
            "invalid length 3, expected a cell: exactly two integers [x, y]",
        ),
        case(
            "a start with four coordinates",
            file(
                "cell4.toml",
                tweak("robot_start = [2, 2]", "robot_start = [2, 2, 9, 9]"),
            ),
            &["info", "cell4.toml"],
            1,
            "invalid length 4, expected a cell: exactly two integers [x, y]",
        ),
        case(
            "an object with three coordinates",
            file(
                "obj3.toml",
                tweak("objects = [[0, 0]", "objects = [[0, 0, 7]"),
            ),
            &["info", "obj3.toml"],
            1,
            "invalid length 3, expected a cell: exactly two integers [x, y]",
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
            "unknown solver `pomcpp` (did you mean `pomcp`?)",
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
            "a fickle human with P outside [0, 1]",
            vec![],
            &[
                "simulate", "grid-3", "--policy", "x.policy", "--human", "fickle:2",
            ],
            2,
            "`fickle:2`: the switch probability P of fickle:P must be a number in [0, 1], not `2`",
        ),
        case(
            "run with zero episodes",
            vec![],
            &["run", "grid-3", "--episodes", "0"],
            2,
            "--episodes must be at least 1",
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
            "grid-N is embedded for N from 3 to 12 only",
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
            "--sweep random: unknown sweep order (use gauss-seidel or jacobi)",
        ),
        // Reading is bounded by --max-memory
        case(
            "an endless stream as the model",
            vec![],
            &["info", "/dev/zero", "--max-memory", "10M"],
            1,
            "cannot read /dev/zero: it goes on past the limit of 10.0 MB",
        ),
        case(
            "a model file larger than the limit",
            vec![],
            &["info", "sparse.pomdp", "--max-memory", "100M"],
            1,
            "cannot read sparse.pomdp: it is 2.0 GB, more than the limit of 100.0 MB (raise it \
             with --max-memory)",
        )
        .setup(|d| {
            // Sparse: two gigabytes that take no space and are refused before being read.
            let f = std::fs::File::create(d.join("sparse.pomdp")).unwrap();
            f.set_len(2_000_000_000).unwrap();
        }),
        case(
            "an endless stream as the policy",
            vec![],
            &[
                "simulate",
                "tiger.pomdp",
                "--policy",
                "/dev/zero",
                "--max-memory",
                "10M",
            ],
            1,
            "cannot read /dev/zero: it goes on past the limit of 10.0 MB",
        ),
        case(
            "a symbolic link loop as the model",
            vec![],
            &["info", "model-loop.pomdp"],
            1,
            "cannot read model-loop.pomdp: Too many levels of symbolic links",
        )
        .setup(|d| {
            link("model-loop-2.pomdp", &d.join("model-loop.pomdp"));
            link("model-loop.pomdp", &d.join("model-loop-2.pomdp"));
        }),
        case(
            "a dangling symbolic link as the model",
            vec![],
            &["info", "dangling.pomdp"],
            1,
            "cannot read dangling.pomdp: it is a symbolic link to a file that does not exist",
        )
        .setup(|d| link("gone.pomdp", &d.join("dangling.pomdp"))),
        // Numeric flags out of range
        case(
            "time limit beyond any clock",
            vec![],
            &[
                "solve",
                "tiger.pomdp",
                "--solver",
                "qmdp",
                "--time-limit",
                "1e300",
                "-o",
                "x.policy",
            ],
            2,
            "--time-limit 1e300: the time limit must be a positive number of seconds, at most 1e9",
        ),
        case(
            "time limit of 2e19 seconds",
            vec![],
            &[
                "solve",
                "tiger.pomdp",
                "--solver",
                "qmdp",
                "--time-limit",
                "2e19",
                "-o",
                "x.policy",
            ],
            2,
            "at most 1e9 (about 31 years)",
        ),
        case(
            "ten thousand threads for a batch",
            vec![],
            &[
                "simulate",
                "tiger.pomdp",
                "--policy",
                "tiger.policy",
                "--threads",
                "10000",
            ],
            2,
            "--threads 10000: at most 256 threads",
        ),
        case(
            "ten thousand threads for Jacobi sweeps",
            vec![],
            &[
                "solve",
                "tiger.pomdp",
                "--solver",
                "qmdp",
                "--sweep",
                "jacobi",
                "--threads",
                "10000",
                "-o",
                "x.policy",
            ],
            2,
            "--threads 10000: at most 256 threads",
        ),
        case(
            "a size of minus infinity",
            vec![],
            &["info", "tiger.pomdp", "--max-memory", "-inf"],
            2,
            "`-inf` is not a size",
        ),
        case(
            "a size of 2^64 bytes",
            vec![],
            &[
                "info",
                "tiger.pomdp",
                "--max-memory",
                "18446744073709551616",
            ],
            2,
            "is too large: a size must be below 16 EiB",
        ),
        case(
            "pomcp simulations beyond the particle limit, particles not given",
            vec![],
            &[
                "solve",
                "tiger.pomdp",
                "--solver",
                "pomcp",
                "--simulations",
                "100000000",
                "-o",
                "x.policy",
            ],
            2,
            "--particles defaults to the simulations",
        ),
        case(
            "pomcp particles beyond the limit",
            vec![],
            &[
                "solve",
                "tiger.pomdp",
                "--solver",
                "pomcp",
                "--particles",
                "100000000",
                "-o",
                "x.policy",
            ],
            2,
            "--particles 100000000: pomcp draws at most 16777216",
        ),
        case(
            "belief grid larger than --max-memory",
            vec![],
            &[
                "solve",
                "tiger.pomdp",
                "--solver",
                "belief-mdp",
                "--resolution",
                "100000000",
                "--max-memory",
                "1G",
                "-o",
                "x.policy",
            ],
            1,
            "more than the memory limit of 1000000000 bytes (lower the resolution or raise the limit); \
             --max-memory sets the limit",
        ),
        // Output files: never replace an input, a read-only file or a directory (devices,
        // the full one included, are rows of fixtures/outputs.toml: nodes made in a scratch
        // directory, never the system's).
        case(
            "output equal to the input model",
            vec![],
            &[
                "solve",
                "tiger.pomdp",
                "--solver",
                "qmdp",
                "-o",
                "tiger.pomdp",
            ],
            2,
            "-o tiger.pomdp is the input: writing it would destroy",
        )
        .keeps(&["tiger.pomdp"]),
        case(
            "output equal to the input model through a link",
            vec![],
            &[
                "solve",
                "tiger-link.pomdp",
                "--solver",
                "qmdp",
                "-o",
                "tiger.pomdp",
            ],
            2,
            "-o tiger.pomdp is the same file as the input tiger-link.pomdp",
        )
        .setup(|d| link("tiger.pomdp", &d.join("tiger-link.pomdp")))
        .keeps(&["tiger.pomdp", "tiger-link.pomdp"]),
        case(
            "export onto its own scenario file",
            file("own.toml", scenario.clone()),
            &["export", "own.toml", "--format", "pomdp", "-o", "own.toml"],
            2,
            "-o own.toml is the input: writing it would destroy",
        )
        .keeps(&["own.toml"]),
        case(
            "output onto a read-only file",
            file("readonly.policy", "keep me"),
            &[
                "solve",
                "tiger.pomdp",
                "--solver",
                "qmdp",
                "-o",
                "readonly.policy",
            ],
            1,
            "cannot write readonly.policy: permission denied: the file is read-only (mode 444)",
        )
        .setup(|d| chmod(&d.join("readonly.policy"), 0o444))
        .keeps(&["readonly.policy"]),
        case(
            "output onto a directory",
            vec![],
            &["solve", "tiger.pomdp", "--solver", "qmdp", "-o", "outdir"],
            1,
            "cannot write outdir: it is a directory",
        )
        .setup(|d| std::fs::create_dir_all(d.join("outdir")).unwrap())
        .keeps(&["outdir"]),
        case(
            "output path ending in a slash",
            vec![],
            &["solve", "tiger.pomdp", "--solver", "qmdp", "-o", "newdir/"],
            1,
            "a path ending in `/` names a directory; give a file name",
        )
        .keeps(&["newdir"]),
        case(
            "output in a directory that does not exist",
            vec![],
            &[
                "export",
                "tiger.pomdp",
                "--format",
                "pomdp",
                "-o",
                "nowhere/x.pomdp",
            ],
            1,
            "the directory nowhere does not exist",
        )
        .keeps(&["nowhere"]),
        case(
            "output through a link loop",
            vec![],
            &["solve", "tiger.pomdp", "--solver", "qmdp", "-o", "loop-a"],
            1,
            "cannot write loop-a: too many levels of symbolic links",
        )
        .setup(|d| {
            link("loop-b", &d.join("loop-a"));
            link("loop-a", &d.join("loop-b"));
        })
        .keeps(&["loop-a", "loop-b"]),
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
        (c.setup)(&dir);
        let before: Vec<String> = c.keeps.iter().map(|p| on_disk(&dir.join(p))).collect();
        let (code, stderr) = tandem(&dir, &c.args);
        for (p, was) in c.keeps.iter().zip(&before) {
            assert_eq!(&on_disk(&dir.join(p)), was, "{}: {p} changed", c.name);
        }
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
