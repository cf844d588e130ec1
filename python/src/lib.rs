//! `walker._walker`, the compiled half of the `walker` Python package (`pip install
//! ./python`): the exact RABBIT plant as numpy functions, scenarios and their runs, the
//! analyses, and the stepping engine of the Gymnasium environment. Everything calls the
//! `walker-sim` library; nothing is implemented twice. The pure-Python half
//! (`python/walker/`) adds DataFrames, the environment and the stubs.

mod analyses;
mod arrays;
mod convert;
mod episode;
mod feet;
mod feet_run;
mod model;
mod render;
mod robot;
mod running;
mod running_run;
mod scenario;
mod sweep;

use pyo3::prelude::*;

#[pymodule]
fn _walker(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_class::<model::Model>()?;
    m.add_class::<robot::RobotTree>()?;
    m.add_class::<scenario::Scenario>()?;
    m.add_class::<scenario::RunResult>()?;
    m.add_class::<feet_run::FeetRunResult>()?;
    m.add_class::<running_run::RunningRunResult>()?;
    m.add_class::<episode::Episode>()?;
    m.add_function(wrap_pyfunction!(scenario::simulate, m)?)?;
    m.add_function(wrap_pyfunction!(analyses::zero_dynamics, m)?)?;
    m.add_function(wrap_pyfunction!(analyses::poincare, m)?)?;
    m.add_function(wrap_pyfunction!(analyses::basin, m)?)?;
    m.add_function(wrap_pyfunction!(analyses::optimize_gait, m)?)?;
    m.add_function(wrap_pyfunction!(analyses::crosscheck, m)?)?;
    m.add_function(wrap_pyfunction!(render::render, m)?)?;
    m.add_function(wrap_pyfunction!(sweep::sweep_toml, m)?)?;
    m.add_function(wrap_pyfunction!(sweep::sweep_anchor, m)?)?;
    m.add_function(wrap_pyfunction!(sweep::sweep_plan, m)?)?;
    m.add_function(wrap_pyfunction!(sweep::sweep_prepare, m)?)?;
    m.add_function(wrap_pyfunction!(sweep::sweep_shard, m)?)?;
    m.add_function(wrap_pyfunction!(sweep::sweep_store, m)?)?;
    m.add_function(wrap_pyfunction!(sweep::sweep_merge, m)?)?;
    m.add_function(wrap_pyfunction!(sweep::sweep_local, m)?)?;
    m.add("OBSERVATION_LEN", episode::OBSERVATION_LEN)?;
    m.add("MAX_ROWS", arrays::MAX_ROWS)?;
    Ok(())
}
