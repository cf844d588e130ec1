//! The analytic plant against its rapier2d multibody twins, each metric with its tolerance and
//! the reason for it (`walker crosscheck`).

use crate::error::{Error, Result};
use crate::report::SCHEMA_VERSION;
use serde::Serialize;
use std::fmt;
use std::path::Path;
use walker_physics::robot::{self, Robot};
use walker_physics::{Model, Params};
use walker_twin::footed::Skeleton;
use walker_twin::metric::Metric;

/// Runs every check on RABBIT (`quick`: 100 random states instead of 1000 for the
/// instantaneous one).
pub fn crosscheck(quick: bool) -> CrosscheckReport {
    report(
        "rabbit",
        walker_twin::crosscheck::run(&Model::rabbit(), quick),
    )
}

/// Runs every check on a robot (`walker crosscheck --robot NAME|FILE [--gait FILE]`; none:
/// RABBIT): a five-link robot or parameter file gets RABBIT's checks on its parameters (with
/// the thesis gait), a walker with feet those of [`walker_twin::crosscheck::run_feet`] on
/// `gait` or its shipped gait ([`crate::feet::load_gait`]), from the gait's orbit (`quick`:
/// 100 random states and 5 steps, not 1000 and 10). A running gait (`"kind": "run"`) on
/// RABBIT or a five-link robot gets [`walker_twin::running::run_running`]: the floating twin
/// running it against the exact run (`quick`: 4 strides, not 10).
pub fn crosscheck_robot(
    path: Option<&Path>,
    gait: Option<&Path>,
    quick: bool,
) -> Result<CrosscheckReport> {
    if let Some(file) = gait.filter(|g| crate::running::is_running_gait(g)) {
        return crosscheck_running(path, file, quick);
    }
    let five_link_gait = || -> Result<()> {
        match gait {
            Some(_) => Err(Error::Input(
                "--gait is for a walker with feet: the five-link checks run the thesis gait".into(),
            )),
            None => Ok(()),
        }
    };
    let Some(path) = path else {
        five_link_gait()?;
        return Ok(crosscheck(quick));
    };
    if let Some(model) = crate::feet::footed(path)? {
        let file = if robot::is_name(&path.to_string_lossy()) && !path.is_file() {
            robot::find(&path.to_string_lossy())
        } else {
            path.to_path_buf()
        };
        let sk = Skeleton::new(&Robot::load(&file)?)
            .map_err(|e| Error::Input(format!("{}: {e}", path.display())))?;
        let gait = crate::feet::load_gait(&sk.model, gait)?;
        let orbit = crate::feet::orbit(&sk.model, &gait)?;
        let metrics = walker_twin::crosscheck::run_feet(&sk, &gait, &orbit.x_plus, quick);
        return Ok(report(&model.name, metrics));
    }
    five_link_gait()?;
    let params: Params = robot::load_params(Some(path))?;
    let name = path
        .file_stem()
        .map_or("robot".into(), |s| s.to_string_lossy());
    Ok(report(
        &name,
        walker_twin::crosscheck::run(&Model::new(params)?, quick),
    ))
}

/// `walker crosscheck [--robot FILE] --gait RUN.json`: the running twin's metrics on
/// RABBIT or a five-link robot.
fn crosscheck_running(path: Option<&Path>, gait: &Path, quick: bool) -> Result<CrosscheckReport> {
    let (name, model) = match path {
        None => ("rabbit".to_string(), Model::rabbit()),
        Some(path) => {
            if crate::feet::footed(path)?.is_some() {
                return Err(Error::Input(format!(
                    "{}: a running gait is for a five-link point-foot walker, not a walker with feet",
                    gait.display()
                )));
            }
            let params: Params = robot::load_params(Some(path))?;
            let name = path
                .file_stem()
                .map_or("robot".into(), |s| s.to_string_lossy().into_owned());
            (name, Model::new(params)?)
        }
    };
    let run = crate::running::load_gait(&model, gait)?;
    Ok(report(
        &name,
        walker_twin::running::run_running(&model, &run, quick),
    ))
}

fn report(robot: &str, metrics: Vec<Metric>) -> CrosscheckReport {
    let metrics: Vec<MetricReport> = metrics.iter().map(MetricReport::from).collect();
    CrosscheckReport {
        schema_version: SCHEMA_VERSION,
        robot: robot.into(),
        failed: metrics.iter().filter(|m| !m.passed).count(),
        metrics,
    }
}

/// One measured discrepancy.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct MetricReport {
    pub name: String,
    pub value: f64,
    pub tolerance: f64,
    pub unit: &'static str,
    pub passed: bool,
    /// Why the tolerance is what it is.
    pub why: String,
}

impl From<&Metric> for MetricReport {
    fn from(m: &Metric) -> Self {
        MetricReport {
            name: m.name.clone(),
            value: m.value,
            tolerance: m.tolerance,
            unit: m.unit,
            passed: m.passed(),
            why: m.why.clone(),
        }
    }
}

/// `walker crosscheck --json`.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct CrosscheckReport {
    pub schema_version: u32,
    /// The robot checked (`rabbit` by default).
    pub robot: String,
    pub metrics: Vec<MetricReport>,
    /// How many metrics are outside their tolerance.
    pub failed: usize,
}

impl fmt::Display for CrosscheckReport {
    fn fmt(&self, out: &mut fmt::Formatter<'_>) -> fmt::Result {
        for m in &self.metrics {
            writeln!(
                out,
                "{} {}\n     {:.3e} {} (tolerance {:.1e}): {}",
                if m.passed { "ok  " } else { "FAIL" },
                m.name,
                m.value,
                m.unit,
                m.tolerance,
                m.why
            )?;
        }
        Ok(())
    }
}
