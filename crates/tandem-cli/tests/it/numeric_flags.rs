//! Every numeric flag of every subcommand, read from clap's own description of the command
//! line (`Cli::command()`, through `tandem_cli::command()`), so that a flag added later is covered without touching this
//! file: given 0, a negative number, 1e300, NaN, ±infinity or 2^64, the binary never
//! panics, and every value that is not finite, negative or out of the flag's type (an
//! integer's range) is a usage error (exit 2) that names the flag or the value; the other
//! values either run to success or are refused the same way.

use std::any::TypeId;
use std::path::{Path, PathBuf};

use clap::Arg;
use tandem_cli::{ExportFormat, ProgressMode, TargetGap};
use tandem_humans::HumanKind;
use tandem_humans::fit::FitKind;

use crate::common::{self, TIGER};

/// How a flag's value is typed, by the name of the type its value parser produces.
#[derive(Clone, Copy, Debug, PartialEq)]
enum Kind {
    Integer,
    Real,
    Other,
}

fn kind(arg: &Arg) -> Kind {
    let id = arg.get_value_parser().type_id();
    let is = |ids: &[TypeId]| ids.iter().any(|t| id == *t);
    if is(&[
        TypeId::of::<u8>(),
        TypeId::of::<u16>(),
        TypeId::of::<u32>(),
        TypeId::of::<u64>(),
        TypeId::of::<usize>(),
        TypeId::of::<i32>(),
        TypeId::of::<i64>(),
    ]) {
        Kind::Integer
    } else if is(&[
        TypeId::of::<f32>(),
        TypeId::of::<f64>(),
        TypeId::of::<TargetGap>(),
    ]) {
        Kind::Real
    } else if is(&[
        // Every other value type by name, so that a flag of a new type is noticed here.
        TypeId::of::<String>(),
        TypeId::of::<PathBuf>(),
        TypeId::of::<bool>(),
        TypeId::of::<ExportFormat>(),
        TypeId::of::<tandem_cli::cli::PolicyFormat>(),
        TypeId::of::<FitKind>(),
        TypeId::of::<HumanKind>(),
        TypeId::of::<ProgressMode>(),
        TypeId::of::<tandem_cli::cli::BaselineArg>(),
    ]) {
        Kind::Other
    } else {
        panic!("--{}: classify its value type here", arg.get_id())
    }
}

/// The extreme values, and whether each must be refused by an integer flag and by a real
/// one (1e300 and 2^64 are finite reals, which a flag may accept if it means something).
const VALUES: [(&str, bool, bool); 7] = [
    ("0", false, false),
    ("1e300", true, false),
    ("-1", true, true),
    ("nan", true, true),
    ("inf", true, true),
    ("-inf", true, true),
    ("18446744073709551616", true, false),
];

/// A command line of `sub` that succeeds on Tiger without `flag`: the model, the required
/// flags, and bounds that keep every run short (left out when they are the flag under test).
fn base(sub: &str, flag: &str, solver: &str) -> Vec<String> {
    let mut args: Vec<&str> = match sub {
        "info" => vec!["info", "tiger.pomdp"],
        "solve" => vec![
            "solve",
            "tiger.pomdp",
            "--solver",
            solver,
            "-o",
            "out.policy",
        ],
        "simulate" => vec!["simulate", "tiger.pomdp", "--policy", "tiger.policy"],
        "run" => vec!["run", "tiger.pomdp"],
        "watch" => vec![
            "watch",
            "tiger.pomdp",
            "--policy",
            "tiger.policy",
            "--frames",
        ],
        "export" => vec![
            "export",
            "tiger.pomdp",
            "--format",
            "pomdp",
            "-o",
            "out.pomdp",
        ],
        "export-policy" => vec![
            "export-policy",
            "tiger.policy",
            "tiger.pomdp",
            "--format",
            "sarsop",
            "-o",
            "out-sarsop.policy",
        ],
        "fit" => vec!["fit", "paper", "paper.jsonl", "-o", "fitted.toml"],
        other => panic!("`{other}` has numeric flags: give it a base command line here"),
    };
    let bounds: &[(&str, &str)] = match sub {
        "solve" => &[("--max-iterations", "300")],
        "simulate" | "run" => &[("--episodes", "3")],
        "watch" => &[("--horizon", "3")],
        _ => &[],
    };
    for (f, v) in bounds {
        if *f != flag {
            args.extend([*f, *v]);
        }
    }
    args.into_iter().map(String::from).collect()
}

fn run(dir: &Path, args: &[String]) -> common::Run {
    let out = std::process::Command::new(env!("CARGO_BIN_EXE_tandem"))
        .current_dir(dir)
        .args(args)
        .env_remove("RUST_BACKTRACE")
        .output()
        .expect("the binary runs");
    common::Run {
        code: out.status.code().unwrap_or(-1),
        stdout: String::from_utf8_lossy(&out.stdout).into_owned(),
        stderr: String::from_utf8_lossy(&out.stderr).into_owned(),
    }
}

#[test]
fn every_numeric_flag_refuses_extreme_values_as_a_usage_error() {
    let dir = common::scratch_dir("numeric");
    std::fs::write(dir.join("tiger.pomdp"), TIGER).unwrap();
    let solved = run(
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
    assert_eq!(solved.code, 0, "{}", solved.stderr);
    // A few recorded episodes of paper, for `fit`.
    for args in [
        &["solve", "paper", "--solver", "qmdp", "-o", "paper.policy"][..],
        &[
            "simulate",
            "paper",
            "--policy",
            "paper.policy",
            "--human",
            "model",
            "--episodes",
            "3",
            "--traces",
            "paper.jsonl",
        ][..],
    ] {
        let r = run(
            &dir,
            &args.iter().map(|a| a.to_string()).collect::<Vec<_>>(),
        );
        assert_eq!(r.code, 0, "{}", r.stderr);
    }
    // The command line exactly as the binary parses it.
    let cli = tandem_cli::command();
    let mut checked = 0;
    for sub in cli.get_subcommands() {
        let name = sub.get_name();
        let numeric: Vec<&Arg> = sub
            .get_arguments()
            .filter(|a| !a.is_positional() && kind(a) != Kind::Other)
            .collect();
        for arg in numeric {
            let flag = format!("--{}", arg.get_long().expect("a long flag"));
            // The solver a solve flag applies to: the first that accepts an ordinary value
            // (the flag's default, or 1).
            // (A decision's tree needs more than a byte: --decision-memory takes a size.)
            let ordinary = match flag.as_str() {
                "--decision-memory" => "64M".to_string(),
                _ => arg
                    .get_default_values()
                    .first()
                    .map_or("1".to_string(), |v| v.to_string_lossy().into_owned()),
            };
            let solver = if name == "solve" {
                ["qmdp", "belief-mdp", "pbvi", "sarsop", "pomcp", "online"]
                    .into_iter()
                    .find(|s| {
                        let mut args = base(name, &flag, s);
                        args.extend([flag.clone(), ordinary.clone()]);
                        run(&dir, &args).code == 0
                    })
                    .unwrap_or_else(|| panic!("{flag} {ordinary} is refused with every solver"))
            } else {
                ""
            };
            for (value, integer_refuses, real_refuses) in VALUES {
                let refused = match kind(arg) {
                    Kind::Integer => integer_refuses,
                    _ => real_refuses,
                };
                let mut args = base(name, &flag, solver);
                args.extend([flag.clone(), value.to_string()]);
                let r = run(&dir, &args);
                let what = format!("tandem {}: exit {}\n{}", args.join(" "), r.code, r.stderr);
                assert!(
                    !r.stderr.contains("panicked") && !r.stderr.contains("internal error"),
                    "{what}"
                );
                assert!(matches!(r.code, 0 | 2), "{what}");
                if refused {
                    assert_eq!(r.code, 2, "{what}");
                }
                if r.code == 2 {
                    assert!(
                        r.stderr.contains(&flag) || r.stderr.contains(value),
                        "the message names neither the flag nor the value: {what}"
                    );
                    assert!(r.stdout.is_empty(), "{what}");
                }
                checked += 1;
            }
        }
    }
    // info, solve, simulate, run, watch and export have some 30 numeric flags between them.
    assert!(checked >= 25 * VALUES.len(), "only {checked} runs");
}
