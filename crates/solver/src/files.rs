//! Files written whole or not at all: every output, raster and checkpoint
//! goes to a temporary name in its folder and is renamed into place, so a
//! run killed mid-write leaves the previous version, never half a file;
//! and the lock that gives a run folder to one run at a time.

use std::io::Write;
use std::path::Path;

/// Writes `path` through `fill`, then renames it into place. On failure
/// (a full disk, a folder that cannot be written) the temporary is
/// removed, the previous file is left as it was, and the error names `path`.
pub fn atomic_write(
    path: &Path,
    fill: impl FnOnce(&mut dyn Write) -> std::io::Result<()>,
) -> std::io::Result<()> {
    let tmp = path.with_extension(format!(
        "{}.tmp",
        path.extension().and_then(|e| e.to_str()).unwrap_or("")
    ));
    let written = (|| {
        let file = std::fs::File::create(&tmp)?;
        let mut w = std::io::BufWriter::new(file);
        fill(&mut w)?;
        w.flush()?;
        w.get_ref().sync_all()?;
        drop(w);
        std::fs::rename(&tmp, path)
    })();
    written.map_err(|e| {
        let _ = std::fs::remove_file(&tmp);
        std::io::Error::new(e.kind(), format!("cannot write {}: {e}", path.display()))
    })
}

/// Takes the run folder `dir` for this process: a lock on `dir/.lock`,
/// held until the returned file is dropped (or the process ends, however
/// it ends). A second run into the same folder is refused, not interleaved.
pub fn lock_folder(dir: &Path) -> Result<std::fs::File, String> {
    let path = dir.join(".lock");
    let file = std::fs::OpenOptions::new()
        .create(true)
        .truncate(false)
        .write(true)
        .open(&path)
        .map_err(|e| format!("cannot create {}: {e}", path.display()))?;
    match file.try_lock() {
        Ok(()) => Ok(file),
        Err(std::fs::TryLockError::WouldBlock) => Err(format!(
            "{}: another talus run is writing into this folder; wait for it to end \
             or give another --out",
            dir.display()
        )),
        Err(std::fs::TryLockError::Error(e)) => Err(format!("cannot lock {}: {e}", path.display())),
    }
}
