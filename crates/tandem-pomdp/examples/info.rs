//! Reads a `.pomdp` file and prints its sizes, or the parse error with its line and column.
//!
//! `cargo run --release -p tandem-pomdp --example info -- FILE.pomdp`

use std::process::ExitCode;

use tandem_pomdp::format::{ParseOptions, parse_pomdp_bytes};

fn main() -> ExitCode {
    let Some(path) = std::env::args().nth(1) else {
        eprintln!("usage: info FILE.pomdp");
        return ExitCode::from(2);
    };
    let bytes = match std::fs::read(&path) {
        Ok(b) => b,
        Err(e) => {
            eprintln!("error: cannot read {path}: {e}");
            return ExitCode::FAILURE;
        }
    };
    match parse_pomdp_bytes(&bytes, &ParseOptions::default()) {
        Ok(m) => {
            let (lo, hi) = m.reward_range();
            println!("{path}: {m}");
            println!("rewards in [{lo}, {hi}], {} bytes in memory", m.bytes());
            ExitCode::SUCCESS
        }
        Err(e) => {
            eprintln!("error: {path}: {e}");
            ExitCode::FAILURE
        }
    }
}
