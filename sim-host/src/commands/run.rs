//! `sim-host run` and `sim-host compare`: the paper's mission in closed loop, and the files
//! it writes (`summary.json`, `trace.csv`, figures).

use std::path::Path;

use controller::{Controller, LawKind};
use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};

use crate::console::{self, Failure};
use crate::error::{FlagError, ResultsError};
use crate::results::{
    law_name, write_events, write_figures, write_summary, Finished, ResultsDir, EVENTS_FILE,
};
use sim_core::closed_loop::{fly_observed, Ending, Verdict};
use sim_core::endpoint::{Endpoint, InProcess, InProcessF32};
use sim_core::link::LinkOptions;
use sim_core::scenario::Scenario;
use sim_core::summary::{summarize, RunStatus, StepCost};

use super::trace_thread::TraceThread;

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
    /// The inputs of the flight (the scenario file, the link capture), refused inside
    /// `out`.
    pub inputs: &'a [(&'static str, &'a Path)],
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
/// complete or incomplete (see [`crate::results`]). A result that cannot be written (the
/// trace, the link capture, a summary) ends the flights, marks the folder incomplete and
/// is the error returned ([`Failure::Results`], exit 5).
pub fn fly_and_write(req: &Request) -> Result<Outcome, Failure> {
    let results = ResultsDir::prepare(req.out, req.inputs)?;
    let mut runs: Vec<Finished> = Vec::new();
    let mut ending = Ending::Complete;
    // The first result that could not be written.
    let mut lost: Option<ResultsError> = None;
    for &law in req.laws {
        let mut flown = req.scenario.clone();
        flown.controller.law = law;
        let mut link = sim_core::link::open(req.link, &flown)?;
        let mut single = if req.f32 {
            if link.is_some() {
                return Err(FlagError::F32WithLink.into());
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
        std::fs::create_dir_all(&dir).map_err(ResultsError::io(&dir))?;
        crate::provenance::write_scenario(&dir, &flown)?;
        let (mut run, mut flight_ending, trace_lost) =
            fly_streaming(&flown, endpoint, req.quiet, &dir)?;
        let mut lose = |e: ResultsError, ending: &mut Ending, run: &mut Finished| {
            if ending.is_complete() {
                let (t, step) = run
                    .record
                    .rows
                    .last()
                    .map_or((0.0, 0), |r| (r.t, run.record.rows.len() as u64 - 1));
                *ending = Ending::Failed {
                    t,
                    step,
                    cause: e.to_string(),
                };
                run.summary.run = RunStatus::of(ending, &run.record.rows, planned(&flown));
            }
            lost.get_or_insert(e);
        };
        if let Some(e) = trace_lost {
            lose(e, &mut flight_ending, &mut run);
        }
        if let Some(l) = link.as_mut() {
            run.summary.step_cost = StepCost::of(&l.step_costs());
            if let Err(source) = l.finish_capture() {
                let path = req.link.record.clone().unwrap_or_default();
                lose(
                    ResultsError::Io { path, source },
                    &mut flight_ending,
                    &mut run,
                );
            }
            console::out(&format!("{}\n", l.report()))?;
        }
        match write_summary(&dir.join("summary.json"), &run.summary) {
            Ok(()) => {}
            Err(e) => lose(e, &mut flight_ending, &mut run),
        }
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
        Err(e) if ending.is_complete() => return Err(e.into()),
        // A partial run may hold values the plots cannot scale; its trace is what matters.
        Err(e) => console::warn(&format!("sim-host: figures of the partial run: {e}")),
    }
    let path = match results.finish(&ending) {
        Ok(p) => p,
        // A full disk: the marker cannot be written either, and `--out` keeps what it
        // had; the first result lost is the error, the marker's a consequence.
        Err(e) => {
            if let Some(first) = lost {
                console::warn(&format!("sim-host: {e}"));
                return Err(first.into());
            }
            return Err(e.into());
        }
    };
    console::out(&format!(
        "results in {}/ ({})\n",
        path.display(),
        if ending.is_complete() {
            "complete"
        } else {
            "INCOMPLETE: see summary.json `run`"
        }
    ))?;
    if let Some(e) = lost {
        return Err(e.into());
    }
    Ok(Outcome {
        pass: runs.first().is_some_and(|r| r.summary.all_pass()),
        ending,
    })
}

/// The steps a scenario plans (its first at t = 0).
fn planned(scenario: &Scenario) -> u64 {
    (scenario.duration / scenario.controller.dt).round() as u64 + 1
}

/// Flies one law, writing its trace row by row into `dir/trace.csv`; the trace's write
/// error, if one stopped the flight.
fn fly_streaming(
    scenario: &Scenario,
    endpoint: &mut dyn Endpoint,
    quiet: bool,
    dir: &Path,
) -> Result<(Finished, Ending, Option<ResultsError>), Failure> {
    let law = scenario.controller.law;
    let path = dir.join("trace.csv");
    let mut trace =
        TraceThread::create(&path, scenario.flight.enabled).map_err(ResultsError::io(&path))?;
    let bar = progress(quiet, law_name(law));
    let mut lost: Option<std::io::Error> = None;
    let flight = fly_observed(scenario, endpoint, |k, n, row| {
        if k == 0 {
            bar.set_length(n);
        }
        if k % 250 == 0 || k == n {
            bar.set_position(k);
        }
        if let Err(e) = trace.row(row) {
            let cause = format!("{}: {e}", path.display());
            lost = Some(e);
            return Verdict::Fail(cause);
        }
        if console::interrupted() {
            return Verdict::Interrupt;
        }
        Verdict::Continue
    })
    .map_err(|e| match e {
        sim_core::closed_loop::RunError::Plant(p) => Failure::Plant(p),
        sim_core::closed_loop::RunError::Endpoint(l) => Failure::Link(l),
        sim_core::closed_loop::RunError::Stopped(cause) => Failure::Flight {
            out: dir.to_path_buf(),
            t: 0.0,
            step: 0,
            cause,
        },
    })?;
    bar.finish_and_clear();
    let ending = flight.ending;
    if lost.is_none() {
        if let Err(e) = trace.finish() {
            lost = Some(e);
        }
    }
    let mut lost = lost.map(|source| ResultsError::Io { path, source });
    if let Err(e) = write_events(&dir.join(EVENTS_FILE), &flight.record.events) {
        lost.get_or_insert(e);
    }
    if flight.record.events.lost > 0 {
        console::warn(&format!(
            "sim-host: {} controller events not kept (the log holds {})",
            flight.record.events.lost,
            sim_core::endpoint::EventLog::CAPACITY
        ));
    }
    let mut summary = summarize(scenario, law_name(law), &flight.record);
    summary.run = RunStatus::of(&ending, &flight.record.rows, planned(scenario));
    Ok((
        Finished {
            scenario: scenario.clone(),
            record: flight.record,
            summary,
        },
        ending,
        lost,
    ))
}
