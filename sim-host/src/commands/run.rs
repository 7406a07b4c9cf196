//! `sim-host run` and `sim-host compare`: the paper's mission in closed loop, and the files
//! it writes (`summary.json`, `trace.csv`, figures).

use std::fs::File;
use std::io::BufWriter;
use std::path::{Path, PathBuf};

use controller::{Controller, LawKind};
use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};

use crate::closed_loop::{fly, Endpoint, InProcess, RunRecord};
use crate::scenario::Scenario;
use crate::summary::{summarize, Summary};
use crate::trace::write_csv;

/// Name of a law on the command line and in reports.
pub fn law_name(law: LawKind) -> &'static str {
    match law {
        LawKind::Ppc => "ppc",
        LawKind::Pd => "pd",
    }
}

/// One finished run.
#[derive(Debug)]
pub struct Finished {
    /// The scenario as flown.
    pub scenario: Scenario,
    /// The record.
    pub record: RunRecord,
    /// Its summary.
    pub summary: Summary,
}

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

/// Writes `trace.csv` and `summary.json` of a run into `dir`.
pub fn write_run(dir: &Path, run: &Finished) -> Result<Vec<PathBuf>, String> {
    std::fs::create_dir_all(dir).map_err(|e| format!("cannot create {}: {e}", dir.display()))?;
    let trace = dir.join("trace.csv");
    let f = File::create(&trace).map_err(|e| format!("{}: {e}", trace.display()))?;
    write_csv(&run.record.rows, BufWriter::new(f))
        .map_err(|e| format!("{}: {e}", trace.display()))?;
    let summary = dir.join("summary.json");
    let json = serde_json::to_string_pretty(&run.summary).map_err(|e| e.to_string())?;
    std::fs::write(&summary, json + "\n").map_err(|e| format!("{}: {e}", summary.display()))?;
    Ok(vec![trace, summary])
}

/// Writes the figures of the runs (the first is the primary, a second is overlaid).
pub fn write_figures(dir: &Path, runs: &[Finished]) -> Result<Vec<PathBuf>, String> {
    let Some(first) = runs.first() else {
        return Ok(Vec::new());
    };
    fn series(r: &Finished) -> crate::plots::Series<'_> {
        crate::plots::Series {
            label: law_name(r.scenario.controller.law),
            rows: &r.record.rows,
        }
    }
    let primary = series(first);
    let secondary = runs.get(1).map(series);
    let f = &first.scenario.controller.funnel;
    crate::plots::write_figures(dir, &primary, secondary.as_ref(), (f.kappa_lo, f.kappa_hi))
        .map_err(|e| e.to_string())
}
