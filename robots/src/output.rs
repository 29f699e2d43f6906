//! Where results go: the results folder and the one atomic-write helper every file uses.

use std::io::Write;
use std::path::{Path, PathBuf};

use anyhow::Context;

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
/// `results/<name>-seed<seed>` under the current directory.
pub fn results_dir(out: Option<&Path>, name: &str, seed: u64) -> anyhow::Result<PathBuf> {
    let dir = match out {
        Some(d) => d.to_path_buf(),
        None => PathBuf::from("results").join(format!("{name}-seed{seed}")),
    };
    std::fs::create_dir_all(&dir)
        .with_context(|| format!("{}: cannot create results folder", dir.display()))?;
    Ok(dir)
}
