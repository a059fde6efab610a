//! Fuzzes the traces reader of `tandem fit`: no input may panic it, and the fitter's
//! likelihood of every accepted episode is a number (`tandem_fuzz::traces_reader`).
#![no_main]

libfuzzer_sys::fuzz_target!(|data: &[u8]| tandem_fuzz::traces_reader(data));
