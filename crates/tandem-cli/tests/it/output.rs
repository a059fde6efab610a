//! The rule for output files, where it succeeds: a regular file is replaced atomically and
//! keeps its mode, a symbolic link is written through (and stays a link), a FIFO's reader
//! gets the bytes and a device stays a device. (The refusals are rows of the bad-input
//! table.)

use std::os::unix::fs::{FileTypeExt, PermissionsExt};
use std::path::Path;
use std::process::Command;

use crate::common::{self, TIGER, tandem};

fn solve_to(dir: &Path, output: &str) {
    let r = tandem(&[
        "solve",
        dir.join("tiger.pomdp").to_str().unwrap(),
        "--solver",
        "qmdp",
        "-o",
        output,
    ]);
    assert_eq!(r.code, 0, "-o {output}: {}", r.stderr);
}

fn mode(path: &Path) -> u32 {
    std::fs::metadata(path).unwrap().permissions().mode() & 0o7777
}

#[test]
fn outputs_keep_modes_follow_links_and_never_replace_devices_or_fifos() {
    let dir = common::scratch_dir("output");
    std::fs::write(dir.join("tiger.pomdp"), TIGER).unwrap();
    let p = |name: &str| dir.join(name).to_string_lossy().into_owned();
    // The reference bytes: a new regular file.
    solve_to(&dir, &p("fresh.policy"));
    let policy = std::fs::read(dir.join("fresh.policy")).unwrap();
    assert!(!policy.is_empty());

    // An existing file is replaced, keeping its mode.
    std::fs::write(dir.join("old.policy"), "old").unwrap();
    std::fs::set_permissions(dir.join("old.policy"), PermissionsExt::from_mode(0o640)).unwrap();
    solve_to(&dir, &p("old.policy"));
    assert_eq!(std::fs::read(dir.join("old.policy")).unwrap(), policy);
    assert_eq!(mode(&dir.join("old.policy")), 0o640);

    // A link is written through to its target, and stays a link.
    std::fs::write(dir.join("target.policy"), "stale").unwrap();
    std::fs::set_permissions(dir.join("target.policy"), PermissionsExt::from_mode(0o600)).unwrap();
    std::os::unix::fs::symlink("target.policy", dir.join("link.policy")).unwrap();
    solve_to(&dir, &p("link.policy"));
    assert!(
        std::fs::symlink_metadata(dir.join("link.policy"))
            .unwrap()
            .file_type()
            .is_symlink()
    );
    assert_eq!(std::fs::read(dir.join("target.policy")).unwrap(), policy);
    assert_eq!(mode(&dir.join("target.policy")), 0o600);

    // A dangling link gets its target created.
    std::os::unix::fs::symlink("made.policy", dir.join("dangling.policy")).unwrap();
    solve_to(&dir, &p("dangling.policy"));
    assert_eq!(std::fs::read(dir.join("made.policy")).unwrap(), policy);
    assert!(
        std::fs::symlink_metadata(dir.join("dangling.policy"))
            .unwrap()
            .file_type()
            .is_symlink()
    );

    // A FIFO's reader gets the policy, and the FIFO stays a FIFO.
    let fifo = dir.join("pipe.policy");
    let made = Command::new("mkfifo")
        .arg(&fifo)
        .status()
        .expect("mkfifo runs");
    assert!(made.success());
    let reader = {
        let fifo = fifo.clone();
        std::thread::spawn(move || std::fs::read(fifo).unwrap())
    };
    solve_to(&dir, &p("pipe.policy"));
    assert_eq!(reader.join().unwrap(), policy);
    assert!(
        std::fs::symlink_metadata(&fifo)
            .unwrap()
            .file_type()
            .is_fifo()
    );

    // A device is written to, not replaced.
    solve_to(&dir, "/dev/null");
    assert!(
        std::fs::metadata("/dev/null")
            .unwrap()
            .file_type()
            .is_char_device()
    );

    // No temporary file is left anywhere.
    for entry in std::fs::read_dir(&dir).unwrap() {
        let name = entry.unwrap().file_name().to_string_lossy().into_owned();
        assert!(!name.contains(".tmp-"), "left behind: {name}");
    }
}
