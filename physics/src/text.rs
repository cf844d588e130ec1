//! Reading the text files a user names (parameters, gaits, scenarios) without trusting them:
//! at most a bounded number of bytes, so `/dev/zero` or a 10 GB file is an error, not a hang
//! or an exhausted memory; a folder, a binary file or UTF-16 are errors too.

use std::io::Read;
use std::path::Path;

/// The largest input file read (parameter, gait and scenario files are a few kB).
pub const MAX_INPUT_BYTES: u64 = 16 << 20;

/// The UTF-8 text of `path`, of at most [`MAX_INPUT_BYTES`]; the error is one line.
pub fn read_text(path: &Path) -> Result<String, String> {
    use std::os::unix::fs::FileTypeExt;
    // A FIFO without a writer would block the open forever: refused before opening.
    let kind = std::fs::metadata(path)
        .map_err(|e| e.to_string())?
        .file_type();
    if kind.is_dir() {
        return Err("is a directory".into());
    }
    if kind.is_fifo() || kind.is_socket() {
        return Err("is a pipe or a socket, not a file (reading it could wait forever)".into());
    }
    let file = std::fs::File::open(path).map_err(|e| e.to_string())?;
    let mut bytes = Vec::new();
    file.take(MAX_INPUT_BYTES + 1)
        .read_to_end(&mut bytes)
        .map_err(|e| e.to_string())?;
    if bytes.len() as u64 > MAX_INPUT_BYTES {
        return Err(format!(
            "larger than {} MiB: not a parameter, gait or scenario file",
            MAX_INPUT_BYTES >> 20
        ));
    }
    if bytes.starts_with(&[0xFF, 0xFE]) || bytes.starts_with(&[0xFE, 0xFF]) {
        return Err("is UTF-16 text; save it as UTF-8".into());
    }
    String::from_utf8(bytes).map_err(|e| {
        format!(
            "is not UTF-8 text (invalid byte at offset {})",
            e.utf8_error().valid_up_to()
        )
    })
}

/// The files of `dir` whose name ends in `.extension`, sorted; an unreadable folder has none
/// (the gait library and the lessons are optional folders).
pub fn files_in(dir: &Path, extension: &str) -> Vec<std::path::PathBuf> {
    let mut files: Vec<std::path::PathBuf> = std::fs::read_dir(dir)
        .map(|d| {
            d.filter_map(|e| e.ok().map(|e| e.path()))
                .filter(|p| p.extension().is_some_and(|x| x == extension))
                .collect()
        })
        .unwrap_or_default();
    files.sort();
    files
}
