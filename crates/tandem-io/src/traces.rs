//! Recorded episodes (`tandem simulate --traces`, the studio's export): JSON lines read
//! within limits and checked against their scenario, with the file, line and column of
//! whatever is wrong.

use std::path::Path;

use tandem_humans::record::{Episode, RecordError, parse_episodes_bytes};
use tandem_model::Domain;

use crate::Limits;
use crate::error::{Error, Result};
use crate::read::read_bounded;

/// Reads the episodes of every traces file in `paths`, each read within `limits`, checked
/// against `domain`'s scenario.
pub fn read_traces(
    paths: &[impl AsRef<Path>],
    domain: &Domain,
    limits: &Limits,
) -> Result<Vec<Episode>> {
    let name = &domain.scenario().name;
    let mut episodes = Vec::new();
    for path in paths {
        let path = path.as_ref();
        let shown = path.display().to_string();
        let not_traces = format!("{shown} is not a traces file of {name}");
        let bytes = read_bounded(path, limits)?;
        let read = parse_episodes_bytes(&bytes, domain).map_err(|e| {
            let error = Error::caused(&not_traces, &e).in_file(&shown);
            match e {
                RecordError::Json { line, column, .. } | RecordError::NotUtf8 { line, column } => {
                    error.at(line, column)
                }
                _ => error.located_in_message(),
            }
        })?;
        episodes.extend(read);
    }
    Ok(episodes)
}
