//! `tandem info`: a model's sizes, and for a scenario a drawing of its grid; for one too
//! large to enumerate, upper bounds computed without enumerating.

use std::process::ExitCode;
use std::sync::Arc;
use std::sync::atomic::AtomicBool;

use anyhow::Result;
use serde_json::{Value, json};
use tandem_io::{Enumerate, Model};
use tandem_pomdp::Bytes;

use super::{model_as, print_json};
use crate::cli::InfoArgs;
use crate::render;

pub fn info(args: InfoArgs, interrupt: Arc<AtomicBool>) -> Result<ExitCode> {
    let model = model_as(&args.model, Enumerate::IfItFits, &interrupt)?;
    if let Model::Generative { planner, stats, .. } = &model {
        return info_unenumerated(&model, planner.generative().domain(), stats, args.json);
    }
    let m = model.momdp()?;
    let mmdp_states = model.domain().map(|d| d.mmdp().num_states());
    if args.json {
        let mut v = json!({
            "model": model.label(),
            "kind": if model.domain().is_some() { "scenario" } else { "pomdp" },
            "observed_states": m.num_observed(),
            "states": m.num_states(),
            "actions": m.num_actions(),
            "observations": m.num_observations(),
            "transitions": m.num_transitions(),
            "bytes": m.bytes(),
            "discount": m.discount(),
        });
        if let Some(n) = mmdp_states {
            v["mmdp_states"] = json!(n);
        }
        if let Some(types) = human_types_json(&model) {
            v["human_types"] = types;
        }
        print_json(&v)?;
        return Ok(ExitCode::SUCCESS);
    }
    println!("{}", model.label());
    if let Some(d) = model.domain() {
        print!("{}", render::scenario_grid(d.domain()));
        println!("R robot start, H human start, (i) object i, [B] box, ### wall");
    }
    let mut rows = vec![
        ("observed parts |X|", m.num_observed().to_string()),
        ("states |S|", m.num_states().to_string()),
        ("actions", m.num_actions().to_string()),
        ("observations", m.num_observations().to_string()),
        ("transitions", m.num_transitions().to_string()),
        ("memory", Bytes(m.bytes() as u64).to_string()),
        ("discount", m.discount().to_string()),
    ];
    if let Some(n) = mmdp_states {
        rows.push(("MMDP states", n.to_string()));
    }
    if let Some(d) = model
        .domain()
        .filter(|d| !d.domain().scenario().human_types.is_empty())
    {
        let d = d.domain();
        rows.push((
            "hidden values per x",
            format!("{} types × {} intentions", d.num_types(), d.objects() + 1),
        ));
        for t in 0..d.num_types() {
            let h = d.human_type(t);
            rows.push((
                if t == 0 { "human types" } else { "" },
                format!("{} (prior {:.4}): {}", h.name, h.prior, h.kind),
            ));
        }
    }
    print!("{}", render::pairs(&rows));
    Ok(ExitCode::SUCCESS)
}

/// `info` for a scenario too large to enumerate: its sizes from upper bounds computed
/// without enumerating.
fn info_unenumerated(
    model: &Model,
    domain: &tandem_model::Domain,
    stats: &tandem_model::ScenarioStats,
    json: bool,
) -> Result<ExitCode> {
    let discount = domain.scenario().discount;
    if json {
        print_json(&json!({
            "model": model.label(),
            "kind": "scenario",
            "enumerated": false,
            "cells": stats.cells,
            "objects": stats.objects,
            "hidden_values": stats.hidden_values,
            "observed_states_bound": stats.observed_bound,
            "states_bound": stats.states_bound,
            "transitions_bound": stats.transitions_bound,
            "bytes_bound": stats.momdp_bytes_bound,
            "actions": tandem_model::ACTIONS,
            "discount": discount,
        }))?;
        return Ok(ExitCode::SUCCESS);
    }
    println!("{}", model.label());
    print!("{}", render::scenario_grid(domain));
    println!("R robot start, H human start, (i) object i, [B] box, ### wall");
    let rows = vec![
        ("cells", stats.cells.to_string()),
        ("objects", stats.objects.to_string()),
        ("hidden values per x", stats.hidden_values.to_string()),
        (
            "observed parts |X|",
            format!("at most {}", stats.observed_bound),
        ),
        ("states |S|", format!("at most {}", stats.states_bound)),
        (
            "transitions",
            format!("at most {}", stats.transitions_bound),
        ),
        (
            "memory if enumerated",
            format!("at most {}", Bytes(stats.momdp_bytes_bound)),
        ),
        ("actions", tandem_model::ACTIONS.to_string()),
        ("discount", discount.to_string()),
    ];
    print!("{}", render::pairs(&rows));
    println!(
        "not enumerated (above --max-memory): plan online with `--solver belief-tree`, or run \
         `--baseline greedy`"
    );
    Ok(ExitCode::SUCCESS)
}

/// A scenario's `[[human_types]]` for `info --json` (priors normalised); `None` without.
fn human_types_json(model: &Model) -> Option<Value> {
    let d = model.domain()?.domain();
    if d.scenario().human_types.is_empty() {
        return None;
    }
    let types: Vec<Value> = (0..d.num_types())
        .map(|t| {
            let h = d.human_type(t);
            let mut v = json!({ "name": h.name, "prior": h.prior, "kind": h.kind.name() });
            for (key, value) in h.kind.parameters() {
                v[key] = json!(value);
            }
            v
        })
        .collect();
    Some(Value::Array(types))
}
