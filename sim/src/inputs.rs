//! The inputs most operations share: a gait file and a parameter file, each optional (the
//! thesis gait and RABBIT by default).

use crate::error::Result;
use std::path::Path;
use walker_control::gait::Gait;
use walker_physics::{Model, Params};

/// The gait at `path`, or the thesis gait (Table 3.1).
pub fn gait(path: Option<&Path>) -> Result<Gait> {
    Ok(Gait::load_or_thesis(path)?)
}

/// The model with the parameters at `path`, or RABBIT (thesis Table 2.1).
pub fn model(path: Option<&Path>) -> Result<Model> {
    Ok(Model::new(Params::load_or_rabbit(path)?)?)
}
