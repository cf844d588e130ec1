//! What can go wrong in the library, each as one line naming the input (the front ends print
//! it and exit 2, or raise it).

use crate::chart::PlotError;
use walker_control::controllers::ControllerError;
use walker_control::gait::GaitError;
use walker_control::scenario::ScenarioError;
use walker_physics::{ParamsError, RobotError};

#[derive(Debug, thiserror::Error)]
pub enum Error {
    #[error(transparent)]
    Scenario(#[from] ScenarioError),
    #[error(transparent)]
    Gait(#[from] GaitError),
    #[error(transparent)]
    Params(#[from] ParamsError),
    #[error(transparent)]
    Robot(#[from] RobotError),
    #[error(transparent)]
    Controller(#[from] ControllerError),
    #[error(transparent)]
    Figure(#[from] PlotError),
    /// An argument no computation can use, e.g. `--grid must look like 41x41 (got `4`)`.
    #[error("{0}")]
    Input(String),
    /// A file that cannot be written, with the option or role that named it.
    #[error("{what} {path}: {message}")]
    Write {
        what: String,
        path: String,
        message: String,
    },
    /// A sample that could not be written to its stream (a closed pipe, a full disk).
    #[error("writing the samples")]
    Sink(#[source] std::io::Error),
    /// An analysis that found no answer (no fixed point, a singular Jacobian, ...).
    #[error("{0}")]
    Analysis(String),
}

pub type Result<T> = std::result::Result<T, Error>;

/// `Err(Error::Input(..))` with a formatted message.
macro_rules! input_error {
    ($($arg:tt)*) => {
        return Err($crate::error::Error::Input(format!($($arg)*)))
    };
}
pub(crate) use input_error;
