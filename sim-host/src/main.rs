//! `sim-host`: the host side of the dual-arm docking simulator.

use std::process::ExitCode;

use std::path::PathBuf;

use clap::{Args, Parser, Subcommand, ValueEnum};
use controller::{LawKind, Profile};
use sim_host::commands::run::{fly_law, write_run, Finished};
use sim_host::commands::{drift, model, parse_vector};
use sim_host::plant::PlantConfig;
use sim_host::scenario::Scenario;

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

#[derive(Clone, Copy, Debug, PartialEq, Eq, ValueEnum)]
enum Which {
    /// Prescribed-performance sliding-mode impedance control with RBF compensation.
    Ppc,
    /// The PD baseline.
    Pd,
    /// Both, overlaid.
    Both,
}

#[derive(Clone, Copy, Debug, PartialEq, Eq, ValueEnum)]
enum ProfileArg {
    /// The paper's profile as printed.
    Literal,
    /// Corners rounded (ours).
    Smoothed,
}

/// What to fly.
#[derive(Args, Debug)]
struct FlyArgs {
    /// Scenario file (TOML); the paper's mission when absent (see `scenario --print-default`).
    #[arg(long)]
    scenario: Option<PathBuf>,
    /// Output folder.
    #[arg(long, default_value = "results")]
    out: PathBuf,
    /// Override the scenario's reference profile.
    #[arg(long, value_enum)]
    profile: Option<ProfileArg>,
    /// Turn the RBF network off.
    #[arg(long)]
    no_rbf: bool,
    /// Give the controller the plant's exact parameters (no model error).
    #[arg(long)]
    exact_model: bool,
    /// Override the simulated time (s).
    #[arg(long)]
    duration: Option<f64>,
    /// Scale the PD baseline's bandwidth by S (Kp by S^2, Kd by S), for tuning sweeps.
    #[arg(long)]
    pd_scale: Option<f64>,
    /// No progress bar.
    #[arg(long)]
    quiet: bool,
    /// Exit with status 1 when a claim of the paper fails.
    #[arg(long)]
    check: bool,
    /// Where the controller runs: inproc, loopback, pipe, tcp:HOST:PORT, serial:PATH, qemu:ELF (processor in the loop).
    #[arg(long, default_value = "inproc")]
    link: sim_host::link::LinkSpec,
    /// Record the raw bytes of both link directions (see docs/PROTOCOL.md).
    #[arg(long)]
    record_link: Option<PathBuf>,
    /// Seeded fault injection on the link, e.g. `corrupt=0.01,drop=0.001,seed=7`.
    #[arg(long)]
    inject: Option<String>,
    /// Paced real time (1 ms per step) instead of lockstep.
    #[arg(long)]
    paced: bool,
    /// Run the in-process controller in single precision (the Cortex-M4F FPU's arithmetic).
    #[arg(long)]
    f32: bool,
}

impl FlyArgs {
    fn scenario(&self) -> Result<Scenario, String> {
        let mut s = match &self.scenario {
            Some(p) => Scenario::load(p).map_err(|e| e.to_string())?,
            None => Scenario::default(),
        };
        if let Some(p) = self.profile {
            s.controller.mission.profile = match p {
                ProfileArg::Literal => Profile::Literal,
                ProfileArg::Smoothed => Profile::Smoothed,
            };
        }
        if self.no_rbf {
            s.controller.rbf.enabled = false;
        }
        if self.exact_model {
            s.controller.model = s.plant.params;
        }
        if let Some(d) = self.duration {
            s.duration = d;
        }
        if let Some(k) = self.pd_scale {
            if !(k.is_finite() && k > 0.0) {
                return Err("--pd-scale must be > 0".into());
            }
            s.controller.pd.kp = s.controller.pd.kp.map(|g| g * k * k);
            s.controller.pd.kd = s.controller.pd.kd.map(|g| g * k);
        }
        s.validate().map_err(|e| e.to_string())?;
        Ok(s)
    }
}

#[derive(Subcommand, Debug)]
enum Command {
    /// Fly the mission in closed loop and write summary.json, trace.csv and the figures.
    ///
    /// With no arguments: the paper's mission (with our 10 % target model error) and the
    /// PPC controller, into ./results.
    Run {
        /// Controller.
        #[arg(long, value_enum, default_value = "ppc")]
        controller: Which,
        #[command(flatten)]
        fly: FlyArgs,
    },
    /// Fly PPC and PD on the same scenario and overlay them (as the paper's figures do).
    Compare {
        #[command(flatten)]
        fly: FlyArgs,
    },
    /// Scenario files.
    Scenario {
        /// Write the built-in default scenario (the paper's mission) as TOML to stdout.
        #[arg(long)]
        print_default: bool,
        /// Check a scenario file and report the first error.
        #[arg(long)]
        check: Option<PathBuf>,
    },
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
    /// Monte Carlo campaign over dispersed scenarios (docs/CAMPAIGN.md); `merge`, `replay`.
    Campaign(sim_host::campaign::cli::CampaignArgs),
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

/// Flies the requested laws, writes the files and prints the claim tables.
fn fly(which: Which, args: &FlyArgs) -> Result<bool, String> {
    let scenario = args.scenario()?;
    let laws: &[LawKind] = match which {
        Which::Ppc => &[LawKind::Ppc],
        Which::Pd => &[LawKind::Pd],
        Which::Both => &[LawKind::Ppc, LawKind::Pd],
    };
    let mut runs: Vec<Finished> = Vec::new();
    if let Some(parent) = args.record_link.as_ref().and_then(|p| p.parent()) {
        if !parent.as_os_str().is_empty() {
            std::fs::create_dir_all(parent).map_err(|e| format!("{}: {e}", parent.display()))?;
        }
    }
    let options = sim_host::link::LinkOptions {
        spec: args.link.clone(),
        record: args.record_link.clone(),
        inject: args.inject.clone(),
        paced: args.paced,
    };
    for &law in laws {
        let mut flown = scenario.clone();
        flown.controller.law = law;
        let mut link = sim_host::link::open(&options, &flown)?;
        let mut single = if args.f32 {
            if link.is_some() {
                return Err(
                    "--f32 is for the in-process controller (a node's precision is its build's)"
                        .into(),
                );
            }
            Some(sim_host::closed_loop::InProcessF32::new(&flown.controller)?)
        } else {
            None
        };
        let endpoint = match (link.as_mut(), single.as_mut()) {
            (Some(l), _) => Some(l.as_mut() as &mut dyn sim_host::closed_loop::Endpoint),
            (None, Some(s)) => Some(s as &mut dyn sim_host::closed_loop::Endpoint),
            (None, None) => None,
        };
        let mut run = fly_law(&scenario, law, endpoint, args.quiet)?;
        if let Some(l) = &link {
            run.summary.step_cost = sim_host::summary::StepCost::of(&l.step_costs());
        }
        if let Some(l) = &link {
            println!("{}", l.report());
        }
        let dir = if laws.len() > 1 {
            args.out.join(sim_host::commands::run::law_name(law))
        } else {
            args.out.clone()
        };
        let files = write_run(&dir, &run)?;
        print!("{}", run.summary.table());
        for f in files {
            println!("wrote {}", f.display());
        }
        println!();
        runs.push(run);
    }
    for f in sim_host::commands::run::write_figures(&args.out, &runs)? {
        println!("wrote {}", f.display());
    }
    Ok(runs.first().is_some_and(|r| r.summary.all_pass()))
}

fn run(cli: Cli) -> Result<(), String> {
    match cli.command {
        Command::Run {
            controller,
            fly: args,
        } => {
            let pass = fly(controller, &args)?;
            if args.check && !pass {
                return Err("a claim of the paper failed (see the table)".into());
            }
        }
        Command::Compare { fly: args } => {
            let pass = fly(Which::Both, &args)?;
            if args.check && !pass {
                return Err("a claim of the paper failed for PPC (see the table)".into());
            }
        }
        Command::Scenario {
            print_default,
            check,
        } => {
            if let Some(path) = check {
                let s = Scenario::load(&path).map_err(|e| e.to_string())?;
                println!("{}: ok ({})", path.display(), s.name);
            } else if print_default {
                print!("{}", Scenario::default().to_toml());
            } else {
                return Err("scenario: give --print-default or --check FILE".into());
            }
        }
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
        Command::Campaign(args) => {
            if !sim_host::campaign::cli::main(args)? {
                return Err("campaign replay differs from its recorded row".into());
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
