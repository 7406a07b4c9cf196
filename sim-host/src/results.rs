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

use crate::error::ResultsError;
use crate::plots;

/// Identifies a folder written by `sim-host`.
pub const MARKER: &str = ".sim-host-results";
/// Written last, when the run is whole.
pub const COMPLETE: &str = "COMPLETE";
/// Written last, when it is not (contains the cause).
pub const INCOMPLETE: &str = "INCOMPLETE";

/// Names an older results folder may hold at its top (from before the marker existed).
fn is_result_name(name: &str) -> bool {
    matches!(
        name,
        "trace.csv"
            | EVENTS_FILE
            | "summary.json"
            | MARKER
            | COMPLETE
            | INCOMPLETE
            | crate::provenance::BUILD_FILE
            | crate::provenance::SCENARIO_FILE
    ) || is_figure(name)
}

fn is_figure(name: &str) -> bool {
    name.starts_with("fig") && name.ends_with(".png")
}

/// The files a law's folder of `compare` holds (`ppc/`, `pd/`).
fn is_law_file(name: &str) -> bool {
    matches!(
        name,
        "trace.csv"
            | EVENTS_FILE
            | "summary.json"
            | crate::provenance::BUILD_FILE
            | crate::provenance::SCENARIO_FILE
    ) || is_figure(name)
}

/// The controller's events of a run, one row each (`step,t,id,name,severity,arg`).
pub const EVENTS_FILE: &str = "events.csv";

/// Writes the events of a run as CSV: the dictionary's ID (hex) and name, the severity's
/// name, the step count and time the controller stamped, the argument (hex); a last
/// line `# not kept: N` when the log was full.
pub fn write_events(path: &Path, log: &sim_core::endpoint::EventLog) -> Result<(), ResultsError> {
    use std::fmt::Write as _;
    let mut s = String::from("step,t,id,name,severity,arg\n");
    for e in &log.events {
        let _ = writeln!(
            s,
            "{},{},{:#06x},{},{},{:#x}",
            e.step,
            e.t,
            e.id.0,
            e.id.name().unwrap_or("UNKNOWN"),
            e.severity.name(),
            e.arg
        );
    }
    if log.lost > 0 {
        let _ = writeln!(s, "# not kept: {}", log.lost);
    }
    std::fs::write(path, s).map_err(ResultsError::io(path))
}

/// The names in an unmarked folder that are not results, looked at in depth: a `ppc/` or
/// `pd/` folder must hold nothing but a law's result files, and a result name must be a
/// file (or a link, which the swap removes without following), not a folder.
fn foreign_names(out: &Path) -> Result<Vec<String>, ResultsError> {
    let mut foreign = Vec::new();
    let entries = |d: &Path| -> Result<Vec<(String, std::fs::FileType)>, ResultsError> {
        let mut v = Vec::new();
        for entry in std::fs::read_dir(d).map_err(ResultsError::io(d))? {
            let entry = entry.map_err(ResultsError::io(d))?;
            let kind = entry.file_type().map_err(ResultsError::io(entry.path()))?;
            v.push((entry.file_name().to_string_lossy().into_owned(), kind));
        }
        Ok(v)
    };
    for (name, kind) in entries(out)? {
        if (name == "ppc" || name == "pd") && kind.is_dir() {
            for (inner, k) in entries(&out.join(&name))? {
                if !is_law_file(&inner) || k.is_dir() {
                    foreign.push(format!("{name}/{inner}"));
                }
            }
        } else if !is_result_name(&name) || kind.is_dir() {
            foreign.push(name);
        }
    }
    foreign.sort();
    Ok(foreign)
}

/// The longest part of `--out`'s name kept in the staging folder's name, so that a name
/// of the file system's longest (255 bytes) still leaves room for `.NAME.partial-PID`.
const STAGING_NAME_BYTES: usize = 200;

/// `path` made absolute, through the deepest part of it that exists (symlinks resolved),
/// so that `a/../b` and a link into `out` are seen for what they are.
pub fn resolved(path: &Path) -> PathBuf {
    let abs = std::path::absolute(path).unwrap_or_else(|_| path.to_path_buf());
    let mut rest = Vec::new();
    let mut head = abs.as_path();
    loop {
        if let Ok(c) = head.canonicalize() {
            return rest.iter().rev().fold(c, |p: PathBuf, n| p.join(n));
        }
        match (head.parent(), head.file_name()) {
            (Some(p), Some(n)) => {
                rest.push(n.to_owned());
                head = p;
            }
            _ => return abs,
        }
    }
}

/// Refuses an input inside the folder `out`, which is about to be replaced whole (or a
/// folder input that holds `out`): the scenario flown, the link capture, the campaign
/// file and its base, a shard folder, a `runs.csv` to check against.
pub fn outside(out: &Path, inputs: &[(&'static str, &Path)]) -> Result<(), ResultsError> {
    let o = resolved(out);
    for (what, p) in inputs {
        let r = resolved(p);
        if r.starts_with(&o) || o.starts_with(&r) && r.is_dir() {
            return Err(ResultsError::InputInside {
                what,
                input: p.to_path_buf(),
                out: out.to_path_buf(),
            });
        }
    }
    Ok(())
}

/// Removes the staging folders (`.NAME.partial-PID`, `.NAME.old-PID`) of earlier runs
/// into the same `--out` whose process is gone (a SIGKILL, a power cut), when they hold
/// the marker (sim-host wrote them). Linux: a live process has `/proc/PID`.
fn remove_stale(parent: &Path, short: &str) {
    if !Path::new("/proc/self").exists() {
        return;
    }
    let Ok(entries) = std::fs::read_dir(parent) else {
        return;
    };
    for entry in entries.filter_map(Result::ok) {
        let name = entry.file_name().to_string_lossy().into_owned();
        let pid = [".partial-", ".old-"].iter().find_map(|tag| {
            name.strip_prefix(&format!(".{short}{tag}"))
                .and_then(|p| p.parse::<u32>().ok())
        });
        let Some(pid) = pid else { continue };
        let path = entry.path();
        if pid != std::process::id()
            && !Path::new("/proc").join(pid.to_string()).exists()
            && std::fs::symlink_metadata(path.join(MARKER)).is_ok()
        {
            let _ = std::fs::remove_dir_all(&path);
        }
    }
}

/// A results folder being written.
#[derive(Debug)]
pub struct ResultsDir {
    out: PathBuf,
    staging: PathBuf,
    finished: bool,
}

impl ResultsDir {
    /// Checks `out` (and that no input is inside it) and creates the staging folder
    /// beside it.
    pub fn prepare(out: &Path, inputs: &[(&'static str, &Path)]) -> Result<Self, ResultsError> {
        let name = out
            .file_name()
            .and_then(|n| n.to_str())
            .filter(|n| !n.is_empty() && *n != "." && *n != "..")
            .ok_or_else(|| ResultsError::Name {
                out: out.to_path_buf(),
            })?
            .to_owned();
        outside(out, inputs)?;
        match std::fs::symlink_metadata(out) {
            Ok(m) if !m.is_dir() => {
                return Err(ResultsError::NotAFolder {
                    out: out.to_path_buf(),
                })
            }
            Ok(_) => {
                let marked = std::fs::symlink_metadata(out.join(MARKER)).is_ok();
                let mut holds = if marked {
                    Vec::new()
                } else {
                    foreign_names(out)?
                };
                if !holds.is_empty() {
                    holds.truncate(3);
                    return Err(ResultsError::Foreign {
                        out: out.to_path_buf(),
                        holds,
                    });
                }
            }
            Err(e) if e.kind() == std::io::ErrorKind::NotFound => {}
            Err(e) => return Err(ResultsError::io(out)(e)),
        }
        let parent = match out.parent() {
            Some(p) if !p.as_os_str().is_empty() => p.to_path_buf(),
            _ => PathBuf::from("."),
        };
        std::fs::create_dir_all(&parent).map_err(ResultsError::io(&parent))?;
        let mut short = name.as_str();
        while short.len() > STAGING_NAME_BYTES {
            let mut end = STAGING_NAME_BYTES.min(short.len() - 1);
            while !short.is_char_boundary(end) {
                end -= 1;
            }
            short = &short[..end];
        }
        remove_stale(&parent, short);
        let staging = parent.join(format!(".{short}.partial-{}", std::process::id()));
        if staging.exists() {
            std::fs::remove_dir_all(&staging).map_err(ResultsError::io(&staging))?;
        }
        std::fs::create_dir(&staging).map_err(ResultsError::io(&staging))?;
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
        .map_err(ResultsError::io(&marker))?;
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
    pub fn finish(self, ending: &Ending) -> Result<PathBuf, ResultsError> {
        match ending {
            Ending::Complete => self.finish_complete(),
            Ending::Failed { t, step, cause } => {
                self.finish_incomplete(&format!("failed at t = {t:.3} s (step {step}): {cause}"))
            }
            Ending::Interrupted { t, step } => {
                self.finish_incomplete(&format!("interrupted at t = {t:.3} s (step {step})"))
            }
        }
    }

    /// Marks the folder `COMPLETE` and moves it into place.
    pub fn finish_complete(self) -> Result<PathBuf, ResultsError> {
        self.swap_in(COMPLETE, "every step flown, every file written")
    }

    /// Marks the folder `INCOMPLETE` with `cause` and moves it into place.
    pub fn finish_incomplete(self, cause: &str) -> Result<PathBuf, ResultsError> {
        self.swap_in(INCOMPLETE, cause)
    }

    fn swap_in(mut self, marker: &str, text: &str) -> Result<PathBuf, ResultsError> {
        let path = self.path(marker);
        std::fs::write(&path, format!("{text}\n")).map_err(ResultsError::io(&path))?;
        // Durable before it is visible: the marker and the files it vouches for.
        let _ = std::fs::File::open(&self.staging).and_then(|d| d.sync_all());
        self.finished = swap(&self.staging, &self.out)?;
        if !self.finished {
            // The staging folder now holds the previous results: removed.
            if let Err(e) = std::fs::remove_dir_all(&self.staging) {
                crate::console::warn(&format!(
                    "sim-host: the previous results, moved to {}, could not be removed: {e}",
                    self.staging.display()
                ));
            }
            self.finished = true;
        }
        Ok(self.out.clone())
    }
}

/// Moves `staging` to `out` in one step: an atomic exchange when `out` exists (Linux
/// `renameat2(RENAME_EXCHANGE)`), so that `out` never stops existing and two runs into the
/// same `out` each swap whole (the last one wins). Returns `true` when `staging` is gone
/// (a plain rename), `false` when it now holds the previous `out` (to be removed).
fn swap(staging: &Path, out: &Path) -> Result<bool, ResultsError> {
    #[cfg(all(target_os = "linux", target_env = "gnu"))]
    {
        use nix::errno::Errno;
        use nix::fcntl::{renameat2, RenameFlags, AT_FDCWD};
        let mut tries = 0;
        loop {
            tries += 1;
            match renameat2(
                AT_FDCWD,
                staging,
                AT_FDCWD,
                out,
                RenameFlags::RENAME_NOREPLACE,
            ) {
                Ok(()) => return Ok(true),
                Err(Errno::EEXIST) | Err(Errno::ENOTEMPTY) => {}
                Err(Errno::EINVAL) | Err(Errno::ENOSYS) => break,
                Err(e) => return Err(ResultsError::io(out)(e.into())),
            }
            match renameat2(
                AT_FDCWD,
                staging,
                AT_FDCWD,
                out,
                RenameFlags::RENAME_EXCHANGE,
            ) {
                Ok(()) => return Ok(false),
                // Removed by another run between the two calls: try again.
                Err(Errno::ENOENT) if tries < 8 => {}
                Err(Errno::EINVAL) | Err(Errno::ENOSYS) => break,
                Err(e) => return Err(ResultsError::io(out)(e.into())),
            }
        }
    }
    // A file system (or a system) without the exchange: two renames, `out` missing for
    // the moment between them.
    if std::fs::symlink_metadata(out).is_ok() {
        let old = staging.with_extension(format!("old-{}", std::process::id()));
        std::fs::rename(out, &old).map_err(ResultsError::io(out))?;
        std::fs::rename(staging, out).map_err(ResultsError::io(out))?;
        std::fs::rename(&old, staging).map_err(ResultsError::io(&old))?;
        Ok(false)
    } else {
        std::fs::rename(staging, out).map_err(ResultsError::io(out))?;
        Ok(true)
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
pub fn write_run(dir: &Path, run: &Finished) -> Result<Vec<PathBuf>, ResultsError> {
    std::fs::create_dir_all(dir).map_err(ResultsError::io(dir))?;
    let trace = dir.join("trace.csv");
    let f = File::create(&trace).map_err(ResultsError::io(&trace))?;
    write_csv(&run.record.rows, BufWriter::new(f)).map_err(ResultsError::io(&trace))?;
    let events = dir.join(EVENTS_FILE);
    write_events(&events, &run.record.events)?;
    let summary = dir.join("summary.json");
    write_summary(&summary, &run.summary)?;
    Ok(vec![trace, events, summary])
}

/// Writes `summary.json` (pretty JSON, one trailing newline).
pub fn write_summary(path: &Path, summary: &Summary) -> Result<(), ResultsError> {
    let json = serde_json::to_string_pretty(summary).map_err(|source| ResultsError::Json {
        path: path.to_path_buf(),
        source,
    })?;
    std::fs::write(path, json + "\n").map_err(ResultsError::io(path))
}

/// Writes the figures of the runs (the first is the primary, a second is overlaid).
pub fn write_figures(dir: &Path, runs: &[Finished]) -> Result<Vec<PathBuf>, ResultsError> {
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
    Ok(plots::write_figures(
        dir,
        &primary,
        secondary.as_ref(),
        (f.kappa_lo, f.kappa_hi),
        (g.force_rating, g.moment_rating),
    )?)
}

#[cfg(test)]
mod tests {
    use super::*;

    type R = Result<(), Box<dyn std::error::Error>>;

    fn tmp(name: &str) -> PathBuf {
        let d =
            std::env::temp_dir().join(format!("sim-host-results-{name}-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&d);
        std::fs::create_dir_all(&d).unwrap_or_default();
        d
    }

    fn names(dir: &Path) -> Result<Vec<String>, std::io::Error> {
        let mut v = std::fs::read_dir(dir)?
            .map(|e| e.map(|e| e.file_name().to_string_lossy().into_owned()))
            .collect::<Result<Vec<_>, _>>()?;
        v.sort();
        Ok(v)
    }

    #[test]
    fn a_new_run_replaces_the_old_folder_whole() -> R {
        let root = tmp("replace");
        let out = root.join("results");
        let first = ResultsDir::prepare(&out, &[])?;
        std::fs::write(first.path("old.only"), "x")?;
        first.finish(&Ending::Complete)?;
        assert!(out.join("old.only").exists() && out.join(COMPLETE).exists());
        let second = ResultsDir::prepare(&out, &[])?;
        // Until the swap a reader still sees the whole previous run.
        assert!(out.join("old.only").exists());
        second.finish(&Ending::Interrupted { t: 1.0, step: 1000 })?;
        assert!(
            !out.join("old.only").exists(),
            "old files mixed into the new run"
        );
        assert!(!out.join(COMPLETE).exists() && out.join(INCOMPLETE).exists());
        assert_eq!(names(&root)?, ["results"], "staging or old folders left");
        Ok(())
    }

    #[test]
    fn a_foreign_folder_is_refused_before_anything_is_written() -> R {
        let root = tmp("foreign");
        std::fs::write(root.join("thesis.tex"), "precious")?;
        let e = ResultsDir::prepare(&root, &[]).err();
        assert!(matches!(e, Some(ResultsError::Foreign { .. })), "{e:?}");
        assert!(root.join("thesis.tex").exists());
        for bad in [".", "..", "/"] {
            assert!(
                matches!(
                    ResultsDir::prepare(Path::new(bad), &[]),
                    Err(ResultsError::Name { .. })
                ),
                "{bad}"
            );
        }
        Ok(())
    }

    /// Issue 17 item 1: a folder without the marker is looked at in depth; on 16712e9
    /// only the top-level names were, and `ppc/thesis.dat` was deleted with the folder.
    #[test]
    fn an_unmarked_folder_is_checked_in_depth() -> R {
        let root = tmp("deep");
        for (dir, file) in [("ppc", "thesis.dat"), ("pd", "notes.txt")] {
            let out = root.join(format!("s-{dir}"));
            std::fs::create_dir_all(out.join(dir))?;
            std::fs::write(out.join(dir).join(file), "precious")?;
            std::fs::write(out.join("summary.json"), "{}")?;
            let e = ResultsDir::prepare(&out, &[]).err();
            assert!(
                matches!(&e, Some(ResultsError::Foreign { holds, .. }) if holds == &[format!("{dir}/{file}")]),
                "{e:?}"
            );
            assert!(out.join(dir).join(file).exists());
        }
        // A result name that is a folder is not a result.
        let out = root.join("s-dir");
        std::fs::create_dir_all(out.join("trace.csv"))?;
        assert!(matches!(
            ResultsDir::prepare(&out, &[]),
            Err(ResultsError::Foreign { .. })
        ));
        // An old compare folder (no marker, only results) is still replaced.
        let out = root.join("old-compare");
        std::fs::create_dir_all(out.join("ppc"))?;
        std::fs::write(out.join("ppc").join("trace.csv"), "t\n")?;
        std::fs::write(out.join("fig2_task.png"), "png")?;
        ResultsDir::prepare(&out, &[])?.finish(&Ending::Complete)?;
        assert!(!out.join("ppc").exists() && out.join(COMPLETE).exists());
        Ok(())
    }

    #[test]
    fn an_input_inside_the_folder_is_refused() -> R {
        let root = tmp("inside");
        let out = root.join("r");
        std::fs::create_dir_all(&out)?;
        let input = out.join("my.toml");
        let e = ResultsDir::prepare(&out, &[("--scenario", &input)]).err();
        assert!(
            matches!(
                e,
                Some(ResultsError::InputInside {
                    what: "--scenario",
                    ..
                })
            ),
            "{e:?}"
        );
        let e = ResultsDir::prepare(&out, &[("shard", &root)]).err();
        assert!(matches!(e, Some(ResultsError::InputInside { .. })), "{e:?}");
        ResultsDir::prepare(&out, &[("--scenario", &root.join("beside.toml"))])?;
        Ok(())
    }

    /// The contract: a legal 250-byte `--out` name works (the staging name is bounded);
    /// on 16712e9 `.NAME.partial-PID` was longer than 255 bytes and the run failed.
    #[test]
    fn a_name_of_the_longest_legal_length_works() -> R {
        let root = tmp("long");
        let out = root.join("é".repeat(100) + &"r".repeat(50));
        assert_eq!(out.file_name().map(|n| n.len()), Some(250));
        ResultsDir::prepare(&out, &[])?.finish(&Ending::Complete)?;
        ResultsDir::prepare(&out, &[])?.finish(&Ending::Complete)?;
        assert!(out.join(COMPLETE).exists());
        assert_eq!(names(&root)?.len(), 1);
        Ok(())
    }

    /// Issue 17 item 10: runs into one `--out` at once each swap whole, `--out` never
    /// stops existing and nothing is stranded beside it (16712e9 renamed twice: a loser
    /// exited 5 and left `.NAME.old-PID`).
    #[test]
    fn concurrent_swaps_into_one_folder_leave_one_whole_folder() -> R {
        let root = tmp("race");
        let out = root.join("r");
        ResultsDir::prepare(&out, &[])?.finish(&Ending::Complete)?;
        let stop = std::sync::Arc::new(std::sync::atomic::AtomicBool::new(false));
        let watcher = {
            let (out, stop) = (out.clone(), stop.clone());
            std::thread::spawn(move || {
                let mut missing = 0;
                while !stop.load(std::sync::atomic::Ordering::SeqCst) {
                    if std::fs::symlink_metadata(&out).is_err() {
                        missing += 1;
                    }
                }
                missing
            })
        };
        let writers: Vec<_> = (0..4)
            .map(|w| {
                let out = out.clone();
                std::thread::spawn(move || -> Result<(), ResultsError> {
                    for i in 0..25 {
                        // One process: the staging names differ by a per-writer prefix.
                        let staging = out.with_file_name(format!(".r.partial-{w}-{i}"));
                        std::fs::create_dir(&staging).map_err(ResultsError::io(&staging))?;
                        std::fs::write(staging.join(COMPLETE), format!("{w} {i}\n"))
                            .map_err(ResultsError::io(&staging))?;
                        if !swap(&staging, &out)? {
                            std::fs::remove_dir_all(&staging)
                                .map_err(ResultsError::io(&staging))?;
                        }
                    }
                    Ok(())
                })
            })
            .collect();
        for w in writers {
            w.join().map_err(|_| "writer panicked")??;
        }
        stop.store(true, std::sync::atomic::Ordering::SeqCst);
        let missing = watcher.join().map_err(|_| "watcher panicked")?;
        assert_eq!(names(&root)?, ["r"], "leftovers beside --out");
        assert_eq!(names(&out)?, [COMPLETE]);
        #[cfg(all(target_os = "linux", target_env = "gnu"))]
        assert_eq!(
            missing, 0,
            "--out was missing {missing} times during the swaps"
        );
        let _ = missing;
        Ok(())
    }

    /// Leftovers of a killed run (SIGKILL cannot be caught) are cleaned by the next run
    /// into the same folder, when sim-host wrote them; anything else is left alone.
    #[test]
    fn the_leftovers_of_a_killed_run_are_cleaned() -> R {
        let root = tmp("stale");
        let out = root.join("r");
        // PID 0x7fff_fff0 is beyond any Linux pid_max: no such process.
        for (name, ours) in [
            (".r.partial-2147483632", true),
            (".r.old-2147483633", true),
            (".r.partial-2147483634", false),
        ] {
            std::fs::create_dir_all(root.join(name))?;
            if ours {
                std::fs::write(root.join(name).join(MARKER), "x")?;
            }
        }
        ResultsDir::prepare(&out, &[])?.finish(&Ending::Complete)?;
        assert_eq!(names(&root)?, [".r.partial-2147483634", "r"]);
        Ok(())
    }

    #[test]
    fn an_unfinished_run_leaves_nothing() -> R {
        let root = tmp("unfinished");
        let out = root.join("r");
        {
            let d = ResultsDir::prepare(&out, &[])?;
            std::fs::write(d.path("trace.csv"), "t\n")?;
        }
        assert!(!out.exists());
        assert_eq!(std::fs::read_dir(&root)?.count(), 0);
        Ok(())
    }
}
