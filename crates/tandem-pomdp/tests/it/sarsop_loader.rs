//! Exports against SARSOP's own loader rules (`tandem_testkit::sarsop`, an emulation of
//! `pomdpsol`'s `.pomdpx` loader written apart from tandem's reader): SARSOP's example file
//! loads and means to SARSOP what it means to tandem; every file tandem writes keeps every
//! rule and means the same to both; the initial belief that SARSOP refused ("Probabilities
//! sum up to 2") is refused by the emulation too; and each rule has a file that breaks it.

use tandem_pomdp::{Momdp, parse_pomdp, parse_pomdpx, to_pomdpx_string};

use crate::pomdpx::{ragged, treasure_by_hand as treasure};
use tandem_testkit::sarsop::{Rule, SarsopModel, sarsop_load};

/// Asserts that SARSOP's reading of a file and tandem's are the same model, densely.
fn assert_same_reading(sarsop: &SarsopModel, m: &Momdp, what: &str) {
    let (n_s, n_a, n_z) = (m.num_states(), m.num_actions(), m.num_observations());
    assert_eq!(sarsop.sizes, [n_s, n_a, n_z], "{what}: sizes");
    assert_eq!(sarsop.observed, m.num_observed(), "{what}: observed parts");
    assert_eq!(sarsop.discount, m.discount(), "{what}: discount");
    let close = |a: f64, b: f64| (a - b).abs() <= 1e-12 * a.abs().max(b.abs()).max(1.0);
    for s in 0..n_s {
        for a in 0..n_a {
            let mut row = vec![0.0; n_s];
            let (next, probs) = m.successors(s, a);
            for (&n, &p) in next.iter().zip(probs) {
                row[n as usize] = p;
            }
            for (n, &p) in row.iter().enumerate() {
                let q = sarsop.transition[(s * n_a + a) * n_s + n];
                assert!(
                    close(p, q),
                    "{what}: T({s}, {a}, {n}) = {p} to tandem, {q} to SARSOP"
                );
            }
            let mut zrow = vec![0.0; n_z];
            let (zs, ps) = m.observations_after(s, a);
            for (&z, &p) in zs.iter().zip(ps) {
                zrow[z as usize] = p;
            }
            for (z, &p) in zrow.iter().enumerate() {
                let q = sarsop.observation[(s * n_a + a) * n_z + z];
                assert!(
                    close(p, q),
                    "{what}: O({a}, {s}, {z}) = {p} to tandem, {q} to SARSOP"
                );
            }
            let (r, q) = (m.reward(s, a), sarsop.reward[s * n_a + a]);
            assert!(
                close(r, q),
                "{what}: R({s}, {a}) = {r} to tandem, {q} to SARSOP"
            );
        }
    }
    let mut b0 = vec![0.0; n_s];
    for &(s, p) in m.initial() {
        b0[s as usize] = p;
    }
    for (s, &p) in b0.iter().enumerate() {
        let q = sarsop.initial[s];
        assert!(
            close(p, q),
            "{what}: b0({s}) = {p} to tandem, {q} to SARSOP"
        );
    }
}

/// Writes `m`, loads the file as SARSOP and as tandem, and checks that both read it alike.
fn check_export(m: &Momdp, what: &str) -> String {
    let text = to_pomdpx_string(m).unwrap();
    let sarsop = sarsop_load(&text).unwrap_or_else(|e| panic!("{what}: SARSOP refuses: {e}"));
    let back = parse_pomdpx(&text).unwrap();
    assert_same_reading(&sarsop, &back, what);
    text
}

#[test]
fn sarsops_own_tiger_loads_and_means_the_same_to_both() {
    let Some(path) = tandem_testkit::shared_sarsop("Tiger.pomdpx") else {
        return;
    };
    let text = std::fs::read_to_string(path).unwrap();
    let sarsop = sarsop_load(&text).unwrap();
    let m = parse_pomdpx(&text).unwrap();
    assert_same_reading(&sarsop, &m, "Tiger.pomdpx");
    // And it is Tiger.
    let tiger = tandem_testkit::tiger();
    assert_eq!(m.num_states(), tiger.num_states());
    assert_eq!(sarsop.initial, vec![0.5, 0.5]);
}

#[test]
fn every_model_tandem_writes_keeps_sarsops_rules_and_means_the_same_to_both() {
    check_export(&tandem_testkit::tiger(), "Tiger");
    let text = check_export(&treasure(), "treasure");
    // One start: the hidden variable's initial belief has no parent.
    assert!(
        text.contains("<Var>hidden_0</Var><Parent>null</Parent>"),
        "{text}"
    );
    let text = check_export(&ragged(), "ragged");
    // Several starts: a distribution for every observed value, each cell once.
    assert!(
        text.contains("<Var>hidden_0</Var><Parent>observed_0</Parent>"),
        "{text}"
    );
    for file in [
        "tiger.95.POMDP",
        "4x3.95.POMDP",
        "1d.POMDP",
        "shuttle.95.POMDP",
    ] {
        let Some(path) = tandem_testkit::shared_pomdp(file) else {
            return;
        };
        let m = parse_pomdp(&std::fs::read_to_string(path).unwrap()).unwrap();
        check_export(&m, file);
    }
}

/// Regression (issue 24): the initial belief tandem wrote before, a default `* a` of 1 and
/// then the row of the start, which SARSOP adds up ("Probabilities sum up to 2").
#[test]
fn a_default_and_an_override_in_the_initial_belief_is_refused_as_sarsop_refused_it() {
    let text = to_pomdpx_string(&treasure()).unwrap();
    let old = text.replace(
        "<CondProb><Var>hidden_0</Var><Parent>null</Parent><Parameter type=\"TBL\">\n\
         <Entry><Instance>a</Instance><ProbTable>0.5</ProbTable></Entry>\n\
         <Entry><Instance>b</Instance><ProbTable>0.5</ProbTable></Entry>",
        "<CondProb><Var>hidden_0</Var><Parent>observed_0</Parent><Parameter type=\"TBL\">\n\
         <Entry><Instance>* a</Instance><ProbTable>1.0</ProbTable></Entry>\n\
         <Entry><Instance>left -</Instance><ProbTable>0.5 0.5</ProbTable></Entry>",
    );
    assert_ne!(old, text);
    let e = sarsop_load(&old).unwrap_err();
    assert_eq!(e.rule, Rule::BeliefSum, "{e}");
    assert!(e.detail.contains("sum up to 2"), "{e}");
    // tandem's own reader lets the later entry win, as SARSOP does elsewhere.
    assert_eq!(parse_pomdpx(&old).unwrap(), parse_pomdpx(&text).unwrap());
    // Without the default, SARSOP wants a distribution for every observed value.
    let bare = old.replace(
        "<Entry><Instance>* a</Instance><ProbTable>1.0</ProbTable></Entry>\n",
        "",
    );
    let e = sarsop_load(&bare).unwrap_err();
    assert_eq!(e.rule, Rule::BeliefSum, "{e}");
    assert!(e.detail.contains("sum up to 0"), "{e}");
}

/// Each rule of the emulation refuses a file that breaks it (so that a file that passes
/// has passed something): one change to an export of Tiger or of the treasure model per
/// rule.
#[test]
fn each_loader_rule_refuses_a_file_that_breaks_it() {
    let tiger = to_pomdpx_string(&tandem_testkit::tiger()).unwrap();
    let treasure = to_pomdpx_string(&treasure()).unwrap();
    let change = |text: &str, from: &str, to: &str| {
        assert!(text.contains(from), "{from}");
        text.replacen(from, to, 1)
    };
    let cases = [
        (
            Rule::Declared,
            change(
                &tiger,
                "<Parent>action state_0</Parent>",
                "<Parent>action nothing</Parent>",
            ),
        ),
        (
            Rule::Declared,
            change(
                &tiger,
                "<Parent>action state_0</Parent>",
                "<Parent>null</Parent>",
            ),
        ),
        (
            Rule::InstanceLength,
            change(
                &tiger,
                "<Instance>listen tiger-left tiger-left</Instance>",
                "<Instance>listen tiger-left</Instance>",
            ),
        ),
        (
            Rule::InstanceValue,
            change(
                &tiger,
                "<Instance>listen tiger-left tiger-left</Instance>",
                "<Instance>0 tiger-left tiger-left</Instance>",
            ),
        ),
        (
            Rule::Uniform,
            change(
                &tiger,
                "<Instance>listen tiger-left tiger-left</Instance><ProbTable>1.0</ProbTable>",
                "<Instance>listen tiger-left -</Instance><ProbTable>uniform</ProbTable>",
            ),
        ),
        (
            Rule::Identity,
            change(
                &treasure,
                "<Instance>* - * -</Instance><ProbTable>identity</ProbTable>",
                "<Instance>- - * -</Instance><ProbTable>identity</ProbTable>",
            ),
        ),
        (
            Rule::TableLength,
            change(
                &tiger,
                "<Instance>listen tiger-left tiger-left</Instance><ProbTable>1.0</ProbTable>",
                "<Instance>listen tiger-left -</Instance><ProbTable>1.0</ProbTable>",
            ),
        ),
        (
            Rule::BeliefSum,
            change(
                &tiger,
                "<Instance>tiger-left</Instance><ProbTable>0.5</ProbTable>",
                "<Instance>tiger-left</Instance><ProbTable>0.6</ProbTable>",
            ),
        ),
        (
            Rule::MissingRow,
            change(
                &tiger,
                "<Entry><Instance>listen tiger-left tiger-left</Instance><ProbTable>1.0</ProbTable></Entry>",
                "",
            ),
        ),
        (
            Rule::RowSum,
            change(
                &tiger,
                "<Instance>listen tiger-left tiger-left</Instance><ProbTable>1.0</ProbTable>",
                "<Instance>listen tiger-left tiger-left</Instance><ProbTable>0.9</ProbTable>",
            ),
        ),
        (
            Rule::Dbn,
            change(
                &treasure,
                "<Parent>action observed_0 hidden_0</Parent><Parameter type=\"TBL\">\n<Entry><Instance>move left a left</Instance>",
                "<Parent>action observed_0 hidden_1</Parent><Parameter type=\"TBL\">\n<Entry><Instance>move left a left</Instance>",
            ),
        ),
        (
            Rule::OneFunction,
            change(
                &tiger,
                "</StateTransitionFunction>",
                "<CondProb><Var>state_1</Var><Parent>action state_0</Parent><Parameter type=\"TBL\"><Entry><Instance>* * -</Instance><ProbTable>0.5 0.5</ProbTable></Entry></Parameter></CondProb></StateTransitionFunction>",
            ),
        ),
        (
            // 3 actions × 2 states × 10^5 × 10^5 values: more rows than an int counts.
            Rule::TableRows,
            change(
                &change(
                    &tiger,
                    "<ObsVar",
                    "<StateVar vnamePrev=\"big_0\" vnameCurr=\"big_1\"><NumValues>100000</NumValues></StateVar>\n<ObsVar",
                ),
                "<Parent>action state_0</Parent>",
                "<Parent>action state_0 big_0 big_1</Parent>",
            ),
        ),
    ];
    for (rule, text) in cases {
        match sarsop_load(&text) {
            Err(e) => assert_eq!(e.rule, rule, "{e}"),
            Ok(_) => panic!("{rule:?}: accepted"),
        }
    }
}
