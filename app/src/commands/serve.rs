//! `walker serve`: the walker in a browser ([`crate::serve`]).

use crate::args::RunArgs;
use crate::commands::window::{feet_live, feet_run};
use anyhow::{Result, bail};
use clap::Args;
use std::io::Write;
use std::net::SocketAddr;
use std::path::PathBuf;
use walker_sim::control::Scenario;

#[derive(Args, Debug)]
pub struct ServeArgs {
    /// Address and port to listen on; 127.0.0.1 (this machine only) unless told otherwise,
    /// 0.0.0.0:8080 for a class on the network, port 0 for any free one.
    #[arg(long, default_value = "127.0.0.1:8080")]
    pub bind: SocketAddr,
    /// The scenario every new session starts from (default: the thesis gait under `mpc`, as
    /// the window opens).
    #[arg(long)]
    pub scenario: Option<PathBuf>,
    /// The robot every new session starts with: a name (`rabbit`, `feet7`, `rabbit-feet`:
    /// assets/robots/NAME.toml) or a robot file; with --scenario, instead of its robot. A
    /// walker with feet (book ch. 10) runs as `walker window --robot feet7` does.
    #[arg(long = "robot", value_name = "NAME|FILE", value_parser = crate::args::robot)]
    pub robot: Option<PathBuf>,
    /// Sessions at once (one per browser tab), 1..=1000.
    #[arg(long, default_value_t = 40)]
    pub max_sessions: usize,
}

pub fn serve(a: &ServeArgs, out: &mut dyn Write) -> Result<()> {
    if !(1..=1000).contains(&a.max_sessions) {
        bail!(
            "--max-sessions must be in 1..=1000 (got {})",
            a.max_sessions
        );
    }
    // A walker with feet (`--robot feet7`, or a scenario whose robot is one) is checked as
    // the window checks it, a scenario of RABBIT's shape as the window opens it: before any
    // tab opens, each of which then starts its own run.
    let mut run = RunArgs::default();
    run.scenario = a.scenario.clone();
    run.params = a.robot.clone();
    let scenario = match feet_run(&run)? {
        Some((robot, scenario)) => {
            feet_live(&robot, &run, scenario.as_ref(), 100_000)?;
            let mut scenario = scenario.unwrap_or_default();
            scenario.params = Some(robot);
            scenario
        }
        None => {
            let mut scenario = match &a.scenario {
                Some(path) => Scenario::load(path)?,
                None => Scenario {
                    controller: "mpc".into(),
                    ..Scenario::default()
                },
            };
            if let Some(robot) = &a.robot {
                scenario.params = Some(robot.clone());
            }
            crate::viewer::live::check_ranges(&scenario)?;
            crate::viewer::live::Live::new(scenario.clone())?;
            scenario
        }
    };
    crate::serve::serve(
        crate::serve::Options {
            bind: a.bind,
            scenario,
            max_sessions: a.max_sessions,
        },
        out,
    )
}
