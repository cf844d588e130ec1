//! `walker sweep SPEC.toml --out DIR`: a disturbance campaign ([`walker_sim::sweep`]).

use anyhow::{Result, bail};
use clap::Args;
use std::io::Write;
use std::path::PathBuf;
use walker_sim::sweep::{self, SweepRequest, spec::SweepSpec};

#[derive(Args, Debug)]
pub struct SweepArgs {
    /// The sweep spec (TOML: base scenario, swept push, axes; docs/sweeps.md).
    pub spec: Option<PathBuf>,
    /// Folder of the shards, _summary.json and the maps (a Parquet dataset as is).
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// Run only shard I of N (0 <= I < N): a Slurm array task, a Kubernetes indexed job.
    #[arg(long)]
    pub shard: Option<String>,
    /// Split a whole run into this many shards (default: one per 2048 runs); a killed sweep
    /// loses at most one shard's work.
    #[arg(long, conflicts_with = "shard")]
    pub shards: Option<u64>,
    /// Write CSV shards instead of Parquet.
    #[arg(long)]
    pub csv: bool,
    /// Run a sweep of more than 10^7 runs.
    #[arg(long)]
    pub yes: bool,
    /// Check that every run of the sweep in DIR is there and write DIR/_summary.json and the
    /// maps.
    #[arg(long, value_name = "DIR", conflicts_with_all = ["spec", "out", "shard", "csv"])]
    pub merge: Option<PathBuf>,
    /// The two axes of the maps, X,Y (default: the first two numeric axes): one heatmap of the
    /// fraction walked per controller (per value of the categorical axes), and a comparison
    /// page.
    #[arg(long, value_name = "X,Y")]
    pub plot: Option<String>,
    /// Print the report as JSON.
    #[arg(long)]
    pub json: bool,
}

fn figures_note(s: &sweep::SweepSummary) -> String {
    match s.figures.as_slice() {
        [] => String::new(),
        files => format!(" and {}", files.join(", ")),
    }
}

fn parse_shard(text: &str) -> Result<(u64, u64)> {
    let parsed = text
        .split_once('/')
        .and_then(|(i, n)| Some((i.trim().parse().ok()?, n.trim().parse().ok()?)));
    match parsed {
        Some(s) => Ok(s),
        None => bail!("--shard must look like I/N, e.g. 3/16 (got `{text}`)"),
    }
}

pub fn sweep(a: &SweepArgs, out: &mut dyn Write) -> Result<()> {
    let plot = a
        .plot
        .as_deref()
        .map(walker_sim::sweep::figures::parse_plot)
        .transpose()?;
    if let Some(dir) = &a.merge {
        let summary = sweep::merge(dir, plot.as_ref().map(|(x, y)| (x.as_str(), y.as_str())))?;
        if a.json {
            writeln!(out, "{}", serde_json::to_string(&summary)?)?;
        } else {
            writeln!(
                out,
                "{}: all {} runs there ({} shards); {} walked ({:.1} %); wrote {}{}",
                dir.display(),
                summary.runs,
                summary.shards,
                summary.walked,
                100.0 * summary.fraction_walked,
                sweep::SUMMARY_FILE,
                figures_note(&summary)
            )?;
        }
        return Ok(());
    }
    let (Some(path), Some(dir)) = (&a.spec, &a.out) else {
        bail!("walker sweep SPEC.toml --out DIR (or --merge DIR)");
    };
    let spec = SweepSpec::load(path)?;
    let request = SweepRequest {
        spec,
        out: dir.clone(),
        shard: a.shard.as_deref().map(parse_shard).transpose()?,
        shards: a.shards,
        csv: a.csv,
        yes: a.yes,
        plot,
    };
    let (runs, _) = sweep::check(&request)?;
    let bar = indicatif::ProgressBar::new(runs);
    bar.set_style(
        indicatif::ProgressStyle::with_template(
            "sweep {bar:40} {pos}/{len} runs  {msg}  {elapsed} (eta {eta})",
        )
        .expect("valid template"),
    );
    let report = sweep::sweep(&request, &|p| {
        bar.set_length(p.total);
        bar.set_position(p.done);
        bar.set_message(format!(
            "{:.0} % walked",
            100.0 * p.walked as f64 / p.done.max(1) as f64
        ));
    })?;
    bar.finish_and_clear();
    if a.json {
        writeln!(out, "{}", serde_json::to_string(&report)?)?;
        return Ok(());
    }
    writeln!(
        out,
        "{} runs in {} shards: ran {}, skipped {} already written ({:.1} s)",
        report.runs,
        report.shards,
        report.ran.len(),
        report.skipped.len(),
        report.seconds
    )?;
    match &report.summary {
        Some(s) => writeln!(
            out,
            "{} walked of {} ({:.1} %); wrote {}{}",
            s.walked,
            s.runs,
            100.0 * s.fraction_walked,
            dir.join(sweep::SUMMARY_FILE).display(),
            figures_note(s)
        )?,
        None => writeln!(
            out,
            "other shards still to come: walker sweep --merge {}",
            dir.display()
        )?,
    }
    Ok(())
}
