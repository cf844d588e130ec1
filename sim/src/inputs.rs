//! The inputs most operations share: a gait file and a parameter file, each optional (the
//! thesis gait and RABBIT by default). These are paths given on the command line or from
//! Python, relative to the working directory; a path named inside a scenario file is resolved
//! from that file's folder when the scenario is loaded (`walker_control::scenario::paths`).

use crate::error::Result;
use std::path::Path;
use walker_control::gait::Gait;
use walker_physics::Model;

/// The gait at `path`, or the thesis gait (Table 3.1).
pub fn gait(path: Option<&Path>) -> Result<Gait> {
    Ok(Gait::load_or_thesis(path)?)
}

/// The model with the parameters at `path`, or RABBIT (thesis Table 2.1).
pub fn model(path: Option<&Path>) -> Result<Model> {
    Ok(Model::new(walker_physics::robot::load_params(path)?)?)
}
