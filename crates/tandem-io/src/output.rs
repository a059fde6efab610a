//! The one rule for output files, which every writer of every front end follows (the
//! command line's `-o`, `--traces` and `fit -o`, Python's `save`, xtask, the studio's
//! exports):
//!
//! - a regular file (new or existing) is written atomically: a temporary file beside it,
//!   fsync, rename; an existing file keeps its permissions and (where allowed) its owner;
//! - a symbolic link is followed, and its target is written by the same rule (the link
//!   stays a link);
//! - a read-only file (no write bit, or one this user may not write) is refused with
//!   "permission denied", even as root, and is left as it was;
//! - a device, FIFO or socket is written to directly, never replaced by a regular file
//!   (and a failed write, such as to a full device, is reported);
//! - a directory, or a path ending in `/`, is refused with "is a directory";
//! - an output that is one of the work's input files (the same file, by device and inode:
//!   through a link or a second name too) is refused by [`Output::check`], which every
//!   writer calls before any work, so that a model is never overwritten by its policy.

use std::fs::{self, File, Metadata, OpenOptions};
use std::io::{self, Write};
use std::os::unix::fs::MetadataExt;
use std::path::{Path, PathBuf};

use crate::error::{Error, Result};

/// Symbolic links followed before giving up, as the kernel does (`ELOOP`).
const MAX_LINKS: usize = 40;

/// An output file, and how the user named it (`-o out.policy`, `--traces t.jsonl`, or the
/// path alone where a function argument named it).
#[derive(Clone, Debug)]
pub struct Output {
    path: PathBuf,
    flag: Option<String>,
}

/// Where the bytes of an output go.
enum Target {
    /// An existing regular file: replaced atomically, keeping its mode and owner.
    Replace { path: PathBuf, meta: Metadata },
    /// Nothing there yet: created atomically.
    Create { path: PathBuf },
    /// A device, FIFO or socket: written in place.
    Direct { path: PathBuf },
}

impl Output {
    /// The output file `path`, named by its path alone in messages.
    pub fn new(path: impl Into<PathBuf>) -> Output {
        Output {
            path: path.into(),
            flag: None,
        }
    }

    /// The output file `path`, given by the flag `flag` (named `-o PATH` in messages).
    pub fn flag(flag: &str, path: impl Into<PathBuf>) -> Output {
        Output {
            path: path.into(),
            flag: Some(flag.to_string()),
        }
    }

    /// The path.
    pub fn path(&self) -> &Path {
        &self.path
    }

    /// How messages name the output: `-o PATH`, or `PATH`.
    fn shown(&self) -> String {
        match &self.flag {
            Some(flag) => format!("{flag} {}", self.path.display()),
            None => self.path.display().to_string(),
        }
    }

    /// Checks, before any work, that the output can be written and is none of `inputs`
    /// (the files the work reads: a model file, a policy, traces).
    pub fn check<P: AsRef<Path>>(&self, inputs: impl IntoIterator<Item = P>) -> Result<()> {
        let Target::Replace { meta, .. } = resolve(&self.path)? else {
            return Ok(());
        };
        for input in inputs {
            let input = input.as_ref();
            if let Ok(m) = fs::metadata(input)
                && m.dev() == meta.dev()
                && m.ino() == meta.ino()
            {
                let what = if self.path == input || same_name(&self.path, input) {
                    "the input".to_string()
                } else {
                    format!("the same file as the input {}", input.display())
                };
                return Err(Error::usage(format!(
                    "{} is {what}: writing it would destroy the input; choose another output \
                     file",
                    self.shown()
                ))
                .in_file(self.path.display()));
            }
        }
        Ok(())
    }

    /// Writes the output by the rule of this module: `write` fills the file.
    pub fn write(&self, write: impl FnOnce(&mut File) -> io::Result<()>) -> Result<()> {
        let path = &self.path;
        let cannot = |e: io::Error| {
            Error::caused(format!("cannot write {}", path.display()), e).in_file(path.display())
        };
        match resolve(path)? {
            Target::Direct { path: at } => {
                let mut f = OpenOptions::new().write(true).open(&at).map_err(cannot)?;
                write(&mut f).and_then(|()| f.flush()).map_err(cannot)
            }
            Target::Create { path: at } => atomic(path, &at, None, write),
            Target::Replace { path: at, meta } => atomic(path, &at, Some(&meta), write),
        }
    }

    /// Writes `bytes` as the output, by the rule of this module.
    pub fn write_bytes(&self, bytes: &[u8]) -> Result<()> {
        self.write(|f| f.write_all(bytes))
    }
}

/// Follows `path` to what writing it would touch, refusing directories, read-only files and
/// missing parent directories.
fn resolve(path: &Path) -> Result<Target> {
    let refuse = |why: String| Err(Error::failure(why).in_file(path.display()));
    if path.as_os_str().is_empty() {
        return Err(Error::usage(
            "an output file needs a name; the path given is empty",
        ));
    }
    if path.as_os_str().as_encoded_bytes().ends_with(b"/") {
        if path.is_dir() {
            return refuse(format!(
                "cannot write {}: it is a directory",
                path.display()
            ));
        }
        return refuse(format!(
            "cannot write {}: a path ending in `/` names a directory; give a file name",
            path.display()
        ));
    }
    let mut at = path.to_path_buf();
    for _ in 0..=MAX_LINKS {
        let meta = match fs::symlink_metadata(&at) {
            Ok(m) => m,
            Err(e) if e.kind() == io::ErrorKind::NotFound => {
                let dir = parent(&at);
                if !dir.is_dir() {
                    return refuse(format!(
                        "cannot write {}: the directory {} does not exist",
                        path.display(),
                        dir.display()
                    ));
                }
                return Ok(Target::Create { path: at });
            }
            Err(e) => return refuse(format!("cannot write {}: {e}", path.display())),
        };
        let kind = meta.file_type();
        if kind.is_symlink() {
            let link = match fs::read_link(&at) {
                Ok(link) => link,
                Err(e) => return refuse(format!("cannot write {}: {e}", path.display())),
            };
            at = match at.parent() {
                Some(dir) if !link.is_absolute() && !dir.as_os_str().is_empty() => dir.join(link),
                _ => link,
            };
        } else if kind.is_dir() {
            return refuse(format!(
                "cannot write {}: it is a directory",
                path.display()
            ));
        } else if kind.is_file() {
            check_writable(path, &at, &meta)?;
            return Ok(Target::Replace { path: at, meta });
        } else {
            return Ok(Target::Direct { path: at });
        }
    }
    refuse(format!(
        "cannot write {}: too many levels of symbolic links (a link loop?)",
        path.display()
    ))
}

/// Whether two paths name the same directory entry (their directories resolved, their last
/// components compared as written): `./a` and `/abs/a`, but not a link and its target.
fn same_name(a: &Path, b: &Path) -> bool {
    let entry = |p: &Path| -> Option<PathBuf> {
        Some(fs::canonicalize(parent(p)).ok()?.join(p.file_name()?))
    };
    matches!((entry(a), entry(b)), (Some(x), Some(y)) if x == y)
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
        Error::failure(format!(
            "cannot write {}{through}: permission denied: the file is read-only (mode {:o}); \
             make it writable or choose another file",
            shown.display(),
            meta.mode() & 0o7777
        ))
        .in_file(shown.display())
    };
    if meta.permissions().readonly() {
        return Err(denied());
    }
    match OpenOptions::new().write(true).open(path) {
        Ok(_) => Ok(()),
        Err(e) if e.kind() == io::ErrorKind::PermissionDenied => Err(denied()),
        Err(e) => Err(Error::caused(
            format!("cannot write {}", shown.display()),
            e,
        )),
    }
}

/// A new temporary file beside `at`, named after it and this process: created with
/// `create_new`, so that it never follows a link or truncates a file someone else made
/// (a leftover of an earlier run with the same process id gets the next number).
fn temporary(at: &Path, name: &std::ffi::OsStr) -> io::Result<(PathBuf, File)> {
    let dir = parent(at);
    let mut last = None;
    for n in 0..64 {
        let tmp = dir.join(format!(
            ".{}.tmp-{}-{n}",
            name.to_string_lossy(),
            std::process::id()
        ));
        match OpenOptions::new().write(true).create_new(true).open(&tmp) {
            Ok(f) => return Ok((tmp, f)),
            Err(e) if e.kind() == io::ErrorKind::AlreadyExists => last = Some(e),
            Err(e) => return Err(e),
        }
    }
    Err(last.unwrap_or_else(|| io::Error::other("no temporary file name is free")))
}

/// A temporary file beside `at`, filled, synced, given the old file's mode and owner, and
/// renamed over `at`; on any failure the temporary file is removed and `at` is untouched.
fn atomic(
    shown: &Path,
    at: &Path,
    old: Option<&Metadata>,
    write: impl FnOnce(&mut File) -> io::Result<()>,
) -> Result<()> {
    let Some(name) = at.file_name() else {
        return Err(Error::usage(format!(
            "{} is not a file name",
            shown.display()
        )));
    };
    let (tmp, mut f) = temporary(at, name).map_err(|e| {
        Error::caused(format!("cannot write {}", shown.display()), e).in_file(shown.display())
    })?;
    let result = (|| -> io::Result<()> {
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
        return Err(
            Error::caused(format!("cannot write {}", shown.display()), e).in_file(shown.display()),
        );
    }
    Ok(())
}
