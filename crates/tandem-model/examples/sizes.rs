//! Prints the model sizes and build times of the embedded `grid-N` scenarios.
//!
//! `cargo run --release -p tandem-model --example sizes -- 3 10`

use std::time::Instant;

use tandem_model::{DomainModel, Scenario};

fn main() {
    let args: Vec<u16> = std::env::args()
        .skip(1)
        .filter_map(|a| a.parse().ok())
        .collect();
    let (lo, hi) = (*args.first().unwrap_or(&3), *args.get(1).unwrap_or(&8));
    println!("grid    |X|       |S|   transitions  B/trans  enumerate  build   mmdp");
    for n in lo..=hi {
        let t = Instant::now();
        let dm = DomainModel::new(Scenario::grid(n)).expect("embedded scenarios are valid");
        let t_enum = t.elapsed();
        let t = Instant::now();
        let m = dm.momdp();
        let t_build = t.elapsed();
        let mmdp = dm.mmdp();
        let st = dm.stats(&m);
        println!(
            "grid-{n:<2} {:>7} {:>9} {:>13} {:>8.2} {:>9.2?} {:>7.2?} {:>6}",
            st.observed_states,
            st.states,
            st.transitions,
            st.bytes_per_transition,
            t_enum,
            t_build,
            mmdp.num_states()
        );
    }
}
