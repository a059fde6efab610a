//! Fuzzes the `.pomdp` parser: no input may panic, hang or exhaust memory, and every
//! accepted model is valid and reads back unchanged from what the writer makes of it.
#![no_main]

use libfuzzer_sys::fuzz_target;
use tandem_pomdp::format::{ParseOptions, parse_pomdp_bytes, to_pomdp_string};
use tandem_pomdp::parse_pomdp;

fuzz_target!(|data: &[u8]| {
    // A small limit keeps every execution fast; the limit's own check is what is tested.
    let options = ParseOptions {
        max_bytes: 32 << 20,
    };
    if let Ok(model) = parse_pomdp_bytes(data, &options) {
        let text = to_pomdp_string(&model).expect("parsed names are writable");
        let again = parse_pomdp(&text).expect("a written model parses");
        assert!(again == model, "parse(write(m)) != m");
    }
});
