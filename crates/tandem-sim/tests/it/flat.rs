//! Flat models, where beliefs are sparse: the update that keeps a belief's support gives
//! the dense update's posterior to the last bit, its support lists every non-zero entry,
//! alpha vectors evaluated over the non-zero entries choose what the plain dot products
//! choose, and an episode simulated with both is the same episode.

use rand::Rng;
use rand_chacha::ChaCha8Rng;
use rand_chacha::rand_core::SeedableRng;
use tandem_pomdp::{
    AlphaVectorPolicy, AlphaVectors, Belief, Momdp, Names, Policy, PomdpBuilder, uniform_index,
    unit_f64,
};
use tandem_sim::{BatchConfig, ModelWorld, run_batch};

/// A flat model of `n` states in blocks of `block` whose observation is the block of the
/// state reached with probability `1 - noise` and the next block with `noise`: beliefs hold
/// a few states after a step when the blocks are small, and spread over the model when one
/// block is the whole model. Every (s, a) has three successors; the start is uniform.
fn blocks(seed: u64, n: usize, block: usize, noise: f64) -> Momdp {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let actions = 3;
    let zs = n / block;
    let mut b = PomdpBuilder::new(
        Names::Count(n),
        Names::Count(actions),
        Names::Count(zs),
        0.95,
    );
    for s in 0..n {
        for a in 0..actions {
            let mut next: Vec<usize> = Vec::new();
            while next.len() < 3 {
                // Mostly nearby, sometimes anywhere.
                let t = if unit_f64(&mut rng) < 0.8 {
                    (s + uniform_index(&mut rng, 8)) % n
                } else {
                    uniform_index(&mut rng, n)
                };
                if !next.contains(&t) {
                    next.push(t);
                }
            }
            let w: Vec<f64> = next
                .iter()
                .map(|_| 1.0 + 3.0 * unit_f64(&mut rng))
                .collect();
            let total: f64 = w.iter().sum();
            for (&t, w) in next.iter().zip(&w) {
                b.transition(s, a, t, w / total);
            }
            b.reward(s, a, 10.0 * unit_f64(&mut rng) - 5.0);
        }
    }
    for t in 0..n {
        for a in 0..actions {
            let z = t / block;
            if noise > 0.0 {
                b.observation(a, t, z, 1.0 - noise);
                b.observation(a, t, (z + 1) % zs, noise);
            } else {
                b.observation(a, t, z, 1.0);
            }
        }
    }
    for s in 0..n {
        b.initial(s, 1.0 / n as f64);
    }
    b.build().unwrap()
}

/// `count` random vectors over the model's states, with random actions.
fn random_vectors(model: &Momdp, seed: u64, count: usize) -> AlphaVectors {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let n = model.num_states();
    AlphaVectors::from_fn(model, |_, push| {
        for _ in 0..count {
            let v: Vec<f64> = (0..n).map(|_| 40.0 * unit_f64(&mut rng) - 20.0).collect();
            push(uniform_index(&mut rng, model.num_actions()), &v);
        }
    })
}

/// The plain rule, computed here: every vector's dot product over every entry, the first
/// action within 1e-9 of the best per-action maximum.
fn dense_action(vectors: &AlphaVectors, belief: &Belief) -> usize {
    let mut per_action = vec![f64::NEG_INFINITY; vectors.num_actions()];
    for (a, v) in vectors.vectors(belief.observed()) {
        let value: f64 = belief.probs().iter().zip(v).map(|(p, q)| p * q).sum();
        per_action[a] = per_action[a].max(value);
    }
    let best = per_action.iter().copied().fold(f64::NEG_INFINITY, f64::max);
    per_action.iter().position(|&v| v >= best - 1e-9).unwrap()
}

#[test]
fn a_revealing_observation_leaves_a_support_of_the_states_it_allows() {
    // Exact observations of blocks of 4: after any step the belief lies within one block.
    let model = blocks(1, 200, 4, 0.0);
    let b0 = model.initial_belief().unwrap();
    assert_eq!(b0.support(), None, "a belief given whole has no support");
    let mut out = Belief::from_raw(0, Vec::new());
    let p = model.update_belief(&b0, 0, 0, 7, &mut out).unwrap();
    let (reference, q) = model.update(&b0, 0, 0, 7).unwrap();
    assert_eq!(p.to_bits(), q.to_bits());
    assert_eq!(out, reference);
    let support = out
        .support()
        .expect("a posterior on 4 of 200 states keeps its support");
    assert!(
        support.iter().all(|&i| (28..32).contains(&i)),
        "{support:?}"
    );
    let nonzero: Vec<u32> = (0..200u32)
        .filter(|&i| out.probs()[i as usize] > 0.0)
        .collect();
    assert_eq!(support, &nonzero[..]);
}

#[test]
fn the_sparse_update_is_the_dense_one_to_the_last_bit() {
    // Along random walks, from beliefs with and without a support, on models whose beliefs
    // stay narrow (blocks of 4, noise 0 and 0.1) and spread (one block: the support is
    // given up past a quarter of the states, and the update scans).
    for (seed, block, noise) in [(2, 4, 0.0), (3, 4, 0.1), (4, 160, 0.0)] {
        let model = blocks(seed, 160, block, noise);
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        let mut state = model.sample_initial(&mut rng);
        let mut belief = model.initial_belief().unwrap();
        let mut spare = Belief::from_raw(0, Vec::new());
        let mut sparse_steps = 0;
        for t in 0..300 {
            let a = uniform_index(&mut rng, model.num_actions());
            let step = model.sample_step(state, a, &mut rng);
            state = step.next;
            let (reference, q) = model.update(&belief, a, 0, step.observation).unwrap();
            let p = model
                .update_belief(&belief, a, 0, step.observation, &mut spare)
                .unwrap();
            assert_eq!(p.to_bits(), q.to_bits(), "seed {seed}, step {t}");
            let bits = |b: &Belief| b.probs().iter().map(|p| p.to_bits()).collect::<Vec<_>>();
            assert_eq!(bits(&spare), bits(&reference), "seed {seed}, step {t}");
            if let Some(support) = spare.support() {
                sparse_steps += 1;
                assert!(support.windows(2).all(|w| w[0] < w[1]), "sorted, distinct");
                assert!(support.len() <= 160 / 4);
                let listed = |i: usize| support.binary_search(&(i as u32)).is_ok();
                assert!(
                    (0..160).all(|i| spare.probs()[i] == 0.0 || listed(i)),
                    "seed {seed}, step {t}: a non-zero entry outside the support"
                );
            }
            std::mem::swap(&mut belief, &mut spare);
        }
        if block == 4 {
            assert_eq!(
                sparse_steps, 300,
                "seed {seed}: every posterior keeps its support"
            );
        } else {
            assert!(
                sparse_steps < 10,
                "seed {seed}: {sparse_steps} narrow posteriors"
            );
        }
    }
}

#[test]
fn vectors_over_the_non_zero_entries_choose_what_the_dot_products_choose() {
    let model = blocks(5, 120, 4, 0.1);
    // Many vectors (summed on the heap) and a few (on the stack).
    for (seed, count) in [(6, 300), (7, 5)] {
        let vectors = random_vectors(&model, seed, count);
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        let mut state = model.sample_initial(&mut rng);
        let mut belief = model.initial_belief().unwrap();
        let mut spare = Belief::from_raw(0, Vec::new());
        for t in 0..200 {
            assert_eq!(
                vectors.action(&belief),
                Some(dense_action(&vectors, &belief)),
                "{count} vectors, step {t}"
            );
            let (k, value) = vectors.best(&belief).unwrap();
            let dot: f64 = belief
                .probs()
                .iter()
                .zip(vectors.vector(0, k).1)
                .map(|(p, q)| p * q)
                .sum();
            assert_eq!(value, dot, "{count} vectors, step {t}");
            assert!(
                (0..count).all(|j| {
                    let v: f64 = belief
                        .probs()
                        .iter()
                        .zip(vectors.vector(0, j).1)
                        .map(|(p, q)| p * q)
                        .sum();
                    v <= value
                }),
                "{count} vectors, step {t}: a better vector than the best"
            );
            let a = uniform_index(&mut rng, model.num_actions());
            let step = model.sample_step(state, a, &mut rng);
            state = step.next;
            model
                .update_belief(&belief, a, 0, step.observation, &mut spare)
                .unwrap();
            std::mem::swap(&mut belief, &mut spare);
        }
    }
}

/// The same policy evaluated by the plain rule on beliefs stripped of their support.
struct Dense(AlphaVectors);

impl Policy for Dense {
    fn action(&self, belief: &Belief, _: &mut dyn Rng) -> usize {
        let plain = Belief::from_raw(belief.observed(), belief.probs().to_vec());
        dense_action(&self.0, &plain)
    }
}

#[test]
fn a_batch_on_a_flat_model_is_the_batch_of_the_plain_rule() {
    let model = blocks(8, 200, 4, 0.05);
    let vectors = random_vectors(&model, 9, 64);
    let config = BatchConfig {
        episodes: 40,
        seed: 10,
        horizon: 60,
    };
    let sparse = run_batch(
        || ModelWorld::new(&model),
        &AlphaVectorPolicy::new(vectors.clone()),
        config,
        &|_| {},
        None,
    )
    .unwrap();
    let plain = run_batch(
        || ModelWorld::new(&model),
        &Dense(vectors),
        config,
        &|_| {},
        None,
    )
    .unwrap();
    assert_eq!(sparse, plain);
}
