//! The results folder (`--out`): written whole, or marked incomplete; never mixed.
//!
//! A run writes into a staging folder beside `--out` (`.NAME.partial-PID`, invisible to a
//! reader of `--out`) and swaps it into place at the end, so a reader sees either the
//! previous results or the new ones, never a mixture, and never a file cut mid-row. The
//! last file written before the swap is the marker: `COMPLETE` when every step flew and
//! every file was written, `INCOMPLETE` (with the cause) when the flight failed or was
//! interrupted; `summary.json` then says where and why (`run`). If even that cannot be
//! written (a full disk), the staging folder is removed and `--out` keeps what it had.
//!
//! An existing non-empty `--out` is replaced only when it is a results folder (it has the
//! [`MARKER`] file, or holds nothing but result files), so a typo in `--out` never deletes
//! somebody's data; it is checked before the flight, not after.
//!
//! Also the files of a run held in memory ([`Finished`]: [`write_run`], [`write_figures`]),
//! which `compare` and a campaign's `replay` write (the analysis layer, so that the
//! campaign never calls a command).

use std::fs::File;
use std::io::BufWriter;
use std::path::{Path, PathBuf};

use controller::LawKind;
use sim_core::closed_loop::{Ending, RunRecord};
use sim_core::scenario::Scenario;
use sim_core::summary::Summary;
use sim_core::trace::write_csv;

use crate::plots;

/// Identifies a folder written by `sim-host`.
pub const MARKER: &str = ".sim-host-results";
/// Written last, when the run is whole.
pub const COMPLETE: &str = "COMPLETE";
/// Written last, when it is not (contains the cause).
pub const INCOMPLETE: &str = "INCOMPLETE";

/// Names an older results folder may hold (from before the marker existed).
fn is_result_name(name: &str) -> bool {
    matches!(
        name,
        "trace.csv"
            | "summary.json"
            | "ppc"
            | "pd"
            | MARKER
            | COMPLETE
            | INCOMPLETE
            | crate::provenance::BUILD_FILE
            | crate::provenance::SCENARIO_FILE
    ) || (name.starts_with("fig") && name.ends_with(".png"))
}

/// A results folder being written.
#[derive(Debug)]
pub struct ResultsDir {
    out: PathBuf,
    staging: PathBuf,
    finished: bool,
}

fn io(path: &Path, e: std::io::Error) -> String {
    format!("{}: {e}", path.display())
}

impl ResultsDir {
    /// Checks `out` and creates the staging folder beside it.
    pub fn prepare(out: &Path) -> Result<Self, String> {
        let name = out
            .file_name()
            .and_then(|n| n.to_str())
            .filter(|n| !n.is_empty() && *n != "." && *n != "..")
            .ok_or_else(|| {
                format!(
                    "--out {}: name a folder (not `.`, `..` or `/`)",
                    out.display()
                )
            })?
            .to_owned();
        match std::fs::symlink_metadata(out) {
            Ok(m) if !m.is_dir() => {
                return Err(format!(
                    "--out {}: exists and is not a folder",
                    out.display()
                ))
            }
            Ok(_) => {
                let mut foreign = Vec::new();
                let mut marked = false;
                for entry in std::fs::read_dir(out).map_err(|e| io(out, e))? {
                    let entry = entry.map_err(|e| io(out, e))?;
                    let n = entry.file_name().to_string_lossy().into_owned();
                    marked |= n == MARKER;
                    if !is_result_name(&n) {
                        foreign.push(n);
                    }
                }
                if !marked && !foreign.is_empty() {
                    foreign.sort();
                    foreign.truncate(3);
                    return Err(format!(
                        "--out {}: not a sim-host results folder (it holds {}); choose another folder or empty it",
                        out.display(),
                        foreign.join(", ")
                    ));
                }
            }
            Err(e) if e.kind() == std::io::ErrorKind::NotFound => {}
            Err(e) => return Err(io(out, e)),
        }
        let parent = match out.parent() {
            Some(p) if !p.as_os_str().is_empty() => p.to_path_buf(),
            _ => PathBuf::from("."),
        };
        std::fs::create_dir_all(&parent).map_err(|e| io(&parent, e))?;
        let staging = parent.join(format!(".{name}.partial-{}", std::process::id()));
        if staging.exists() {
            std::fs::remove_dir_all(&staging).map_err(|e| io(&staging, e))?;
        }
        std::fs::create_dir(&staging).map_err(|e| io(&staging, e))?;
        let dir = Self {
            out: out.to_path_buf(),
            staging,
            finished: false,
        };
        let marker = dir.path(MARKER);
        std::fs::write(
            &marker,
            "written by sim-host; replaced whole by the next run\n",
        )
        .map_err(|e| io(&marker, e))?;
        crate::provenance::write_build(&dir.path(""))?;
        Ok(dir)
    }

    /// Where a file of the results is written now (inside the staging folder).
    pub fn path(&self, relative: impl AsRef<Path>) -> PathBuf {
        self.staging.join(relative)
    }

    /// Where the results will be once finished.
    pub fn final_path(&self, relative: impl AsRef<Path>) -> PathBuf {
        self.out.join(relative)
    }

    /// Writes the marker for `ending` and moves the folder into place.
    pub fn finish(mut self, ending: &Ending) -> Result<PathBuf, String> {
        let (name, text) = match ending {
            Ending::Complete => (
                COMPLETE,
                "every step flown, every file written\n".to_owned(),
            ),
            Ending::Failed { t, step, cause } => (
                INCOMPLETE,
                format!("failed at t = {t:.3} s (step {step}): {cause}\n"),
            ),
            Ending::Interrupted { t, step } => (
                INCOMPLETE,
                format!("interrupted at t = {t:.3} s (step {step})\n"),
            ),
        };
        let marker = self.path(name);
        std::fs::write(&marker, text).map_err(|e| io(&marker, e))?;
        if self.out.exists() {
            let old = self.staging.with_file_name(format!(
                ".{}.old-{}",
                self.out
                    .file_name()
                    .map(|n| n.to_string_lossy().into_owned())
                    .unwrap_or_default(),
                std::process::id()
            ));
            std::fs::rename(&self.out, &old).map_err(|e| io(&self.out, e))?;
            std::fs::rename(&self.staging, &self.out).map_err(|e| io(&self.out, e))?;
            std::fs::remove_dir_all(&old).map_err(|e| io(&old, e))?;
        } else {
            std::fs::rename(&self.staging, &self.out).map_err(|e| io(&self.out, e))?;
        }
        self.finished = true;
        Ok(self.out.clone())
    }
}

impl Drop for ResultsDir {
    /// Not finished (the marker could not be written): nothing of this run is left, and
    /// `--out` keeps what it had.
    fn drop(&mut self) {
        if !self.finished {
            let _ = std::fs::remove_dir_all(&self.staging);
        }
    }
}

// A finished run's files: what `run`, `compare` and a campaign's `replay` write of a run
// held in memory.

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

/// Writes `trace.csv` and `summary.json` of a run into `dir` (a finished run in memory; the
/// CLI streams its trace instead: `commands::run::fly_and_write`).
pub fn write_run(dir: &Path, run: &Finished) -> Result<Vec<PathBuf>, String> {
    std::fs::create_dir_all(dir).map_err(|e| format!("cannot create {}: {e}", dir.display()))?;
    let trace = dir.join("trace.csv");
    let f = File::create(&trace).map_err(|e| format!("{}: {e}", trace.display()))?;
    write_csv(&run.record.rows, BufWriter::new(f))
        .map_err(|e| format!("{}: {e}", trace.display()))?;
    let summary = dir.join("summary.json");
    write_summary(&summary, &run.summary)?;
    Ok(vec![trace, summary])
}

/// Writes `summary.json` (pretty JSON, one trailing newline).
pub fn write_summary(path: &Path, summary: &Summary) -> Result<(), String> {
    let json = serde_json::to_string_pretty(summary).map_err(|e| e.to_string())?;
    std::fs::write(path, json + "\n").map_err(|e| format!("{}: {e}", path.display()))
}

/// Writes the figures of the runs (the first is the primary, a second is overlaid).
pub fn write_figures(dir: &Path, runs: &[Finished]) -> Result<Vec<PathBuf>, String> {
    let Some(first) = runs.first() else {
        return Ok(Vec::new());
    };
    fn series(r: &Finished) -> plots::Series<'_> {
        plots::Series {
            label: law_name(r.scenario.controller.law),
            rows: &r.record.rows,
        }
    }
    let primary = series(first);
    let secondary = runs.get(1).map(series);
    let f = &first.scenario.controller.funnel;
    let g = &first.scenario.gripper;
    plots::write_figures(
        dir,
        &primary,
        secondary.as_ref(),
        (f.kappa_lo, f.kappa_hi),
        (g.force_rating, g.moment_rating),
    )
    .map_err(|e| e.to_string())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn tmp(name: &str) -> PathBuf {
        let d =
            std::env::temp_dir().join(format!("sim-host-results-{name}-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&d);
        std::fs::create_dir_all(&d).unwrap_or_default();
        d
    }

    #[test]
    fn a_new_run_replaces_the_old_folder_whole() -> Result<(), String> {
        let root = tmp("replace");
        let out = root.join("results");
        let first = ResultsDir::prepare(&out)?;
        std::fs::write(first.path("old.only"), "x").map_err(|e| e.to_string())?;
        first.finish(&Ending::Complete)?;
        assert!(out.join("old.only").exists() && out.join(COMPLETE).exists());
        let second = ResultsDir::prepare(&out)?;
        // Until the swap a reader still sees the whole previous run.
        assert!(out.join("old.only").exists());
        second.finish(&Ending::Interrupted { t: 1.0, step: 1000 })?;
        assert!(
            !out.join("old.only").exists(),
            "old files mixed into the new run"
        );
        assert!(!out.join(COMPLETE).exists() && out.join(INCOMPLETE).exists());
        let leftovers: Vec<_> = std::fs::read_dir(&root)
            .map_err(|e| e.to_string())?
            .filter_map(Result::ok)
            .map(|e| e.file_name())
            .collect();
        assert_eq!(
            leftovers.len(),
            1,
            "staging or old folders left: {leftovers:?}"
        );
        Ok(())
    }

    #[test]
    fn a_foreign_folder_is_refused_before_anything_is_written() -> Result<(), String> {
        let root = tmp("foreign");
        std::fs::write(root.join("thesis.tex"), "precious").map_err(|e| e.to_string())?;
        let e = ResultsDir::prepare(&root).err().unwrap_or_default();
        assert!(e.contains("not a sim-host results folder"), "{e}");
        assert!(root.join("thesis.tex").exists());
        for bad in [".", "..", "/"] {
            assert!(ResultsDir::prepare(Path::new(bad)).is_err(), "{bad}");
        }
        Ok(())
    }

    #[test]
    fn an_unfinished_run_leaves_nothing() -> Result<(), String> {
        let root = tmp("unfinished");
        let out = root.join("r");
        {
            let d = ResultsDir::prepare(&out)?;
            std::fs::write(d.path("trace.csv"), "t\n").map_err(|e| e.to_string())?;
        }
        assert!(!out.exists());
        assert_eq!(
            std::fs::read_dir(&root).map_err(|e| e.to_string())?.count(),
            0
        );
        Ok(())
    }
}
