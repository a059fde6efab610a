//! Every standard benchmark of `../shared/pomdp/` parses, validates, has the published
//! sizes, and round-trips through the writer bit for bit.

use tandem_pomdp::{parse_pomdp, to_pomdp_string};
use tandem_testkit::{REFERENCES, shared_pomdp};

#[test]
fn every_shared_file_parses_with_its_published_sizes_and_round_trips() {
    for r in REFERENCES {
        let Some(path) = shared_pomdp(r.file) else {
            return;
        };
        let text = std::fs::read_to_string(&path).unwrap();
        let model = parse_pomdp(&text).unwrap_or_else(|e| panic!("{}: {e}", r.file));
        assert_eq!(
            (
                model.num_states(),
                model.num_actions(),
                model.num_observations()
            ),
            r.sizes,
            "{}",
            r.file
        );
        assert_eq!(model.discount(), r.discount, "{}", r.file);
        let written = to_pomdp_string(&model).unwrap();
        let again = parse_pomdp(&written).unwrap_or_else(|e| panic!("{} rewritten: {e}", r.file));
        assert!(again == model, "{}: parse(write(m)) differs from m", r.file);
    }
}

/// The one place a missing shared directory shows by name: without `CI` the harness prints
/// the `SKIPPED` line beside this test's `ok`; under CI this test fails.
#[test]
fn the_shared_benchmark_files_are_there_or_their_skip_is_announced() {
    let Some(dir) = tandem_testkit::shared_pomdp_dir() else {
        return;
    };
    for r in REFERENCES {
        assert!(
            dir.join(r.file).is_file(),
            "{} is missing from {}",
            r.file,
            dir.display()
        );
    }
}
