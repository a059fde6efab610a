//! Fuzzes the policy-file decoder. The first byte picks the mode: raw bytes (the header's
//! checks), or the rest wrapped in a valid header so that the bincode payload and the
//! model-fit checks are reached. No input may panic or allocate without bound, and every
//! accepted policy acts on the model it was checked against.
#![no_main]

use std::sync::{Arc, LazyLock};

use libfuzzer_sys::fuzz_target;
use rand_chacha::ChaCha8Rng;
use rand_chacha::rand_core::SeedableRng;
use tandem_pomdp::{Belief, Momdp, Policy, parse_pomdp};
use tandem_solvers::policy_file::{FORMAT_VERSION, MAGIC, checksum, decode};

static TIGER: LazyLock<Arc<Momdp>> = LazyLock::new(|| {
    Arc::new(
        parse_pomdp(
            "discount: 0.95 values: reward states: left right actions: listen open-left open-right
             observations: hear-left hear-right
             T: listen identity T: open-left uniform T: open-right uniform
             O: listen 0.85 0.15 0.15 0.85 O: open-left uniform O: open-right uniform
             R: listen : * : * : * -1
             R: open-left : left : * : * -100 R: open-left : right : * : * 10
             R: open-right : left : * : * 10 R: open-right : right : * : * -100",
        )
        .expect("Tiger parses"),
    )
});

/// A valid header (as `policy_file::encode` writes it) around `payload`.
fn wrap(payload: &[u8]) -> Vec<u8> {
    let mut out = Vec::with_capacity(45 + payload.len());
    out.extend_from_slice(MAGIC);
    out.extend_from_slice(&FORMAT_VERSION.to_le_bytes());
    out.extend_from_slice(&(!FORMAT_VERSION).to_le_bytes());
    out.extend_from_slice(&(payload.len() as u64).to_le_bytes());
    out.extend_from_slice(&checksum(payload).to_le_bytes());
    let header = checksum(&out);
    out.extend_from_slice(&header.to_le_bytes());
    out.extend_from_slice(payload);
    out
}

fuzz_target!(|data: &[u8]| {
    let Some((&mode, rest)) = data.split_first() else {
        return;
    };
    let bytes = if mode & 1 == 0 { rest.to_vec() } else { wrap(rest) };
    if let Ok(file) = decode(&bytes, &TIGER)
        && let Ok(policy) = file.into_policy(&TIGER)
    {
        let b = Belief::new(&TIGER, 0, vec![0.5, 0.5]).expect("a belief");
        let mut rng = ChaCha8Rng::seed_from_u64(0);
        let a = policy.action(&b, &mut rng);
        assert!(a < TIGER.num_actions());
    }
});
