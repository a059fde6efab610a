//! `tandem fit`: fitting human types to recorded episodes (`tandem simulate --traces`), and
//! the writing of those traces.

use std::io::Write;
use std::path::{Path, PathBuf};
use std::process::ExitCode;
use std::sync::atomic::AtomicBool;

use anyhow::{Context, Result};
use clap::Args;
use indicatif::ProgressBar;
use serde_json::{Value, json};
use tandem_humans::HumanKind;
use tandem_humans::fit::{Fit, FitConfig, FitKind, fit};
use tandem_humans::record::parse_episodes;
use tandem_model::{Domain, Scenario};
use tandem_pomdp::Policy;
use tandem_sim::{BatchConfig, BatchResult, DomainWorld, episode_record, run_batch_traced};

use crate::UsageError;
use crate::load::{Model, write_atomic};
use crate::render;

/// `tandem fit`.
#[derive(Debug, Args)]
pub struct FitArgs {
    /// The scenario the episodes were recorded on: an embedded name or a scenario TOML file.
    pub scenario: String,
    /// Traces files (JSON lines, one episode a line, as `tandem simulate --traces` writes).
    #[arg(required = true, value_name = "TRACES")]
    pub traces: Vec<PathBuf>,
    /// The number of types K, fitted by EM over episodes when above 1.
    #[arg(long, value_name = "K", default_value_t = 1)]
    pub types: usize,
    /// The kinds a type may take, comma-separated: boltzmann, closest-first, random, fickle.
    #[arg(
        long,
        value_name = "KINDS",
        value_delimiter = ',',
        default_value = "boltzmann,closest-first,random"
    )]
    pub kinds: Vec<FitKind>,
    /// The seed of the starts of several types of one kind.
    #[arg(long, value_name = "S", default_value_t = 0)]
    pub seed: u64,
    /// Where to write the scenario with the fitted `[[human_types]]` (a scenario file that
    /// `tandem solve` takes), atomically.
    #[arg(short, long, value_name = "FILE")]
    pub output: PathBuf,
    /// Print one JSON object instead of text.
    #[arg(long)]
    pub json: bool,
}

/// Reads a scenario named on the command line: an embedded name or a TOML file.
fn scenario(spec: &str) -> Result<Scenario> {
    if let Ok(s) = Scenario::embedded(spec) {
        return Ok(s);
    }
    let path = Path::new(spec);
    if !path.exists() {
        return Err(UsageError(format!(
            "`{spec}` is neither an embedded scenario nor a file (`tandem scenarios` lists the \
             embedded ones)"
        ))
        .into());
    }
    let text =
        std::fs::read_to_string(path).with_context(|| format!("cannot read {}", path.display()))?;
    Scenario::from_toml(&text)
        .with_context(|| format!("{} is not a valid scenario", path.display()))
}

/// Runs `tandem fit`.
pub fn run(args: FitArgs) -> Result<ExitCode> {
    let scenario = scenario(&args.scenario)?;
    let domain = Domain::new(scenario.clone())?;
    let mut episodes = Vec::new();
    for path in &args.traces {
        let text = std::fs::read_to_string(path)
            .with_context(|| format!("cannot read {}", path.display()))?;
        let read = parse_episodes(&text, &domain).with_context(|| {
            format!(
                "{} is not a traces file of {}",
                path.display(),
                scenario.name
            )
        })?;
        episodes.extend(read);
    }
    let config = FitConfig {
        seed: args.seed,
        ..FitConfig::new(args.types, args.kinds.clone())
    };
    let fitted = fit(&domain, &episodes, &config).map_err(|e| UsageError(e.to_string()))?;
    let mut typed = scenario.clone();
    typed.human_types = fitted.human_types();
    typed.validate()?;
    let text = format!("{}{}", header(&fitted, &args), typed.to_toml());
    write_atomic(&args.output, |f| f.write_all(text.as_bytes()))?;
    if args.json {
        let v = fit_json(&fitted, &typed, &args);
        let mut out = std::io::stdout().lock();
        serde_json::to_writer_pretty(&mut out, &v)?;
        writeln!(out)?;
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

/// A batch of a scenario's episodes whose records go, one JSON line each, to `path`
/// (atomically, after the batch; an interrupted batch writes the episodes it finished).
pub fn batch_with_traces(
    model: &Model,
    policy: &dyn Policy,
    human: Option<HumanKind>,
    config: BatchConfig,
    bar: &ProgressBar,
    interrupt: &AtomicBool,
    path: &Path,
) -> Result<BatchResult> {
    let (Some(domain), Some(human)) = (model.domain(), human) else {
        return Err(UsageError(format!(
            "--traces applies to scenarios only; {} is a plain POMDP with no human",
            model.label()
        ))
        .into());
    };
    let momdp = model.momdp();
    let progress = |n: u64| bar.set_position(n);
    let d = domain.domain();
    let (result, lines) = run_batch_traced(
        || DomainWorld::of_kind(domain, momdp, human),
        policy,
        config,
        &progress,
        Some(interrupt),
        &|_, trace| {
            episode_record(d, trace, Some(human))
                .map(|r| serde_json::to_string(&r).expect("records serialise"))
        },
    )?;
    write_atomic(path, |f| {
        let mut w = std::io::BufWriter::new(f);
        for line in lines.iter().filter_map(|(_, l)| l.as_ref()) {
            writeln!(w, "{line}")?;
        }
        w.flush()
    })?;
    Ok(result)
}
