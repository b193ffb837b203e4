//! Atomic file output for the CLI and the window: write to a temporary file beside the
//! target, rename on success. The CSV columns themselves are the engine's schema
//! ([`quadflat_engine::sim::Column`]).

use std::io::Write;
use std::path::{Path, PathBuf};

/// Writes a file atomically: `body` writes into a temporary file next to `path`, which
/// is renamed onto `path` only when `body` succeeds; on failure nothing is left behind.
pub fn write_atomic<T>(path: &Path, body: impl FnOnce(&mut dyn Write) -> anyhow::Result<T>) -> anyhow::Result<T> {
    let dir = match path.parent() {
        Some(p) if !p.as_os_str().is_empty() => p.to_path_buf(),
        _ => PathBuf::from("."),
    };
    if !dir.is_dir() {
        anyhow::bail!("output directory `{}` does not exist", dir.display());
    }
    let name = path.file_name().map(|n| n.to_string_lossy().into_owned()).unwrap_or_default();
    if name.is_empty() {
        anyhow::bail!("output path `{}` has no file name", path.display());
    }
    let tmp = dir.join(format!(".{name}.tmp-{}", std::process::id()));
    let result = (|| {
        let file =
            std::fs::File::create(&tmp).map_err(|e| anyhow::anyhow!("cannot create `{}`: {e}", tmp.display()))?;
        let mut w = std::io::BufWriter::with_capacity(1 << 16, file);
        let value = body(&mut w)?;
        w.flush()?;
        w.into_inner().map_err(|e| anyhow::anyhow!("{e}"))?.sync_all()?;
        Ok(value)
    })();
    match result {
        Ok(v) => {
            std::fs::rename(&tmp, path)
                .map_err(|e| anyhow::anyhow!("cannot move output into `{}`: {e}", path.display()))?;
            Ok(v)
        }
        Err(e) => {
            let _ = std::fs::remove_file(&tmp);
            Err(e)
        }
    }
}
