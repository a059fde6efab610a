//! What each fuzz target checks, as plain functions: the libFuzzer targets in
//! `fuzz_targets/` call them, and the workspace's test suite replays every seed and corpus
//! file through them (`tests/tests/it/fuzz_seeds.rs` includes this file), so that `cargo
//! test` runs the fuzzers' code paths on what they found.

use std::sync::{Arc, LazyLock};

use rand_chacha::ChaCha8Rng;
use rand_chacha::rand_core::SeedableRng;
use tandem_humans::fit::log_likelihoods;
use tandem_humans::record::parse_episodes_bytes;
use tandem_model::{Domain, DomainModel, HumanModelParams, Scenario, TypeKind};
use tandem_pomdp::format::pomdpx::{
    PomdpxWriteError, SarsopLoad, parse_pomdpx, parse_pomdpx_bytes, to_pomdpx_string,
};
use tandem_pomdp::format::sarsop_policy::to_sarsop_policy_string;
use tandem_pomdp::format::sarsop_policy::{read_sarsop_policy, read_sarsop_policy_bytes};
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

/// The `.pomdpx` reader: no input may panic, hang or exhaust memory; every accepted model
/// is written again (unless its names cannot be values, like `*`), and the written file
/// reads back: a plain POMDP bit for bit, a mixed one with every state under its name and
/// its rows within the writer's two ulps.
pub fn pomdpx_parser(data: &[u8]) {
    let options = ParseOptions {
        max_bytes: 32 << 20,
    };
    let Ok(model) = parse_pomdpx_bytes(data, &options) else {
        return;
    };
    let _ = SarsopLoad::of(&model);
    let text = match to_pomdpx_string(&model) {
        Ok(text) => text,
        Err(PomdpxWriteError::BadName { .. } | PomdpxWriteError::DuplicateName { .. }) => return,
        Err(e) => panic!("writing a parsed model failed: {e}"),
    };
    let again = parse_pomdpx(&text).expect("a written model parses");
    if model.is_flat() {
        assert!(again == model, "parse(write(m)) != m");
        return;
    }
    assert_eq!(again.num_observed(), model.num_observed());
    assert_eq!(again.num_actions(), model.num_actions());
    assert_eq!(again.num_observations(), model.num_observations());
    let map: Vec<usize> = match model.states().as_list() {
        Some(_) => (0..model.num_states())
            .map(|s| {
                again
                    .states()
                    .find(&model.states().name(s))
                    .expect("a state by name")
            })
            .collect(),
        None => return,
    };
    for s in 0..model.num_states() {
        for a in 0..model.num_actions() {
            let (next, probs) = model.successors(s, a);
            let (bn, bp) = again.successors(map[s], a);
            assert_eq!(next.len(), bn.len());
            let mut expected: Vec<(u32, f64)> = next
                .iter()
                .zip(probs)
                .map(|(&n, &p)| (map[n as usize] as u32, p))
                .collect();
            expected.sort_by_key(|e| e.0);
            for ((&n, &p), &(en, ep)) in bn.iter().zip(bp).zip(&expected) {
                assert_eq!(n, en);
                assert!((p - ep).abs() <= 2.0 * f64::EPSILON * ep.max(f64::MIN_POSITIVE));
            }
            assert_eq!(again.reward(map[s], a), model.reward(s, a));
        }
    }
}

/// A mixed model to read policies against: the domain's 1×3 corridor (four observed parts,
/// two of them with two hidden values).
pub static CORRIDOR: LazyLock<Momdp> = LazyLock::new(|| {
    let mut s = Scenario::embedded("paper").expect("paper");
    s.width = 3;
    s.height = 1;
    s.box_cell = tandem_model::Cell::new(1, 0);
    s.objects = vec![tandem_model::Cell::new(0, 0)];
    s.robot_start = tandem_model::Cell::new(2, 0);
    s.human_start = tandem_model::Cell::new(1, 0);
    DomainModel::new(s)
        .expect("the corridor builds")
        .named_momdp()
});

/// SARSOP's `.policy` readers (the XML and the plane format), against Tiger and a mixed
/// model: no input may panic or allocate without bound; every accepted policy acts at every
/// belief it covers, and written again it reads back to the same vectors.
pub fn policy_reader(data: &[u8]) {
    let options = ParseOptions {
        max_bytes: 32 << 20,
    };
    for model in [&**TIGER, &*CORRIDOR] {
        let Ok(vectors) = read_sarsop_policy_bytes(data, model, &options) else {
            continue;
        };
        for x in 0..model.num_observed() {
            let n = model.hidden_len(x);
            let b = Belief::new(model, x, vec![1.0 / n as f64; n]).expect("a belief");
            let a = vectors.action(&b).expect("a policy acts everywhere");
            assert!(a < model.num_actions());
            assert!(vectors.value(&b).expect("a value").is_finite());
        }
        let text = to_sarsop_policy_string(&vectors, model, "fuzz").expect("vectors fit");
        let back = read_sarsop_policy(&text, model).expect("a written policy reads");
        assert!(back == vectors, "read(write(v)) != v");
    }
}

static PAPER: LazyLock<Domain> =
    LazyLock::new(|| Domain::new(Scenario::embedded("paper").expect("paper")).expect("paper"));

/// The traces reader (`tandem fit`'s input): no input may panic it; every accepted episode
/// has steps, and the fitter's likelihood of it under each kind is a number no greater
/// than 0 (`-inf` only where the kind gives a recorded move probability 0).
pub fn traces_reader(data: &[u8]) {
    let Ok(episodes) = parse_episodes_bytes(data, &PAPER) else {
        return;
    };
    assert!(episodes.iter().all(|e| !e.steps.is_empty()));
    for kind in [
        TypeKind::Random,
        TypeKind::ClosestFirst { noise: 0.05 },
        TypeKind::Boltzmann(HumanModelParams::PAPER),
    ] {
        for ll in log_likelihoods(&PAPER, &episodes, &kind) {
            assert!(!ll.is_nan() && ll <= 1e-9, "{ll}");
        }
    }
}
