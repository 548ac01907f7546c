//! Files written whole or not at all: every output, raster and checkpoint
//! goes to a temporary name in its folder and is renamed into place, so a
//! run killed mid-write leaves the previous version, never half a file.

use std::io::Write;
use std::path::Path;

/// Writes `path` through `fill`, then renames it into place.
pub fn atomic_write(
    path: &Path,
    fill: impl FnOnce(&mut dyn Write) -> std::io::Result<()>,
) -> std::io::Result<()> {
    let tmp = path.with_extension(format!(
        "{}.tmp",
        path.extension().and_then(|e| e.to_str()).unwrap_or("")
    ));
    {
        let file = std::fs::File::create(&tmp)?;
        let mut w = std::io::BufWriter::new(file);
        fill(&mut w)?;
        w.flush()?;
        w.get_ref().sync_all()?;
    }
    std::fs::rename(&tmp, path)
}
