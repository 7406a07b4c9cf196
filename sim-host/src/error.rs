//! The host tools' errors, as data: what failed and with what, so that a caller (and a
//! test) matches on the kind, never on the text. Beside `sim_core::error` (the link, the
//! world models) and `sim_core::scenario::ScenarioError`: the results folder
//! ([`ResultsError`], also what `provenance` writes), the Monte Carlo campaign
//! ([`CampaignError`], its rows [`RowsError`]) and the controller node's process
//! ([`NodeError`]). `console::Failure` carries one of them and maps it to its exit code,
//! in one place (docs/HOST.md's table).

use std::fmt;
use std::io;
use std::path::PathBuf;

use sim_core::scenario::keys::KeyError;
use sim_core::scenario::ScenarioError;

use crate::plots::PlotError;

/// Why a results folder (`--out`) could not be prepared, written or swapped into place.
#[derive(Debug)]
#[non_exhaustive]
pub enum ResultsError {
    /// `--out` names no folder (`.`, `..`, `/`, or a name that is not UTF-8).
    Name {
        /// The value given.
        out: PathBuf,
    },
    /// `--out` exists and is not a folder.
    NotAFolder {
        /// The value given.
        out: PathBuf,
    },
    /// `--out` is a folder sim-host did not write: it is never replaced.
    Foreign {
        /// The folder.
        out: PathBuf,
        /// Up to three of the names it holds that are not results (`ppc/thesis.dat`).
        holds: Vec<String>,
    },
    /// An input of the command inside the folder it replaces whole (it would be deleted
    /// at the swap).
    InputInside {
        /// The flag or setting that names it, e.g. `--scenario`.
        what: &'static str,
        /// The input.
        input: PathBuf,
        /// The results folder.
        out: PathBuf,
    },
    /// A file or folder could not be created, written or moved.
    Io {
        /// The path.
        path: PathBuf,
        /// Why.
        source: io::Error,
    },
    /// A JSON file could not be encoded.
    Json {
        /// The file.
        path: PathBuf,
        /// Why.
        source: serde_json::Error,
    },
    /// A TOML file could not be encoded.
    Toml {
        /// The file.
        path: PathBuf,
        /// Why.
        source: toml::ser::Error,
    },
    /// The scenario flown could not be written as TOML.
    Scenario {
        /// The file.
        path: PathBuf,
        /// Why.
        source: ScenarioError,
    },
    /// A CSV file (a campaign's `runs.csv`) could not be written.
    Csv {
        /// The file.
        path: PathBuf,
        /// Why.
        source: csv::Error,
    },
    /// A figure could not be drawn or written.
    Figures(PlotError),
}

impl ResultsError {
    /// An I/O error at `path`.
    pub fn io(path: impl Into<PathBuf>) -> impl FnOnce(io::Error) -> Self {
        let path = path.into();
        move |source| ResultsError::Io { path, source }
    }
}

impl fmt::Display for ResultsError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            ResultsError::Name { out } => write!(
                f,
                "--out {}: name a folder (not `.`, `..` or `/`, in UTF-8)",
                out.display()
            ),
            ResultsError::NotAFolder { out } => {
                write!(f, "--out {}: exists and is not a folder", out.display())
            }
            ResultsError::Foreign { out, holds } => write!(
                f,
                "--out {}: not a sim-host results folder (it holds {}); choose another folder or empty it",
                out.display(),
                holds.join(", ")
            ),
            ResultsError::InputInside { what, input, out } => write!(
                f,
                "{what} {} is inside --out {} (or holds it): the results folder is replaced whole; keep the input elsewhere",
                input.display(),
                out.display()
            ),
            ResultsError::Io { path, source } => write!(f, "{}: {source}", path.display()),
            ResultsError::Json { path, source } => write!(f, "{}: {source}", path.display()),
            ResultsError::Toml { path, source } => write!(f, "{}: {source}", path.display()),
            ResultsError::Scenario { path, source } => {
                write!(f, "{}: {source}", path.display())
            }
            ResultsError::Csv { path, source } => write!(f, "{}: {source}", path.display()),
            ResultsError::Figures(e) => write!(f, "{e}"),
        }
    }
}

impl std::error::Error for ResultsError {
    fn source(&self) -> Option<&(dyn std::error::Error + 'static)> {
        match self {
            ResultsError::Io { source, .. } => Some(source),
            ResultsError::Json { source, .. } => Some(source),
            ResultsError::Toml { source, .. } => Some(source),
            ResultsError::Scenario { source, .. } => Some(source),
            ResultsError::Csv { source, .. } => Some(source),
            ResultsError::Figures(e) => Some(e),
            _ => None,
        }
    }
}

impl From<PlotError> for ResultsError {
    fn from(e: PlotError) -> Self {
        ResultsError::Figures(e)
    }
}

/// Why a campaign's `runs.csv` could not be read back.
#[derive(Debug)]
#[non_exhaustive]
pub enum RowsError {
    /// The CSV itself (syntax, I/O).
    Csv(csv::Error),
    /// The header is not this campaign's.
    Columns,
    /// A field that is not of its column's type.
    Field {
        /// Data row, from 1.
        row: usize,
        /// The column.
        column: String,
    },
    /// `all_pass` disagrees with the row's pass flags.
    AllPass {
        /// Data row, from 1.
        row: usize,
    },
}

impl fmt::Display for RowsError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            RowsError::Csv(e) => write!(f, "{e}"),
            RowsError::Columns => f.write_str("columns differ from this campaign's"),
            RowsError::Field { row, column } => write!(f, "row {row}: bad {column}"),
            RowsError::AllPass { row } => {
                write!(f, "row {row}: all_pass disagrees with the row's pass flags")
            }
        }
    }
}

impl std::error::Error for RowsError {
    fn source(&self) -> Option<&(dyn std::error::Error + 'static)> {
        match self {
            RowsError::Csv(e) => Some(e),
            _ => None,
        }
    }
}

/// What is wrong with a row of `runs.csv` given to `campaign merge`.
#[derive(Clone, Debug, PartialEq)]
#[non_exhaustive]
pub enum RowProblem {
    /// A law the campaign does not fly.
    LawNotFlown,
    /// A run index at or beyond the campaign's `runs`.
    Beyond {
        /// The campaign's runs.
        runs: u64,
    },
    /// A seed that is not `run_seed(seed, run)`.
    Seed {
        /// The row's.
        got: u64,
        /// The run's.
        expected: u64,
    },
    /// A pass flag its figure contradicts.
    Contradicts {
        /// The claim.
        claim: &'static str,
        /// The row's figure.
        figure: f64,
        /// The claim's bound.
        bound: f64,
        /// The run aborted (it passes nothing).
        aborted: bool,
    },
}

/// Why a campaign (or `merge`, `replay`) could not be flown or written.
#[derive(Debug)]
#[non_exhaustive]
pub enum CampaignError {
    /// An input file could not be read.
    Read {
        /// The file.
        path: PathBuf,
        /// Why.
        source: io::Error,
    },
    /// An input file larger than [`crate::campaign::config::MAX_FILE_BYTES`].
    TooLarge {
        /// The file.
        path: PathBuf,
        /// The bound (bytes).
        limit: u64,
    },
    /// The campaign file is not TOML of the campaign's form.
    Parse(toml::de::Error),
    /// A file named in `dispersions_from` is refused (why: `source`).
    From {
        /// The file.
        path: PathBuf,
        /// Why.
        source: Box<CampaignError>,
    },
    /// `dispersions_from` names a file already in its own chain.
    FromCycle(PathBuf),
    /// A chain of `dispersions_from` longer than
    /// [`crate::campaign::config::MAX_FROM_DEPTH`] files.
    FromDepth(PathBuf),
    /// The base scenario is invalid (or an override of it).
    Base(ScenarioError),
    /// A scenario key refused (unknown, wrong type, bad index).
    Key(KeyError),
    /// A dispersion's parameters are invalid.
    Dispersion {
        /// Its key.
        key: String,
        /// What is wrong.
        problem: &'static str,
    },
    /// A correlated group's parameters are invalid.
    Group {
        /// Its keys.
        keys: Vec<String>,
        /// What is wrong.
        problem: &'static str,
    },
    /// A draw that is not a finite number.
    NotFinite {
        /// The key.
        key: String,
        /// The value drawn.
        value: f64,
    },
    /// A truncation that holds almost no mass (no draw inside it after many tries).
    NoMass {
        /// The key or group.
        what: String,
    },
    /// `runs` out of `1..=MAX_RUNS`.
    Runs {
        /// The setting, e.g. `--runs`.
        what: &'static str,
        /// The value.
        runs: u64,
    },
    /// `worst` beyond [`crate::campaign::config::MAX_WORST`].
    Worst(usize),
    /// `confidence` outside (0, 1).
    Confidence(f64),
    /// `controllers` is empty.
    NoLaws,
    /// A law that is neither `ppc` nor `pd`.
    UnknownLaw(String),
    /// A law named twice in `controllers`.
    LawTwice(String),
    /// `noise.seed` dispersed (it is the run's seed).
    SeedDispersed(String),
    /// One value dispersed twice (under any spelling).
    Twice {
        /// The key.
        key: String,
        /// The earlier spelling.
        also: String,
    },
    /// The base scenario as a key tree.
    Tree(toml::ser::Error),
    /// A run's dispersed scenario is not a scenario.
    RunTree {
        /// The run.
        run: u64,
        /// Why.
        source: toml::de::Error,
    },
    /// A run's dispersed scenario is invalid.
    RunScenario {
        /// The run.
        run: u64,
        /// Why.
        source: ScenarioError,
    },
    /// A run's controller configuration is refused.
    RunConfig {
        /// The run.
        run: u64,
        /// Why.
        source: controller::config::ConfigError,
    },
    /// `--shard` or Slurm's variables that name no slice.
    Shard {
        /// The value (or `SLURM_...=value`).
        value: String,
        /// What is wrong.
        problem: &'static str,
    },
    /// `--jobs` out of `1..=MAX_JOBS`.
    Jobs(usize),
    /// The worker threads could not be started.
    Threads(rayon::ThreadPoolBuildError),
    /// `merge` with no folder.
    NoFolders,
    /// A shard folder of another campaign than the first's.
    OtherCampaign {
        /// The folder.
        dir: PathBuf,
        /// The first folder.
        first: PathBuf,
    },
    /// A `runs.csv` that cannot be read back.
    Rows {
        /// The file.
        path: PathBuf,
        /// Why.
        source: RowsError,
    },
    /// A row that contradicts the campaign.
    Row {
        /// The file.
        path: PathBuf,
        /// The row's run.
        run: u64,
        /// The row's law.
        law: String,
        /// What is wrong.
        problem: RowProblem,
    },
    /// A run present more than once in the merged rows.
    Duplicate {
        /// The law.
        law: String,
        /// The run.
        run: u64,
        /// How often.
        times: u32,
    },
    /// Runs missing from the merged rows.
    Missing {
        /// The law.
        law: String,
        /// Rows found.
        found: u64,
        /// The campaign's runs.
        runs: u64,
        /// The first missing runs (at most 10).
        first: Vec<u64>,
    },
    /// `replay --run` beyond the campaign.
    ReplayBeyond {
        /// The run asked.
        run: u64,
        /// The campaign's runs.
        runs: u64,
    },
    /// `replay --controller` a law the campaign does not fly.
    LawNotFlown {
        /// The law asked.
        law: String,
        /// The campaign's laws.
        flown: Vec<String>,
    },
    /// No row for the replayed run in the `runs.csv` to check against.
    NoRow {
        /// The file.
        path: PathBuf,
        /// The run.
        run: u64,
        /// The law.
        law: String,
    },
    /// `campaign` without `--config`.
    NoConfig,
    /// Stopped by SIGINT, SIGTERM or SIGHUP (exit 130).
    Interrupted {
        /// The results folder.
        out: PathBuf,
        /// What was written is in `out`, marked `INCOMPLETE` (else `out` is as it was).
        marked: bool,
    },
    /// The results folder.
    Results(ResultsError),
}

impl CampaignError {
    /// Whether the error is invalid input (exit 3); otherwise an output (the results
    /// folder) or the machine (worker threads).
    pub fn is_input(&self) -> bool {
        !matches!(
            self,
            CampaignError::Results(_)
                | CampaignError::Threads(_)
                | CampaignError::Interrupted { .. }
        )
    }
}

impl From<ResultsError> for CampaignError {
    fn from(e: ResultsError) -> Self {
        CampaignError::Results(e)
    }
}

impl From<KeyError> for CampaignError {
    fn from(e: KeyError) -> Self {
        CampaignError::Key(e)
    }
}

impl fmt::Display for CampaignError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        use crate::campaign::config::{MAX_RUNS, MAX_WORST};
        match self {
            CampaignError::Read { path, source } => write!(f, "{}: {source}", path.display()),
            CampaignError::TooLarge { path, limit } => write!(
                f,
                "{}: larger than {limit} bytes (the bound on an input file)",
                path.display()
            ),
            CampaignError::Parse(e) => write!(f, "campaign: {e}"),
            CampaignError::From { path, source } => {
                write!(f, "dispersions_from {}: {source}", path.display())
            }
            CampaignError::FromCycle(path) => write!(
                f,
                "dispersions_from {}: the file is already in its own chain (a cycle)",
                path.display()
            ),
            CampaignError::FromDepth(path) => write!(
                f,
                "dispersions_from {}: more than {} files in the chain",
                path.display(),
                crate::campaign::config::MAX_FROM_DEPTH
            ),
            CampaignError::Base(e) => write!(f, "{e}"),
            CampaignError::Key(e) => write!(f, "campaign: {e}"),
            CampaignError::Dispersion { key, problem } => {
                write!(f, "dispersion `{key}`: {problem}")
            }
            CampaignError::Group { keys, problem } => {
                write!(f, "correlated group [{}]: {problem}", keys.join(", "))
            }
            CampaignError::NotFinite { key, value } => {
                write!(f, "dispersion `{key}`: drew {value}, not a finite number")
            }
            CampaignError::NoMass { what } => {
                write!(f, "{what}: the truncation holds almost no mass")
            }
            CampaignError::Runs { what, runs } => {
                write!(f, "{what} = {runs}: expected 1 to {MAX_RUNS} runs")
            }
            CampaignError::Worst(w) => write!(
                f,
                "campaign: `worst` = {w} is more than the {MAX_WORST} worst runs a campaign lists and replays"
            ),
            CampaignError::Confidence(c) => {
                write!(f, "campaign: `confidence` = {c} must be in (0, 1)")
            }
            CampaignError::NoLaws => {
                f.write_str("campaign: `controllers` must name at least one law")
            }
            CampaignError::UnknownLaw(l) => {
                write!(f, "campaign: unknown controller `{l}` (ppc or pd)")
            }
            CampaignError::LawTwice(l) => write!(f, "campaign: `controllers` names `{l}` twice"),
            CampaignError::SeedDispersed(k) => write!(
                f,
                "campaign: scenario key `{k}`: the noise seed of run i is the run's seed (run_seed(seed, i)) and cannot be dispersed"
            ),
            CampaignError::Twice { key, also } => write!(
                f,
                "campaign: scenario key `{key}` is dispersed twice (also as `{also}`)"
            ),
            CampaignError::Tree(e) => write!(f, "scenario: {e}"),
            CampaignError::RunTree { run, source } => write!(f, "run {run}: {source}"),
            CampaignError::RunScenario { run, source } => write!(f, "run {run}: {source}"),
            CampaignError::RunConfig { run, source } => write!(f, "run {run}: {source}"),
            CampaignError::Shard { value, problem } => write!(f, "shard `{value}`: {problem}"),
            CampaignError::Jobs(j) => write!(
                f,
                "--jobs {j}: expected 1 to {} worker threads",
                crate::campaign::MAX_JOBS
            ),
            CampaignError::Threads(e) => write!(f, "campaign: worker threads: {e}"),
            CampaignError::NoFolders => f.write_str("campaign merge: give at least one folder"),
            CampaignError::OtherCampaign { dir, first } => write!(
                f,
                "campaign merge: {} is from another campaign than {}",
                dir.display(),
                first.display()
            ),
            CampaignError::Rows { path, source } => write!(f, "{}: {source}", path.display()),
            CampaignError::Row {
                path,
                run,
                law,
                problem,
            } => {
                write!(f, "campaign merge: {}: run {run} ({law}): ", path.display())?;
                match problem {
                    RowProblem::LawNotFlown => {
                        write!(f, "a row of law `{law}`, which the campaign does not fly")
                    }
                    RowProblem::Beyond { runs } => write!(f, "beyond the campaign's {runs} runs"),
                    RowProblem::Seed { got, expected } => write!(
                        f,
                        "seed {got} is not the run's seed {expected} (run_seed of the campaign seed)"
                    ),
                    RowProblem::Contradicts {
                        claim,
                        figure,
                        bound,
                        aborted,
                    } => write!(
                        f,
                        "`{claim}_pass` = 1 contradicts its figure {claim} = {figure} (bound {bound}{})",
                        if *aborted { ", and the run aborted" } else { "" }
                    ),
                }
            }
            CampaignError::Duplicate { law, run, times } => {
                write!(f, "campaign merge: {law}: run {run} appears {times} times")
            }
            CampaignError::Missing {
                law,
                found,
                runs,
                first,
            } => write!(
                f,
                "campaign merge: {law}: {found} rows for {runs} runs (missing {first:?}{})",
                if found + (first.len() as u64) < *runs {
                    " ..."
                } else {
                    ""
                }
            ),
            CampaignError::ReplayBeyond { run, runs } => {
                write!(f, "replay: run {run} is beyond the campaign's {runs} runs")
            }
            CampaignError::LawNotFlown { law, flown } => {
                write!(f, "replay: the campaign does not fly `{law}` ({flown:?})")
            }
            CampaignError::NoRow { path, run, law } => {
                write!(f, "{}: no row for run {run} ({law})", path.display())
            }
            CampaignError::NoConfig => {
                f.write_str("campaign: give --config FILE (or merge / replay)")
            }
            CampaignError::Interrupted { out, marked: true } => write!(
                f,
                "interrupted; what was written is in {} (marked INCOMPLETE)",
                out.display()
            ),
            CampaignError::Interrupted { out, marked: false } => {
                write!(f, "interrupted; {} left as it was", out.display())
            }
            CampaignError::Results(e) => write!(f, "{e}"),
        }
    }
}

impl std::error::Error for CampaignError {
    fn source(&self) -> Option<&(dyn std::error::Error + 'static)> {
        match self {
            CampaignError::Read { source, .. } => Some(source),
            CampaignError::Parse(e) => Some(e),
            CampaignError::From { source, .. } => Some(source.as_ref()),
            CampaignError::Base(e) => Some(e),
            CampaignError::Key(e) => Some(e),
            CampaignError::Tree(e) => Some(e),
            CampaignError::RunTree { source, .. } => Some(source),
            CampaignError::RunScenario { source, .. } => Some(source),
            CampaignError::RunConfig { source, .. } => Some(source),
            CampaignError::Threads(e) => Some(e),
            CampaignError::Rows { source, .. } => Some(source),
            CampaignError::Results(e) => Some(e),
            _ => None,
        }
    }
}

/// Why the controller node's process stopped or could not start.
#[derive(Debug)]
#[non_exhaustive]
pub enum NodeError {
    /// A flag out of its range (invalid input).
    Flag {
        /// The flag, e.g. `--watchdog-ms`.
        flag: &'static str,
        /// The value given.
        value: String,
        /// What it takes.
        expected: &'static str,
    },
    /// Not exactly one of `--stdio`, `--tcp-listen`, `--serial`.
    Transport,
    /// The node's configuration was refused.
    Config(controller::config::ConfigError),
    /// The TCP address could not be bound.
    Bind {
        /// The address.
        addr: String,
        /// Why.
        source: io::Error,
    },
    /// The stream (a serial device, stdout) could not be opened, read or written.
    Io {
        /// What, e.g. the device's path or `write`.
        what: String,
        /// Why.
        source: io::Error,
    },
}

impl NodeError {
    /// Whether the error is invalid input (a flag), not a failed link.
    pub fn is_input(&self) -> bool {
        matches!(
            self,
            NodeError::Flag { .. } | NodeError::Transport | NodeError::Config(_)
        )
    }
}

impl fmt::Display for NodeError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            NodeError::Flag {
                flag,
                value,
                expected,
            } => write!(f, "{flag} {value}: expected {expected}"),
            NodeError::Transport => {
                f.write_str("give exactly one of --stdio, --tcp-listen ADDR, --serial PATH")
            }
            NodeError::Config(e) => write!(f, "{e}"),
            NodeError::Bind { addr, source } => write!(f, "bind {addr}: {source}"),
            NodeError::Io { what, source } => write!(f, "{what}: {source}"),
        }
    }
}

impl std::error::Error for NodeError {
    fn source(&self) -> Option<&(dyn std::error::Error + 'static)> {
        match self {
            NodeError::Config(e) => Some(e),
            NodeError::Bind { source, .. } | NodeError::Io { source, .. } => Some(source),
            _ => None,
        }
    }
}

/// A command-line value refused before anything was flown (the flags that are not
/// scenario keys: `--pd-scale`, `model --q`, `drift --dt`, ...).
#[derive(Clone, Debug, PartialEq, Eq)]
#[non_exhaustive]
pub enum FlagError {
    /// A flag out of its range.
    Range {
        /// The flag.
        flag: &'static str,
        /// What it takes.
        expected: String,
    },
    /// A list of numbers of the wrong length.
    Count {
        /// The flag.
        flag: String,
        /// The numbers expected.
        expected: usize,
        /// The numbers given.
        got: usize,
    },
    /// An entry of a list that is not a finite number.
    Entry {
        /// The flag.
        flag: String,
        /// The entry, from 1.
        index: usize,
        /// Its text.
        text: String,
    },
    /// `scenario` without `--print-default` or `--check`.
    ScenarioAction,
    /// `--f32` with a link (the node's precision is its build's).
    F32WithLink,
}

impl fmt::Display for FlagError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            FlagError::Range { flag, expected } => write!(f, "{flag}: {expected}"),
            FlagError::Count {
                flag,
                expected,
                got,
            } => write!(
                f,
                "--{flag}: expected {expected} comma-separated numbers, got {got}"
            ),
            FlagError::Entry { flag, index, text } => {
                write!(
                    f,
                    "--{flag}: entry {index} (`{text}`) is not a finite number"
                )
            }
            FlagError::ScenarioAction => {
                f.write_str("scenario: give --print-default or --check FILE")
            }
            FlagError::F32WithLink => f.write_str(
                "--f32 is for the in-process controller (a node's precision is its build's)",
            ),
        }
    }
}

impl std::error::Error for FlagError {}
