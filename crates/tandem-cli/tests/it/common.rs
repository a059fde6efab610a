//! What the binary's test files share: running `tandem`, scratch directories, Tiger.

#![allow(dead_code)] // each test file uses its own part

use std::path::{Path, PathBuf};
use std::process::Command;
use std::sync::atomic::{AtomicUsize, Ordering};

pub use tandem_testkit::TIGER;

/// What a run of the binary gave.
pub struct Run {
    pub code: i32,
    pub stdout: String,
    pub stderr: String,
}

/// Runs `tandem args` to its end (without `RUST_BACKTRACE`, as a user would).
pub fn tandem(args: &[&str]) -> Run {
    run(Command::new(env!("CARGO_BIN_EXE_tandem")).args(args))
}

/// Runs `tandem args` in the directory `dir`, as [`tandem`] does.
pub fn tandem_in(dir: &Path, args: &[&str]) -> Run {
    run(Command::new(env!("CARGO_BIN_EXE_tandem"))
        .args(args)
        .current_dir(dir))
}

fn run(command: &mut Command) -> Run {
    let out = command
        .env_remove("RUST_BACKTRACE")
        .output()
        .expect("the binary runs");
    Run {
        code: out.status.code().unwrap_or(-1),
        stdout: String::from_utf8(out.stdout).unwrap(),
        stderr: String::from_utf8(out.stderr).unwrap(),
    }
}

/// A fresh, empty directory named after `tag`, this process and a counter.
pub fn scratch_dir(tag: &str) -> PathBuf {
    static N: AtomicUsize = AtomicUsize::new(0);
    let dir = Path::new(env!("CARGO_TARGET_TMPDIR")).join(format!(
        "{tag}-{}-{}",
        std::process::id(),
        N.fetch_add(1, Ordering::Relaxed)
    ));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}
