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

#[cfg(test)]
mod tests {
    use super::*;

    fn scratch(tag: &str) -> std::path::PathBuf {
        let d = std::env::temp_dir().join(format!("walker-sim-files-{}-{tag}", std::process::id()));
        let _ = std::fs::remove_dir_all(&d);
        std::fs::create_dir_all(&d).unwrap();
        d
    }

    fn temporaries(dir: &Path) -> usize {
        std::fs::read_dir(dir)
            .unwrap()
            .filter(|e| {
                e.as_ref()
                    .unwrap()
                    .file_name()
                    .to_string_lossy()
                    .ends_with(".tmp")
            })
            .count()
    }

    #[test]
    fn writes_and_replaces_without_leaving_a_temporary_file() {
        let dir = scratch("ok");
        let path = dir.join("sub/out.csv");
        write_atomic("--csv", &path, b"a,b\n").unwrap();
        write_atomic("--csv", &path, b"c,d\n").unwrap();
        assert_eq!(std::fs::read(&path).unwrap(), b"c,d\n");
        assert_eq!(temporaries(path.parent().unwrap()), 0);
        std::fs::remove_dir_all(dir).unwrap();
    }

    #[test]
    fn an_impossible_path_is_one_line_naming_the_option_and_the_path() {
        let dir = scratch("bad");
        let blocker = dir.join("blocker");
        std::fs::write(&blocker, b"x").unwrap();
        let e = write_atomic("--png", &blocker.join("x.png"), b"png")
            .unwrap_err()
            .to_string();
        assert!(
            e.starts_with("--png ") && e.contains("blocker/x.png"),
            "{e}"
        );
        assert!(!e.contains('\n'), "{e}");
        assert_eq!(temporaries(&dir), 0);
        std::fs::remove_dir_all(dir).unwrap();
    }
}
