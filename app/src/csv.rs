//! The run CSV and atomic file output for the CLI and the window: fly a scenario into its
//! CSV; write to a temporary file beside the target, rename on success. The CSV columns
//! themselves are the engine's schema ([`quadflat_engine::sim::Column`]).

use quadflat_engine::sim::column::{write_csv_header, write_csv_row};
use quadflat_engine::sim::{ColumnInfo, Destination, Outcome};
use quadflat_engine::vehicle::Vehicle;
use sha2::{Digest, Sha256};
use std::io::Write;
use std::path::{Path, PathBuf};

/// Temporary files being written now: what an interrupt (Ctrl-C) must remove.
static PENDING: std::sync::Mutex<Vec<PathBuf>> = std::sync::Mutex::new(Vec::new());

/// Removes every temporary file a [`write_atomic`] is writing now (the binary's Ctrl-C
/// handler calls it before exiting, so an interrupted run leaves no partial output).
pub fn remove_pending() {
    if let Ok(mut pending) = PENDING.lock() {
        for f in pending.drain(..) {
            let _ = std::fs::remove_file(f);
        }
    }
}

fn pending(tmp: &Path, add: bool) {
    if let Ok(mut p) = PENDING.lock() {
        if add {
            p.push(tmp.to_path_buf());
        } else {
            p.retain(|x| x != tmp);
        }
    }
}

/// Writes a file atomically: `body` writes into a temporary file next to `path`, which
/// is renamed onto `path` only when `body` succeeds; on failure nothing is left behind.
pub fn write_atomic<T>(path: &Path, body: impl FnOnce(&mut dyn Write) -> anyhow::Result<T>) -> anyhow::Result<T> {
    write_atomic_file(path, |w| body(w))
}

/// [`write_atomic`] into the temporary file itself (buffered, and seekable: an MCAP log
/// streams into it and seeks back to finish its records).
pub fn write_atomic_file<T>(
    path: &Path,
    body: impl FnOnce(&mut std::io::BufWriter<std::fs::File>) -> anyhow::Result<T>,
) -> anyhow::Result<T> {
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
    pending(&tmp, true);
    let result = (|| {
        let file =
            std::fs::File::create(&tmp).map_err(|e| anyhow::anyhow!("cannot create `{}`: {e}", tmp.display()))?;
        let mut w = std::io::BufWriter::with_capacity(1 << 16, file);
        let value = body(&mut w)?;
        w.flush()?;
        w.into_inner().map_err(|e| anyhow::anyhow!("{e}"))?.sync_all()?;
        Ok(value)
    })();
    let out = match result {
        Ok(v) => std::fs::rename(&tmp, path)
            .map(|()| v)
            .map_err(|e| anyhow::anyhow!("cannot move output into `{}`: {e}", path.display())),
        Err(e) => Err(e),
    };
    if out.is_err() {
        let _ = std::fs::remove_file(&tmp);
    }
    pending(&tmp, false);
    out
}

/// A writer that hashes what passes through it, and optionally writes it on.
pub struct Tee<'a> {
    inner: Option<&'a mut dyn Write>,
    hash: Sha256,
}

impl std::fmt::Debug for Tee<'_> {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Tee").field("writes_on", &self.inner.is_some()).finish()
    }
}

impl<'a> Tee<'a> {
    /// Hashes, and writes to `inner` when given.
    pub fn new(inner: Option<&'a mut dyn Write>) -> Self {
        Self { inner, hash: Sha256::new() }
    }
    /// The digest so far, lowercase hex.
    pub fn hex(self) -> String {
        hex(&self.hash.finalize())
    }
}

impl Write for Tee<'_> {
    fn write(&mut self, buf: &[u8]) -> std::io::Result<usize> {
        let n = match &mut self.inner {
            Some(w) => w.write(buf)?,
            None => buf.len(),
        };
        self.hash.update(&buf[..n]);
        Ok(n)
    }
    fn flush(&mut self) -> std::io::Result<()> {
        self.inner.as_mut().map_or(Ok(()), |w| w.flush())
    }
}

fn hex(bytes: &[u8]) -> String {
    bytes.iter().map(|b| format!("{b:02x}")).collect()
}

/// Flies a vehicle (a validated scenario's, or any [`Vehicle`]), writing its CSV (the
/// schema's CSV columns: header and rows) into `out` when given.
pub fn fly_into(vehicle: &dyn Vehicle, out: Option<&mut dyn Write>) -> anyhow::Result<Outcome> {
    fly_into_reporting(vehicle, out, &mut |_| {})
}

/// [`fly_into`], calling `progress` with the time of every logged row (the first column).
pub fn fly_into_reporting(
    vehicle: &dyn Vehicle,
    out: Option<&mut dyn Write>,
    progress: &mut dyn FnMut(f64),
) -> anyhow::Result<Outcome> {
    let mut sim = vehicle.simulate();
    let columns = sim.columns();
    let n_csv = csv_width(&columns);
    match out {
        None => {
            sim.run_rows(&mut |row| progress(row[0]));
        }
        Some(w) => {
            write_csv_header(w, columns[..n_csv].iter().map(|c| c.name))?;
            // A failed write ends the run there, with its error.
            quadflat_engine::sim::run_into(&mut *sim, &mut |row| {
                progress(row[0]);
                write_csv_row(w, &row[..n_csv])
            })?;
        }
    }
    Ok(sim.outcome())
}

/// Writes the reference CSV of `vehicle` sampled every `dt` (header and rows) into `w`.
pub fn write_reference(vehicle: &dyn Vehicle, dt: f64, w: &mut dyn Write) -> anyhow::Result<()> {
    let columns = quadflat_engine::reference::columns(vehicle)?;
    write_csv_header(w, columns.iter().map(|c| c.name))?;
    quadflat_engine::reference::sample(vehicle, dt, &mut |row| write_csv_row(w, row).map_err(|e| e.to_string()))?;
    Ok(())
}

/// The number of leading CSV columns (the schema lists them first).
pub fn csv_width(columns: &[ColumnInfo]) -> usize {
    columns.iter().take_while(|c| c.destination == Destination::Csv).count()
}
