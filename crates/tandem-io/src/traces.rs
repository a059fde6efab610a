//! Recorded episodes (`tandem simulate --traces`, the studio's export): JSON lines read
//! within limits and checked against their scenario, with the file, line and column of
//! whatever is wrong.

use std::path::Path;

use tandem_humans::record::{Episode, RecordError, parse_episodes};
use tandem_model::Domain;

use crate::Limits;
use crate::error::{Error, Result};
use crate::read::read_bounded;

/// The line and column (in characters) of byte `offset` of `bytes`.
fn line_column(bytes: &[u8], offset: usize) -> (usize, usize) {
    let before = &bytes[..offset];
    let line = before.iter().filter(|&&b| b == b'\n').count() + 1;
    let start = before
        .iter()
        .rposition(|&b| b == b'\n')
        .map_or(0, |i| i + 1);
    let column = String::from_utf8_lossy(&before[start..]).chars().count() + 1;
    (line, column)
}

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
        let body = bytes.strip_prefix(b"\xef\xbb\xbf").unwrap_or(&bytes);
        let skipped = bytes.len() - body.len();
        let text = std::str::from_utf8(body).map_err(|e| {
            let (line, column) = line_column(&bytes, skipped + e.valid_up_to());
            Error::failure(format!(
                "{not_traces}: line {line}, column {column}: not UTF-8 text (traces are JSON \
                 lines, UTF-8)"
            ))
            .in_file(&shown)
            .at(line, column)
        })?;
        let read = parse_episodes(text, domain).map_err(|e| {
            let error = Error::caused(&not_traces, &e).in_file(&shown);
            match e {
                RecordError::Json { line, column, .. } => {
                    // The byte-order mark is not a character of the first line.
                    error.at(line, column)
                }
                _ => error.located_in_message(),
            }
        })?;
        episodes.extend(read);
    }
    Ok(episodes)
}

#[cfg(test)]
mod tests {
    use super::line_column;

    #[test]
    fn places_count_characters_from_1() {
        let text = "ab\ncdé\nf".as_bytes();
        assert_eq!(line_column(text, 0), (1, 1));
        assert_eq!(line_column(text, 3), (2, 1));
        assert_eq!(line_column(text, text.len() - 1), (3, 1));
        // After the two-byte é: the column counts it once.
        assert_eq!(line_column(text, 7), (2, 4));
    }
}
