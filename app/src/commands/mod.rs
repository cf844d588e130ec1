//! One module per group of subcommands: its options (clap) and how it prints the library's
//! report. The work itself is `walker_sim`'s.

pub mod analyses;
pub mod golden;
pub mod optimize;
pub mod serve;
pub mod simulate;
pub mod sweep;
pub mod window;
