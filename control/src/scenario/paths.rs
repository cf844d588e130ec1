//! Paths named inside files: a gait or params file in a scenario, a scenario in a lesson, the
//! `base` of a sweep spec. A relative path in a file is relative to the folder of that file
//! (as in Cargo manifests and build files), so a file loads from any working directory; a
//! path given inline or on the command line is relative to the working directory.

use std::path::{Component, Path, PathBuf};

/// `path` as named by the file `file`: relative to `file`'s folder, or as is if absolute.
/// `..` and `.` are folded away where they can be (`assets/scenarios/../gaits/hzd-0.5.json`
/// is `assets/gaits/hzd-0.5.json`), so a path reads as it would from the working directory.
pub fn from_file(file: &Path, path: &Path) -> PathBuf {
    match file.parent() {
        Some(dir) if path.is_relative() => normalize(&dir.join(path)),
        _ => path.to_path_buf(),
    }
}

/// `path` with `.` components dropped and each `name/..` folded (lexically: a symlinked
/// folder is taken as named). A leading `..` stays.
pub fn normalize(path: &Path) -> PathBuf {
    let mut out: Vec<Component> = Vec::new();
    for c in path.components() {
        match c {
            Component::CurDir => {}
            Component::ParentDir => match out.last() {
                Some(Component::Normal(_)) => {
                    out.pop();
                }
                Some(Component::RootDir | Component::Prefix(_)) => {}
                _ => out.push(c),
            },
            _ => out.push(c),
        }
    }
    if out.is_empty() {
        PathBuf::from(".")
    } else {
        out.iter().collect()
    }
}

/// How a file written at `file` names `path` (relative to the working directory or
/// absolute) so that it reads back from any working directory: relative to `file`'s folder
/// when the two share a folder below the file system's root (a run saved in the checkout
/// moves with it), absolute otherwise (a run saved in `/tmp` names `/home/...`).
pub fn for_file(file: &Path, path: &Path) -> PathBuf {
    let (Ok(target), Ok(file)) = (std::path::absolute(path), std::path::absolute(file)) else {
        return path.to_path_buf();
    };
    let (target, dir) = (
        normalize(&target),
        normalize(file.parent().unwrap_or(Path::new("/"))),
    );
    let (t, d): (Vec<_>, Vec<_>) = (target.components().collect(), dir.components().collect());
    let common = t.iter().zip(&d).take_while(|(a, b)| a == b).count();
    let below_root = t
        .iter()
        .take(common)
        .any(|c| matches!(c, Component::Normal(_)));
    if !below_root {
        return target;
    }
    let mut rel = PathBuf::new();
    for _ in common..d.len() {
        rel.push("..");
    }
    for c in &t[common..] {
        rel.push(c);
    }
    rel
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_path_in_a_file_is_taken_from_the_file_s_folder() {
        let f = Path::new("assets/scenarios/push-40.toml");
        assert_eq!(
            from_file(f, Path::new("../gaits/hzd-0.5.json")),
            Path::new("assets/gaits/hzd-0.5.json")
        );
        assert_eq!(
            from_file(f, Path::new("./fall.toml")),
            Path::new("assets/scenarios/fall.toml")
        );
        assert_eq!(from_file(f, Path::new("/g/x.json")), Path::new("/g/x.json"));
        // A file in the working directory, naming a path above it.
        assert_eq!(
            from_file(Path::new("s.toml"), Path::new("../g.json")),
            Path::new("../g.json")
        );
        assert_eq!(normalize(Path::new("a/../../b")), Path::new("../b"));
        assert_eq!(normalize(Path::new("/../b")), Path::new("/b"));
    }

    #[test]
    fn a_written_path_reads_back_from_the_written_file() {
        let cwd = std::env::current_dir().unwrap();
        let gait = Path::new("assets/gaits/hzd-0.5.json");
        // Saved beside the checkout's scenarios: relative, and it resolves to the same file.
        let saved = Path::new("assets/scenarios/nominal.toml");
        let written = for_file(saved, gait);
        assert_eq!(written, Path::new("../gaits/hzd-0.5.json"));
        assert_eq!(from_file(saved, &written), gait);
        // Saved where it shares only the root: absolute.
        let far = for_file(Path::new("/walker-nowhere/run.toml"), gait);
        assert_eq!(far, normalize(&cwd.join(gait)));
        assert!(far.is_absolute());
        // Already absolute under a shared folder: relative.
        let abs = cwd.join("assets/params/rabbit.toml");
        assert_eq!(
            for_file(&cwd.join("runs/a/x.toml"), &abs),
            Path::new("../../assets/params/rabbit.toml")
        );
    }
}
