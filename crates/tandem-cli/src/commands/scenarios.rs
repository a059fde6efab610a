//! `tandem scenarios`, `tandem scenario` and `tandem solvers`: the embedded scenarios, one
//! as TOML, and the solver catalog (every name, description and setting from the catalog
//! itself, so that a new solver shows here without touching this crate).

use std::process::ExitCode;

use anyhow::Result;
use tandem_model::Scenario;

use serde_json::json;
use tandem_solvers::SolverKind;

use super::print_json;
use crate::UsageError;
use crate::render;

pub fn scenarios() -> Result<ExitCode> {
    let mut rows = Vec::new();
    for name in Scenario::embedded_names() {
        let s = Scenario::embedded(&name).expect("embedded names are valid");
        rows.push(vec![
            name.clone(),
            format!("{}×{}", s.width, s.height),
            s.objects.len().to_string(),
            s.walls.len().to_string(),
            if name == "paper" {
                "the paper's setting (= grid-5)".to_string()
            } else {
                String::new()
            },
        ]);
    }
    print!(
        "{}",
        render::table(&["scenario", "grid", "objects", "walls", ""], &rows)
    );
    Ok(ExitCode::SUCCESS)
}

pub fn scenario(name: &str) -> Result<ExitCode> {
    let s = Scenario::embedded(name).map_err(|e| UsageError(e.to_string()))?;
    print!("{}", s.to_toml());
    Ok(ExitCode::SUCCESS)
}

/// `tandem solvers`: the catalog, a row per solver with its settings' flags.
pub fn solvers(as_json: bool) -> Result<ExitCode> {
    let catalog: Vec<(&str, SolverKind)> = SolverKind::NAMES
        .iter()
        .filter_map(|&name| SolverKind::from_name(name).map(|k| (name, k)))
        .collect();
    if as_json {
        let solvers: Vec<_> = catalog
            .iter()
            .map(|(name, kind)| {
                let settings: Vec<&str> = kind.settings().iter().map(|s| s.name()).collect();
                json!({
                    "name": name,
                    "aliases": kind.aliases(),
                    "description": kind.description(),
                    "settings": settings,
                })
            })
            .collect();
        print_json(&json!({ "solvers": solvers }))?;
        return Ok(ExitCode::SUCCESS);
    }
    let width = catalog.iter().map(|(n, _)| n.len()).max().unwrap_or(0) + 2;
    for (name, kind) in &catalog {
        let flags: Vec<String> = kind.settings().iter().map(|s| format!("--{s}")).collect();
        println!("{name:width$}{}", kind.description());
        for alias in kind.aliases() {
            println!("{:width$}also called {alias}", "");
        }
        println!("{:width$}settings: {}", "", flags.join(" "));
    }
    println!("(every solver also takes --max-iterations, --time-limit and --max-memory)");
    Ok(ExitCode::SUCCESS)
}
