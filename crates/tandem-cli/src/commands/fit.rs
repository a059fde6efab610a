//! `tandem fit`: fitting human types to recorded episodes (`tandem simulate --traces`, the
//! studio's export), written as a scenario with `[[human_types]]`.

use std::process::ExitCode;
use std::sync::Arc;
use std::sync::atomic::AtomicBool;

use anyhow::Result;
use serde_json::{Value, json};
use tandem_humans::fit::{Fit, FitConfig, fit as fit_types};
use tandem_io::{Output, load_scenario, model_file, read_traces};
use tandem_model::{Domain, Scenario};

use super::{limits, print_json};
use crate::UsageError;
use crate::cli::FitArgs;
use crate::render;

/// Runs `tandem fit`: the output is checked against the scenario file and every traces file
/// before anything is read.
pub fn fit(args: FitArgs, interrupt: Arc<AtomicBool>) -> Result<ExitCode> {
    let output = Output::flag("-o", &args.output);
    output.check(
        model_file(Some(&args.scenario))
            .into_iter()
            .chain(args.traces.iter().cloned()),
    )?;
    let limits = limits(args.max_memory, &interrupt);
    let scenario = load_scenario(&args.scenario, &limits)?;
    let domain = Domain::new(scenario.clone())?;
    let episodes = read_traces(&args.traces, &domain, &limits)?;
    let config = FitConfig {
        seed: args.seed,
        ..FitConfig::new(args.types, args.kinds.clone())
    };
    let fitted = fit_types(&domain, &episodes, &config).map_err(|e| UsageError(e.to_string()))?;
    let mut typed = scenario.clone();
    typed.human_types = fitted.human_types();
    typed.validate()?;
    let text = format!("{}{}", header(&fitted, &args), typed.to_toml());
    output.write_bytes(text.as_bytes())?;
    if args.json {
        print_json(&fit_json(&fitted, &typed, &args))?;
    } else {
        print!("{}", fit_text(&fitted, &typed, &args));
    }
    Ok(ExitCode::SUCCESS)
}

/// The comment lines above the written scenario: what was fitted, and how well.
fn header(f: &Fit, args: &FitArgs) -> String {
    let files: Vec<String> = args
        .traces
        .iter()
        .map(|p| p.display().to_string())
        .collect();
    let mut out = format!(
        "# tandem fit: {} types fitted to {} episodes ({} human moves) of {}\n\
         # log-likelihood {:.4}, BIC {:.4}; kinds tried: {}\n",
        f.types.len(),
        f.episodes,
        f.moves,
        files.join(", "),
        f.log_likelihood,
        f.bic,
        args.kinds
            .iter()
            .map(|k| k.name())
            .collect::<Vec<_>>()
            .join(", ")
    );
    for (t, h) in f.types.iter().zip(f.human_types()) {
        let params: Vec<String> = t
            .parameters
            .iter()
            .map(|p| {
                format!(
                    "{} {:.4} [{:.4}, {:.4}]",
                    p.name, p.value, p.ci95[0], p.ci95[1]
                )
            })
            .collect();
        out.push_str(&format!(
            "# {}: weight {:.4} [{:.4}, {:.4}]{}{}\n",
            h.name,
            t.weight,
            t.weight_ci95[0],
            t.weight_ci95[1],
            if params.is_empty() { "" } else { "; " },
            params.join(", ")
        ));
    }
    out.push_str(
        "# (95% intervals from the observed information; see tandem-humans' fit module)\n\n",
    );
    out
}

fn fit_text(f: &Fit, typed: &Scenario, args: &FitArgs) -> String {
    let mut out = format!(
        "{}: {} episodes, {} human moves; {} type{} by maximum likelihood{}\n",
        typed.name,
        f.episodes,
        f.moves,
        f.types.len(),
        if f.types.len() == 1 { "" } else { "s" },
        if f.types.len() > 1 {
            format!(
                " (EM: {} iterations, {})",
                f.iterations,
                if f.converged {
                    "converged"
                } else {
                    "iteration limit"
                }
            )
        } else {
            String::new()
        }
    );
    out.push_str(&render::pairs(&[
        ("log-likelihood", format!("{:.4}", f.log_likelihood)),
        ("BIC", format!("{:.4}", f.bic)),
    ]));
    let rows: Vec<Vec<String>> = f
        .candidates
        .iter()
        .map(|c| {
            vec![
                c.kinds
                    .iter()
                    .map(|k| k.name())
                    .collect::<Vec<_>>()
                    .join(" + "),
                format!("{:.4}", c.log_likelihood),
                format!("{:.4}", c.bic),
            ]
        })
        .collect();
    out.push_str("\nkinds tried (the lowest BIC is kept):\n");
    out.push_str(&render::table(&["kinds", "log-likelihood", "BIC"], &rows));
    for (t, h) in f.types.iter().zip(&typed.human_types) {
        out.push_str(&format!(
            "\ntype {} ({}): weight {:.4}, 95% interval [{:.4}, {:.4}], {:.1} episodes\n",
            h.name, t.kind, t.weight, t.weight_ci95[0], t.weight_ci95[1], t.episodes
        ));
        if !t.parameters.is_empty() {
            let rows: Vec<Vec<String>> = t
                .parameters
                .iter()
                .map(|p| {
                    vec![
                        p.name.to_string(),
                        format!("{:.4}", p.value),
                        format!("{:.4}", p.std_error),
                        format!("[{:.4}, {:.4}]", p.ci95[0], p.ci95[1]),
                    ]
                })
                .collect();
            out.push_str(&render::table(
                &["parameter", "estimate", "std error", "95% interval"],
                &rows,
            ));
        }
    }
    out.push_str(&format!(
        "\nwrote {} (the scenario with these [[human_types]]; `tandem solve {} --solver qmdp`)\n",
        args.output.display(),
        args.output.display()
    ));
    out
}

fn fit_json(f: &Fit, typed: &Scenario, args: &FitArgs) -> Value {
    let types: Vec<Value> = f
        .types
        .iter()
        .zip(&typed.human_types)
        .map(|(t, h)| {
            let mut params = serde_json::Map::new();
            for p in &t.parameters {
                params.insert(
                    p.name.to_string(),
                    json!({ "value": p.value, "std_error": finite(p.std_error), "ci95": p.ci95 }),
                );
            }
            json!({
                "name": h.name,
                "kind": t.kind.name(),
                "weight": t.weight,
                "weight_ci95": t.weight_ci95,
                "episodes": t.episodes,
                "parameters": params,
            })
        })
        .collect();
    let candidates: Vec<Value> = f
        .candidates
        .iter()
        .map(|c| {
            json!({
                "kinds": c.kinds.iter().map(|k| k.name()).collect::<Vec<_>>(),
                "log_likelihood": c.log_likelihood,
                "bic": c.bic,
                "iterations": c.iterations,
                "converged": c.converged,
            })
        })
        .collect();
    json!({
        "scenario": typed.name,
        "traces": args.traces.iter().map(|p| p.display().to_string()).collect::<Vec<_>>(),
        "episodes": f.episodes,
        "moves": f.moves,
        "log_likelihood": f.log_likelihood,
        "bic": f.bic,
        "iterations": f.iterations,
        "converged": f.converged,
        "seed": args.seed,
        "types": types,
        "candidates": candidates,
        "output": args.output.display().to_string(),
    })
}

/// JSON has no infinity: an undetermined standard error is `null`.
fn finite(v: f64) -> Value {
    if v.is_finite() { json!(v) } else { Value::Null }
}
