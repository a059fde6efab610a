//! Fuzzes the scenario loader: no TOML may panic it, every accepted scenario validates, and
//! small accepted ones build into a model whose rows sum to 1.
#![no_main]

use libfuzzer_sys::fuzz_target;
use tandem_model::{DomainModel, Scenario};

fuzz_target!(|data: &[u8]| {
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
});
