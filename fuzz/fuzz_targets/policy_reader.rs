//! Fuzzes SARSOP's `.policy` readers (XML and the plane format) against Tiger and a mixed
//! model: no input may panic, every accepted policy acts, and it reads back as written
//! (`tandem_fuzz::policy_reader`).
#![no_main]

libfuzzer_sys::fuzz_target!(|data: &[u8]| tandem_fuzz::policy_reader(data));
