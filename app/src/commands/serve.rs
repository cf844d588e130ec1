//! `walker serve`: the walker in a browser ([`crate::serve`]).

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
    let scenario = match &a.scenario {
        Some(path) => Scenario::load(path)?,
        None => Scenario {
            controller: "mpc".into(),
            ..Scenario::default()
        },
    };
    // A scenario the page cannot show, or that does not build, is refused here, before any
    // tab opens (as the window refuses it).
    crate::viewer::live::check_ranges(&scenario)?;
    crate::viewer::live::Live::new(scenario.clone())?;
    crate::serve::serve(
        crate::serve::Options {
            bind: a.bind,
            scenario,
            max_sessions: a.max_sessions,
        },
        out,
    )
}
