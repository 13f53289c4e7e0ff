//! Atomic file writes: every output of flexcut is written to a temporary name in its directory
//! and renamed, so a reader never sees a half-written file, and temporaries of writers that were
//! killed are removed by the next writer.

use std::io::Write;
use std::path::Path;

use crate::error::{FxbError, Result};

/// Writes a file atomically: to a temporary name in the same directory, then renames it, so a
/// reader never sees a half-written file.
pub fn write_atomic(path: &Path, bytes: &[u8]) -> Result<()> {
    let dir = path.parent().filter(|p| !p.as_os_str().is_empty()).unwrap_or(Path::new("."));
    let name = path.file_name().map(|n| n.to_string_lossy().to_string()).unwrap_or_else(|| "out".into());
    remove_stale_temporaries(dir, &name);
    let tmp = dir.join(format!(".{name}.tmp{}", std::process::id()));
    let io = |e| FxbError::Write { path: path.to_path_buf(), err: e };
    let written = (|| -> std::io::Result<()> {
        let mut f = std::fs::File::create(&tmp)?;
        f.write_all(bytes)?;
        f.sync_all()?;
        std::fs::rename(&tmp, path)
    })();
    // on every failure (a full disk, a rename across devices) the temporary goes too
    written.map_err(|e| {
        let _ = std::fs::remove_file(&tmp);
        io(e)
    })
}

/// Removes `.<name>.tmp<pid>` files in `dir` left by a `write_atomic` whose process no longer
/// runs (killed mid-write: a SIGKILL leaves no chance to clean up, so the next writer does).
fn remove_stale_temporaries(dir: &Path, name: &str) {
    let prefix = format!(".{name}.tmp");
    let Ok(entries) = std::fs::read_dir(dir) else { return };
    for e in entries.flatten() {
        let file = e.file_name().to_string_lossy().to_string();
        let Some(pid) = file.strip_prefix(&prefix).and_then(|p| p.parse::<i32>().ok()) else { continue };
        if pid != std::process::id() as i32 && !process_alive(pid) {
            let _ = std::fs::remove_file(e.path());
        }
    }
}

/// Whether process `pid` exists (signal 0 probes without sending anything).
fn process_alive(pid: i32) -> bool {
    // SAFETY: kill with signal 0 performs only the existence and permission check
    let r = unsafe { libc::kill(pid, 0) };
    r == 0 || std::io::Error::last_os_error().raw_os_error() == Some(libc::EPERM)
}

#[cfg(test)]
mod atomic_tests {
    /// A SIGKILL during a write left `.platform.fxb.tmpNNN` (90 MB) behind for good.
    #[test]
    fn write_atomic_removes_temporaries_of_dead_writers_and_its_own_on_failure() {
        let dir = tempfile::tempdir().unwrap();
        // a pid far above pid_max: no such process
        let stale = dir.path().join(".out.bin.tmp2147483000");
        std::fs::write(&stale, b"half").unwrap();
        let target = dir.path().join("out.bin");
        super::write_atomic(&target, b"whole").unwrap();
        assert!(!stale.exists(), "the dead writer's temporary is removed");
        assert_eq!(std::fs::read(&target).unwrap(), b"whole");
        // a target that is a directory: the rename fails, and no temporary is left
        let blocked = dir.path().join("sub");
        std::fs::create_dir(&blocked).unwrap();
        std::fs::write(blocked.join("x"), b"x").unwrap();
        assert!(super::write_atomic(&blocked, b"data").is_err());
        let left: Vec<String> = std::fs::read_dir(dir.path()).unwrap().flatten().map(|e| e.file_name().to_string_lossy().to_string()).filter(|n| n.contains(".tmp")).collect();
        assert!(left.is_empty(), "{left:?}");
    }
}
