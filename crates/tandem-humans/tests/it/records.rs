//! Recorded episodes: a record reads back as written, and a record that does not belong
//! to the scenario is refused naming its line and step.

use tandem_humans::HumanKind;
use tandem_humans::record::{EpisodeRecord, RecordError, parse_episodes, parse_episodes_bytes};
use tandem_model::{Domain, Scenario};

use crate::fitting::recorded;

fn paper() -> Domain {
    Domain::new(Scenario::embedded("paper").unwrap()).unwrap()
}

/// Three episodes of the model human as JSON lines.
fn lines() -> Vec<String> {
    let s = Scenario::embedded("paper").unwrap();
    let d = paper();
    recorded(&s, HumanKind::Model, 3, 4, 30)
        .iter()
        .map(|e| {
            let r = EpisodeRecord {
                scenario: "paper".into(),
                seed: Some(4),
                episode: None,
                human: Some(HumanKind::Fickle { switch: 0.2 }),
                human_model: None,
                study: Default::default(),
                steps: e
                    .steps
                    .iter()
                    .map(|s| tandem_humans::record::RecordedStep {
                        x: tandem_humans::record::RecordedX::of(&d, s.x),
                        human: s.human,
                        robot: s.robot,
                    })
                    .collect(),
                end: tandem_humans::record::RecordedX::of(&d, e.end),
            };
            serde_json::to_string(&r).unwrap()
        })
        .collect()
}

#[test]
fn a_record_reads_back_as_written() {
    let text = lines().join("\n\n");
    let episodes = parse_episodes(&text, &paper()).unwrap();
    assert_eq!(episodes.len(), 3);
    assert_eq!(
        episodes.iter().map(|e| e.line).collect::<Vec<_>>(),
        [1, 3, 5]
    );
    assert_eq!(episodes[0].human, Some(HumanKind::Fickle { switch: 0.2 }));
    let first: serde_json::Value = serde_json::from_str(&lines()[0]).unwrap();
    assert_eq!(first["steps"][0]["x"]["robot"], serde_json::json!([4, 4]));
    assert_eq!(first["steps"][0]["x"]["objects"], "fff");
    assert_eq!(
        first["human"],
        serde_json::json!({"kind": "fickle", "switch": 0.2})
    );
}

#[test]
fn records_that_do_not_belong_are_refused_with_their_line_and_step() {
    let good = lines();
    let with = |line: usize, f: &dyn Fn(&str) -> String| -> String {
        let mut l = good.clone();
        l[line] = f(&l[line]);
        let text = l.join("\n");
        match parse_episodes(&text, &paper()) {
            Ok(_) => panic!("accepted"),
            Err(e) => e.to_string(),
        }
    };
    let cases: Vec<(&str, String)> = vec![
        (
            "another scenario",
            with(1, &|l| {
                l.replace("\"scenario\":\"paper\"", "\"scenario\":\"grid-3\"")
            }),
        ),
        ("not JSON", with(2, &|l| l[..l.len() / 2].to_string())),
        (
            "an unknown action",
            with(0, &|l| l.replacen("\"human\":\"", "\"human\":\"up", 1)),
        ),
        (
            "a cell off the grid",
            with(1, &|l| l.replacen("\"robot\":[4,4]", "\"robot\":[9,4]", 1)),
        ),
        (
            "a start elsewhere",
            with(1, &|l| l.replacen("\"robot\":[4,4]", "\"robot\":[3,4]", 1)),
        ),
        (
            "a wrong number of objects",
            with(0, &|l| {
                l.replacen("\"objects\":\"fff\"", "\"objects\":\"ff\"", 1)
            }),
        ),
        (
            "an x that does not follow",
            with(0, &|l| {
                // The robot's first recorded move swapped for another.
                let at = l.find("\"robot\":\"").unwrap() + 9;
                let end = at + l[at..].find('"').unwrap();
                let other = if &l[at..end] == "wait" {
                    "north"
                } else {
                    "wait"
                };
                format!("{}{other}{}", &l[..at], &l[end..])
            }),
        ),
    ];
    let report: String = cases
        .iter()
        .map(|(name, msg)| format!("{name}:\n    {msg}\n"))
        .collect();
    insta::assert_snapshot!(report);
    assert_eq!(parse_episodes("\n\n", &paper()), Err(RecordError::Empty));
}

/// Regression (issue 24): a traces file with a byte-order mark read as invalid JSON at
/// line 1; a Latin-1 file got no place; columns counted bytes; control characters from the
/// file reached the message raw.
#[test]
fn a_bom_latin_1_wide_characters_and_control_characters_get_their_place() {
    let good = lines().join("\n");
    // A BOM is skipped.
    let bom = format!("\u{feff}{good}");
    assert_eq!(
        parse_episodes_bytes(bom.as_bytes(), &paper()).unwrap(),
        parse_episodes(&good, &paper()).unwrap()
    );
    assert_eq!(
        parse_episodes(&bom, &paper()).unwrap(),
        parse_episodes(&good, &paper()).unwrap()
    );
    // Latin-1: `é` as the single byte 0xE9 on the second line, after 14 characters.
    let mut latin = good.clone().into_bytes();
    let second = latin.iter().position(|&b| b == b'\n').unwrap() + 1;
    latin[second + 14] = 0xe9;
    assert_eq!(
        parse_episodes_bytes(&latin, &paper()),
        Err(RecordError::NotUtf8 {
            line: 2,
            column: 15
        })
    );
    // A column counts characters: the bad token after a scenario name with two `é`.
    let wide = good.replacen("\"scenario\":\"paper\"", "\"scenario\":\"éé\",x", 1);
    let e = parse_episodes(&wide, &paper()).unwrap_err();
    let RecordError::Json { line, column, .. } = e else {
        panic!("{e}");
    };
    assert_eq!((line, column), (1, 18));
    // ESC and NUL from the file are shown escaped.
    let hostile = good.replacen(
        "\"scenario\":\"paper\"",
        "\"scenario\":\"p\\u001b[2J\\u0000\"",
        1,
    );
    let e = parse_episodes(&hostile, &paper()).unwrap_err().to_string();
    assert!(e.contains("`p\\u{1b}[2J\\0`"), "{e}");
    assert!(!e.contains('\u{1b}') && !e.contains('\0'), "{e:?}");
}
