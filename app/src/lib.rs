//! The `walker` front end: the command line, the window and the headless renderer, over the
//! `walker-sim` library. The binary is a thin wrapper around [`cli::run`], so tests drive
//! exactly what users run.

mod args;
pub mod cli;
mod commands;
pub mod goldens;
pub mod serve;
pub mod viewer;
pub mod webdriver;
