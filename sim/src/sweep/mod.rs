//! Disturbance campaigns: `walker sweep SPEC.toml --out DIR` runs every point of a sweep spec
//! ([`spec`]) and writes the rows ([`row`]) as shards ([`table`]): `DIR/shard-IIIII-of-NNNNN`
//! `.parquet` (or `.csv`), then `DIR/_summary.json` and the maps. Every side file's name starts
//! with `_` (`_spec.toml`, `_summary.json`, `_map-*.png`, a CSV shard's `_….meta`) and every
//! temporary file's with `.`: dataset readers (pyarrow, so pandas; DuckDB) read the folder as
//! one table.
//!
//! Shard `I` of `N` holds the runs `I, I + N, I + 2N, ...` (interleaved, so neighbouring,
//! similar-cost runs spread over the shards); a run's row depends on its index alone, never on
//! the shard count. A shard is written whole or not at all (temporary file, rename), and a
//! rerun skips the shards already written for the same spec (row count and spec hash), so a
//! killed sweep resumes where it stopped. `--shard I/N` runs one shard: a Slurm array task, a
//! Kubernetes indexed job, a Dask task; `--merge DIR` checks that every run is there and
//! writes the summary.

pub mod csv;
pub mod figures;
pub mod row;
pub mod spec;
pub mod table;
#[cfg(test)]
mod tests;

use crate::report::SCHEMA_VERSION;
use crate::{Error, Result};
use rayon::prelude::*;
use serde::Serialize;
use spec::SweepSpec;
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicU64, Ordering};
pub use table::Point;

/// Runs per shard when the sweep chooses the shard count (a local run): a killed sweep loses
/// at most one shard's work.
pub const RUNS_PER_SHARD: u64 = 2048;
/// The most shards of a sweep (five digits in the file names).
pub const MAX_SHARDS: u64 = 99_999;
/// The spec, kept in the folder for `--merge` and resuming.
pub const SPEC_FILE: &str = "_spec.toml";
/// What [`merge`] writes.
pub const SUMMARY_FILE: &str = "_summary.json";

/// What to run.
#[derive(Debug, Clone)]
pub struct SweepRequest {
    pub spec: SweepSpec,
    pub out: PathBuf,
    /// Run only shard `I` of `N`; `None`: all of them.
    pub shard: Option<(u64, u64)>,
    /// The shard count of a run of all shards (default [`default_shards`]).
    pub shards: Option<u64>,
    /// CSV instead of Parquet.
    pub csv: bool,
    /// Confirms a sweep of more than [`spec::CONFIRM_ABOVE`] runs.
    pub yes: bool,
    /// The two axes of the maps (default: the first two numeric axes).
    pub plot: Option<(String, String)>,
}

/// Progress so far (for a progress bar).
#[derive(Debug, Clone, Copy)]
pub struct Progress {
    pub done: u64,
    pub walked: u64,
    pub total: u64,
}

/// What a sweep did (`walker sweep` prints it).
#[derive(Debug, Clone, Serialize)]
pub struct SweepReport {
    pub schema_version: u32,
    pub runs: u64,
    pub shards: u64,
    /// Shards run now, and skipped because a finished file was there.
    pub ran: Vec<u64>,
    pub skipped: Vec<u64>,
    pub seconds: f64,
    /// Written when every shard is there (a local run, or the last of the shards).
    pub summary: Option<SweepSummary>,
}

/// `DIR/_summary.json`.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct SweepSummary {
    pub schema_version: u32,
    pub spec_hash: String,
    pub runs: u64,
    pub walked: u64,
    pub fell: u64,
    pub fraction_walked: f64,
    /// The fraction walked for each value of each categorical axis (`controller`, `gait`).
    pub walked_by: BTreeMap<String, BTreeMap<String, f64>>,
    pub shards: u64,
    /// The maps written beside it ([`figures`]): one per value of the categorical axes, and
    /// `_comparison.png` when there are several.
    pub figures: Vec<String>,
}

/// The file of shard `i` of `n`.
pub fn shard_path(dir: &Path, i: u64, n: u64, csv: bool) -> PathBuf {
    dir.join(format!(
        "shard-{i:05}-of-{n:05}.{}",
        if csv { "csv" } else { "parquet" }
    ))
}

/// The runs of shard `i` of `n`.
pub fn shard_runs(runs: u64, i: u64, n: u64) -> impl Iterator<Item = u64> {
    (i..runs).step_by(n as usize)
}

/// The shard count a local run uses.
pub fn default_shards(runs: u64) -> u64 {
    runs.div_ceil(RUNS_PER_SHARD).clamp(1, MAX_SHARDS)
}

/// Checks what can be checked before any run: the size, the shard, the folder.
pub fn check(r: &SweepRequest) -> Result<(u64, u64)> {
    let runs = r.spec.runs()?;
    if runs > spec::CONFIRM_ABOVE && !r.yes {
        return Err(Error::Input(format!(
            "the sweep has {runs} runs (more than {}): pass --yes to run it",
            spec::CONFIRM_ABOVE
        )));
    }
    let n = match r.shard {
        Some((i, n)) => {
            if n == 0 || n > MAX_SHARDS || i >= n {
                return Err(Error::Input(format!(
                    "--shard {i}/{n}: must be I/N with 0 <= I < N <= {MAX_SHARDS}"
                )));
            }
            n
        }
        None => match r.shards {
            Some(n) if n == 0 || n > MAX_SHARDS => {
                return Err(Error::Input(format!(
                    "--shards must be between 1 and {MAX_SHARDS} (got {n})"
                )));
            }
            Some(n) => n,
            None => default_shards(runs),
        },
    };
    if let Some((x, y)) = &r.plot {
        figures::check_axes(&r.spec, (x, y))?;
    }
    check_folder(&r.out)?;
    Ok((runs, n))
}

fn check_folder(out: &Path) -> Result<()> {
    if out.exists() && !out.is_dir() {
        return Err(Error::Input(format!(
            "--out {}: is not a directory",
            out.display()
        )));
    }
    std::fs::create_dir_all(out)
        .map_err(|e| Error::Input(format!("--out {}: cannot create it ({e})", out.display())))?;
    crate::files::check_writable("--out", &out.join(SUMMARY_FILE))
}

/// Makes `out` the folder of `spec`'s sweep: creates it, removes the temporary files of killed
/// writers (files no process holds), and keeps the spec there as [`SPEC_FILE`]; refuses a
/// folder that holds another sweep. Safe when many shards start at once on one shared folder:
/// the first to write the spec wins, atomically, and the others check theirs against it.
pub fn prepare(out: &Path, spec: &SweepSpec) -> Result<()> {
    check_folder(out)?;
    if out.join("spec.toml").is_file() && !out.join(SPEC_FILE).exists() {
        return Err(Error::Input(format!(
            "--out {}: holds a sweep of an older layout (spec.toml); choose another folder",
            out.display()
        )));
    }
    crate::files::clean_temporaries(out)
        .map_err(|e| Error::Input(format!("--out {}: {e}", out.display())))?;
    let kept = out.join(SPEC_FILE);
    if crate::files::write_new("--out", &kept, spec.text.as_bytes())? {
        return Ok(());
    }
    match std::fs::read_to_string(&kept) {
        Ok(text) if text == spec.text => Ok(()),
        Ok(_) => Err(Error::Input(format!(
            "--out {}: holds another sweep (its {SPEC_FILE} differs); choose another folder",
            out.display()
        ))),
        Err(e) => Err(Error::Input(format!("{}: {e}", kept.display()))),
    }
}

/// The shards of `n` not yet written completely in `out` (what a resumed sweep runs).
pub fn pending(out: &Path, spec: &SweepSpec, n: u64, csv: bool) -> Result<Vec<u64>> {
    let runs = spec.runs()?;
    let hash = spec.hash();
    Ok((0..n)
        .filter(|&i| {
            let expected = shard_runs(runs, i, n).count() as u64;
            table::finished(&shard_path(out, i, n, csv)) != Some((expected, hash.clone()))
        })
        .collect())
}

/// Runs shard `i` of `n` on all cores (`progress` after each run with the runs done so far
/// and how many walked) and returns its rows in run order.
pub fn run_shard(
    spec: &SweepSpec,
    i: u64,
    n: u64,
    progress: &(dyn Fn(bool) + Sync),
) -> Result<Vec<row::Row>> {
    let indices: Vec<u64> = shard_runs(spec.runs()?, i, n).collect();
    indices
        .par_iter()
        .map(|&k| {
            let row = row::run(spec, k)?;
            progress(row.walked);
            Ok(row)
        })
        .collect()
}

/// Shard `i` of `n` of `spec` as a Parquet file in memory: what a Dask task returns.
pub fn shard_parquet(spec: &SweepSpec, i: u64, n: u64) -> Result<Vec<u8>> {
    if n == 0 || n > MAX_SHARDS || i >= n {
        return Err(Error::Input(format!(
            "shard {i}/{n}: must be I/N with 0 <= I < N <= {MAX_SHARDS}"
        )));
    }
    let rows = run_shard(spec, i, n, &|_| {})?;
    table::parquet_bytes(spec, &format!("{i}/{n}"), &rows)
}

/// Writes `bytes`, shard `i` of `n` of `spec` made elsewhere, into `out` (atomically), and
/// checks that it is that shard, finished; a file that is not is removed and named.
pub fn store_shard(out: &Path, spec: &SweepSpec, i: u64, n: u64, bytes: &[u8]) -> Result<()> {
    let path = shard_path(out, i, n, false);
    crate::files::write_atomic("--out", &path, bytes)?;
    let expected = shard_runs(spec.runs()?, i, n).count() as u64;
    if table::finished(&path) == Some((expected, spec.hash())) {
        return Ok(());
    }
    let _ = std::fs::remove_file(&path);
    Err(Error::Input(format!(
        "{}: not shard {i}/{n} of this sweep ({expected} rows and spec hash {} expected)",
        path.display(),
        spec.hash()
    )))
}

/// Runs the sweep (all its shards on all cores, or the one asked for) and, when every shard
/// is there, writes [`SUMMARY_FILE`].
pub fn sweep(r: &SweepRequest, progress: &(dyn Fn(Progress) + Sync)) -> Result<SweepReport> {
    let started = std::time::Instant::now();
    let (runs, n) = check(r)?;
    let shards: Vec<u64> = match r.shard {
        Some((i, _)) => vec![i],
        None => (0..n).collect(),
    };
    let total: u64 = shards
        .iter()
        .map(|&i| shard_runs(runs, i, n).count() as u64)
        .sum();
    let (done, walked) = (AtomicU64::new(0), AtomicU64::new(0));
    let (mut ran, mut skipped) = (Vec::new(), Vec::new());
    let hash = r.spec.hash();
    prepare(&r.out, &r.spec)?;
    for i in shards {
        let path = shard_path(&r.out, i, n, r.csv);
        let expected = shard_runs(runs, i, n).count() as u64;
        if table::finished(&path) == Some((expected, hash.clone())) {
            skipped.push(i);
            done.fetch_add(expected, Ordering::Relaxed);
            continue;
        }
        let rows = run_shard(&r.spec, i, n, &|w| {
            walked.fetch_add(u64::from(w), Ordering::Relaxed);
            let d = done.fetch_add(1, Ordering::Relaxed) + 1;
            progress(Progress {
                done: d,
                walked: walked.load(Ordering::Relaxed),
                total,
            });
        })?;
        let shard = format!("{i}/{n}");
        if r.csv {
            table::write_csv(&r.spec, &shard, &rows, &path)?;
        } else {
            table::write_parquet(&r.spec, &shard, &rows, &path)?;
        }
        ran.push(i);
    }
    let plot = r.plot.as_ref().map(|(x, y)| (x.as_str(), y.as_str()));
    let summary = match merge(&r.out, plot) {
        Ok(s) => Some(s),
        Err(_) if r.shard.is_some() => None, // other shards still to come
        Err(e) => return Err(e),
    };
    Ok(SweepReport {
        schema_version: SCHEMA_VERSION,
        runs,
        shards: n,
        ran,
        skipped,
        seconds: started.elapsed().as_secs_f64(),
        summary,
    })
}

/// The sweep's table, read back from `dir` (its [`SPEC_FILE`] and shard files): every row in
/// run order, with the spec and the shard count. Fails naming what is missing.
pub fn read_back(dir: &Path) -> Result<(SweepSpec, u64, Vec<Point>)> {
    let text = std::fs::read_to_string(dir.join(SPEC_FILE)).map_err(|e| {
        Error::Input(format!(
            "{}: no sweep here ({SPEC_FILE}: {e})",
            dir.display()
        ))
    })?;
    let spec = SweepSpec::parse(&text)?;
    let runs = spec.runs()?;
    let mut shard_files: BTreeMap<u64, Vec<(u64, PathBuf)>> = BTreeMap::new();
    for entry in
        std::fs::read_dir(dir).map_err(|e| Error::Input(format!("{}: {e}", dir.display())))?
    {
        let path = entry.map_err(|e| Error::Input(e.to_string()))?.path();
        let name = path
            .file_name()
            .and_then(|n| n.to_str())
            .unwrap_or("")
            .to_string();
        let Some(rest) = name.strip_prefix("shard-") else {
            continue;
        };
        let Some((stem, ext)) = rest.rsplit_once('.') else {
            continue;
        };
        if ext != "parquet" && ext != "csv" {
            continue;
        }
        let Some((i, n)) = stem
            .split_once("-of-")
            .and_then(|(i, n)| Some((i.parse::<u64>().ok()?, n.parse::<u64>().ok()?)))
        else {
            continue;
        };
        shard_files.entry(n).or_default().push((i, path));
    }
    let Some((&n, files)) = shard_files.iter().next() else {
        return Err(Error::Input(format!(
            "{}: holds no shard files",
            dir.display()
        )));
    };
    if shard_files.len() > 1 {
        return Err(Error::Input(format!(
            "{}: shards of {} different shard counts",
            dir.display(),
            shard_files.len()
        )));
    }
    let mut rows = Vec::new();
    for (i, path) in files {
        match table::finished(path) {
            Some((_, hash)) if hash == spec.hash() => {}
            Some((_, hash)) => {
                return Err(Error::Input(format!(
                    "{}: written for other inputs (hash {hash}, now {}: the spec, its base \
                     scenario or a gait file changed since); rerun its shard",
                    path.display(),
                    spec.hash()
                )));
            }
            None => {
                return Err(Error::Input(format!(
                    "{}: not a finished shard of this sweep",
                    path.display()
                )));
            }
        }
        let mut shard = if path.extension().is_some_and(|e| e == "csv") {
            table::csv_points(path, &spec)?
        } else {
            table::parquet_points(path, &spec)?
        };
        if shard.iter().any(|r| r.run % n != *i) {
            return Err(Error::Input(format!(
                "{}: rows of another shard",
                path.display()
            )));
        }
        rows.append(&mut shard);
    }
    rows.sort_by_key(|r| r.run);
    rows.dedup_by_key(|r| r.run);
    let missing: Vec<u64> = {
        let mut have = rows.iter().map(|r| r.run).peekable();
        (0..runs)
            .filter(|k| {
                if have.peek() == Some(k) {
                    have.next();
                    false
                } else {
                    true
                }
            })
            .collect()
    };
    if !missing.is_empty() {
        let shards: std::collections::BTreeSet<u64> = missing.iter().map(|k| k % n).collect();
        return Err(Error::Input(format!(
            "{}: {} of {runs} runs missing (shards {} of {n})",
            dir.display(),
            missing.len(),
            shards
                .iter()
                .map(u64::to_string)
                .collect::<Vec<_>>()
                .join(", ")
        )));
    }
    Ok((spec, n, rows))
}

/// Checks that every run of the sweep in `dir` is there and writes `dir/_summary.json` and the
/// maps over the axes `plot` (default: the first two numeric axes; [`figures`]).
pub fn merge(dir: &Path, plot: Option<(&str, &str)>) -> Result<SweepSummary> {
    let (spec, shards, points) = read_back(dir)?;
    let walked = points.iter().filter(|p| p.walked).count() as u64;
    let runs = points.len() as u64;
    let mut walked_by = BTreeMap::new();
    for (i, a) in spec.axes.iter().enumerate() {
        if !a.field.categorical() {
            continue;
        }
        let mut counts: BTreeMap<String, (u64, u64)> = BTreeMap::new();
        for p in &points {
            let e = counts.entry(p.values[i].name().to_string()).or_default();
            e.0 += u64::from(p.walked);
            e.1 += 1;
        }
        walked_by.insert(
            a.field.name().to_string(),
            counts
                .into_iter()
                .map(|(k, (w, t))| (k, w as f64 / t as f64))
                .collect(),
        );
    }
    let figures = figures::figures(&spec, &points, plot)?;
    for f in &figures {
        crate::files::write_atomic("figure", &dir.join(&f.file), &f.png)?;
    }
    let summary = SweepSummary {
        schema_version: SCHEMA_VERSION,
        spec_hash: spec.hash(),
        runs,
        walked,
        fell: runs - walked,
        fraction_walked: walked as f64 / runs.max(1) as f64,
        walked_by,
        shards,
        figures: figures.into_iter().map(|f| f.file).collect(),
    };
    let json = serde_json::to_string_pretty(&summary).expect("serialisable") + "\n";
    crate::files::write_atomic("summary", &dir.join(SUMMARY_FILE), json.as_bytes())?;
    Ok(summary)
}
