//! Output files, always safe: a reader never sees a half-written file, a failure leaves no
//! temporary file behind and never replaces an existing output, and a target can be checked
//! before the long work that fills it.
//!
//! - A regular file (or a new one) is written to a temporary file in the same folder, with a
//!   short name (`.walker-PID-N.tmp`, well under `NAME_MAX` whatever the target's name), and
//!   renamed onto the target only when everything is written ([`Output::commit`]). Dropped
//!   uncommitted (an error, a failed run), the temporary file is removed.
//! - A symlink is followed: the file it points to is replaced, the link stays.
//! - A FIFO or a character device (`/dev/stdout`) is a stream: written directly.
//! - A folder is refused.

use crate::error::{Error, Result};
use std::fs::{File, OpenOptions};
use std::io::{self, BufWriter, Write};
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicUsize, Ordering};

/// Writes `contents` to `path` (see the module's rules). `what` names the input that chose
/// the path (`--csv`, `--png`, ...) in the error.
pub fn write_atomic(what: &str, path: &Path, contents: &[u8]) -> Result<()> {
    let mut out = Output::create(what, path)?;
    out.write_all(contents)
        .map_err(|e| write_error(what, path, &e))?;
    out.commit()
}

/// Checks, creating nothing, that `path` can be written: it is not a folder, and its folder
/// exists and is writable, or can be created (the nearest existing ancestor is a writable
/// folder). For the checks before long work (`optimize --out`, `simulate --csv`).
pub fn check_writable(what: &str, path: &Path) -> Result<()> {
    let fail = |message: String| Error::Write {
        what: what.into(),
        path: path.display().to_string(),
        message,
    };
    let target = resolve(path).map_err(|e| fail(e.to_string()))?;
    match std::fs::metadata(&target) {
        Ok(m) if m.is_dir() => return Err(fail("is a directory".into())),
        Ok(m) if !m.is_file() => return Ok(()), // a stream: FIFO, /dev/stdout
        Ok(_) => {}
        Err(e)
            if matches!(
                e.kind(),
                io::ErrorKind::NotFound | io::ErrorKind::NotADirectory
            ) => {}
        Err(e) => return Err(fail(e.to_string())),
    }
    let mut dir = folder_of(&target);
    while !dir.exists() {
        match dir.parent() {
            Some(p) if !p.as_os_str().is_empty() => dir = p.to_path_buf(),
            _ => {
                dir = PathBuf::from(".");
                break;
            }
        }
    }
    if !dir.is_dir() {
        return Err(fail(format!("{} is not a directory", dir.display())));
    }
    // Permission bits do not tell what root may write (or a read-only mount): try it.
    let probe = dir.join(temporary_name());
    File::create(&probe)
        .map(|_| {
            let _ = std::fs::remove_file(&probe);
        })
        .map_err(|e| fail(format!("cannot write in {}: {e}", dir.display())))
}

/// An output being written; see the module's rules. `commit` publishes it.
pub struct Output {
    what: String,
    /// The path as given (for messages).
    path: PathBuf,
    /// The file that is replaced (symlinks followed).
    target: PathBuf,
    /// The temporary file, for a regular target.
    temporary: Option<PathBuf>,
    file: BufWriter<File>,
}

impl Output {
    /// Opens `path` for writing: a temporary file beside a regular target (its folder is
    /// created if needed), or the stream itself.
    pub fn create(what: &str, path: &Path) -> Result<Output> {
        let fail = |e: &io::Error| write_error(what, path, e);
        let target = resolve(path).map_err(|e| fail(&e))?;
        match std::fs::metadata(&target) {
            Ok(m) if m.is_dir() => {
                return Err(Error::Write {
                    what: what.into(),
                    path: path.display().to_string(),
                    message: "is a directory".into(),
                });
            }
            Ok(m) if !m.is_file() => {
                let file = OpenOptions::new()
                    .write(true)
                    .open(&target)
                    .map_err(|e| fail(&e))?;
                return Ok(Output {
                    what: what.into(),
                    path: path.into(),
                    target,
                    temporary: None,
                    file: BufWriter::new(file),
                });
            }
            _ => {}
        }
        let dir = folder_of(&target);
        std::fs::create_dir_all(&dir).map_err(|e| fail(&e))?;
        let temporary = dir.join(temporary_name());
        let file = File::create(&temporary).map_err(|e| fail(&e))?;
        Ok(Output {
            what: what.into(),
            path: path.into(),
            target,
            temporary: Some(temporary),
            file: BufWriter::new(file),
        })
    }

    /// Flushes and publishes the output (renames the temporary file onto the target).
    pub fn commit(mut self) -> Result<()> {
        let flushed = self.file.flush().and_then(|()| match &self.temporary {
            Some(_) => self.file.get_ref().sync_all(),
            None => Ok(()),
        });
        let result = flushed.and_then(|()| match self.temporary.take() {
            Some(tmp) => std::fs::rename(&tmp, &self.target).inspect_err(|_| {
                let _ = std::fs::remove_file(&tmp);
            }),
            None => Ok(()),
        });
        result.map_err(|e| write_error(&self.what, &self.path, &e))
    }
}

impl Write for Output {
    fn write(&mut self, buf: &[u8]) -> io::Result<usize> {
        self.file.write(buf)
    }

    fn flush(&mut self) -> io::Result<()> {
        self.file.flush()
    }
}

impl Drop for Output {
    fn drop(&mut self) {
        if let Some(tmp) = self.temporary.take() {
            let _ = std::fs::remove_file(tmp);
        }
    }
}

fn write_error(what: &str, path: &Path, e: &io::Error) -> Error {
    Error::Write {
        what: what.into(),
        path: path.display().to_string(),
        message: format!("cannot write: {e}"),
    }
}

/// `.walker-PID-N.tmp`: unique in this process, short whatever the target's name.
fn temporary_name() -> String {
    static NEXT: AtomicUsize = AtomicUsize::new(0);
    format!(
        ".walker-{}-{}.tmp",
        std::process::id(),
        NEXT.fetch_add(1, Ordering::Relaxed)
    )
}

fn folder_of(path: &Path) -> PathBuf {
    match path.parent() {
        Some(p) if !p.as_os_str().is_empty() => p.to_path_buf(),
        _ => PathBuf::from("."),
    }
}

/// `path` with its symlinks followed (also a dangling one: its target is created).
fn resolve(path: &Path) -> io::Result<PathBuf> {
    let mut p = path.to_path_buf();
    for _ in 0..40 {
        match std::fs::symlink_metadata(&p) {
            Ok(m) if m.file_type().is_symlink() => {
                let link = std::fs::read_link(&p)?;
                p = if link.is_absolute() {
                    link
                } else {
                    folder_of(&p).join(link)
                };
            }
            _ => return Ok(p),
        }
    }
    Err(io::Error::other("too many levels of symbolic links"))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn scratch(tag: &str) -> PathBuf {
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
        check_writable("--csv", &path).unwrap();
        assert!(!dir.join("sub").exists(), "the check creates nothing");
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
        let target = blocker.join("x.png");
        let checked = check_writable("--png", &target).unwrap_err().to_string();
        let e = write_atomic("--png", &target, b"png")
            .unwrap_err()
            .to_string();
        for e in [checked, e] {
            assert!(
                e.starts_with("--png ") && e.contains("blocker/x.png"),
                "{e}"
            );
            assert!(!e.contains('\n'), "{e}");
        }
        let on_dir = write_atomic("--out", &dir, b"x").unwrap_err().to_string();
        assert!(on_dir.contains("is a directory"), "{on_dir}");
        assert_eq!(temporaries(&dir), 0);
        std::fs::remove_dir_all(dir).unwrap();
    }

    #[test]
    fn an_uncommitted_output_leaves_the_old_file_and_nothing_else() {
        let dir = scratch("drop");
        let path = dir.join("run.csv");
        std::fs::write(&path, b"old").unwrap();
        {
            let mut out = Output::create("--csv", &path).unwrap();
            out.write_all(b"new, partial").unwrap();
        }
        assert_eq!(std::fs::read(&path).unwrap(), b"old");
        assert_eq!(temporaries(&dir), 0);
        std::fs::remove_dir_all(dir).unwrap();
    }

    #[test]
    fn a_symlink_is_written_through_and_a_long_name_works() {
        let dir = scratch("link");
        let real = dir.join("real.csv");
        let link = dir.join("link.csv");
        std::fs::write(&real, b"old").unwrap();
        std::os::unix::fs::symlink("real.csv", &link).unwrap();
        write_atomic("--csv", &link, b"new").unwrap();
        assert!(
            std::fs::symlink_metadata(&link)
                .unwrap()
                .file_type()
                .is_symlink()
        );
        assert_eq!(std::fs::read(&real).unwrap(), b"new");
        let long = dir.join(format!("{}.csv", "n".repeat(250)));
        write_atomic("--csv", &long, b"x").unwrap();
        assert_eq!(std::fs::read(&long).unwrap(), b"x");
        assert_eq!(temporaries(&dir), 0);
        std::fs::remove_dir_all(dir).unwrap();
    }
}
