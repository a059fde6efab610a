//! Human types: the `[[human_types]]` schema and its errors, one Boltzmann type that is
//! exactly `[human_model]`, sizes by hand with two types, every typed MOMDP row against a
//! direct construction from the type forms, and the generative model against the typed
//! MOMDP, row by row and along episodes.

use proptest::prelude::*;
use rand_chacha::ChaCha8Rng;
use rand_chacha::rand_core::SeedableRng;
use tandem_model::{
    Action, DomainModel, Generative, HiddenDist, HumanModelParams, HumanType, MAX_HIDDEN,
    MAX_LABELS, Scenario, ScenarioError, ScenarioStats, State, Successors, TypeKind,
};
use tandem_pomdp::{Belief, Momdp, parse_pomdp};

use crate::generative::small_scenario;
use crate::model::{corridor, layout, walled};

/// A type entry.
fn ty(name: &str, prior: f64, kind: TypeKind) -> HumanType {
    HumanType {
        name: name.into(),
        prior,
        kind,
    }
}

/// The three types of the issue and of Figure 4.
fn three_types() -> Vec<HumanType> {
    vec![
        ty(
            "rational",
            0.5,
            TypeKind::Boltzmann(HumanModelParams::PAPER),
        ),
        ty("closest-first", 0.3, TypeKind::ClosestFirst { noise: 0.05 }),
        ty("random", 0.2, TypeKind::Random),
    ]
}

/// Four types, one of each kind, with constants away from the defaults.
fn four_kinds() -> Vec<HumanType> {
    vec![
        ty(
            "eager",
            0.4,
            TypeKind::Boltzmann(HumanModelParams {
                rationality: 3.0,
                redraw_beta: 0.5,
                idle: 0.2,
                switch: 0.2,
            }),
        ),
        ty("cf", 0.3, TypeKind::ClosestFirst { noise: 0.1 }),
        ty("rnd", 0.2, TypeKind::Random),
        ty(
            "fickle",
            0.1,
            TypeKind::Fickle {
                switch: 0.3,
                noise: 0.05,
            },
        ),
    ]
}

/// The domain `dm` with these types instead of its one model.
fn typed(dm: &DomainModel, types: Vec<HumanType>) -> DomainModel {
    let mut s = dm.domain().scenario().clone();
    s.human_types = types;
    DomainModel::new(s).unwrap()
}

fn two_by_two() -> DomainModel {
    layout(2, 2, &[], [0, 0], &[[1, 1]], [1, 0], [0, 1])
}

fn paper() -> Scenario {
    Scenario::embedded("paper").unwrap()
}

const THREE_TYPES_TOML: &str = r#"
[[human_types]]
name = "rational"
prior = 0.5
kind = "boltzmann"      # rationality, redraw_beta, idle, switch as in [human_model]
rationality = 2.0
[[human_types]]
name = "closest-first"
prior = 0.3
kind = "closest-first"  # the simulated agent's own rule, as a model
noise = 0.05            # probability of a uniformly random move instead
[[human_types]]
name = "random"
prior = 0.2
kind = "random"
"#;

#[test]
fn the_issues_three_types_read_from_toml_and_round_trip() {
    let text = format!("{}{THREE_TYPES_TOML}", paper().to_toml());
    let s = Scenario::from_toml(&text).unwrap();
    // Keys left out take the design's values: the rational type is `[human_model]`.
    assert_eq!(s.human_types, three_types());
    let written = s.to_toml();
    assert_eq!(Scenario::from_toml(&written).unwrap(), s);
    let block = &written[written.find("[[human_types]]").unwrap()..];
    insta::assert_snapshot!(block);
    // Defaults: a closest-first or fickle type without `noise` moves at random one step in
    // twenty; fickle switches with 0.1, as the fickle human does.
    let text = format!(
        "{}[[human_types]]\nname = \"a\"\nprior = 1\nkind = \"closest-first\"\n\
         [[human_types]]\nname = \"b\"\nprior = 1\nkind = \"fickle\"\n",
        paper().to_toml()
    );
    let s = Scenario::from_toml(&text).unwrap();
    assert_eq!(
        s.human_types[0].kind,
        TypeKind::ClosestFirst { noise: 0.05 }
    );
    assert_eq!(
        s.human_types[1].kind,
        TypeKind::Fickle {
            switch: 0.1,
            noise: 0.05
        }
    );
    // `[human_model]` may be left out, key by key too.
    let text = paper().to_toml().replace("rationality = 2.0\n", "");
    assert_eq!(Scenario::from_toml(&text).unwrap(), paper());
}

/// The validation message for `paper` with these types.
fn type_error(change: impl FnOnce(&mut Vec<HumanType>)) -> String {
    let mut s = paper();
    s.human_types = three_types();
    change(&mut s.human_types);
    match s.validate() {
        Ok(()) => panic!("accepted {:?}", s.human_types),
        Err(e @ ScenarioError::Invalid { .. }) => e.to_string(),
        Err(e) => panic!("unexpected kind of error: {e}"),
    }
}

/// The message for a `[[human_types]]` block appended to `paper`.
fn toml_error(block: &str) -> String {
    let text = format!("{}{block}", paper().to_toml());
    Scenario::from_toml(&text).unwrap_err().to_string()
}

#[test]
fn every_type_error_names_its_field_or_its_place() {
    let cases: Vec<(&str, String)> = vec![
        ("prior of 0", type_error(|t| t[1].prior = 0.0)),
        ("negative prior", type_error(|t| t[2].prior = -0.2)),
        ("prior not a number", type_error(|t| t[0].prior = f64::NAN)),
        ("infinite prior", type_error(|t| t[0].prior = f64::INFINITY)),
        (
            "a prior that normalising would make 0",
            type_error(|t| {
                t[0].prior = 1e308;
                t[2].prior = 1e-10;
            }),
        ),
        (
            "noise above 1",
            type_error(|t| t[1].kind = TypeKind::ClosestFirst { noise: 1.5 }),
        ),
        (
            "fickle switch below 0",
            type_error(|t| {
                t[2].kind = TypeKind::Fickle {
                    switch: -0.1,
                    noise: 0.0,
                }
            }),
        ),
        (
            "negative rationality",
            type_error(|t| {
                t[0].kind = TypeKind::Boltzmann(HumanModelParams {
                    rationality: -1.0,
                    ..HumanModelParams::PAPER
                })
            }),
        ),
        ("empty name", type_error(|t| t[1].name = String::new())),
        (
            "name with a space",
            type_error(|t| t[1].name = "closest first".into()),
        ),
        (
            "duplicate name",
            type_error(|t| t[2].name = "rational".into()),
        ),
        (
            "a name with control characters (shown escaped)",
            type_error(|t| t[1].name = "cf\u{1b}[2J\0".into()),
        ),
        (
            "too many hidden values",
            type_error(|t| {
                t.push(ty("b", 1.0, TypeKind::Random));
                t.push(ty("c", 1.0, TypeKind::Random));
            }),
        ),
        (
            "a key of another kind",
            toml_error(
                "[[human_types]]\nname = \"r\"\nprior = 1\nkind = \"boltzmann\"\nnoise = 0.1\n",
            ),
        ),
        (
            "a key of no kind",
            toml_error("[[human_types]]\nname = \"r\"\nprior = 1\nkind = \"random\"\nbeta = 1\n"),
        ),
        (
            "an unknown kind",
            toml_error("[[human_types]]\nname = \"r\"\nprior = 1\nkind = \"closest\"\n"),
        ),
        (
            "no prior",
            toml_error("[[human_types]]\nname = \"r\"\nkind = \"random\"\n"),
        ),
    ];
    let report: String = cases
        .iter()
        .map(|(name, msg)| format!("{name}:\n    {}\n", msg.replace('\n', "\n    ")))
        .collect();
    insta::assert_snapshot!(report);
}

/// Regression (issue 24): two priors of 1e308 summed to infinity, normalised to 0, and the
/// builder panicked on an initial distribution summing to 0. Priors at the edges of the
/// floating-point range are normalised without overflow or underflow.
#[test]
fn priors_at_the_edges_of_floating_point_normalise_to_a_valid_model() {
    let dm = two_by_two();
    for (priors, expected) in [
        ([1e308, 1e308], [0.5, 0.5]),
        ([f64::MAX, f64::MAX / 3.0], [0.75, 0.25]),
        ([5e-324, 5e-324], [0.5, 0.5]),
        ([1e-300, 3e-300], [0.25, 0.75]),
    ] {
        let mut s = dm.domain().scenario().clone();
        s.human_types = vec![
            ty("a", priors[0], TypeKind::Random),
            ty("b", priors[1], TypeKind::ClosestFirst { noise: 0.05 }),
        ];
        s.validate().unwrap();
        let m = DomainModel::new(s).unwrap();
        let d = m.domain();
        for (t, e) in expected.iter().enumerate() {
            let p = d.human_type(t).prior;
            assert!((p - e).abs() < 1e-15, "{priors:?}: type {t} has {p}");
        }
        let b0: f64 = m.momdp().initial().iter().map(|e| e.1).sum();
        assert!((b0 - 1.0).abs() < 1e-12, "{priors:?}: b0 sums to {b0}");
        let (_, b) = Generative::new(d.clone()).initial();
        let total: f64 = b.iter().sum();
        assert!(
            (total - 1.0).abs() < 1e-12,
            "{priors:?}: b0 sums to {total}"
        );
    }
}

#[test]
fn one_boltzmann_type_is_exactly_the_human_model() {
    let one = DomainModel::new(paper()).unwrap();
    let expected = one.momdp();
    // The same constants under any name and prior: the same model, bit for bit.
    let mut s = paper();
    s.human_types = vec![ty(
        "rational",
        0.3,
        TypeKind::Boltzmann(HumanModelParams::PAPER),
    )];
    let same = DomainModel::new(s.clone()).unwrap();
    assert_eq!(same.momdp(), expected);
    assert_eq!(same.named_momdp(), one.named_momdp());
    assert_eq!(
        ScenarioStats::of(&s).unwrap(),
        ScenarioStats::of(&paper()).unwrap()
    );
    // A type with other constants is that scenario's one model.
    let other = HumanModelParams {
        rationality: 3.0,
        redraw_beta: 0.5,
        idle: 0.2,
        switch: 0.1,
    };
    s.human_types[0].kind = TypeKind::Boltzmann(other.clone());
    let mut single = paper();
    single.human_model = other;
    assert_eq!(
        DomainModel::new(s).unwrap().momdp(),
        DomainModel::new(single).unwrap().momdp()
    );
}

fn names(m: &Momdp) -> Vec<String> {
    (0..m.num_states()).map(|s| m.states().name(s)).collect()
}

#[test]
fn the_corridor_with_two_types_by_hand() {
    // One model: x0 with {o0, none}, the two x where the human holds the object with
    // {o0}, the finished x with {none}: 5 states. A random type adds `none` at x0, `o0`
    // while holding and `none` when done: 4 more, the same 4 x (every move is possible
    // under both). A closest-first type with noise adds the same 4 (its target at x0 is
    // o0, the nearest).
    let base = corridor();
    for (second, kind) in [
        ("random", TypeKind::Random),
        ("cf", TypeKind::ClosestFirst { noise: 0.05 }),
    ] {
        let dm = typed(
            &base,
            vec![
                ty("model", 1.0, TypeKind::Boltzmann(HumanModelParams::PAPER)),
                ty(second, 1.0, kind),
            ],
        );
        let sp = dm.space();
        assert_eq!(
            (sp.num_observed(), sp.num_states(), sp.num_types()),
            (4, 9, 2)
        );
        let m = dm.named_momdp();
        let expected_second = if second == "random" { "none" } else { "o0" };
        assert_eq!(
            names(&m),
            [
                "r2_0-h1_0-f-model-o0".to_string(),
                "r2_0-h1_0-f-model-none".into(),
                format!("r2_0-h1_0-f-{second}-{expected_second}"),
                "r2_0-h0_0-h-model-o0".into(),
                format!("r2_0-h0_0-h-{second}-o0"),
                "r1_0-h0_0-h-model-o0".into(),
                format!("r1_0-h0_0-h-{second}-o0"),
                "r2_0-h1_0-b-model-none".into(),
                format!("r2_0-h1_0-b-{second}-none"),
            ]
        );
        // b0: the prior halves; the model's half is its redraw at the human's start.
        let q = (-1.0f64).exp() / ((-1.0f64).exp() + 0.1);
        let b0 = m.initial_belief().unwrap();
        let expected = [0.5 * q, 0.5 * (1.0 - q), 0.5];
        for (p, e) in b0.probs().iter().zip(expected) {
            assert!((p - e).abs() < 1e-15, "{:?}", b0.probs());
        }
        // Each type's states lead to states of the same type only.
        for s in 0..m.num_states() {
            for a in 0..5 {
                for &s2 in m.successors(s, a).0 {
                    assert_eq!(sp.state_type(s2 as usize), sp.state_type(s));
                }
            }
        }
    }
}

#[test]
fn the_two_by_two_with_two_types_by_hand() {
    // One model: 27 x and 30 states (model.rs). A second type of either kind has one
    // intention at each x: o0 at the 3 x with the object on the floor (a random type:
    // `none`), the held object at the 18 where an agent holds it (held by the robot: `none`
    // for random, and for closest-first none is left to target either), and `none` at
    // the 6 finished ones: 27 more states.
    let base = two_by_two();
    for kind in [TypeKind::Random, TypeKind::ClosestFirst { noise: 0.05 }] {
        let dm = typed(
            &base,
            vec![
                ty("model", 2.0, TypeKind::Boltzmann(HumanModelParams::PAPER)),
                ty("other", 1.0, kind),
            ],
        );
        let sp = dm.space();
        assert_eq!((sp.num_observed(), sp.num_states()), (27, 57));
        let per_x: Vec<u32> = (0..27).map(|x| sp.type_mask(x, 1).count_ones()).collect();
        assert!(per_x.iter().all(|&n| n == 1), "{per_x:?}");
        let stats = ScenarioStats::of(dm.domain().scenario()).unwrap();
        assert_eq!(stats.hidden_values, 4);
        assert!(stats.states_bound >= 57);
        // The priors are normalised: 2/3 and 1/3.
        assert!((dm.domain().human_type(0).prior - 2.0 / 3.0).abs() < 1e-15);
    }
}

#[test]
fn the_bounds_hold_for_typed_models() {
    for (dm, types) in [
        (DomainModel::new(paper()).unwrap(), three_types()),
        (walled(), four_kinds()),
        (DomainModel::new(Scenario::grid(3)).unwrap(), four_kinds()),
    ] {
        let dm = typed(&dm, types);
        let st = ScenarioStats::of(dm.domain().scenario()).unwrap();
        let m = dm.momdp();
        assert!(st.states_bound >= m.num_states() as u64);
        assert!(st.transitions_bound >= m.num_transitions() as u64);
        assert!(st.momdp_bytes_bound >= m.bytes() as u64);
    }
}

/// The successors of a typed state built directly from `resolve` and the type forms'
/// action probabilities and conditional next intentions, a fresh call for every
/// (state, a_r, a_h): the oracle for the builder.
fn direct(dm: &DomainModel, s: usize, a_r: usize) -> (Vec<(usize, f64)>, f64) {
    let (d, sp) = (dm.domain(), dm.space());
    let k = d.objects();
    let (x, t, g) = sp.decode_typed(s);
    let xv = sp.observed(x);
    if d.is_terminal(xv) {
        return (vec![(s, 1.0)], 0.0);
    }
    let mut out: Vec<(usize, f64)> = Vec::new();
    let mut r = 0.0;
    let mut next_g = [0.0; MAX_LABELS];
    for (a_h, &p) in d.type_action_probs(t, xv, g).iter().enumerate() {
        if p == 0.0 {
            continue;
        }
        let a_h = Action::from_index(a_h);
        let (next, ev) = d.resolve(xv, g, Action::from_index(a_r), a_h);
        r += p * d.reward(ev);
        let xi = sp.index_of(next).unwrap();
        d.type_next_into(t, xv, g, a_h, next, &mut next_g);
        for (label, &q) in next_g.iter().enumerate().take(k + 1) {
            if q > 0.0 {
                let s2 = sp.state_of(xi, t, label).unwrap();
                match out.iter_mut().find(|e| e.0 == s2) {
                    Some(e) => e.1 += p * q,
                    None => out.push((s2, p * q)),
                }
            }
        }
    }
    out.sort_by_key(|e| e.0);
    (out, r)
}

fn assert_matches_direct(dm: &DomainModel) {
    let m = dm.momdp();
    for s in 0..m.num_states() {
        for a in 0..5 {
            let (expected, r) = direct(dm, s, a);
            let (next, p) = m.successors(s, a);
            assert_eq!(next.len(), expected.len(), "state {s} action {a}");
            for i in 0..next.len() {
                assert_eq!(next[i] as usize, expected[i].0);
                assert!((p[i] - expected[i].1).abs() < 1e-12);
            }
            assert!((m.reward(s, a) - r).abs() < 1e-9, "reward of {s}, {a}");
        }
    }
    // b0: each type's prior times its intention at x0.
    let d = dm.domain();
    let b0 = m.initial_belief().unwrap();
    for (s, &p) in m.states_of(0).zip(b0.probs()) {
        let (_, t, g) = dm.space().decode_typed(s);
        let expected = d.human_type(t).prior * d.type_initial(t)[g.label(d.objects())];
        assert!((p - expected).abs() < 1e-15);
    }
}

#[test]
fn every_typed_row_equals_a_direct_construction_from_the_type_forms() {
    for dm in [corridor(), two_by_two(), walled()] {
        assert_matches_direct(&typed(&dm, four_kinds()));
    }
    assert_matches_direct(&typed(&DomainModel::new(paper()).unwrap(), three_types()));
}

#[test]
fn a_typed_export_reads_back_as_the_same_model() {
    let dm = typed(&walled(), four_kinds());
    let mut text = Vec::new();
    dm.export_pomdp(&mut text).unwrap();
    let text = String::from_utf8(text).unwrap();
    assert!(text.contains("-fickle-o1"), "state names carry the type");
    let read = parse_pomdp(&text).unwrap();
    let m = dm.momdp();
    assert_eq!(read.num_states(), m.num_states());
    assert_eq!(
        read.num_transitions(),
        dm.momdp().to_flat().num_transitions()
    );
}

// The generative model with types, against the enumerated MOMDP.

/// The MOMDP's belief at x as a generative belief over hidden values.
fn hidden_of(dm: &DomainModel, belief: &Belief) -> HiddenDist {
    let k = dm.domain().objects();
    let mut b = [0.0; MAX_HIDDEN];
    for ((t, g), &p) in dm.space().hidden(belief.observed()).zip(belief.probs()) {
        b[t * (k + 1) + g.label(k)] = p;
    }
    b
}

fn assert_close(a: &HiddenDist, b: &HiddenDist, what: &str) {
    for h in 0..MAX_HIDDEN {
        assert!(
            (a[h] - b[h]).abs() < 1e-12,
            "{what}: hidden value {h}: {} vs {}\n{a:?}\n{b:?}",
            a[h],
            b[h]
        );
    }
}

/// Every row: successors from point beliefs rebuild T and R, updates from point and
/// uniform beliefs equal `Momdp::update`, samples land on the row.
fn check_every_row(dm: &DomainModel) {
    let g = Generative::new(dm.domain().clone());
    let m = dm.momdp();
    let (d, sp) = (dm.domain(), dm.space());
    let k = d.objects();
    let mut rng = ChaCha8Rng::seed_from_u64(3);
    let mut out = Successors::new();
    let mut post = [0.0; MAX_HIDDEN];
    for s in 0..sp.num_states() {
        let (x, t, y) = sp.decode_typed(s);
        let xv = sp.observed(x);
        let mut point = [0.0; MAX_HIDDEN];
        point[g.hidden_index(t, y)] = 1.0;
        g.check(xv, &point).unwrap();
        for a in 0..5 {
            let a_r = Action::from_index(a);
            g.successors(xv, &point, a_r, &mut out);
            let mut rebuilt: Vec<(usize, f64)> = Vec::new();
            for succ in &out {
                let xi = sp
                    .index_of(succ.next)
                    .expect("a successor the MOMDP reached");
                for (h, &p) in succ.belief.iter().enumerate() {
                    if p > 0.0 {
                        let (t2, g2) = g.hidden_value(h);
                        assert_eq!(t2, t, "the type never changes");
                        let s2 = sp.state_of(xi, t2, g2.label(k)).expect("reachable");
                        rebuilt.push((s2, succ.prob * p));
                    }
                }
            }
            rebuilt.sort_by_key(|e| e.0);
            let (next, p) = m.successors(s, a);
            assert_eq!(rebuilt.len(), next.len(), "state {s} action {a}");
            for (i, &(s2, q)) in rebuilt.iter().enumerate() {
                assert_eq!(s2, next[i] as usize, "state {s} action {a}");
                assert!((q - p[i]).abs() < 1e-12, "state {s} action {a} to {s2}");
            }
            let r = m.reward(s, a);
            assert!((out.expected_reward() - r).abs() < 1e-12 * r.abs().max(1.0));
            let point_belief = Belief::point(&m, s);
            for succ in &out {
                let xi = sp.index_of(succ.next).unwrap();
                let (expected, pe) = m.update(&point_belief, a, xi, 0).unwrap();
                let pg = g.update(xv, &point, a_r, succ.next, &mut post);
                assert!((pg - pe).abs() < 1e-12, "state {s} action {a}: P(x')");
                assert_close(&post, &hidden_of(dm, &expected), "point update");
            }
            let step = g.sample_as(t, State { x: xv, y }, a_r, &mut rng);
            let xi = sp
                .index_of(step.next.x)
                .expect("a sampled x' the MOMDP reached");
            let s2 = sp
                .typed_state(xi, t, step.next.y)
                .expect("a reachable hidden value");
            assert!(next.contains(&(s2 as u32)), "state {s} action {a}: sample");
            if !d.is_terminal(xv) {
                assert_eq!(
                    d.resolve(xv, y, a_r, step.human),
                    (step.next.x, step.events)
                );
            }
        }
    }
    // Updates from the uniform belief over each x's hidden values: types are mixed.
    for x in 0..sp.num_observed() {
        let xv = sp.observed(x);
        let n = sp.hidden(x).count();
        let mut b = [0.0; MAX_HIDDEN];
        for (t, y) in sp.hidden(x) {
            b[g.hidden_index(t, y)] = 1.0 / n as f64;
        }
        let belief = Belief::from_raw(x, vec![1.0 / n as f64; n]);
        for a in 0..5 {
            let a_r = Action::from_index(a);
            g.successors(xv, &b, a_r, &mut out);
            let total: f64 = out.iter().map(|s| s.prob).sum();
            assert!((total - 1.0).abs() < 1e-12);
            for succ in &out {
                let xi = sp.index_of(succ.next).unwrap();
                let (expected, pe) = m.update(&belief, a, xi, 0).unwrap();
                let pg = g.update(xv, &b, a_r, succ.next, &mut post);
                assert!((pg - pe).abs() < 1e-12 && (succ.prob - pe).abs() < 1e-12);
                assert_close(&post, &hidden_of(dm, &expected), "uniform update");
                assert_close(&succ.belief, &post, "successor's belief");
            }
        }
    }
}

#[test]
fn the_generative_model_with_types_agrees_with_the_typed_momdp_on_every_row() {
    for dm in [corridor(), two_by_two(), walled()] {
        check_every_row(&typed(&dm, four_kinds()));
    }
    // One type of a kind other than Boltzmann takes the general path alone.
    check_every_row(&typed(
        &walled(),
        vec![ty("cf", 1.0, TypeKind::ClosestFirst { noise: 0.0 })],
    ));
}

#[test]
fn a_typed_episode_on_paper_tracks_the_momdps_belief_and_learns_the_type() {
    let dm = typed(&DomainModel::new(paper()).unwrap(), three_types());
    let g = Generative::new(dm.domain().clone());
    let m = dm.momdp();
    let sp = dm.space();
    let (x0, b0) = g.initial();
    assert_close(&b0, &hidden_of(&dm, &m.initial_belief().unwrap()), "b0");
    assert!((g.type_probability(&b0, 1) - 0.3).abs() < 1e-15);
    use Action::{North, Wait, West};
    let script = [
        North, West, North, Wait, West, North, North, West, West, Wait,
    ];
    for t in 0..3 {
        let mut rng = ChaCha8Rng::seed_from_u64(t as u64);
        // The human's intention drawn from its own type's part of b0.
        let mut own = [0.0; MAX_HIDDEN];
        let l = dm.domain().objects() + 1;
        own[t * l..(t + 1) * l].copy_from_slice(&b0[t * l..(t + 1) * l]);
        let (drawn, y) = g.sample_hidden(&own, &mut rng);
        assert_eq!(drawn, t);
        let mut state = State { x: x0, y };
        let (mut b, mut belief) = (b0, m.initial_belief().unwrap());
        let mut next_b = [0.0; MAX_HIDDEN];
        let mut probs = Vec::new();
        for step_no in 0..40 {
            if g.is_terminal(state.x) {
                break;
            }
            let a_r = script[step_no % script.len()];
            let step = g.sample_as(t, state, a_r, &mut rng);
            let p = g.update(state.x, &b, a_r, step.next.x, &mut next_b);
            let xi = sp.index_of(step.next.x).unwrap();
            let pm = m
                .update_into(&belief, a_r.index(), xi, 0, &mut probs)
                .unwrap();
            belief = Belief::from_raw(xi, std::mem::take(&mut probs));
            assert!((p - pm).abs() < 1e-12);
            assert_close(
                &next_b,
                &hidden_of(&dm, &belief),
                &format!("step {step_no}"),
            );
            assert!(next_b[g.hidden_index(t, step.next.y)] > 0.0);
            b = next_b;
            state = step.next;
        }
        assert!(
            g.type_probability(&b, t) > 0.5,
            "type {t} after an episode: {b:?}"
        );
    }
}

proptest! {
    // A fixed seed and no persisted failures: the same cases on every run and machine.
    #![proptest_config(ProptestConfig {
        cases: 24,
        rng_seed: proptest::test_runner::RngSeed::Fixed(2009),
        failure_persistence: None,
        ..ProptestConfig::default()
    })]

    /// On random small scenarios with random types, the builder equals the oracle and the
    /// generative model the MOMDP.
    #[test]
    fn random_typed_scenarios_agree(
        s in small_scenario(),
        noise in prop_oneof![Just(0.0), 0.0f64..0.3],
        switch in 0.0f64..0.5,
        second in 0usize..3,
    ) {
        prop_assume!(s.is_some(), "an invalid scenario");
        let mut s = s.expect("assumed");
        prop_assume!(s.objects.len() <= 3, "more than three objects");
        let kind = [
            TypeKind::ClosestFirst { noise },
            TypeKind::Random,
            TypeKind::Fickle { switch, noise },
        ][second].clone();
        s.human_types = vec![
            ty("a", 1.0, TypeKind::Boltzmann(s.human_model.clone())),
            ty("b", 0.5, kind),
            ty("c", 0.25, TypeKind::Fickle { switch: 1.0 - switch, noise: 0.1 }),
        ];
        let dm = DomainModel::new(s).unwrap();
        assert_matches_direct(&dm);
        check_every_row(&dm);
    }
}
