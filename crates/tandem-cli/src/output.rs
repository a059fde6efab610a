//! The one rule for output files (`-o`):
//!
//! - a regular file (new or existing) is written atomically: a temporary file beside it,
//!   fsync, rename; an existing file keeps its permissions and (where allowed) its owner;
//! - a symbolic link is followed, and its target is written by the same rule (the link
//!   stays a link);
//! - a read-only file (no write bit, or one this user may not write) is refused with
//!   "permission denied", even as root, and is left as it was;
//! - a device, FIFO or socket is written to directly, never replaced by a regular file;
//! - a directory, or a path ending in `/`, is refused with "is a directory";
//! - an output that is one of the command's input files (the same file, by device and
//!   inode) is refused before any work, so that a model is never overwritten by its policy.

use std::fs::{self, File, Metadata, OpenOptions};
use std::io::{self, Write};
use std::os::unix::fs::MetadataExt;
use std::path::{Path, PathBuf};

use anyhow::{Context, Result, bail};

use crate::UsageError;

/// Symbolic links followed before giving up, as the kernel does (`ELOOP`).
const MAX_LINKS: usize = 40;

/// Where the bytes of an output go.
enum Target {
    /// An existing regular file: replaced atomically, keeping its mode and owner.
    Replace { path: PathBuf, meta: Metadata },
    /// Nothing there yet: created atomically.
    Create { path: PathBuf },
    /// A device, FIFO or socket: written in place.
    Direct { path: PathBuf },
}

/// Follows `path` to what writing it would touch, refusing directories, read-only files and
/// missing parent directories.
fn resolve(path: &Path) -> Result<Target> {
    if path.as_os_str().as_encoded_bytes().ends_with(b"/") {
        if path.is_dir() {
            bail!("cannot write {}: it is a directory", path.display());
        }
        bail!(
            "cannot write {}: a path ending in `/` names a directory; give a file name",
            path.display()
        );
    }
    let mut at = path.to_path_buf();
    for _ in 0..=MAX_LINKS {
        let meta = match fs::symlink_metadata(&at) {
            Ok(m) => m,
            Err(e) if e.kind() == io::ErrorKind::NotFound => {
                let dir = parent(&at);
                if !dir.is_dir() {
                    bail!(
                        "cannot write {}: the directory {} does not exist",
                        path.display(),
                        dir.display()
                    );
                }
                return Ok(Target::Create { path: at });
            }
            Err(e) => return Err(e).with_context(|| format!("cannot write {}", path.display())),
        };
        let kind = meta.file_type();
        if kind.is_symlink() {
            let link =
                fs::read_link(&at).with_context(|| format!("cannot write {}", path.display()))?;
            at = match at.parent() {
                Some(dir) if !link.is_absolute() && !dir.as_os_str().is_empty() => dir.join(link),
                _ => link,
            };
        } else if kind.is_dir() {
            bail!("cannot write {}: it is a directory", path.display());
        } else if kind.is_file() {
            check_writable(path, &at, &meta)?;
            return Ok(Target::Replace { path: at, meta });
        } else {
            return Ok(Target::Direct { path: at });
        }
    }
    bail!(
        "cannot write {}: too many levels of symbolic links (a link loop?)",
        path.display()
    )
}

/// The directory a path's file sits in.
fn parent(path: &Path) -> PathBuf {
    match path.parent() {
        Some(d) if !d.as_os_str().is_empty() => d.to_path_buf(),
        _ => PathBuf::from("."),
    }
}

/// Refuses a regular file that has no write bit (which root could otherwise replace) or that
/// this user may not open for writing.
fn check_writable(shown: &Path, path: &Path, meta: &Metadata) -> Result<()> {
    let denied = || {
        let through = if shown == path {
            String::new()
        } else {
            format!(" (the link's target {})", path.display())
        };
        anyhow::anyhow!(
            "cannot write {}{through}: permission denied: the file is read-only (mode {:o}); \
             make it writable or choose another file",
            shown.display(),
            meta.mode() & 0o7777
        )
    };
    if meta.permissions().readonly() {
        return Err(denied());
    }
    match OpenOptions::new().write(true).open(path) {
        Ok(_) => Ok(()),
        Err(e) if e.kind() == io::ErrorKind::PermissionDenied => Err(denied()),
        Err(e) => Err(e).with_context(|| format!("cannot write {}", shown.display())),
    }
}

/// Checks, before any work, that `output` can be written and is none of `inputs`.
pub fn check(output: &Path, inputs: impl IntoIterator<Item = PathBuf>) -> Result<()> {
    let Target::Replace { meta, .. } = resolve(output)? else {
        return Ok(());
    };
    for input in inputs {
        if let Ok(m) = fs::metadata(&input)
            && m.dev() == meta.dev()
            && m.ino() == meta.ino()
        {
            let what = if output == input.as_path() {
                "the input".to_string()
            } else {
                format!("the same file as the input {}", input.display())
            };
            return Err(UsageError(format!(
                "-o {} is {what}: writing it would destroy the input; choose another output \
                 file",
                output.display()
            ))
            .into());
        }
    }
    Ok(())
}

/// Writes `path` by the rule of this module: `write` fills the file.
pub fn write(path: &Path, write: impl FnOnce(&mut File) -> io::Result<()>) -> Result<()> {
    match resolve(path)? {
        Target::Direct { path: at } => {
            let mut f = OpenOptions::new()
                .write(true)
                .open(&at)
                .with_context(|| format!("cannot write {}", path.display()))?;
            write(&mut f)
                .and_then(|()| f.flush())
                .with_context(|| format!("cannot write {}", path.display()))
        }
        Target::Create { path: at } => atomic(path, &at, None, write),
        Target::Replace { path: at, meta } => atomic(path, &at, Some(&meta), write),
    }
}

/// A temporary file beside `at`, filled, synced, given the old file's mode and owner, and
/// renamed over `at`; on any failure the temporary file is removed and `at` is untouched.
fn atomic(
    shown: &Path,
    at: &Path,
    old: Option<&Metadata>,
    write: impl FnOnce(&mut File) -> io::Result<()>,
) -> Result<()> {
    let name = at
        .file_name()
        .with_context(|| format!("{} is not a file name", shown.display()))?;
    let tmp = parent(at).join(format!(
        ".{}.tmp-{}",
        name.to_string_lossy(),
        std::process::id()
    ));
    let result = (|| -> io::Result<()> {
        let mut f = File::create(&tmp)?;
        write(&mut f)?;
        f.flush()?;
        f.sync_all()?;
        if let Some(old) = old {
            fs::set_permissions(&tmp, old.permissions())?;
            let me = fs::metadata(&tmp)?;
            if me.uid() != old.uid() || me.gid() != old.gid() {
                // Only root may give a file away; others keep their own ownership.
                let _ = std::os::unix::fs::chown(&tmp, Some(old.uid()), Some(old.gid()));
            }
        }
        fs::rename(&tmp, at)
    })();
    if let Err(e) = result {
        let _ = fs::remove_file(&tmp);
        return Err(e).with_context(|| format!("cannot write {}", shown.display()));
    }
    Ok(())
}
