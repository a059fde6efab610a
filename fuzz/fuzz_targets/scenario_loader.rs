//! Fuzzes the scenario loader: no TOML may panic it, every accepted scenario validates, and
//! small accepted ones build into a model whose rows sum to 1 (`tandem_fuzz::scenario_loader`).
#![no_main]

libfuzzer_sys::fuzz_target!(|data: &[u8]| tandem_fuzz::scenario_loader(data));
