//! Parse throughput of the `.pomdp` reader: Hallway.pomdp (from `../shared/pomdp/`, skipped
//! when absent) and a generated sparse model of more than 50 MB.
//!
//! Run with `cargo bench -p tandem-pomdp --bench parse`. Target: at least 50 MB/s.

use std::path::PathBuf;

use criterion::{Criterion, Throughput, criterion_group, criterion_main};
use tandem_pomdp::{Names, PomdpBuilder, parse_pomdp, to_pomdp_string};

/// A random sparse model (three successors per row, two observations), written out.
fn generated_file(states: usize, actions: usize) -> String {
    let mut seed = 0x9e37_79b9_7f4a_7c15u64;
    let mut next = move || {
        seed ^= seed << 13;
        seed ^= seed >> 7;
        seed ^= seed << 17;
        seed
    };
    let names = |n: usize, p: &str| Names::List((0..n).map(|i| format!("{p}{i}")).collect());
    let mut b = PomdpBuilder::new(names(states, "s"), names(actions, "a"), names(2, "z"), 0.95);
    for s in 0..states {
        for a in 0..actions {
            let w = [1 + next() % 7, 1 + next() % 7, 1 + next() % 7];
            let total = (w[0] + w[1] + w[2]) as f64;
            // Three distinct successors: offsets 0, 1..=97 and 100..=196.
            let offsets = [0, 1 + next() as usize % 97, 100 + next() as usize % 97];
            for (&off, &wk) in offsets.iter().zip(&w) {
                b.transition(s, a, (s + off) % states, wk as f64 / total);
            }
            let p = (next() % 1000) as f64 / 1000.0;
            b.observation(a, s, 0, p).observation(a, s, 1, 1.0 - p);
            b.reward(s, a, (next() % 2001) as f64 / 100.0 - 10.0);
        }
        b.initial(s, 1.0 / states as f64);
    }
    to_pomdp_string(&b.build().unwrap()).unwrap()
}

fn bench(c: &mut Criterion) {
    let mut group = c.benchmark_group("parse");
    group.sample_size(10);
    let hallway =
        PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../../shared/pomdp/Hallway.pomdp");
    match std::fs::read_to_string(&hallway) {
        Ok(text) => {
            group.throughput(Throughput::Bytes(text.len() as u64));
            group.bench_function("Hallway.pomdp", |b| b.iter(|| parse_pomdp(&text).unwrap()));
        }
        Err(_) => eprintln!("SKIPPED Hallway.pomdp: ../shared/pomdp is not beside this clone"),
    }
    let big = generated_file(200_000, 4);
    assert!(big.len() > 50_000_000, "generated only {} bytes", big.len());
    group.throughput(Throughput::Bytes(big.len() as u64));
    group.bench_function("generated-50MB", |b| b.iter(|| parse_pomdp(&big).unwrap()));
    group.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
