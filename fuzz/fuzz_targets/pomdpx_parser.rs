//! Fuzzes the `.pomdpx` reader: no input may panic, hang or exhaust memory, and every
//! accepted model is written again and reads back (`tandem_fuzz::pomdpx_parser`).
#![no_main]

libfuzzer_sys::fuzz_target!(|data: &[u8]| tandem_fuzz::pomdpx_parser(data));
