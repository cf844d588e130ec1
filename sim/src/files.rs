//! Output files, always safe: a reader never sees a half-written file, a failure leaves no
//! temporary file behind and never replaces an existing output, and a target can be checked
//! before the long work that fills it.
//!
//! - A regular file (or a new one) is written to a temporary file in the same folder, with a
//!   short random name (`.walker-<32 hex digits>.tmp`, well under `NAME_MAX` whatever the
//!   target's name, created with `create_new`: unique across processes and hosts, even
//!   processes with the same PID in different PID namespaces on one shared volume), and
//!   renamed onto the target only when everything is written ([`Output::commit`]). Dropped
//!   uncommitted (an error, a failed run), the temporary file is removed.
//! - The writer holds an exclusive advisory lock (`flock`; on NFS, Linux maps it to a POSIX
//!   lock, seen by every client) on its temporary file until it is published, so
//!   [`clean_temporaries`] can tell a killed writer's leftover (no lock) from a live write.
//! - A symlink is followed: the file it points to is replaced, the link stays.
//! - A FIFO or a character device (`/dev/stdout`) is a stream: written directly.
//! - A folder is refused.

use crate::error::{Error, Result};
use std::fs::{File, OpenOptions, TryLockError};
use std::io::{self, BufWriter, Write};
use std::path::{Path, PathBuf};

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
    create_temporary(&dir)
        .map(|(probe, _)| {
            let _ = std::fs::remove_file(&probe);
        })
        .map_err(|e| fail(format!("cannot write in {}: {e}", dir.display())))
}

/// Writes `contents` to `path` unless `path` already exists: the first of several processes
/// creating it at once wins, atomically (the whole file appears under its name, or nothing
/// changes), and the others find the winner's file. Returns whether this call created it.
pub fn write_new(what: &str, path: &Path, contents: &[u8]) -> Result<bool> {
    let fail = |e: &io::Error| write_error(what, path, e);
    let dir = folder_of(path);
    std::fs::create_dir_all(&dir).map_err(|e| fail(&e))?;
    let (tmp, mut file) = create_temporary(&dir).map_err(|e| fail(&e))?;
    let written = file.write_all(contents).and_then(|()| file.sync_all());
    // A hard link fails if the name exists: the atomic "create if absent" of POSIX.
    let linked = written.and_then(|()| std::fs::hard_link(&tmp, path));
    let _ = std::fs::remove_file(&tmp);
    match linked {
        Ok(()) => Ok(true),
        Err(e) if e.kind() == io::ErrorKind::AlreadyExists => Ok(false),
        // A file system without hard links (some FUSE and SMB mounts: link(2) gives EPERM or
        // EOPNOTSUPP): the name itself is created exclusively. The first writer still wins,
        // but a reader racing it may see the file partly written.
        Err(e)
            if matches!(
                e.kind(),
                io::ErrorKind::PermissionDenied | io::ErrorKind::Unsupported
            ) =>
        {
            match std::fs::OpenOptions::new()
                .write(true)
                .create_new(true)
                .open(path)
            {
                Ok(mut f) => {
                    f.write_all(contents)
                        .and_then(|()| f.sync_all())
                        .map_err(|e| fail(&e))?;
                    Ok(true)
                }
                Err(e) if e.kind() == io::ErrorKind::AlreadyExists => Ok(false),
                Err(e) => Err(fail(&e)),
            }
        }
        Err(e) => Err(fail(&e)),
    }
}

/// Removes the temporary files in `dir` that no process is writing: a killed writer's (see
/// the module's rules; a live writer holds its file's lock, and its file is kept). Returns
/// how many it removed.
pub fn clean_temporaries(dir: &Path) -> io::Result<usize> {
    let mut removed = 0;
    for entry in std::fs::read_dir(dir)? {
        let path = entry?.path();
        let name = path.file_name().and_then(|n| n.to_str()).unwrap_or("");
        if !(name.starts_with(".walker-") && name.ends_with(".tmp")) {
            continue;
        }
        // Opened for writing (never created or truncated): on NFS, Linux turns `flock` into a
        // POSIX lock, and an exclusive one needs a file open for writing.
        let Ok(file) = std::fs::OpenOptions::new()
            .read(true)
            .write(true)
            .open(&path)
        else {
            continue; // gone meanwhile: published or removed by its writer
        };
        if file.try_lock().is_ok() && same_file(&file, &path) {
            // Locked by us: no writer holds it, and none can take it before it is gone.
            let _ = std::fs::remove_file(&path);
            removed += 1;
        }
    }
    Ok(removed)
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
        let (temporary, file) = create_temporary(&dir).map_err(|e| fail(&e))?;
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

/// A new temporary file in `dir`, `.walker-<128 random bits in hex>.tmp` ([`random`]), created with
/// `create_new` (never an existing file, whoever made it) and locked (see the module's rules).
fn create_temporary(dir: &Path) -> io::Result<(PathBuf, File)> {
    for _ in 0..16 {
        let path = dir.join(format!(".walker-{:016x}{:016x}.tmp", random(), random()));
        let file = match OpenOptions::new().write(true).create_new(true).open(&path) {
            Ok(f) => f,
            Err(e) if e.kind() == io::ErrorKind::AlreadyExists => continue,
            Err(e) => return Err(e),
        };
        // Between `open` and the lock, a cleaner may take the lock and remove the file: the
        // lock then fails, or the name no longer leads to this file. Try another name.
        match file.try_lock() {
            Ok(()) if same_file(&file, &path) => return Ok((path, file)),
            Ok(()) | Err(TryLockError::WouldBlock) => continue,
            // No locks on this file system: written unlocked (never cleaned as stale).
            Err(TryLockError::Error(_)) => return Ok((path, file)),
        }
    }
    Err(io::Error::other(
        "no unique temporary file name after 16 tries",
    ))
}

/// 64 random bits: SipHash under the 128-bit key std draws from the OS's random source for
/// each process (`RandomState`, a fresh key for every call), of this process's id and the
/// time. No two processes, hosts or PID namespaces share a key.
fn random() -> u64 {
    use std::hash::{BuildHasher, Hasher};
    let mut h = std::collections::hash_map::RandomState::new().build_hasher();
    h.write_u32(std::process::id());
    let now = std::time::SystemTime::now().duration_since(std::time::UNIX_EPOCH);
    h.write_u128(now.map_or(0, |d| d.as_nanos()));
    h.finish()
}

/// Whether `path` still names the open `file` (same device and inode).
fn same_file(file: &File, path: &Path) -> bool {
    use std::os::unix::fs::MetadataExt;
    match (file.metadata(), std::fs::metadata(path)) {
        (Ok(a), Ok(b)) => a.dev() == b.dev() && a.ino() == b.ino(),
        _ => false,
    }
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
    use std::collections::HashSet;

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

    /// The child of the test below: starts an output in `dir`, says so, and waits (for the
    /// kill).
    const WRITER: &str = "WALKER_FILES_TEST_WRITER";

    #[test]
    fn a_killed_writers_temporary_is_cleaned_and_a_live_ones_kept() {
        use std::io::BufRead;
        if let Ok(dir) = std::env::var(WRITER) {
            let mut out = Output::create("--csv", &Path::new(&dir).join("run.csv")).unwrap();
            out.write_all(b"partial").unwrap();
            out.flush().unwrap();
            println!("\nwriter-ready");
            io::stdout().flush().unwrap();
            std::thread::sleep(std::time::Duration::from_secs(120));
            return;
        }
        let dir = scratch("killed");
        let writer = || {
            let mut child = std::process::Command::new(std::env::current_exe().unwrap())
                .args([
                    "--exact",
                    "files::tests::a_killed_writers_temporary_is_cleaned_and_a_live_ones_kept",
                    "--nocapture",
                    "--test-threads=1",
                ])
                .env(WRITER, &dir)
                .stdout(std::process::Stdio::piped())
                .spawn()
                .unwrap();
            let stdout = io::BufReader::new(child.stdout.take().unwrap());
            // (libtest prints the test's name before it, on the same line.)
            let said = stdout
                .lines()
                .map(|l| l.unwrap())
                .any(|l| l.ends_with("writer-ready"));
            assert!(said, "the writer did not start");
            child
        };
        let mut killed = writer();
        killed.kill().unwrap(); // SIGKILL: no destructor runs, its temporary file stays
        killed.wait().unwrap();
        let mut live = writer();
        assert_eq!(temporaries(&dir), 2);
        assert_eq!(
            clean_temporaries(&dir).unwrap(),
            1,
            "the killed writer's only"
        );
        assert_eq!(temporaries(&dir), 1);
        assert_eq!(
            clean_temporaries(&dir).unwrap(),
            0,
            "the live writer's is kept"
        );
        live.kill().unwrap();
        live.wait().unwrap();
        assert_eq!(clean_temporaries(&dir).unwrap(), 1);
        assert_eq!(temporaries(&dir), 0);
        assert!(!dir.join("run.csv").exists());
        std::fs::remove_dir_all(dir).unwrap();
    }

    #[test]
    fn of_writers_creating_one_file_at_once_the_first_wins_whole() {
        let dir = scratch("new");
        let path = dir.join("spec.toml");
        let created: Vec<bool> = std::thread::scope(|s| {
            let writers: Vec<_> = (0..8)
                .map(|k| {
                    let path = &path;
                    s.spawn(move || {
                        write_new(
                            "--out",
                            path,
                            format!("writer {k}\n").repeat(1000).as_bytes(),
                        )
                        .unwrap()
                    })
                })
                .collect();
            writers.into_iter().map(|w| w.join().unwrap()).collect()
        });
        assert_eq!(created.iter().filter(|c| **c).count(), 1, "{created:?}");
        let winner = created.iter().position(|c| *c).unwrap();
        let text = std::fs::read_to_string(&path).unwrap();
        assert_eq!(text, format!("writer {winner}\n").repeat(1000));
        assert!(!write_new("--out", &path, b"late").unwrap());
        assert_eq!(std::fs::read_to_string(&path).unwrap(), text);
        assert_eq!(temporaries(&dir), 0);
        std::fs::remove_dir_all(dir).unwrap();
    }

    #[test]
    fn temporary_names_are_random_and_never_reused() {
        let dir = scratch("names");
        let names: HashSet<String> = (0..64)
            .map(|_| {
                let (p, _) = create_temporary(&dir).unwrap();
                p.file_name().unwrap().to_string_lossy().into_owned()
            })
            .collect();
        assert_eq!(names.len(), 64);
        for n in &names {
            // `.walker-` + 32 hex digits + `.tmp`: no PID in it (every pod of an indexed job
            // is PID 1).
            assert_eq!(n.len(), 8 + 32 + 4, "{n}");
            assert!(!n.contains(&format!("-{}-", std::process::id())), "{n}");
        }
        std::fs::remove_dir_all(dir).unwrap();
    }
}
