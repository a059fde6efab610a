//! Fuzzes the policy-file decoder: raw bytes, or a payload wrapped in a valid header; no
//! input may panic or allocate without bound, and every accepted policy acts on the model it
//! was checked against (`tandem_fuzz::policy_decoder`).
#![no_main]

libfuzzer_sys::fuzz_target!(|data: &[u8]| tandem_fuzz::policy_decoder(data));
