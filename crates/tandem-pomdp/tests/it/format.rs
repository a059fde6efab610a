//! The `.pomdp` format: hand-checked models, every syntax error class with its message, and
//! the writer's round trip.

use tandem_pomdp::format::{ParseOptions, parse_pomdp_bytes, parse_pomdp_with};
use tandem_pomdp::{Momdp, Names, PomdpBuilder, parse_pomdp, to_pomdp_string};
use tandem_testkit::TIGER;

fn names(v: &[&str]) -> Names {
    Names::List(v.iter().map(|s| s.to_string()).collect())
}

/// Tiger from its textbook definition, entry by entry.
fn tiger_by_hand() -> Momdp {
    let mut b = PomdpBuilder::new(
        names(&["tiger-left", "tiger-right"]),
        names(&["listen", "open-left", "open-right"]),
        names(&["tiger-left", "tiger-right"]),
        0.95,
    );
    let (listen, open_left, open_right) = (0, 1, 2);
    for s in 0..2 {
        b.transition(s, listen, s, 1.0);
        for open in [open_left, open_right] {
            b.transition(s, open, 0, 0.5).transition(s, open, 1, 0.5);
            b.observation(open, s, 0, 0.5).observation(open, s, 1, 0.5);
        }
        b.observation(listen, s, s, 0.85)
            .observation(listen, s, 1 - s, 0.15);
        b.reward(s, listen, -1.0);
        b.initial(s, 0.5);
    }
    b.reward(0, open_left, -100.0).reward(1, open_left, 10.0);
    b.reward(0, open_right, 10.0).reward(1, open_right, -100.0);
    b.build().unwrap()
}

#[test]
fn tiger_parses_to_exactly_its_textbook_matrices() {
    let parsed = parse_pomdp(TIGER).unwrap();
    assert_eq!(parsed, tiger_by_hand());
    // Spot checks of the matrices themselves, in case the builder were wrong the same way.
    assert_eq!(parsed.transition_prob(0, 0, 0), 1.0);
    assert_eq!(parsed.transition_prob(0, 0, 1), 0.0);
    assert_eq!(parsed.transition_prob(1, 1, 0), 0.5);
    assert_eq!(parsed.observation_prob(0, 0, 0), 0.85);
    assert_eq!(parsed.observation_prob(0, 1, 0), 0.15);
    assert_eq!(parsed.observation_prob(2, 1, 1), 0.5);
    assert_eq!(parsed.reward(0, 1), -100.0);
    assert_eq!(parsed.reward(1, 1), 10.0);
    assert_eq!(parsed.reward(1, 0), -1.0);
    assert_eq!(parsed.initial(), &[(0, 0.5), (1, 0.5)]);
}

#[test]
fn a_two_state_chain_parses_to_its_matrices() {
    let src = "discount: 0.9 values: cost states: 2 actions: go observations: 1
        start include: 0
        T: go : 0 : 0 0.3
        T: go : 0 : 1 0.7
        T: go : 1 : 1 1.0
        O: * : * : * 1
        R: go : 0 : * : * 2   # a cost, so the reward is -2
        R: go : 1 : 1 : 0 5";
    let m = parse_pomdp(src).unwrap();
    let mut b = PomdpBuilder::new(Names::Count(2), names(&["go"]), Names::Count(1), 0.9);
    b.transition(0, 0, 0, 0.3).transition(0, 0, 1, 0.7);
    b.transition(1, 0, 1, 1.0);
    b.reward(0, 0, -2.0).reward(1, 0, -5.0).initial(0, 1.0);
    assert_eq!(m, b.build().unwrap());
}

#[test]
fn rewards_collapse_over_next_states_and_observations() {
    // R(a, s, s', o) depends on s' and o: R(s, a) = Σ T Σ O R.
    let src = "discount: 0.5 values: reward states: 2 actions: 1 observations: 2
        T: 0 : 0 0.25 0.75
        T: 0 : 1 uniform
        O: 0 : 0 0.5 0.5
        O: 0 : 1 : 1 1
        R: 0 : * : * : * 1
        R: 0 : 0 : 1 : * 3
        R: 0 : 0 : 1 : 1 7";
    let m = parse_pomdp(src).unwrap();
    // s=0: s'=0 (0.25) gives 1; s'=1 (0.75) always sees o=1, the last rule says 7.
    assert_eq!(m.reward(0, 0), 0.25 * 1.0 + 0.75 * 7.0);
    // s=1: only the first rule applies.
    assert_eq!(m.reward(1, 0), 1.0);
}

#[test]
fn a_later_value_replaces_an_earlier_one_and_wildcards_expand() {
    let src = "discount: 0.5 values: reward states: a b c actions: x y observations: 1
        start exclude: c
        T: * uniform
        T: x : a 0 1 0
        T: y : * : c 1
        T: y : * : a 0
        T: y : * : b 0
        O: * : * : * 1";
    let m = parse_pomdp(src).unwrap();
    assert_eq!(m.successors(0, 0), (&[1u32][..], &[1.0][..]));
    assert_eq!(m.successors(1, 0).0, &[0u32, 1, 2][..]);
    for s in 0..3 {
        assert_eq!(m.successors(s, 1), (&[2u32][..], &[1.0][..]));
    }
    assert_eq!(m.initial(), &[(0, 0.5), (1, 0.5)]);
}

#[test]
fn rows_within_the_format_tolerance_are_renormalised() {
    let src = "discount: 0.5 values: reward states: 2 actions: 1 observations: 1
        start: 0.500001 0.5
        T: 0 : 0 0.333333 0.666666
        T: 0 : 1 identity
        O: * uniform";
    // `identity` is a whole matrix only.
    assert_eq!(
        error(src),
        "line 4, column 18: `identity` is not allowed in a transition row (`identity` is a \
         whole matrix: `T: a identity`)"
    );
    let src = src.replace("T: 0 : 1 identity", "T: 0 : 1 : 1 1");
    let m = parse_pomdp(&src).unwrap();
    let (_, p) = m.successors(0, 0);
    assert!((p[0] + p[1] - 1.0).abs() < 1e-15);
    assert!((p[0] - 1.0 / 3.0).abs() < 1e-6);
    let sum: f64 = m.initial().iter().map(|e| e.1).sum();
    assert!((sum - 1.0).abs() < 1e-15);
}

#[test]
fn the_writer_round_trips_tiger_bit_for_bit() {
    let m = parse_pomdp(TIGER).unwrap();
    let text = to_pomdp_string(&m).unwrap();
    assert_eq!(parse_pomdp(&text).unwrap(), m);
    insta::assert_snapshot!(text);
}

/// The message for a bad file.
fn error(src: &str) -> String {
    match parse_pomdp(src) {
        Ok(_) => panic!("accepted a bad file:\n{src}"),
        Err(e) => e.to_string(),
    }
}

const PREAMBLE: &str =
    "discount: 0.95\nvalues: reward\nstates: s0 s1\nactions: a0 a1\nobservations: z0 z1\n";

#[test]
fn every_class_of_syntax_error_names_its_line_and_column() {
    let good_tail = "T: * identity\nO: * uniform\n";
    let cases: Vec<(&str, String)> = vec![
        ("missing colon", "discount 0.95\n".to_string()),
        ("bad value type", "values: profit\n".to_string()),
        ("zero states", "states: 0\n".to_string()),
        ("duplicate name", "states: a b a\n".to_string()),
        (
            "repeated preamble item",
            "discount: 0.9\ndiscount: 0.8\n".to_string(),
        ),
        ("discount out of range", "discount: 1.5\n".to_string()),
        (
            "missing discount",
            "values: reward states: 2 actions: 2 observations: 2\nT: * identity\n".to_string(),
        ),
        (
            "missing states",
            "discount: 0.9 actions: 2 observations: 2\nT: * identity\n".to_string(),
        ),
        (
            "an MDP file",
            "discount: 0.9 states: 2 actions: 2\nT: * identity\n".to_string(),
        ),
        ("unknown state", format!("{PREAMBLE}T: a0 : s0 : s9 1.0\n")),
        (
            "unknown action",
            format!("{PREAMBLE}T: jump : s0 : s1 1.0\n"),
        ),
        (
            "unknown observation",
            format!("{PREAMBLE}O: a0 : s0 : z7 1.0\n"),
        ),
        (
            "index out of range",
            format!("{PREAMBLE}T: 0 : 2 : 0 1.0\n"),
        ),
        (
            "probability above 1",
            format!("{PREAMBLE}T: a0 : s0 : s1 1.5\n"),
        ),
        (
            "negative probability",
            format!("{PREAMBLE}T: a0 : s0 : s1 -0.5\n"),
        ),
        (
            "too few row entries",
            format!("{PREAMBLE}T: a0 : s0 1.0\nO: * uniform\n"),
        ),
        (
            "too many row entries",
            format!("{PREAMBLE}T: a0 : s0 0.5 0.5 0.0\n"),
        ),
        (
            "too few matrix entries",
            format!("{PREAMBLE}T: a0 1 0 0\nO: * uniform\n"),
        ),
        (
            "too few start entries",
            format!("{PREAMBLE}start: 1.0\n{good_tail}"),
        ),
        (
            "start after a specification",
            format!("{PREAMBLE}{good_tail}start: uniform\n"),
        ),
        (
            "preamble after a specification",
            format!("{PREAMBLE}{good_tail}states: 3\n"),
        ),
        ("reset in start", format!("{PREAMBLE}start: reset\n")),
        (
            "identity in an observation matrix",
            format!("{PREAMBLE}O: a0 identity\n"),
        ),
        (
            "identity in a transition row",
            format!("{PREAMBLE}T: a0 : s0 identity\n"),
        ),
        (
            "start excluding every state",
            format!("{PREAMBLE}start exclude: s0 s1\n{good_tail}"),
        ),
        (
            "MDP reward form",
            format!("{PREAMBLE}{good_tail}R: a0 1 2 3 4\n"),
        ),
        (
            "number out of range",
            format!("{PREAMBLE}{good_tail}R: a0 : s0 : * : * 1e999\n"),
        ),
        ("bad character", format!("{PREAMBLE}T: a0 : s0 : s1 @\n")),
        (
            "unexpected token between specifications",
            format!("{PREAMBLE}{good_tail}reward\n"),
        ),
        (
            "end of file inside a specification",
            format!("{PREAMBLE}T: a0 :"),
        ),
        (
            "reward without a value",
            format!("{PREAMBLE}{good_tail}R: a0 : s0 : s1 : z0\n"),
        ),
        (
            "row that does not sum to 1",
            format!("{PREAMBLE}T: * identity\nT: a1 : s1 : s1 0.5\nO: * uniform\n"),
        ),
        (
            "observation row never given",
            format!("{PREAMBLE}T: * identity\nO: a0 uniform\n"),
        ),
        (
            "a matrix row that does not sum to 1 (at its statement)",
            format!("{PREAMBLE}T: a1 identity\nT: a0\n1 0\n0.3 0.3\nO: * uniform\n"),
        ),
        (
            "a start that does not sum to 1",
            format!("{PREAMBLE}start: 0.5 0.4\n{good_tail}"),
        ),
        (
            "a row that does not sum to 1 after a byte-order mark",
            format!("\u{feff}{PREAMBLE}T: * identity\nT: a1 : s1 : s1 0.5\nO: * uniform\n"),
        ),
        (
            "huge declared size",
            "discount: 0.9 states: 4000000000 actions: 2 observations: 2\nT: * identity\n"
                .to_string(),
        ),
    ];
    let report: String = cases
        .iter()
        .map(|(name, src)| format!("{name}:\n    {}\n", error(src)))
        .collect();
    insta::assert_snapshot!(report);
}

#[test]
fn bytes_that_are_not_utf8_are_reported_where_they_are() {
    let mut bytes = PREAMBLE.as_bytes().to_vec();
    bytes.extend_from_slice(b"T: a0 \xff\n");
    let e = parse_pomdp_bytes(&bytes, &ParseOptions::default()).unwrap_err();
    assert_eq!(
        e.to_string(),
        "line 6, column 7: the file is not UTF-8 text"
    );
}

#[test]
fn a_wildcard_that_would_exceed_the_memory_limit_is_refused_before_allocating() {
    let src = "discount: 0.9 states: 100000 actions: 2 observations: 2\nT: * uniform\n";
    let options = ParseOptions { max_bytes: 1 << 30 };
    let e = parse_pomdp_with(src, &options).unwrap_err().to_string();
    assert!(
        e.starts_with(
            "line 2, column 6: the declared sizes are too large: the model needs at least"
        ),
        "{e}"
    );
}

#[test]
fn columns_count_characters_and_comments_are_skipped() {
    let src = format!("# é comment\n{PREAMBLE}T: a0 : s0 : s1 2 # é\n");
    assert_eq!(
        error(&src),
        "line 7, column 17: 2 is not a probability (outside [0, 1])"
    );
}

#[test]
fn a_single_observation_needs_no_observation_lines() {
    let src = "discount: 0.9 values: reward states: 2 actions: 1 observations: 1
        T: * identity R: * : 1 : * : * 1";
    let m = parse_pomdp(src).unwrap();
    assert_eq!(m.observations_after(0, 0), (&[0u32][..], &[1.0][..]));
    // Given, a single observation's row must still be [1].
    let e = parse_pomdp(&format!("{src} O: * : 0 : 0 0.5"))
        .unwrap_err()
        .to_string();
    assert!(e.contains("sums to 0.5"), "{e}");
}

#[test]
fn a_byte_order_mark_is_skipped_and_columns_are_counted_without_it() {
    let with_bom = format!("\u{feff}{TIGER}");
    assert!(parse_pomdp(&with_bom).unwrap() == parse_pomdp(TIGER).unwrap());
    let bad = "\u{feff}discount: 1.5\n";
    assert_eq!(
        error(bad),
        "line 1, column 11: discount 1.5 is outside [0, 1]"
    );
}

#[test]
fn the_token_that_ends_the_preamble_is_reported_where_it_is() {
    const ITEM: &str = "a preamble item (`discount:`, `values:`, `states:`, `actions:`, \
                        `observations:`), or `start:`, `T:`, `O:`, `R:` after it";
    const NAME: &str = "another name (names start with a letter), the next preamble item \
                        (`discount:`, `values:`, `states:`, `actions:`, `observations:`), or \
                        `start:`, `T:`, `O:`, `R:`";
    let cases = [
        // A hexadecimal discount reads as 0 and then a name.
        (
            "discount: 0x10\nstates: 2\n",
            format!("line 1, column 12: expected {ITEM}, found name `x10`"),
        ),
        // A number among the state names.
        (
            "discount: 0.9\nstates: a 7 b\n",
            format!("line 2, column 11: expected {NAME}, found number `7`"),
        ),
        (
            "\0discount: 0.9\n",
            format!("line 1, column 1: expected {ITEM}, found unexpected character '\\0'"),
        ),
        // A scenario TOML file given as .pomdp.
        (
            "name = \"grid-3\"\nwidth = 3\n",
            format!("line 1, column 1: expected {ITEM}, found name `name`"),
        ),
    ];
    for (src, expected) in cases {
        assert_eq!(error(src), expected, "{src:?}");
    }
}

#[test]
fn declared_sizes_too_large_are_refused_with_a_real_estimate() {
    use tandem_pomdp::format::{ParseError, SyntaxErrorKind};
    let e =
        parse_pomdp("discount: 0.9 states: 1000000000000 actions: 2 observations: 2").unwrap_err();
    let ParseError::Syntax {
        line: 1,
        column: 23,
        kind,
    } = &e
    else {
        panic!("{e:?}")
    };
    assert_eq!(
        kind,
        &SyntaxErrorKind::TooMany {
            set: "states",
            count: "1000000000000".into(),
            max: 4_294_967_294,
            estimate: 16_000_000_000_000,
        }
    );
    assert_eq!(
        e.to_string(),
        "line 1, column 23: the declared sizes are too large: 1000000000000 states are more \
         than tandem can number (at most 4294967294), and would need at least 16.0 TB"
    );
    // Within the index range but not the memory limit: the estimate of the rows.
    let e = parse_pomdp_with(
        "discount: 0.9 states: 100000 actions: 1000 observations: 2",
        &ParseOptions { max_bytes: 1 << 30 },
    )
    .unwrap_err();
    let ParseError::Syntax {
        kind: SyntaxErrorKind::TooLarge { estimate, limit },
        ..
    } = e
    else {
        panic!("{e:?}")
    };
    // 48 bytes per (s, a) row and 8 per state.
    assert_eq!(
        (estimate, limit),
        (100_000 * 1000 * 48 + 100_000 * 8, 1 << 30)
    );
    // A count beyond 64 bits saturates its estimate instead of overflowing.
    let e = error("discount: 0.9 actions: 99999999999999999999999");
    assert!(
        e.ends_with("and would need at least more than 18.4 EB"),
        "{e}"
    );
}

/// Found by `cargo xtask fuzz` (pomdp_parser): a uniform start over 71,670 states sums to 1
/// only within 7e-12, past the 1e-12 under which rows are kept as written, so each reading
/// renormalised it again and `parse(write(m)) != m`. Long rows now allow their rounding.
#[test]
fn long_rows_round_trip_bit_for_bit() {
    let src = "discount: 0.9 values: cost states: 71670 actions: a b observations: 1
        start include: * 0 1
        T: * identity";
    let m = parse_pomdp(src).unwrap();
    let again = parse_pomdp(&to_pomdp_string(&m).unwrap()).unwrap();
    assert!(again == m, "parse(write(m)) != m");
    let total: f64 = m.initial().iter().map(|e| e.1).sum();
    assert!((total - 1.0).abs() < 2.0 * 71670.0 * f64::EPSILON);
    // A row given far from 1 (within the format's tolerance) is still renormalised.
    let m = parse_pomdp(
        "discount: 0.9 states: 2 actions: 1 observations: 1 start: 0.5 0.500001 T: * uniform",
    )
    .unwrap();
    let total: f64 = m.initial().iter().map(|e| e.1).sum();
    assert!((total - 1.0).abs() < 1e-15, "{total}");
}
