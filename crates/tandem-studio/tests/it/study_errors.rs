//! Every field of the study file: a bad value gets a message that names the field (and its
//! line and column), snapshotted; and a study whose scenario or robot cannot be made is
//! refused at start-up naming its condition.

use std::path::Path;

use tandem_io::Limits;
use tandem_studio::Study;
use tandem_studio::condition::prepare;

const CONDITION: &str = "[[conditions]]\nname = \"a\"\n";

/// The message for the study `text`, read as `study.toml` from the current directory.
fn message(text: &str) -> String {
    match Study::parse(text, "study.toml", Path::new(".")) {
        Ok(_) => "(accepted)".to_string(),
        Err(e) => {
            // Every message names the file, and a place when there is one.
            assert_eq!(e.file.as_deref(), Some("study.toml"), "{}", e.message);
            assert!(e.is_usage(), "{}", e.message);
            if let (Some(l), Some(c)) = (e.line, e.column) {
                assert!(
                    e.message.contains(&format!("line {l}, column {c}")),
                    "{}",
                    e.message
                );
            }
            e.message
        }
    }
}

#[test]
fn every_bad_field_of_a_study_file_gets_a_message_naming_it() {
    let cases: Vec<(&str, String)> = vec![
        ("an unknown key", format!("titel = \"x\"\n{CONDITION}")),
        ("title not a string", format!("title = 3\n{CONDITION}")),
        ("title empty", format!("title = \"\"\n{CONDITION}")),
        (
            "instructions not a string",
            format!("instructions = 5\n{CONDITION}"),
        ),
        ("episodes 0", format!("episodes = 0\n{CONDITION}")),
        ("episodes too many", format!("episodes = 1001\n{CONDITION}")),
        (
            "episodes a string",
            format!("episodes = \"3\"\n{CONDITION}"),
        ),
        ("order misspelt", format!("order = \"latin\"\n{CONDITION}")),
        ("order a number", format!("order = 1\n{CONDITION}")),
        ("step misspelt", format!("step = \"ticks\"\n{CONDITION}")),
        (
            "tick without tick_ms",
            format!("step = \"tick\"\n{CONDITION}"),
        ),
        (
            "tick_ms too short",
            format!("step = \"tick\"\ntick_ms = 50\n{CONDITION}"),
        ),
        (
            "tick_ms with turn",
            format!("step = \"turn\"\ntick_ms = 500\n{CONDITION}"),
        ),
        ("tick_ms alone", format!("tick_ms = 500\n{CONDITION}")),
        (
            "completion_code empty",
            format!("completion_code = \"\"\n{CONDITION}"),
        ),
        (
            "completion_code two lines",
            format!("completion_code = \"a\\nb\"\n{CONDITION}"),
        ),
        (
            "completion_code a number",
            format!("completion_code = 7\n{CONDITION}"),
        ),
        ("seed negative", format!("seed = -1\n{CONDITION}")),
        ("rate_limit 0", format!("rate_limit = 0\n{CONDITION}")),
        (
            "rate_limit a string",
            format!("rate_limit = \"fast\"\n{CONDITION}"),
        ),
        ("sync misspelt", format!("sync = \"fsync\"\n{CONDITION}")),
        ("no conditions", "title = \"x\"\n".to_string()),
        ("conditions empty", "conditions = []\n".to_string()),
        (
            "a condition's unknown key",
            format!("{CONDITION}robots = \"qmdp\"\n"),
        ),
        (
            "a condition without a name",
            "[[conditions]]\nscenario = \"paper\"\n".to_string(),
        ),
        (
            "a condition's name empty",
            "[[conditions]]\nname = \"\"\n".to_string(),
        ),
        (
            "a condition's name with a slash",
            "[[conditions]]\nname = \"a/b\"\n".to_string(),
        ),
        (
            "two conditions of one name",
            format!("{CONDITION}{CONDITION}"),
        ),
        (
            "the second condition's scenario",
            format!("{CONDITION}[[conditions]]\nname = \"b\"\nscenario = 3\n"),
        ),
        ("scenario empty", format!("{CONDITION}scenario = \"\"\n")),
        ("robot misspelt", format!("{CONDITION}robot = \"qmpd\"\n")),
        ("robot a number", format!("{CONDITION}robot = 5\n")),
        (
            "robot table without solver",
            format!("{CONDITION}robot = {{ simulations = 3 }}\n"),
        ),
        (
            "robot solver misspelt",
            format!("{CONDITION}robot = {{ solver = \"onlin\" }}\n"),
        ),
        (
            "robot setting 0",
            format!("{CONDITION}robot = {{ solver = \"online\", simulations = 0 }}\n"),
        ),
        (
            "robot setting negative",
            format!("{CONDITION}robot = {{ solver = \"online\", depth = -2 }}\n"),
        ),
        (
            "robot setting for another solver",
            format!("{CONDITION}robot = {{ solver = \"qmdp\", simulations = 10 }}\n"),
        ),
        (
            "robot setting misspelt",
            format!("{CONDITION}robot = {{ solver = \"online\", simulation = 10 }}\n"),
        ),
        (
            "robot two settings that conflict",
            format!(
                "{CONDITION}robot = {{ solver = \"online\", simulations = 10, time_per_step = 5 }}\n"
            ),
        ),
        (
            "robot gap not a gap",
            format!("{CONDITION}robot = {{ solver = \"sarsop\", target_gap = \"wide\" }}\n"),
        ),
        (
            "robot epsilon for sarsop",
            format!("{CONDITION}robot = {{ solver = \"sarsop\", epsilon = 0.1 }}\n"),
        ),
        (
            "robot sweep misspelt",
            format!("{CONDITION}robot = {{ solver = \"value-iteration\", sweep = \"gauss\" }}\n"),
        ),
        (
            "robot decision_memory not a size",
            format!("{CONDITION}robot = {{ solver = \"online\", decision_memory = \"lots\" }}\n"),
        ),
        (
            "robot time_limit negative",
            format!("{CONDITION}robot = {{ solver = \"qmdp\", time_limit = -1 }}\n"),
        ),
        (
            "robot policy missing",
            format!("{CONDITION}robot = {{ policy = \"missing.policy\" }}\n"),
        ),
        (
            "robot policy with settings",
            format!("{CONDITION}robot = {{ policy = \"p\", seed = 1 }}\n"),
        ),
        (
            "show_belief a string",
            format!("{CONDITION}show_belief = \"yes\"\n"),
        ),
        ("not TOML", "[[conditions]\nname = \"a\"\n".to_string()),
        (
            "a good study",
            format!(
                "title = \"ok\"\norder = \"latin-square\"\nstep = \"tick\"\ntick_ms = 400\n{CONDITION}robot = {{ solver = \"online\", simulations = 200, decision_memory = \"64M\" }}\nshow_belief = true\n"
            ),
        ),
    ];
    let mut out = String::new();
    for (what, text) in &cases {
        out.push_str(&format!(
            "## {what}\n{}\n=> {}\n\n",
            text.trim_end(),
            message(text)
        ));
    }
    insta::assert_snapshot!(out);
}

#[test]
fn a_condition_whose_scenario_or_robot_cannot_be_made_is_refused_naming_it() {
    let interrupt = std::sync::Arc::new(std::sync::atomic::AtomicBool::new(false));
    let cases = [
        (
            "an unknown scenario",
            "[[conditions]]\nname = \"a\"\nscenario = \"grid-99\"\n",
        ),
        (
            "a missing scenario file",
            "[[conditions]]\nname = \"a\"\nscenario = \"nowhere.toml\"\n",
        ),
        (
            "a plain POMDP",
            "[[conditions]]\nname = \"a\"\nscenario = \"tiger.pomdp\"\n",
        ),
        (
            "a scenario too large to enumerate for qmdp",
            "[[conditions]]\nname = \"a\"\nscenario = \"grid-12\"\n",
        ),
    ];
    let dir = crate::common::scratch_dir("prepare");
    std::fs::write(dir.join("tiger.pomdp"), tandem_testkit::TIGER).unwrap();
    let mut out = String::new();
    for (what, text) in cases {
        let study = Study::parse(text, "study.toml", &dir).unwrap();
        let limits = Limits::new(50_000_000);
        let message = match prepare(&study, &limits, &interrupt, &mut |_| {}) {
            Ok(_) => "(accepted)".to_string(),
            Err(e) => e.message.replace(&dir.display().to_string(), "DIR"),
        };
        assert!(
            message.starts_with("condition a (conditions[0]): "),
            "{message}"
        );
        out.push_str(&format!("## {what}\n{text}=> {message}\n\n"));
    }
    insta::assert_snapshot!(out);
}
