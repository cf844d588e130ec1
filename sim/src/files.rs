//! Files are written atomically: to a temporary file beside the target, then renamed, so a
//! reader never sees a half-written file.

use crate::error::{Error, Result};
use std::path::Path;

/// Writes `contents` to `path` via a temporary file and a rename. `what` names the input that
/// chose the path (`--csv`, `--png`, ...) in the error.
pub fn write_atomic(what: &str, path: &Path, contents: &[u8]) -> Result<()> {
    let fail = |message: String| Error::Write {
        what: what.into(),
        path: path.display().to_string(),
        message,
    };
    let dir = path.parent().filter(|p| !p.as_os_str().is_empty());
    if let Some(dir) = dir {
        std::fs::create_dir_all(dir)
            .map_err(|e| fail(format!("cannot create directory {}: {e}", dir.display())))?;
    }
    let name = path
        .file_name()
        .ok_or_else(|| fail("not a file path".into()))?;
    let tmp = path.with_file_name(format!(
        ".{}.{}.tmp",
        name.to_string_lossy(),
        std::process::id()
    ));
    std::fs::write(&tmp, contents)
        .map_err(|e| fail(format!("cannot write {}: {e}", tmp.display())))?;
    std::fs::rename(&tmp, path).map_err(|e| fail(format!("cannot write {}: {e}", path.display())))
}
