//! Reading an input file within limits: a regular file larger than the limit is refused by
//! its size before anything is read; a stream (a pipe, a FIFO, a device such as
//! `/dev/zero`) is read to at most the limit, in chunks between which an interrupt stops
//! the read.

use std::fs;
use std::io::{self, Read};
use std::path::Path;

use tandem_pomdp::Bytes;

use crate::Limits;
use crate::error::{Error, Result};

/// How much is read between two looks at the interrupt flag: a few milliseconds of reading.
const CHUNK: usize = 1 << 20;

/// Reads `path` within `limits` (its byte limit and its interrupt flag).
pub fn read_bounded(path: &Path, limits: &Limits) -> Result<Vec<u8>> {
    let shown = path.display().to_string();
    let fail = |message: String| Error::failure(message).in_file(&shown);
    let limit = limits.max_bytes;
    let meta = match fs::metadata(path) {
        Ok(m) => m,
        Err(e) if e.kind() == io::ErrorKind::NotFound => {
            if fs::symlink_metadata(path).is_ok() {
                return Err(fail(format!(
                    "cannot read {shown}: it is a symbolic link to a file that does not exist"
                )));
            }
            return Err(fail(format!("cannot read {shown}: no such file")));
        }
        // A link loop is `ELOOP`: "Too many levels of symbolic links".
        Err(e) => return Err(fail(format!("cannot read {shown}: {e}"))),
    };
    if meta.is_dir() {
        return Err(fail(format!("{shown} is a directory, not a file")));
    }
    if meta.is_file() && meta.len() > limit {
        return Err(fail(format!(
            "cannot read {shown}: it is {}, more than the limit of {} (raise it with {})",
            Bytes(meta.len()),
            Bytes(limit),
            limits.memory_setting()
        )));
    }
    let mut file = fs::File::open(path).map_err(|e| fail(format!("cannot read {shown}: {e}")))?;
    let mut bytes = Vec::with_capacity(if meta.is_file() {
        meta.len() as usize
    } else {
        0
    });
    // One byte past the limit tells a stream that ends at the limit from a longer one.
    let cap = limit.saturating_add(1);
    let mut chunk = vec![0u8; CHUNK];
    loop {
        if limits.interrupted() {
            return Err(Error::interrupted(format!(
                "interrupted while reading {shown}"
            )));
        }
        let room = usize::try_from(cap - bytes.len() as u64)
            .unwrap_or(usize::MAX)
            .min(CHUNK);
        if room == 0 {
            break;
        }
        match file.read(&mut chunk[..room]) {
            Ok(0) => break,
            Ok(n) => bytes.extend_from_slice(&chunk[..n]),
            Err(e) if e.kind() == io::ErrorKind::Interrupted => {}
            Err(e) => return Err(fail(format!("cannot read {shown}: {e}"))),
        }
    }
    if bytes.len() as u64 > limit {
        return Err(fail(format!(
            "cannot read {shown}: it goes on past the limit of {} (a stream is read to at most \
             {}; raise it to read more)",
            Bytes(limit),
            limits.memory_setting()
        )));
    }
    Ok(bytes)
}
