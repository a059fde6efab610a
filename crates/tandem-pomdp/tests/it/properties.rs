//! Properties: random valid models round-trip through the writer; random bytes and random
//! token soups never panic the parser; beliefs stay normalised; models given entry by entry
//! are built exactly, or refused with the error of their one defect.

use proptest::prelude::*;
use rand_chacha::ChaCha8Rng;
use rand_chacha::rand_core::SeedableRng;
use tandem_pomdp::format::{ParseOptions, parse_pomdp_bytes};
use tandem_pomdp::{
    ModelError, Momdp, Names, Place, PomdpBuilder, parse_pomdp, sample_weighted, to_pomdp_string,
};

/// A random distribution over `n` values with some zeros.
fn distribution(n: usize) -> impl Strategy<Value = Vec<f64>> {
    prop::collection::vec(prop_oneof![Just(0.0), 0.01f64..1.0], n).prop_map(|mut w| {
        if w.iter().all(|&x| x == 0.0) {
            w[0] = 1.0;
        }
        let total: f64 = w.iter().sum();
        w.iter().map(|x| x / total).collect()
    })
}

fn set(n: usize, named: bool, prefix: &str) -> Names {
    if named {
        Names::List((0..n).map(|i| format!("{prefix}{i}")).collect())
    } else {
        Names::Count(n)
    }
}

prop_compose! {
    fn model()(n_s in 1usize..6, n_a in 1usize..4, n_z in 1usize..4, named in any::<bool>())
        (trans in prop::collection::vec(distribution(n_s), n_s * n_a),
         obs in prop::collection::vec(distribution(n_z), n_s * n_a),
         rewards in prop::collection::vec(-1000.0f64..1000.0, n_s * n_a),
         init in distribution(n_s),
         discount in 0.0f64..1.0,
         n_s in Just(n_s), n_a in Just(n_a), n_z in Just(n_z), named in Just(named))
        -> Momdp
    {
        let mut b = PomdpBuilder::new(
            set(n_s, named, "s"), set(n_a, named, "a"), set(n_z, named, "z"), discount);
        for s in 0..n_s {
            for a in 0..n_a {
                for (n, &p) in trans[s * n_a + a].iter().enumerate() {
                    b.transition(s, a, n, p);
                }
                for (z, &p) in obs[s * n_a + a].iter().enumerate() {
                    b.observation(a, s, z, p);
                }
                b.reward(s, a, rewards[s * n_a + a]);
            }
            b.initial(s, init[s]);
        }
        b.build().unwrap()
    }
}

const VOCABULARY: &[&str] = &[
    "discount",
    "values",
    "states",
    "actions",
    "observations",
    "start",
    "include",
    "exclude",
    "T",
    "O",
    "R",
    "uniform",
    "identity",
    "reset",
    "reward",
    "cost",
    ":",
    "*",
    "-",
    "+",
    "0",
    "1",
    "2",
    "0.5",
    "1.",
    "1e-3",
    "1e999",
    "99999999999999999999999",
    "a",
    "s0",
    "z1",
    "#x\n",
    "\n",
    "@",
    "é",
];

proptest! {
    // A fixed seed: the same cases on every run and machine, so that CI never flakes; a
    // failure is reproducible from the test alone.
    #![proptest_config(ProptestConfig {
        cases: 256,
        rng_seed: proptest::test_runner::RngSeed::Fixed(2009),
        failure_persistence: None,
        ..ProptestConfig::default()
    })]
    #[test]
    fn random_valid_models_round_trip(m in model()) {
        let text = to_pomdp_string(&m).unwrap();
        let again = parse_pomdp(&text).unwrap();
        prop_assert!(again == m);
    }

    #[test]
    fn random_bytes_never_panic_the_parser(bytes in prop::collection::vec(any::<u8>(), 0..400)) {
        let _ = parse_pomdp_bytes(&bytes, &ParseOptions::default());
    }

    #[test]
    fn token_soups_never_panic_the_parser(
        prefix in any::<bool>(),
        tokens in prop::collection::vec(prop::sample::select(VOCABULARY), 0..80),
    ) {
        let mut src = String::new();
        if prefix {
            src.push_str("discount: 0.9 values: reward states: 2 actions: 2 observations: 2\n");
        }
        src.push_str(&tokens.join(" "));
        let options = ParseOptions { max_bytes: 1 << 24 };
        let _ = tandem_pomdp::format::parse_pomdp_with(&src, &options);
    }

    #[test]
    fn beliefs_stay_normalised_along_sampled_runs(m in model(), seed in any::<u64>()) {
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        let mut s = m.sample_initial(&mut rng);
        let mut belief = m.initial_belief().unwrap();
        for _ in 0..20 {
            let a = tandem_pomdp::uniform_index(&mut rng, m.num_actions());
            let step = m.sample_step(s, a, &mut rng);
            let (next, p) = m
                .update(&belief, a, m.observed_of(step.next), step.observation)
                .expect("a sampled outcome has positive probability");
            prop_assert!(p > 0.0 && p <= 1.0 + 1e-12);
            let total: f64 = next.probs().iter().sum();
            prop_assert!((total - 1.0).abs() < 1e-9);
            prop_assert!(next.probs().iter().all(|&q| q >= 0.0));
            belief = next;
            s = step.next;
        }
    }

    #[test]
    fn weighted_sampling_only_returns_positive_weights(
        w in prop::collection::vec(prop_oneof![Just(0.0), 0.0f64..5.0], 1..10),
        seed in any::<u64>(),
    ) {
        let total: f64 = w.iter().sum();
        prop_assume!(total > 0.0);
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        for _ in 0..20 {
            let i = sample_weighted(&mut rng, &w, total);
            prop_assert!(w[i] > 0.0);
        }
    }
}

/// One thing wrong with a model given entry by entry, or nothing.
#[derive(Clone, Debug)]
enum Defect {
    /// The discount (1.5, -0.1, NaN or infinity).
    Discount(f64),
    /// T(s, a, n) replaced by p (negative, above 1, NaN or infinite).
    Probability(usize, usize, usize, f64),
    /// The row T(s, a, ·) scaled by 0.9.
    RowSum(usize, usize),
    /// R(s, a) replaced by r (NaN or infinite).
    Reward(usize, usize, f64),
    /// An entry T(s, a, n_s), past the last state.
    OutOfRange(usize, usize),
}

fn defect(n_s: usize) -> impl Strategy<Value = Defect> {
    let bad_p = prop_oneof![Just(-0.5), Just(1.5), Just(f64::NAN), Just(f64::INFINITY)];
    let bad_r = prop_oneof![Just(f64::NAN), Just(f64::INFINITY), Just(f64::NEG_INFINITY)];
    prop_oneof![
        prop_oneof![Just(1.5), Just(-0.1), Just(f64::NAN), Just(f64::INFINITY)]
            .prop_map(Defect::Discount),
        (0..n_s, 0..2usize, 0..n_s, bad_p).prop_map(|(s, a, n, p)| Defect::Probability(s, a, n, p)),
        (0..n_s, 0..2usize).prop_map(|(s, a)| Defect::RowSum(s, a)),
        (0..n_s, 0..2usize, bad_r).prop_map(|(s, a, r)| Defect::Reward(s, a, r)),
        (0..n_s, 0..2usize).prop_map(|(s, a)| Defect::OutOfRange(s, a)),
    ]
}

prop_compose! {
    /// A valid flat model with two actions given entry by entry, and half the time one
    /// defect: (states, rows of T by s * 2 + a, rewards by s * 2 + a, discount, defect).
    fn entries()(n_s in 1usize..4)
        (rows in prop::collection::vec(distribution(n_s), n_s * 2),
         rewards in prop::collection::vec(-10.0f64..10.0, n_s * 2),
         discount in 0.0f64..=1.0,
         defect in prop::option::of(defect(n_s)),
         n_s in Just(n_s))
        -> (usize, Vec<Vec<f64>>, Vec<f64>, f64, Option<Defect>)
    {
        (n_s, rows, rewards, discount, defect)
    }
}

proptest! {
    #![proptest_config(ProptestConfig {
        cases: 512,
        rng_seed: proptest::test_runner::RngSeed::Fixed(2009),
        failure_persistence: None,
        ..ProptestConfig::default()
    })]

    /// Models given entry by entry: a valid one (half the cases) is built with exactly its
    /// entries; one with a defect is refused with the error that names that defect's place.
    #[test]
    fn entries_give_exactly_their_model_or_the_error_of_their_defect(
        (n_s, mut rows, mut rewards, mut discount, defect) in entries(),
    ) {
        let mut extra = None;
        match defect {
            Some(Defect::Discount(d)) => discount = d,
            Some(Defect::Probability(s, a, n, p)) => rows[s * 2 + a][n] = p,
            Some(Defect::RowSum(s, a)) => {
                for p in &mut rows[s * 2 + a] {
                    *p *= 0.9;
                }
            }
            Some(Defect::Reward(s, a, r)) => rewards[s * 2 + a] = r,
            Some(Defect::OutOfRange(s, a)) => extra = Some((s, a)),
            None => {}
        }
        let mut b = PomdpBuilder::new(Names::Count(n_s), Names::Count(2), Names::Count(1), discount);
        for s in 0..n_s {
            for a in 0..2 {
                for (n, &p) in rows[s * 2 + a].iter().enumerate() {
                    b.transition(s, a, n, p);
                }
                b.reward(s, a, rewards[s * 2 + a]);
            }
        }
        if let Some((s, a)) = extra {
            b.transition(s, a, n_s, 0.5);
        }
        b.initial(0, 1.0);
        let built = b.build();
        let transition = |s: usize, a: usize, next: Option<usize>| Place::Transition {
            state: s.to_string(),
            action: a.to_string(),
            next: next.map(|n| n.to_string()),
        };
        match (defect, built) {
            (None, Ok(m)) => {
                prop_assert_eq!(m.discount(), discount);
                for s in 0..n_s {
                    for a in 0..2 {
                        let (next, probs) = m.successors(s, a);
                        let given: Vec<(u32, f64)> = rows[s * 2 + a]
                            .iter()
                            .enumerate()
                            .filter(|e| *e.1 > 0.0)
                            .map(|(n, &p)| (n as u32, p))
                            .collect();
                        let built: Vec<(u32, f64)> =
                            next.iter().copied().zip(probs.iter().copied()).collect();
                        prop_assert_eq!(built, given);
                        prop_assert_eq!(m.reward(s, a), rewards[s * 2 + a]);
                    }
                }
            }
            (Some(Defect::Discount(d)), Err(ModelError::Discount { value })) => {
                prop_assert!(value.to_bits() == d.to_bits());
            }
            (Some(Defect::Probability(s, a, n, p)), Err(ModelError::Probability { place, value })) => {
                prop_assert_eq!(place, transition(s, a, Some(n)));
                prop_assert!(value.to_bits() == p.to_bits());
            }
            (Some(Defect::RowSum(s, a)), Err(ModelError::RowSum { place, sum })) => {
                prop_assert_eq!(place, transition(s, a, None));
                prop_assert!((sum - 0.9).abs() < 1e-9, "{}", sum);
            }
            (Some(Defect::Reward(s, a, r)), Err(ModelError::NotFinite { place, value })) => {
                prop_assert_eq!(
                    place,
                    Place::Reward { state: s.to_string(), action: a.to_string() }
                );
                prop_assert!(value.to_bits() == r.to_bits());
            }
            (Some(Defect::OutOfRange(..)), Err(ModelError::Shape { what })) => {
                prop_assert!(what.contains("out of range"), "{}", what);
            }
            (defect, built) => {
                prop_assert!(false, "{:?} gave {:?}", defect, built.map(|_| "a model"));
            }
        }
    }
}
