//! Replays: a recorded episode stepped through on the page (`/replay/EPISODE`), from the
//! database (`N-E`: participant number N's episode E) or from a traces file that `tandem
//! serve --replay FILE` was given (`file-K`: its K-th episode, from 1), read through
//! `tandem-io` and checked against one of the study's scenarios.

use std::path::Path;

use serde_json::{Value, json};
use tandem_humans::record::RecordedX;
use tandem_io::{Error, Limits, Result, read_traces};
use tandem_model::Intention;

use crate::condition::Condition;
use crate::session::event_keys;
use crate::store::StoredEpisode;

/// The replays of a traces file, by key.
#[derive(Default)]
pub struct Replays {
    episodes: Vec<(String, Value)>,
}

impl Replays {
    /// No file.
    pub fn none() -> Replays {
        Replays::default()
    }

    /// The episodes of the traces file `path`, read against the first of the study's
    /// scenarios that they are of.
    pub fn load(path: &Path, conditions: &[Condition], limits: &Limits) -> Result<Replays> {
        let mut first_error = None;
        for c in conditions {
            let domain = c.domain();
            match read_traces(&[path], domain, limits) {
                Ok(episodes) => {
                    let episodes = episodes
                        .iter()
                        .enumerate()
                        .map(|(i, e)| {
                            let mut frames: Vec<Value> = e
                                .steps
                                .iter()
                                .map(|s| json!(RecordedX::of(domain, s.x)))
                                .collect();
                            frames.push(json!(RecordedX::of(domain, e.end)));
                            let steps: Vec<Value> = e
                                .steps
                                .iter()
                                .map(|s| {
                                    let (_, events) =
                                        domain.resolve(s.x, Intention::None, s.robot, s.human);
                                    json!({
                                        "human": s.human.name(),
                                        "robot": s.robot.name(),
                                        "events": event_keys(events),
                                        "reward": domain.reward(events),
                                    })
                                })
                                .collect();
                            let key = format!("file-{}", i + 1);
                            let title = format!(
                                "{}, line {}{}",
                                path.display(),
                                e.line,
                                e.human.map(|h| format!(" (human {h})")).unwrap_or_default()
                            );
                            let value = json!({
                                "key": key,
                                "title": title,
                                "layout": c.layout,
                                "frames": frames,
                                "steps": steps,
                                "note": "events recomputed from the file's moves; a traces \
                                         file does not record the human's intention, so \
                                         took_intended is not shown",
                            });
                            (key, value)
                        })
                        .collect();
                    return Ok(Replays { episodes });
                }
                Err(e) => {
                    first_error.get_or_insert(e);
                }
            }
        }
        Err(first_error
            .unwrap_or_else(|| Error::usage("the study has no condition"))
            .context(format!(
                "--replay {}: the traces must be of one of the study's scenarios",
                path.display()
            )))
    }

    /// The keys, in file order.
    pub fn keys(&self) -> Vec<&str> {
        self.episodes.iter().map(|(k, _)| k.as_str()).collect()
    }

    /// A replay by key.
    pub fn get(&self, key: &str) -> Option<&Value> {
        self.episodes.iter().find(|(k, _)| k == key).map(|(_, v)| v)
    }
}

/// The replay of an episode from the database.
pub fn of_stored(e: &StoredEpisode, layout: &Value) -> Value {
    let r = &e.record;
    let mut frames: Vec<Value> = r.steps.iter().map(|s| json!(s.x)).collect();
    frames.push(json!(r.end));
    let steps: Vec<Value> = r
        .steps
        .iter()
        .zip(&e.events)
        .zip(&e.rewards)
        .map(|((s, ev), reward)| {
            json!({
                "human": s.human.name(),
                "robot": s.robot.name(),
                "events": ev,
                "reward": reward,
            })
        })
        .collect();
    json!({
        "key": format!("{}-{}", e.number, e.episode),
        "title": format!(
            "participant {}, episode {} (condition {}, robot {}){}",
            r.study.participant.as_deref().unwrap_or("?"),
            e.episode + 1,
            r.study.condition.as_deref().unwrap_or("?"),
            r.study.robot.as_deref().unwrap_or("?"),
            if e.finished { "" } else { ", still being played" }
        ),
        "layout": layout,
        "frames": frames,
        "steps": steps,
    })
}
