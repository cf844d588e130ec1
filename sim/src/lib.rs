//! `walker-sim`: the one library beneath every front end (the `walker` command line, the
//! window and the headless renderer, and the Python package and sweep runner to come). It
//! owns what they all do (run a [`Scenario`], analyse it, design a gait) and what they print:
//! every result is a `serde::Serialize` report with a `schema_version` and a `Display` text
//! form, so the CLI's JSON and its tables come from the same place. No window, no GPU: `cargo
//! tree -p walker-sim` lists no Bevy, winit, wgpu or egui crate (`tests/architecture.rs`).
//!
//! | operation | function | report |
//! |---|---|---|
//! | run a scenario | [`run::run`] | [`run::RunReport`] (+ CSV of samples) |
//! | hybrid zero dynamics (thesis 3.19–3.53) | [`zero_dynamics::analyse`] | [`zero_dynamics::ZeroDynamicsReport`] (+ figure) |
//! | stride map (thesis 6.2) | [`poincare::poincare`] | [`poincare::PoincareReport`] |
//! | basin of attraction (thesis 6.1) | [`basin::basin`] | [`basin::BasinReport`] (+ CSV, heatmap) |
//! | PD gain search (thesis §3.6.1) | [`tune::tune_pd`] | [`tune::TuneReport`] |
//! | rapier2d cross-check | [`crosscheck::crosscheck`], [`crosscheck::crosscheck_robot`] | [`crosscheck::CrosscheckReport`] |
//! | gait design (thesis 3.66) | [`design::optimize`] | [`design::DesignReport`] |
//! | stride-to-stride PI direction (book 7.27–7.28) | [`stride::directions`] | [`stride::StrideReport`] |
//! | walkers with feet (book ch. 10): run, stride map, design | [`feet::run`], [`feet::poincare`], [`feet::optimize`] | [`feet::FeetRunReport`], [`feet::FeetPoincareReport`], [`feet::FeetDesignReport`] |
//! | the gait library | [`library::GaitLibrary::scan`] | |
//! | the performance table | [`bench::bench`] | [`bench::BenchReport`] |
//! | a frame of a run (the window's scene, on the CPU) | [`picture::frames`], [`picture::draw`] | [`picture::Frame`] (+ PNG) |
//!
//! ```
//! use walker_sim::Scenario;
//! # fn main() -> Result<(), Box<dyn std::error::Error>> {
//! let run = walker_sim::run::run(&Scenario { controller: "mpc-plus".into(), steps: 5, ..Scenario::default() })?;
//! println!("{}", run.report());                                  // the per-step table
//! println!("{}", serde_json::to_string(&run.report())?);         // `walker simulate --json`
//! let (zd, report) = walker_sim::zero_dynamics::analyse(&walker_sim::physics::Model::rabbit(), &run.scenario.load_gait()?)?;
//! assert_eq!(run.report().outcome, "walked");
//! assert!(report.stable && zd.delta_zero_sq < 1.0);
//! # Ok(())
//! # }
//! ```
//!
//! The layers below are re-exported whole ([`physics`], [`control`], [`twin`]), so a front
//! end depends on this crate alone.

pub mod animation;
pub mod basin;
pub mod bench;
pub mod chart;
pub mod crosscheck;
pub mod design;
pub mod error;
pub mod feet;
pub mod files;
pub mod inputs;
pub use walker_control::gait::library;
pub mod picture;
pub mod poincare;
pub mod report;
pub mod run;
pub mod running;
pub mod stride;
pub mod sweep;
pub mod tune;
pub mod zero_dynamics;

pub use error::{Error, Result};
pub use walker_control as control;
pub use walker_control::Scenario;
pub use walker_physics as physics;
pub use walker_twin as twin;
