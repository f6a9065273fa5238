//! Atomic file writes: a temporary file in the same directory, synced, then renamed over the
//! target, so a reader (or a resumed run) sees the old file or the new one, never half of one.

use std::io::Write;
use std::path::Path;

use crate::faults;

pub fn write_atomic(path: &Path, contents: &[u8]) -> std::io::Result<()> {
    let dir = path.parent().filter(|p| !p.as_os_str().is_empty()).unwrap_or(Path::new("."));
    let name = path.file_name().and_then(|n| n.to_str()).unwrap_or("file");
    let mut tmp = tempfile::Builder::new().prefix(&format!(".{name}.")).suffix(".tmp").tempfile_in(dir)?;
    if let Some(n) = faults::fail_this_write() {
        tmp.write_all(&contents[..contents.len() / 2])?;
        return Err(std::io::Error::new(std::io::ErrorKind::StorageFull, format!("no space left on device (injected: MCTS_CEM_FAIL_WRITE={n})")));
    }
    tmp.write_all(contents)?;
    tmp.as_file().sync_all()?;
    faults::stall(faults::Point::Write);
    tmp.persist(path).map_err(|e| e.error)?;
    Ok(())
}

/// Remove temporary files a killed process left behind for `path`.
pub fn remove_leftover_temps(path: &Path) {
    let (Some(dir), Some(name)) = (path.parent(), path.file_name().and_then(|n| n.to_str())) else { return };
    let prefix = format!(".{name}.");
    let Ok(entries) = std::fs::read_dir(dir) else { return };
    for entry in entries.flatten() {
        let file_name = entry.file_name();
        let file_name = file_name.to_string_lossy();
        if file_name.starts_with(&prefix) && file_name.ends_with(".tmp") {
            let _ = std::fs::remove_file(entry.path());
        }
    }
}
