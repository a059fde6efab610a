//! Fuzzes the `.pomdp` parser: no input may panic, hang or exhaust memory, and every
//! accepted model is valid and reads back unchanged from what the writer makes of it
//! (`tandem_fuzz::pomdp_parser`).
#![no_main]

libfuzzer_sys::fuzz_target!(|data: &[u8]| tandem_fuzz::pomdp_parser(data));
