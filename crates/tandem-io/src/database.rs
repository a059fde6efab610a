//! Database files (the studio's SQLite file, `tandem serve --db`): what may be opened as
//! one. A database is written in place, by SQLite's own journal (which makes each
//! transaction atomic), so the output rule's atomic rename does not apply; what it protects
//! still holds: a device, FIFO, socket or directory is refused (never written to or
//! replaced), a read-only file is refused even as root, a link is followed, and a database
//! that is one of the work's inputs (the study file, a scenario, a policy) is refused before
//! any work. SQLite's companion files (`FILE-wal`, `FILE-shm`, `FILE-journal`) are held to the same
//! rule.

use std::fs;
use std::os::unix::fs::MetadataExt;
use std::path::{Path, PathBuf};

use crate::error::{Error, Result};
use crate::output::{Target, resolve};

/// The database file `path` (given by `flag`, as in `--db FILE`), checked to be written: a
/// regular file or none yet (in an existing directory), none of `inputs`. Returns the path to
/// open (a link's target).
pub fn database_to_write<P: AsRef<Path>>(
    flag: &str,
    path: &Path,
    inputs: impl IntoIterator<Item = P>,
) -> Result<PathBuf> {
    let shown = format!("{flag} {}", path.display());
    let at = match resolve(path).map_err(|e| e.context(&shown))? {
        Target::Direct { .. } => {
            return Err(Error::usage(format!(
                "{shown} is a device, FIFO or socket, not a database file: give a file name \
                 (it is created if missing)"
            ))
            .in_file(path.display()));
        }
        Target::Create { path } => path,
        Target::Replace { path: at, meta } => {
            for input in inputs {
                let input = input.as_ref();
                if let Ok(m) = fs::metadata(input)
                    && m.dev() == meta.dev()
                    && m.ino() == meta.ino()
                {
                    return Err(Error::usage(format!(
                        "{shown} is the input {}: a database there would destroy it; choose \
                         another database file",
                        input.display()
                    ))
                    .in_file(path.display()));
                }
            }
            at
        }
    };
    companions(&shown, &at)?;
    Ok(at)
}

/// The database file `path`, checked to be read: an existing regular file (a link is
/// followed). Returns the path to open.
pub fn database_to_read(path: &Path) -> Result<PathBuf> {
    let meta = fs::metadata(path).map_err(|e| {
        Error::caused(format!("cannot read the database {}", path.display()), e)
            .in_file(path.display())
    })?;
    if !meta.is_file() {
        return Err(Error::usage(format!(
            "{} is not a database file (a directory, device, FIFO or socket)",
            path.display()
        ))
        .in_file(path.display()));
    }
    let at = fs::canonicalize(path).unwrap_or_else(|_| path.to_path_buf());
    companions(&path.display().to_string(), &at)?;
    Ok(at)
}

/// SQLite's `-wal`, `-shm` and `-journal` files beside the database: regular files or none.
fn companions(shown: &str, at: &Path) -> Result<()> {
    for suffix in ["-wal", "-shm", "-journal"] {
        let mut name = at.as_os_str().to_os_string();
        name.push(suffix);
        let companion = PathBuf::from(name);
        if let Ok(m) = fs::symlink_metadata(&companion)
            && !m.is_file()
        {
            return Err(Error::usage(format!(
                "{shown}: {} is not a regular file; SQLite keeps its journal there, so it \
                 must be a file or absent",
                companion.display()
            ))
            .in_file(companion.display()));
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn dir(tag: &str) -> PathBuf {
        let d = std::env::temp_dir().join(format!("tandem-io-db-{tag}-{}", std::process::id()));
        let _ = fs::remove_dir_all(&d);
        fs::create_dir_all(&d).unwrap();
        d
    }

    #[test]
    fn a_new_or_existing_file_is_a_database_and_an_input_is_not() {
        let d = dir("files");
        let db = d.join("study.db");
        assert_eq!(database_to_write("--db", &db, [&d.join("x")]).unwrap(), db);
        fs::write(&db, b"").unwrap();
        let study = d.join("study.toml");
        fs::write(&study, b"x").unwrap();
        assert!(database_to_write("--db", &db, [&study]).is_ok());
        let e = database_to_write("--db", &study, [&study]).unwrap_err();
        assert!(e.message.contains("is the input"), "{}", e.message);
        assert!(e.is_usage());
    }

    #[test]
    fn a_fifo_a_directory_and_a_read_only_file_are_refused() {
        let d = dir("special");
        let fifo = d.join("fifo");
        assert!(
            std::process::Command::new("mkfifo")
                .arg(&fifo)
                .status()
                .unwrap()
                .success()
        );
        let e = database_to_write("--db", &fifo, [&d]).unwrap_err();
        assert!(e.message.contains("FIFO"), "{}", e.message);
        assert!(database_to_write("--db", &d, [&fifo]).is_err());
        let ro = d.join("ro.db");
        fs::write(&ro, b"").unwrap();
        let mut p = fs::metadata(&ro).unwrap().permissions();
        p.set_readonly(true);
        fs::set_permissions(&ro, p).unwrap();
        let e = database_to_write("--db", &ro, [&fifo]).unwrap_err();
        assert!(e.message.contains("read-only"), "{}", e.message);
        assert!(database_to_read(&fifo).is_err());
        let db = d.join("a.db");
        fs::write(&db, b"").unwrap();
        let wal = d.join("a.db-wal");
        assert!(
            std::process::Command::new("mkfifo")
                .arg(&wal)
                .status()
                .unwrap()
                .success()
        );
        let e = database_to_write("--db", &db, [&fifo]).unwrap_err();
        assert!(e.message.contains("a.db-wal"), "{}", e.message);
    }
}
