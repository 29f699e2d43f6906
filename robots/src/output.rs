//! Where results go: the results folder and the one atomic-write helper every file uses.

use std::io::Write;
use std::path::{Path, PathBuf};

use anyhow::Context;

use crate::error::{self, Error};

/// Writes `bytes` to `path` atomically and durably: a temporary file in the same folder,
/// flushed to disk, renamed over the target, then the folder itself synced so that the
/// rename survives a crash. A reader (or a killed run) never sees half a file.
pub fn write_atomic(path: &Path, bytes: &[u8]) -> anyhow::Result<()> {
    let dir = path.parent().filter(|p| !p.as_os_str().is_empty()).unwrap_or(Path::new("."));
    let name = path.file_name().map(|n| n.to_string_lossy().into_owned()).unwrap_or_default();
    let tmp = dir.join(format!(".{name}.tmp{}", std::process::id()));
    let written = (|| -> anyhow::Result<()> {
        let mut file = std::fs::File::create(&tmp)
            .with_context(|| format!("{}: cannot create", tmp.display()))?;
        file.write_all(bytes).with_context(|| format!("{}: cannot write", tmp.display()))?;
        file.sync_all().with_context(|| format!("{}: cannot sync", tmp.display()))?;
        drop(file);
        std::fs::rename(&tmp, path)
            .with_context(|| format!("{}: cannot replace", path.display()))?;
        Ok(())
    })();
    if written.is_err() {
        let _ = std::fs::remove_file(&tmp);
    }
    written?;
    sync_dir(dir)
}

/// Syncs a folder's entries (on Unix; elsewhere opening a folder is not supported and the
/// rename is as durable as the platform makes it).
fn sync_dir(dir: &Path) -> anyhow::Result<()> {
    #[cfg(unix)]
    std::fs::File::open(dir)
        .and_then(|d| d.sync_all())
        .with_context(|| format!("{}: cannot sync folder", dir.display()))?;
    #[cfg(not(unix))]
    let _ = dir;
    Ok(())
}

/// Serialises `value` as pretty JSON (one trailing newline) and writes it atomically.
pub fn write_json<T: serde::Serialize + ?Sized>(path: &Path, value: &T) -> anyhow::Result<()> {
    let mut text = serde_json::to_string_pretty(value)?;
    text.push('\n');
    write_atomic(path, text.as_bytes())
}

/// Creates (if needed) and returns the results folder: `out` if given, otherwise
/// `results/<name>-seed<seed>` under the current directory. A folder that cannot be created
/// or written in is the user's to fix (a file in the way, no permission): a user error
/// naming the folder and the reason, before anything is written.
pub fn results_dir(out: Option<&Path>, name: &str, seed: u64) -> error::Result<PathBuf> {
    let dir = match out {
        Some(d) => d.to_path_buf(),
        None => PathBuf::from("results").join(format!("{name}-seed{seed}")),
    };
    if dir.exists() && !dir.is_dir() {
        return Err(Error::user(format!(
            "{}: is a file; the results folder (--out) must be a folder",
            dir.display()
        )));
    }
    std::fs::create_dir_all(&dir).map_err(|e| {
        Error::user(format!("{}: cannot create the results folder: {e}", dir.display()))
    })?;
    writable(&dir)?;
    Ok(dir)
}

/// Checks that files can be created in `dir`, by creating and removing one: a read-only
/// results folder is reported before a run or a redraw has done any work.
pub fn writable(dir: &Path) -> error::Result<()> {
    let probe = dir.join(format!("{PROBE}{}", std::process::id()));
    std::fs::File::create(&probe)
        .map_err(|e| Error::user(format!("{}: cannot write in this folder: {e}", dir.display())))?;
    let _ = std::fs::remove_file(&probe);
    Ok(())
}

const PROBE: &str = ".evojit-probe";

/// The file whose lock marks a results folder as in use by a running process (kept: it is
/// never removed, so that every process locks the same file).
pub const LOCK_FILE: &str = ".evojit-lock";

/// Takes `dir`'s lock for as long as the returned file lives: a second process running or
/// resuming into the same folder is refused, since two writers would interleave one log.
/// The operating system releases the lock when the process ends, `kill -9` included, so a
/// killed run never leaves its folder locked.
pub fn lock(dir: &Path) -> error::Result<std::fs::File> {
    let path = dir.join(LOCK_FILE);
    let file =
        std::fs::OpenOptions::new().write(true).create(true).truncate(false).open(&path).map_err(
            |e| Error::user(format!("{}: cannot write in this folder: {e}", dir.display())),
        )?;
    match file.try_lock() {
        Ok(()) => Ok(file),
        Err(std::fs::TryLockError::WouldBlock) => Err(Error::user(format!(
            "{}: another evojit process is running in this folder; let it finish or stop it \
             first",
            dir.display()
        ))),
        // A file system without locks: run unguarded rather than not at all.
        Err(std::fs::TryLockError::Error(_)) => Ok(file),
    }
}

/// Whether `name` is one of our own scratch files: a [`write_atomic`] temporary
/// (`.NAME.tmpPID`) or a [`writable`] probe, left behind only by a killed process.
pub fn is_scratch(name: &str) -> bool {
    let temp = name.starts_with('.')
        && name
            .rsplit_once(".tmp")
            .is_some_and(|(_, pid)| !pid.is_empty() && pid.bytes().all(|b| b.is_ascii_digit()));
    temp || name.starts_with(PROBE)
}

/// What a results folder holds before a run writes into it, as far as every kind of run
/// reads it alike (the run's own header decides the rest).
pub enum Folder {
    /// Nothing but our scratch files and lock: free to write.
    Empty,
    /// Other files and no `header.json`.
    NoHeader,
    /// A `header.json` that is not readable JSON.
    BadHeader,
    Header(serde_json::Value),
}

/// Reads `dir` (a missing folder is [`Folder::Empty`]).
pub fn folder(dir: &Path) -> Folder {
    let any = std::fs::read_dir(dir).into_iter().flatten().flatten().any(|e| {
        let name = e.file_name().to_string_lossy().into_owned();
        !is_scratch(&name) && name != LOCK_FILE
    });
    if !any {
        return Folder::Empty;
    }
    let path = dir.join("header.json");
    match std::fs::read_to_string(&path).ok().and_then(|t| serde_json::from_str(&t).ok()) {
        Some(h) => Folder::Header(h),
        None if path.exists() => Folder::BadHeader,
        None => Folder::NoHeader,
    }
}

/// Removes the scratch files a killed run left in `dir` (they are never read).
pub fn remove_scratch(dir: &Path) {
    for entry in std::fs::read_dir(dir).into_iter().flatten().flatten() {
        if is_scratch(&entry.file_name().to_string_lossy()) {
            let _ = std::fs::remove_file(entry.path());
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn scratch_names_are_our_temporaries_only() {
        assert!(is_scratch(".checkpoint.json.tmp4242"));
        assert!(is_scratch(".evojit-probe17"));
        for name in ["checkpoint.json", ".checkpoint.json.tmp", ".x.tmpabc", "log.tmp12", ".hidden"]
        {
            assert!(!is_scratch(name), "{name}");
        }
    }

    #[test]
    fn a_locked_folder_is_refused_until_its_lock_is_dropped() {
        let dir = std::env::temp_dir().join(format!("evojit-lock-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let held = lock(&dir).unwrap();
        match lock(&dir) {
            Err(Error::User(m)) => assert!(m.contains("another evojit process"), "{m}"),
            other => panic!("{other:?}"),
        }
        drop(held);
        lock(&dir).unwrap();
        let _ = std::fs::remove_dir_all(&dir);
    }

    #[test]
    fn a_folder_is_read_as_empty_foreign_or_headed() {
        let dir = std::env::temp_dir().join(format!("evojit-folder-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        assert!(matches!(folder(&dir), Folder::Empty), "a missing folder");
        std::fs::create_dir_all(&dir).unwrap();
        std::fs::write(dir.join(LOCK_FILE), "").unwrap();
        std::fs::write(dir.join(".log.ndjson.tmp77"), "x").unwrap();
        assert!(matches!(folder(&dir), Folder::Empty), "only our lock and scratch files");
        std::fs::write(dir.join("notes.txt"), "x").unwrap();
        assert!(matches!(folder(&dir), Folder::NoHeader));
        std::fs::write(dir.join("header.json"), "{ not json").unwrap();
        assert!(matches!(folder(&dir), Folder::BadHeader));
        std::fs::write(dir.join("header.json"), r#"{"seed": 3}"#).unwrap();
        match folder(&dir) {
            Folder::Header(h) => assert_eq!(h["seed"], 3),
            _ => panic!("a readable header"),
        }
        let _ = std::fs::remove_dir_all(&dir);
    }

    #[test]
    fn a_file_in_the_way_is_the_users_error() {
        let base = std::env::temp_dir().join(format!("evojit-out-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&base);
        std::fs::create_dir_all(&base).unwrap();
        let file = base.join("f.txt");
        std::fs::write(&file, "x").unwrap();
        for (out, says) in [(file.clone(), "is a file"), (file.join("sub"), "cannot create")] {
            match results_dir(Some(&out), "x", 1) {
                Err(Error::User(m)) => {
                    assert!(m.starts_with(&out.display().to_string()) && m.contains(says), "{m}")
                }
                other => panic!("{out:?}: {other:?}"),
            }
        }
        let dir = results_dir(Some(&base.join("new")), "x", 1).unwrap();
        assert!(dir.is_dir());
        assert_eq!(std::fs::read_dir(&dir).unwrap().count(), 0, "the probe is removed");
        let _ = std::fs::remove_dir_all(&base);
    }
}
