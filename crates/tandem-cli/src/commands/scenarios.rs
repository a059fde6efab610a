//! `tandem scenarios` and `tandem scenario`: the embedded scenarios, and one as TOML.

use std::process::ExitCode;

use anyhow::Result;
use tandem_model::Scenario;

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
