//! SARSOP's `.policy` files: a file as SARSOP writes it reads to the vectors it lists, a
//! written file reads back to the same vectors (and so the same values at b0), a file for
//! another model is refused, and every class of bad input has its message.

use tandem_pomdp::format::ParseOptions;
use tandem_pomdp::format::sarsop_policy::{
    read_sarsop_policy, read_sarsop_policy_with, to_sarsop_policy_string, vector_length,
};
use tandem_pomdp::{AlphaVectors, Momdp, Names, PomdpBuilder, parse_pomdp, value_at_initial};

const TIGER: &str = "discount: 0.95 values: reward states: tiger-left tiger-right
    actions: listen open-left open-right observations: tiger-left tiger-right
    start: 0.5 0.5
    T: listen identity  T: open-left uniform  T: open-right uniform
    O: listen 0.85 0.15 0.15 0.85  O: open-left uniform  O: open-right uniform
    R: listen : * : * : * -1
    R: open-left : tiger-left : * : * -100  R: open-left : tiger-right : * : * 10
    R: open-right : tiger-left : * : * 10  R: open-right : tiger-right : * : * -100";

fn tiger() -> Momdp {
    parse_pomdp(TIGER).unwrap()
}

/// The blind policies' vectors (always the same action), one per action and observed part,
/// by value iteration: a real, model-dependent set of vectors to write and read back.
fn blind_vectors(m: &Momdp) -> AlphaVectors {
    let (n_s, n_a) = (m.num_states(), m.num_actions());
    let mut alpha = vec![vec![0.0; n_s]; n_a];
    for _ in 0..500 {
        for (a, v) in alpha.iter_mut().enumerate() {
            let next: Vec<f64> = (0..n_s)
                .map(|s| {
                    let (ns, ps) = m.successors(s, a);
                    m.reward(s, a)
                        + m.discount()
                            * ns.iter()
                                .zip(ps)
                                .map(|(&n, &p)| p * v[n as usize])
                                .sum::<f64>()
                })
                .collect();
            *v = next;
        }
    }
    AlphaVectors::from_fn(m, |x, push| {
        for (a, v) in alpha.iter().enumerate() {
            push(a, &v[m.states_of(x)]);
        }
    })
}

/// A mixed model with observed parts of 1, 3 and 2 hidden values.
fn ragged() -> Momdp {
    let mut b = PomdpBuilder::new(Names::Count(6), Names::Count(2), Names::Count(1), 0.9)
        .observed_parts(
            Names::List(vec!["x0".into(), "x1".into(), "x2".into()]),
            vec![0, 1, 4, 6],
        );
    for s in 0..6 {
        b.transition(s, 0, (s + 1) % 6, 1.0);
        b.transition(s, 1, s, 1.0);
        b.reward(s, 0, s as f64);
        b.reward(s, 1, 1.0);
    }
    b.initial(1, 0.25).initial(3, 0.75);
    b.build().unwrap()
}

/// A policy for Tiger as SARSOP writes one: six significant digits, a space after each
/// number, one dense and one sparse vector per action.
const SARSOP_TIGER: &str = r#"<?xml version="1.0" encoding="ISO-8859-1"?>
<Policy version="0.1" type="value" model="Tiger.pomdp" xmlns:xsi="http://www.w3.org/2001/XMLSchema-instance" xsi:noNamespaceSchemaLocation="policyx.xsd">
<AlphaVector vectorLength="2" numObsValue="1" numVectors="3">
<Vector action="0" obsValue="0">19.3713 19.3713 </Vector>
<Vector action="1" obsValue="0">-81.5975 28.4265 </Vector>
<SparseVector action="2" obsValue="0"><Entry>0 28.4265</Entry><Entry>1 -81.5975</Entry></SparseVector>
</AlphaVector> </Policy>
"#;

#[test]
fn a_policy_as_sarsop_writes_it_reads_to_its_vectors() {
    let m = tiger();
    let v = read_sarsop_policy(SARSOP_TIGER, &m).unwrap();
    assert_eq!(v.num_observed(), 1);
    assert_eq!(v.count(0), 3);
    assert_eq!(v.vector(0, 0), (0, &[19.3713, 19.3713][..]));
    assert_eq!(v.vector(0, 1), (1, &[-81.5975, 28.4265][..]));
    assert_eq!(v.vector(0, 2), (2, &[28.4265, -81.5975][..]));
    // At b0 listening is best, worth SARSOP's 19.37.
    let b0 = m.initial_belief().unwrap();
    assert_eq!(v.action(&b0), Some(0));
    assert!((v.value(&b0).unwrap() - 19.3713).abs() < 1e-12);
}

#[test]
fn a_written_policy_reads_back_to_the_same_vectors_and_values() {
    for m in [tiger(), ragged()] {
        let original = blind_vectors(&m);
        let text = to_sarsop_policy_string(&original, &m, "model").unwrap();
        let back = read_sarsop_policy(&text, &m).unwrap();
        assert_eq!(back, original);
        let v0 = value_at_initial(&m, |b| original.value(b)).unwrap();
        let v1 = value_at_initial(&m, |b| back.value(b)).unwrap();
        assert_eq!(v0, v1);
    }
}

#[test]
fn a_ragged_model_writes_vectors_padded_to_the_largest_hidden_part() {
    let m = ragged();
    assert_eq!(vector_length(&m), 3);
    let v = AlphaVectors::from_fn(&m, |x, push| {
        let len = m.hidden_len(x);
        push(
            x % 2,
            &(0..len).map(|i| (10 * x + i) as f64).collect::<Vec<_>>(),
        );
    });
    let text = to_sarsop_policy_string(&v, &m, "ragged").unwrap();
    insta::assert_snapshot!(text);
    // The padding entries SARSOP would give (any finite value) are read and dropped.
    let from_sarsop = text.replace(
        "<Vector action=\"0\" obsValue=\"0\">0.0 0 0 </Vector>",
        "<Vector action=\"0\" obsValue=\"0\">0.0 -3.5 7 </Vector>",
    );
    assert_ne!(from_sarsop, text);
    assert_eq!(read_sarsop_policy(&from_sarsop, &m).unwrap(), v);
}

#[test]
fn a_policy_for_another_model_is_refused() {
    let text = to_sarsop_policy_string(&blind_vectors(&tiger()), &tiger(), "tiger").unwrap();
    // Another number of states.
    let e = read_sarsop_policy(&text, &ragged())
        .unwrap_err()
        .to_string();
    assert_eq!(
        e,
        "line 3, column 1: vectorLength is 2, but this model's vectors have 3 entries (its \
         hidden values per observed part, padded to the largest): is the policy for another \
         model?"
    );
    // The same states but fewer actions.
    let one_action = parse_pomdp(
        "discount: 0.95 values: reward states: 2 actions: 1 observations: 1 T: * identity",
    )
    .unwrap();
    let e = read_sarsop_policy(&text, &one_action)
        .unwrap_err()
        .to_string();
    assert_eq!(
        e,
        "line 5, column 1: action 1 is out of range: the model has 1 actions"
    );
    // A mixed model read against a flat one of the same vector length.
    let flat3 = parse_pomdp(
        "discount: 0.9 values: reward states: 3 actions: 2 observations: 1 T: * identity",
    )
    .unwrap();
    let ragged_text =
        to_sarsop_policy_string(&blind_vectors(&ragged()), &ragged(), "ragged").unwrap();
    let e = read_sarsop_policy(&ragged_text, &flat3)
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("numObsValue is 3, but this model has 1 observed values"),
        "{e}"
    );
    // Vectors that do not fit the model are not written.
    assert!(to_sarsop_policy_string(&blind_vectors(&tiger()), &ragged(), "x").is_err());
}

/// The message for a bad file read against Tiger.
fn error(src: &str) -> String {
    match read_sarsop_policy(src, &tiger()) {
        Ok(_) => panic!("accepted a bad file:\n{src}"),
        Err(e) => e.to_string(),
    }
}

#[test]
fn every_class_of_bad_input_names_its_line_and_column() {
    let with = |from: &str, to: &str| {
        assert!(SARSOP_TIGER.contains(from), "{from}");
        SARSOP_TIGER.replacen(from, to, 1)
    };
    let cases: Vec<(&str, String)> = vec![
        ("malformed XML", with("</AlphaVector>", "</AlphaVectors>")),
        ("wrong root", "<Polcy></Polcy>".to_string()),
        (
            "not a value policy",
            with("type=\"value\"", "type=\"graph\""),
        ),
        (
            "no AlphaVector",
            with(
                "<AlphaVector vectorLength=\"2\" numObsValue=\"1\" numVectors=\"3\">",
                "<Other>",
            )
            .replace("</AlphaVector>", "</Other>"),
        ),
        ("missing vectorLength", with("vectorLength=\"2\" ", "")),
        (
            "vectorLength not a number",
            with("vectorLength=\"2\"", "vectorLength=\"two\""),
        ),
        ("missing action", with("<Vector action=\"0\" ", "<Vector ")),
        (
            "obsValue out of range",
            with("action=\"1\" obsValue=\"0\"", "action=\"1\" obsValue=\"4\""),
        ),
        ("too few numbers", with("19.3713 19.3713 ", "19.3713 ")),
        ("not a number", with("-81.5975 28.4265 ", "-81.5975 x28 ")),
        ("not finite", with("-81.5975 28.4265 ", "-81.5975 inf ")),
        (
            "NaN in a sparse entry",
            with("<Entry>1 -81.5975</Entry>", "<Entry>1 nan</Entry>"),
        ),
        (
            "sparse index out of range",
            with("<Entry>1 -81.5975</Entry>", "<Entry>2 -81.5975</Entry>"),
        ),
        (
            "bad sparse entry",
            with("<Entry>1 -81.5975</Entry>", "<Entry>1</Entry>"),
        ),
        (
            "wrong element",
            with("<SparseVector action=\"2\"", "<Dense action=\"2\"")
                .replace("</SparseVector>", "</Dense>"),
        ),
        (
            "numVectors disagrees",
            with("numVectors=\"3\"", "numVectors=\"4\""),
        ),
        (
            "unclosed",
            SARSOP_TIGER.replace("</AlphaVector> </Policy>", ""),
        ),
    ];
    let report: String = cases
        .iter()
        .map(|(name, src)| format!("{name}:\n    {}\n", error(src)))
        .collect();
    insta::assert_snapshot!(report);
}

#[test]
fn an_observed_part_without_vectors_is_refused_by_name() {
    let m = ragged();
    let v = blind_vectors(&m);
    let text = to_sarsop_policy_string(&v, &m, "ragged").unwrap();
    let without_x1: String = text
        .lines()
        .filter(|l| !l.contains("obsValue=\"1\""))
        .map(|l| format!("{l}\n"))
        .collect::<String>()
        .replace("numVectors=\"6\"", "numVectors=\"4\"");
    let e = read_sarsop_policy(&without_x1, &m).unwrap_err().to_string();
    assert_eq!(
        e,
        "line 8, column 1: observed value 1 (`x1`) has no vector: a policy must cover every \
         observed value"
    );
}

#[test]
fn vectors_over_the_memory_limit_are_refused() {
    let m = tiger();
    let e = read_sarsop_policy_with(SARSOP_TIGER, &m, &ParseOptions { max_bytes: 30 })
        .unwrap_err()
        .to_string();
    assert!(
        e.starts_with("line 5, column 1: the vectors would need about"),
        "{e}"
    );
}

/// SARSOP's own files (`../shared/sarsop/`, written by `pomdpsol`; its README gives what
/// SARSOP reported): the model, the policy and its text.
fn shared(model: &str, policy: &str) -> Option<(Momdp, AlphaVectors)> {
    let (Some(model_path), Some(policy_path)) = (
        if model.ends_with(".pomdpx") {
            tandem_testkit::shared_sarsop(model)
        } else {
            tandem_testkit::shared_pomdp(model)
        },
        tandem_testkit::shared_sarsop(policy),
    ) else {
        return None;
    };
    let text = std::fs::read_to_string(model_path).unwrap();
    let m = if model.ends_with(".pomdpx") {
        tandem_pomdp::parse_pomdpx(&text).unwrap()
    } else {
        parse_pomdp(&text).unwrap()
    };
    let bytes = std::fs::read(policy_path).unwrap();
    let v = tandem_pomdp::format::sarsop_policy::read_sarsop_policy_bytes(
        &bytes,
        &m,
        &ParseOptions::default(),
    )
    .unwrap_or_else(|e| panic!("{policy}: {e}"));
    Some((m, v))
}

/// The exact discounted return of acting on Tiger by `v` (tiger's belief after d net hears
/// on the left is `tiger_left(d)`), by dynamic programming over the beliefs Tiger reaches
/// (400 steps: the tail beyond is below 1e-5).
fn tiger_return(m: &Momdp, v: &AlphaVectors) -> f64 {
    tandem_testkit::tiger_value_of(400, &|d| {
        let left = tandem_testkit::tiger_left(d);
        let b = tandem_pomdp::Belief::new(m, 0, vec![left, 1.0 - left]).unwrap();
        let mut row = [0.0; 3];
        row[v.action(&b).unwrap()] = 1.0;
        row
    })
}

#[test]
fn sarsops_tiger_policy_is_worth_what_sarsop_reported_and_acts_optimally() {
    let Some((m, v)) = shared("tiger.95.POMDP", "tiger.95-sarsop.policy") else {
        return;
    };
    assert_eq!(v.count(0), 5);
    // SARSOP reported bounds at b0 of [19.3713, 19.3714]; its vectors are written to six
    // significant digits.
    let b0 = m.initial_belief().unwrap();
    let value = v.value(&b0).unwrap();
    assert!((19.3713 - 1e-6..=19.3714).contains(&value), "{value}");
    // Independently: the optimum by dynamic programming, and the return of acting on these
    // vectors, which a lower bound's greedy policy reaches at least.
    let optimum = tandem_testkit::tiger_optimum(400);
    let ret = tiger_return(&m, &v);
    assert!((optimum - value).abs() < 1e-3, "{optimum} vs {value}");
    assert!(ret >= value - 1e-3 && ret <= optimum + 1e-9, "{ret}");
}

/// SARSOP's `examples/POMDPX/Tiger.policy`, in the older plane format, read against the
/// `Tiger.pomdpx` beside it: five planes, worth Tiger's optimum.
#[test]
fn sarsops_plane_format_tiger_policy_reads_and_acts_optimally() {
    let Some((m, v)) = shared("Tiger.pomdpx", "Tiger.policy") else {
        return;
    };
    assert_eq!(v.count(0), 5);
    assert_eq!(v.vector(0, 1), (2, &[28.4025, -81.5975][..]));
    let b0 = m.initial_belief().unwrap();
    assert_eq!(v.value(&b0), Some(19.3711));
    assert_eq!(v.action(&b0), Some(0));
    let optimum = tandem_testkit::tiger_optimum(400);
    let ret = tiger_return(&m, &v);
    assert!((optimum - 19.3711).abs() < 1e-3, "{optimum}");
    assert!(ret >= 19.3711 - 1e-3 && ret <= optimum + 1e-9, "{ret}");
    // The same vectors as SARSOP's XML policy for the same problem, to its rounding.
    let Some((m95, xml)) = shared("tiger.95.POMDP", "tiger.95-sarsop.policy") else {
        return;
    };
    let b = m95.initial_belief().unwrap();
    assert!((xml.value(&b).unwrap() - 19.3711).abs() < 3e-4);
}

#[test]
fn sarsops_hallway_policy_is_worth_its_reported_lower_bound() {
    let Some((m, v)) = shared("Hallway.pomdp", "Hallway-sarsop-10s.policy") else {
        return;
    };
    assert_eq!(v.count(0), 139);
    // SARSOP reported [0.970911, 1.21949] after 10 s; its lower bound is these vectors'
    // value at b0 (six significant digits per entry), below FIB's 1.2894.
    let b0 = m.initial_belief().unwrap();
    let value = v.value(&b0).unwrap();
    assert!((value - 0.970911).abs() < 1e-5, "{value}");
    assert!(
        value <= 1.21949,
        "{value} above SARSOP's upper bound (and FIB's 1.2894 above it)"
    );
}

/// A Tiger policy in SARSOP's older plane format, as `examples/POMDPX/Tiger.policy` writes
/// one (comments, then the record).
const PLANES_TIGER: &str = r#"# A POMDP policy as lower bound planes.
# (comments run to the end of the line)

{
  policyType => "MaxPlanesLowerBoundWithObservedState",
  numPlanes => 2,
  planes => [
    {
      action => 2,
      observed state val => 0,
      numEntries => 2,
      entries => [
        0, 28.4025,
        1, -81.5975
      ]
    },
    {
      action => 0,
      observed state val => 0,
      numEntries => 2,
      entries => [
        0, 19.3711,
        1, 19.3711
      ]
    }
  ]
}
"#;

#[test]
fn a_plane_format_policy_reads_to_its_planes() {
    let m = tiger();
    let v = read_sarsop_policy(PLANES_TIGER, &m).unwrap();
    assert_eq!(v.count(0), 2);
    assert_eq!(v.vector(0, 0), (2, &[28.4025, -81.5975][..]));
    assert_eq!(v.vector(0, 1), (0, &[19.3711, 19.3711][..]));
    assert!(tandem_pomdp::format::sarsop_policy::is_sarsop_policy(
        PLANES_TIGER.as_bytes()
    ));
    assert!(!tandem_pomdp::format::sarsop_policy::is_sarsop_policy(
        b"TNDM\x00\x01"
    ));
}

/// A plane that leaves an entry out applies only to beliefs without that state; it is read
/// with the entry at min R / (1 - γ) (Tiger: -100 / 0.05 = -2000), a value no plan falls
/// below, so that it still wins where it applies and bounds its plan everywhere.
#[test]
fn a_partial_plane_is_read_with_the_lowest_value_for_its_missing_entries() {
    let m = tiger();
    let partial = PLANES_TIGER.replace(
        "numEntries => 2,\n      entries => [\n        0, 28.4025,\n        1, -81.5975\n      ]",
        "numEntries => 1,\n      entries => [\n        0, 28.4025\n      ]",
    );
    assert_ne!(partial, PLANES_TIGER);
    let v = read_sarsop_policy(&partial, &m).unwrap();
    assert_eq!(v.vector(0, 0), (2, &[28.4025, -100.0 / (1.0 - 0.95)][..]));
    // Where it applies (the tiger certainly on the left) it is the plane.
    let left = tandem_pomdp::Belief::new(&m, 0, vec![1.0, 0.0]).unwrap();
    assert_eq!((v.value(&left), v.action(&left)), (Some(28.4025), Some(2)));
    // Undiscounted, no value bounds every plan: refused by name.
    let concert = parse_pomdp(&TIGER.replace("discount: 0.95", "discount: 1.0")).unwrap();
    let e = read_sarsop_policy(&partial, &concert).unwrap_err();
    assert!(e.to_string().contains("leaves out entries"), "{e}");
}

#[test]
fn every_class_of_bad_plane_format_input_names_its_line_and_column() {
    let with = |from: &str, to: &str| {
        assert!(PLANES_TIGER.contains(from), "{from}");
        PLANES_TIGER.replacen(from, to, 1)
    };
    let cases: Vec<(&str, String)> = vec![
        ("neither format", "policy: tiger\n".to_string()),
        (
            "another policy type",
            with(
                "MaxPlanesLowerBoundWithObservedState",
                "MaxPlanesLowerBound",
            ),
        ),
        (
            "no policy type",
            with(
                "  policyType => \"MaxPlanesLowerBoundWithObservedState\",\n",
                "",
            ),
        ),
        ("unknown key", with("numPlanes", "numPlans")),
        (
            "key given twice",
            with("numPlanes => 2,", "numPlanes => 2, numPlanes => 2,"),
        ),
        (
            "numPlanes disagrees",
            with("numPlanes => 2", "numPlanes => 3"),
        ),
        (
            "numEntries disagrees",
            with("numEntries => 2", "numEntries => 3"),
        ),
        ("action out of range", with("action => 2", "action => 3")),
        (
            "observed value out of range",
            with("observed state val => 0", "observed state val => 1"),
        ),
        ("entry out of range", with("1, -81.5975", "2, -81.5975")),
        ("entry given twice", with("1, -81.5975", "0, -81.5975")),
        ("not a number", with("28.4025", "28.4x")),
        ("not finite", with("28.4025", "1e999")),
        ("a plane without an action", with("action => 2,\n", "")),
        ("unclosed", PLANES_TIGER.replace("  ]\n}\n", "")),
        ("content after the record", format!("{PLANES_TIGER}}}\n")),
        (
            "a policy type with control characters",
            with("MaxPlanesLowerBoundWithObservedState", "Max\u{1b}[2J\u{0}"),
        ),
    ];
    let m = tiger();
    let report: String = cases
        .iter()
        .map(|(name, src)| {
            let e = read_sarsop_policy(src, &m).unwrap_err().to_string();
            format!("{name}:\n    {e}\n")
        })
        .collect();
    insta::assert_snapshot!(report);
}
