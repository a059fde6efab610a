//! What each fuzz target checks, as plain functions: the libFuzzer targets in
//! `fuzz_targets/` call them, and the workspace's test suite replays every seed and corpus
//! file through them (`tests/tests/it/fuzz_seeds.rs` includes this file), so that `cargo
//! test` runs the fuzzers' code paths on what they found.

use std::sync::{Arc, LazyLock};

use rand_chacha::ChaCha8Rng;
use rand_chacha::rand_core::SeedableRng;
use tandem_model::{DomainModel, Scenario};
use tandem_pomdp::format::{ParseOptions, parse_pomdp_bytes, to_pomdp_string};
use tandem_pomdp::{Belief, Momdp, Policy, parse_pomdp};
use tandem_solvers::policy_file::{FORMAT_VERSION, MAGIC, checksum, decode};

/// The `.pomdp` parser: no input may panic, hang or exhaust memory, and every accepted
/// model is valid and reads back unchanged from what the writer makes of it.
pub fn pomdp_parser(data: &[u8]) {
    // A small limit keeps every execution fast; the limit's own check is what is tested.
    let options = ParseOptions {
        max_bytes: 32 << 20,
    };
    if let Ok(model) = parse_pomdp_bytes(data, &options) {
        let text = to_pomdp_string(&model).expect("parsed names are writable");
        let again = parse_pomdp(&text).expect("a written model parses");
        assert!(again == model, "parse(write(m)) != m");
    }
}

/// The scenario loader: no TOML may panic it, every accepted scenario validates, and small
/// accepted ones build into a model whose rows sum to 1.
pub fn scenario_loader(data: &[u8]) {
    let Ok(text) = std::str::from_utf8(data) else {
        return;
    };
    if let Ok(scenario) = Scenario::from_toml(text) {
        scenario.validate().expect("an accepted scenario is valid");
        let cells = scenario.width as usize * scenario.height as usize;
        if cells <= 12 && scenario.objects.len() <= 2 {
            let domain = DomainModel::new(scenario).expect("a valid scenario builds");
            let m = domain.momdp();
            for s in 0..m.num_states() {
                for a in 0..m.num_actions() {
                    let total: f64 = m.successors(s, a).1.iter().sum();
                    assert!((total - 1.0).abs() < 1e-9);
                }
            }
        }
    }
}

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

/// The policy-file decoder. The first byte picks the mode: raw bytes (the header's checks),
/// or the rest wrapped in a valid header so that the bincode payload and the model-fit
/// checks are reached. No input may panic or allocate without bound, and every accepted
/// policy acts on the model it was checked against.
pub fn policy_decoder(data: &[u8]) {
    let Some((&mode, rest)) = data.split_first() else {
        return;
    };
    let bytes = if mode & 1 == 0 {
        rest.to_vec()
    } else {
        wrap(rest)
    };
    if let Ok(file) = decode(&bytes, &TIGER)
        && let Ok(policy) = file.into_policy(&TIGER)
    {
        let b = Belief::new(&TIGER, 0, vec![0.5, 0.5]).expect("a belief");
        let mut rng = ChaCha8Rng::seed_from_u64(0);
        let a = policy.action(&b, &mut rng);
        assert!(a < TIGER.num_actions());
    }
}
