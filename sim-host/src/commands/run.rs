//! `sim-host run` and `sim-host compare`: the paper's mission in closed loop, and the files
//! it writes (`summary.json`, `trace.csv`, figures).

use std::fs::File;
use std::io::BufWriter;
use std::path::Path;

use controller::{Controller, LawKind};
use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};

use crate::console::{self, Failure};
use crate::results::{law_name, write_figures, write_summary, Finished, ResultsDir};
use sim_core::closed_loop::{fly, fly_observed, Ending, Verdict};
use sim_core::endpoint::{Endpoint, InProcess, InProcessF32};
use sim_core::link::LinkOptions;
use sim_core::scenario::Scenario;
use sim_core::summary::{summarize, RunStatus, StepCost};
use sim_core::trace::TraceWriter;

/// A progress bar on stderr for long runs (hidden when stderr is not a terminal or when
/// `quiet`).
pub fn progress(quiet: bool, label: &str) -> ProgressBar {
    let bar = ProgressBar::new(0);
    if quiet {
        bar.set_draw_target(ProgressDrawTarget::hidden());
    }
    if let Ok(style) = ProgressStyle::with_template(
        "{msg:>8} [{bar:40}] {percent:>3}% sim {pos}/{len} ms, eta {eta}",
    ) {
        bar.set_style(style.progress_chars("=> "));
    }
    bar.set_message(label.to_owned());
    bar
}

/// Flies `scenario` with `law` against an endpoint (in process when `None`).
pub fn fly_law(
    scenario: &Scenario,
    law: LawKind,
    endpoint: Option<&mut dyn Endpoint>,
    quiet: bool,
) -> Result<Finished, String> {
    let mut scenario = scenario.clone();
    scenario.controller.law = law;
    let bar = progress(quiet, law_name(law));
    let mut local;
    let endpoint: &mut dyn Endpoint = match endpoint {
        Some(e) => e,
        None => {
            local = InProcess(Controller::new(scenario.controller).map_err(|e| e.to_string())?);
            &mut local
        }
    };
    let record = fly(&scenario, endpoint, |k, n| {
        if k == 0 {
            bar.set_length(n);
        }
        if k % 250 == 0 || k == n {
            bar.set_position(k);
        }
    })
    .map_err(|e| e.to_string())?;
    bar.finish_and_clear();
    let summary = summarize(&scenario, law_name(law), &record);
    Ok(Finished {
        scenario,
        record,
        summary,
    })
}

/// What the CLI flies and where it writes it.
#[derive(Debug)]
pub struct Request<'a> {
    /// The scenario (validated).
    pub scenario: &'a Scenario,
    /// The laws, flown in order (the first is the primary of the figures).
    pub laws: &'a [LawKind],
    /// Where the controller runs.
    pub link: &'a LinkOptions,
    /// The in-process controller in single precision.
    pub f32: bool,
    /// No progress bar.
    pub quiet: bool,
    /// The results folder.
    pub out: &'a Path,
}

/// How the flights went.
#[derive(Debug)]
pub struct Outcome {
    /// The first law's claims all passed (and it flew to the end).
    pub pass: bool,
    /// How the last flight ended (the first that did not complete, if any).
    pub ending: Ending,
}

/// Flies the request's laws, streaming each trace into the results folder, and writes the
/// summaries and figures; the folder is swapped into place whole at the end, marked
/// complete or incomplete (see [`crate::results`]).
pub fn fly_and_write(req: &Request) -> Result<Outcome, Failure> {
    let results = ResultsDir::prepare(req.out).map_err(Failure::Output)?;
    let mut runs: Vec<Finished> = Vec::new();
    let mut ending = Ending::Complete;
    for &law in req.laws {
        let mut flown = req.scenario.clone();
        flown.controller.law = law;
        let mut link = sim_core::link::open(req.link, &flown)?;
        let mut single = if req.f32 {
            if link.is_some() {
                return Err(Failure::Input(
                    "--f32 is for the in-process controller (a node's precision is its build's)"
                        .into(),
                ));
            }
            Some(InProcessF32::new(&flown.controller)?)
        } else {
            None
        };
        let mut local = None;
        let endpoint: &mut dyn Endpoint = match (link.as_mut(), single.as_mut()) {
            (Some(l), _) => l.as_mut(),
            (None, Some(s)) => s,
            (None, None) => local.insert(InProcess(Controller::new(flown.controller)?)),
        };
        let relative = if req.laws.len() > 1 {
            law_name(law)
        } else {
            ""
        };
        let dir = results.path(relative);
        std::fs::create_dir_all(&dir)
            .map_err(|e| Failure::Output(format!("{}: {e}", dir.display())))?;
        crate::provenance::write_scenario(&dir, &flown).map_err(Failure::Output)?;
        let (mut run, flight_ending) = fly_streaming(&flown, endpoint, req.quiet, &dir)?;
        if let Some(l) = &link {
            run.summary.step_cost = StepCost::of(&l.step_costs());
            console::out(&format!("{}\n", l.report()))?;
        }
        write_summary(&dir.join("summary.json"), &run.summary).map_err(Failure::Output)?;
        console::out(&run.summary.table())?;
        console::out(&format!(
            "wrote {}\n\n",
            results.final_path(relative).display()
        ))?;
        runs.push(run);
        if !flight_ending.is_complete() {
            ending = flight_ending;
            break;
        }
    }
    match write_figures(&results.path(""), &runs) {
        Ok(_) => {}
        Err(e) if ending.is_complete() => return Err(Failure::Output(e)),
        // A partial run may hold values the plots cannot scale; its trace is what matters.
        Err(e) => console::warn(&format!("sim-host: figures of the partial run: {e}")),
    }
    let path = results.finish(&ending).map_err(Failure::Output)?;
    console::out(&format!(
        "results in {}/ ({})\n",
        path.display(),
        if ending.is_complete() {
            "complete"
        } else {
            "INCOMPLETE: see summary.json `run`"
        }
    ))?;
    Ok(Outcome {
        pass: runs.first().is_some_and(|r| r.summary.all_pass()),
        ending,
    })
}

/// Flies one law, writing its trace row by row into `dir/trace.csv`.
fn fly_streaming(
    scenario: &Scenario,
    endpoint: &mut dyn Endpoint,
    quiet: bool,
    dir: &Path,
) -> Result<(Finished, Ending), Failure> {
    let law = scenario.controller.law;
    let path = dir.join("trace.csv");
    let file =
        File::create(&path).map_err(|e| Failure::Output(format!("{}: {e}", path.display())))?;
    let mut trace = TraceWriter::with_columns(BufWriter::new(file), scenario.flight.enabled)
        .map_err(|e| Failure::Output(format!("{}: {e}", path.display())))?;
    let bar = progress(quiet, law_name(law));
    let flight = fly_observed(scenario, endpoint, |k, n, row| {
        if k == 0 {
            bar.set_length(n);
        }
        if k % 250 == 0 || k == n {
            bar.set_position(k);
        }
        if let Err(e) = trace.row(row) {
            return Verdict::Fail(format!("{}: {e}", path.display()));
        }
        if console::interrupted() {
            return Verdict::Interrupt;
        }
        Verdict::Continue
    })
    .map_err(|e| Failure::Run(e.to_string()))?;
    bar.finish_and_clear();
    let mut ending = flight.ending;
    let flushed = trace
        .finish()
        .and_then(|w| w.into_inner().map_err(|e| e.into_error()))
        .and_then(|f| f.sync_all());
    if let Err(e) = flushed {
        let (t, step) = flight
            .record
            .rows
            .last()
            .map_or((0.0, 0), |r| (r.t, flight.record.rows.len() as u64 - 1));
        if ending.is_complete() {
            ending = Ending::Failed {
                t,
                step,
                cause: format!("{}: {e}", path.display()),
            };
        }
    }
    let planned = (scenario.duration / scenario.controller.dt).round() as u64 + 1;
    let mut summary = summarize(scenario, law_name(law), &flight.record);
    summary.run = RunStatus::of(&ending, &flight.record.rows, planned);
    Ok((
        Finished {
            scenario: scenario.clone(),
            record: flight.record,
            summary,
        },
        ending,
    ))
}
