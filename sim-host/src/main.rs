//! `sim-host`: the host side of the dual-arm docking simulator.

use std::process::ExitCode;

use clap::{Parser, Subcommand};
use sim_host::commands::{drift, model, parse_vector};
use sim_host::plant::PlantConfig;

/// Host simulator for the dual-arm space robot docking a captured target.
///
/// All quantities are SI (m, kg, s, N, N m) and angles are radians, unless a flag says
/// otherwise.
#[derive(Parser, Debug)]
#[command(version, about)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand, Debug)]
enum Command {
    /// Evaluate the dynamics model at one configuration (paper parameters).
    ///
    /// Prints M(q) (9x9), the bias C(q,q')q' (with --qd), the task vector X, the target
    /// pose implied by the left chain, the lock residuals and the closed-chain Mc (4x4).
    /// SI units, radians.
    Model {
        /// q = "x0,y0,th0,th1,th2,th3,th4,th5,th6" (m, rad).
        #[arg(long, allow_hyphen_values = true)]
        q: String,
        /// q' = "dx0,dy0,dth0,...,dth6" (m/s, rad/s).
        #[arg(long, allow_hyphen_values = true)]
        qd: Option<String>,
        /// Print one JSON object instead of text.
        #[arg(long)]
        json: bool,
    },
    /// Free (zero-torque) closed-chain motion after the capture, with energy, momentum and
    /// lock residuals over time.
    Drift {
        /// Duration (s).
        #[arg(long, default_value_t = 10.0)]
        duration: f64,
        /// Print a sample every this many seconds.
        #[arg(long, default_value_t = 1.0)]
        every: f64,
        /// Integration step (s).
        #[arg(long, default_value_t = 1e-3)]
        dt: f64,
        /// Print one JSON object instead of text.
        #[arg(long)]
        json: bool,
    },
}

fn run(cli: Cli) -> Result<(), String> {
    match cli.command {
        Command::Model { q, qd, json } => {
            let q = parse_vector::<9>("q", &q)?;
            let qd = qd.map(|s| parse_vector::<9>("qd", &s)).transpose()?;
            let report = model::evaluate(q, qd);
            if json {
                println!(
                    "{}",
                    serde_json::to_string(&report).map_err(|e| e.to_string())?
                );
            } else {
                print!("{}", model::render_text(&report));
            }
        }
        Command::Drift {
            duration,
            every,
            dt,
            json,
        } => {
            if !(duration.is_finite()
                && duration >= 0.0
                && dt.is_finite()
                && dt > 0.0
                && every > 0.0)
            {
                return Err("--duration must be >= 0, --dt and --every > 0".into());
            }
            let config = PlantConfig {
                dt,
                ..PlantConfig::default()
            };
            let report = drift::run(config, duration, every).map_err(|e| e.to_string())?;
            if json {
                println!(
                    "{}",
                    serde_json::to_string(&report).map_err(|e| e.to_string())?
                );
            } else {
                print!("{}", drift::render_text(&report));
            }
        }
    }
    Ok(())
}

fn main() -> ExitCode {
    match run(Cli::parse()) {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("sim-host: {e}");
            ExitCode::from(2)
        }
    }
}
