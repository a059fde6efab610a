//! The packed observed part at its limits: 16 objects and the largest cell indices, and
//! the bit operations that read loads and masks against their plain definitions.

use proptest::prelude::*;
use tandem_model::{MAX_OBJECTS, MAX_SIDE, Observed, Status};

fn status(i: u8) -> Status {
    [Status::Floor, Status::Robot, Status::Human, Status::Boxed][i as usize % 4]
}

#[test]
fn sixteen_objects_and_the_last_cell_fit_in_64_bits() {
    let last = MAX_SIDE * MAX_SIDE - 1;
    let statuses: Vec<Status> = (0..16).map(|i| status(i as u8)).collect();
    let x = Observed::new(last, last - 1, &statuses);
    assert_eq!((x.robot(), x.human()), (last, last - 1));
    for (i, &s) in statuses.iter().enumerate() {
        assert_eq!(x.status(i), s, "object {i}");
    }
    // Object 15's status is the word's top two bits.
    assert_eq!(x.key() >> 62, Status::Boxed as u64);
    let y = x.with_status(15, Status::Floor).with_robot(0).with_human(1);
    assert_eq!(
        (y.robot(), y.human(), y.status(15), y.status(14)),
        (0, 1, Status::Floor, Status::Human)
    );
    // Statuses past the sixteenth are not kept.
    let more: Vec<Status> = (0..20).map(|_| Status::Boxed).collect();
    assert!(Observed::new(0, 1, &more).all_boxed(MAX_OBJECTS));
}

proptest! {
    #![proptest_config(ProptestConfig {
        cases: 512,
        rng_seed: proptest::test_runner::RngSeed::Fixed(2009),
        failure_persistence: None,
        ..ProptestConfig::default()
    })]

    /// Loads, masks and completion read by bit operations equal their definitions by a
    /// loop over the first k objects.
    #[test]
    fn bit_reads_match_the_plain_definitions(
        codes in prop::collection::vec(0u8..4, 16),
        k in 0usize..=16,
    ) {
        let statuses: Vec<Status> = codes.iter().map(|&c| status(c)).collect();
        let x = Observed::new(3, 7, &statuses);
        let first = |s: Status| (0..k).find(|&i| x.status(i) == s);
        let mask = |s: Status| (0..k).filter(|&i| x.status(i) == s).fold(0u32, |m, i| m | 1 << i);
        prop_assert_eq!(x.robot_load(k), first(Status::Robot));
        prop_assert_eq!(x.human_load(k), first(Status::Human));
        prop_assert_eq!(x.floor_mask(k), mask(Status::Floor));
        for s in [Status::Floor, Status::Robot, Status::Human, Status::Boxed] {
            prop_assert_eq!(x.mask_of(k, s), mask(s));
        }
        prop_assert_eq!(x.all_boxed(k), (0..k).all(|i| x.status(i) == Status::Boxed));
    }
}
