//! Command-line interface (the contract of `docs/cli.md`): parses the arguments and hands
//! each subcommand to its module in `commands/`. Errors are one line on stderr naming
//! the bad input, exit code 2.

use crate::commands::analyses::{
    BasinArgs, CrosscheckArgs, PoincareArgs, StrideDirectionArgs, TunePdArgs, ZeroDynamicsArgs,
};
use crate::commands::golden::GoldenArgs;
use crate::commands::optimize::OptimizeArgs;
use crate::commands::simulate::SimulateArgs;
use crate::commands::window::{HeadlessArgs, WindowArgs};
use crate::commands::{analyses, golden, optimize, simulate, window};
use anyhow::Result;
use clap::{Args, Parser, Subcommand};
use std::ffi::OsString;
use std::io::Write;

#[derive(Parser, Debug)]
#[command(
    name = "walker",
    version,
    about = "Underactuated planar bipedal walking: the five-link RABBIT walker"
)]
struct Cli {
    #[command(subcommand)]
    command: Option<Command>,
}

#[derive(Subcommand, Debug)]
enum Command {
    /// Run a scenario: per-step table, --csv with every sample, --json summary.
    Simulate(Box<SimulateArgs>),
    /// The performance table (medians of repeated timings).
    Bench(BenchArgs),
    /// The hybrid zero dynamics of a gait: V_zero, δ², ζ*, existence and stability.
    ZeroDynamics(ZeroDynamicsArgs),
    /// Fixed point and eigenvalues of the closed-loop stride-to-stride map.
    Poincare(PoincareArgs),
    /// Basin of attraction over q5, q5' offsets of the initial state (thesis 6.1).
    Basin(Box<BasinArgs>),
    /// The thesis' PD gain search (§3.6.1) on the Poincaré eigenvalues.
    TunePd(TunePdArgs),
    /// The coefficient event-based PI control (--stride pi) updates, for each gait: the
    /// finite-difference test of book (7.27)-(7.28).
    StrideDirection(StrideDirectionArgs),
    /// A disturbance campaign: every point of a sweep spec, as Parquet shards and a summary.
    Sweep(Box<crate::commands::sweep::SweepArgs>),
    /// Open the window (the default without a subcommand).
    Window(Box<WindowArgs>),
    /// Render a scenario off-screen to numbered PNGs, a GIF or an APNG (the window's frames,
    /// deterministic).
    Headless(Box<HeadlessArgs>),
    /// Screenshot goldens: `golden add NAME --scenario FILE --at SECONDS` registers a new one.
    Golden(GoldenArgs),
    /// The analytic plant against its rapier2d multibody twins, each metric with its tolerance.
    Crosscheck(CrosscheckArgs),
    /// The walker in a browser: an HTTP + WebSocket server, one simulation per tab.
    Serve(crate::commands::serve::ServeArgs),
    /// HZD gait design (thesis 3.66): SQP over the Bézier coefficients; --out gait.json.
    /// Exit code 1 when the design is infeasible or does not converge.
    Optimize(Box<OptimizeArgs>),
}

#[derive(Args, Debug)]
struct BenchArgs {
    /// Fewer repetitions (for a quick look; medians get noisier).
    #[arg(long)]
    quick: bool,
}

/// Runs the command line `args` (including the program name); returns the exit code.
pub fn run<I, T>(args: I, out: &mut dyn Write, err: &mut dyn Write) -> i32
where
    I: IntoIterator<Item = T>,
    T: Into<OsString> + Clone,
{
    let cli = match Cli::try_parse_from(args) {
        Ok(cli) => cli,
        Err(e) => {
            let code = if e.use_stderr() { 2 } else { 0 };
            let text = e.render().to_string();
            let _ = if code == 0 {
                write!(out, "{text}")
            } else {
                writeln!(err, "{}", clap_one_line(&text))
            };
            return code;
        }
    };
    match dispatch(cli, out, err) {
        Ok(code) => code,
        // A closed stdout (`walker simulate | head -1`) is the reader's choice, not bad input.
        Err(e) if is_broken_pipe(&e) => 0,
        Err(e) => {
            let _ = writeln!(err, "error: {}", one_line(&e));
            2
        }
    }
}

/// clap's message up to its usage line, as one line: the problem and what it names (a
/// missing argument is on the line after "the following required arguments were not
/// provided:").
fn clap_one_line(text: &str) -> String {
    let named: Vec<&str> = text
        .lines()
        .map(str::trim)
        .take_while(|l| !l.is_empty() && !l.starts_with("Usage:"))
        .collect();
    if named.is_empty() {
        "error: invalid arguments".into()
    } else {
        named.join(" ")
    }
}

fn is_broken_pipe(e: &anyhow::Error) -> bool {
    e.chain().any(|c| {
        c.downcast_ref::<std::io::Error>()
            .is_some_and(|io| io.kind() == std::io::ErrorKind::BrokenPipe)
    })
}

fn one_line(e: &anyhow::Error) -> String {
    let chain: Vec<String> = e.chain().map(|c| c.to_string()).collect();
    chain.join(": ").replace('\n', " ")
}

fn dispatch(cli: Cli, out: &mut dyn Write, err: &mut dyn Write) -> Result<i32> {
    match cli.command {
        Some(Command::Simulate(a)) => simulate::simulate(&a, out, err),
        Some(Command::Bench(b)) => {
            let mut report = walker_sim::bench::bench(b.quick)?;
            report.rows.extend(crate::viewer::bench_animation(b.quick)?);
            write!(out, "{report}").map_err(Into::into)
        }
        Some(Command::ZeroDynamics(z)) => analyses::zero_dynamics(&z, out, err),
        Some(Command::StrideDirection(d)) => analyses::stride_direction(&d, out),
        Some(Command::Poincare(p)) => analyses::poincare(&p, out),
        Some(Command::Basin(b)) => analyses::basin(&b, out, err),
        Some(Command::TunePd(t)) => analyses::tune_pd(&t, out),
        Some(Command::Sweep(s)) => crate::commands::sweep::sweep(&s, out),
        Some(Command::Window(w)) => window::window(&w, out),
        Some(Command::Headless(h)) => window::headless(&h, out),
        Some(Command::Golden(g)) => golden::golden(&g, out),
        Some(Command::Crosscheck(c)) => analyses::crosscheck(&c, out),
        Some(Command::Serve(s)) => crate::commands::serve::serve(&s, out),
        Some(Command::Optimize(o)) => {
            return Ok(if optimize::optimize(&o, out, err)? {
                0
            } else {
                1
            });
        }
        None => window::window(&WindowArgs::default(), out),
    }
    .map(|()| 0)
}
