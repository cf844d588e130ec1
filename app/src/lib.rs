//! The `walker` command line, the window and the headless renderer.
//! The binary is a thin wrapper around [`cli::run`], so tests drive exactly what users run.

pub mod analysis;
pub mod atomic;
pub mod bench;
pub mod chart;
pub mod cli;
pub mod optimize;
pub mod report;
pub mod viewer;
