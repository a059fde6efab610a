//! Building the explicit MOMDP of `grid-3` ... `grid-10` (enumeration included).
//!
//! Run with `cargo bench -p tandem-model --bench build`. Target: `grid-10` in at most 3 s on
//! one core with at most 16 bytes per stored transition (the sizes are printed once).

use criterion::{Criterion, criterion_group, criterion_main};
use tandem_model::{DomainModel, Scenario};

fn bench(c: &mut Criterion) {
    let mut group = c.benchmark_group("build-momdp");
    group.sample_size(10);
    for n in 3..=10u16 {
        let dm = DomainModel::new(Scenario::grid(n)).unwrap();
        let st = dm.stats(&dm.momdp());
        eprintln!(
            "grid-{n}: |X| = {}, |S| = {}, transitions = {}, {:.2} bytes per transition",
            st.observed_states, st.states, st.transitions, st.bytes_per_transition
        );
        group.bench_function(format!("grid-{n}"), |b| {
            b.iter(|| {
                let dm = DomainModel::new(Scenario::grid(n)).unwrap();
                dm.momdp()
            })
        });
    }
    group.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
