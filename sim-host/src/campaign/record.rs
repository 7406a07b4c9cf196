//! One row per run: seed, dispersed values, each claim's figure and verdict, the failure
//! reason; written to and read back from `runs.csv` exactly (floats in shortest
//! round-trip form).

use std::io::{Read, Write};

use sim_core::summary::Summary;

use crate::error::RowsError;

/// A claim as the campaign tracks it.
#[derive(Clone, Copy, Debug)]
pub struct ClaimDef {
    /// Column name.
    pub name: &'static str,
    /// The paper's bound.
    pub bound: f64,
    /// Unit.
    pub unit: &'static str,
    /// Smaller figures are better (all but the insertion depth).
    pub lower_is_better: bool,
}

/// The paper's claims, in `Summary::claims` order.
pub const CLAIMS: [ClaimDef; 6] = [
    ClaimDef {
        name: "attitude_deg",
        bound: 0.5,
        unit: "deg",
        lower_is_better: true,
    },
    ClaimDef {
        name: "position_m",
        bound: 1e-3,
        unit: "m",
        lower_is_better: true,
    },
    ClaimDef {
        name: "force_n",
        bound: 0.5,
        unit: "N",
        lower_is_better: true,
    },
    ClaimDef {
        name: "funnel_steps",
        bound: 1.0,
        unit: "steps",
        lower_is_better: true,
    },
    ClaimDef {
        // Docking: |depth - 0.4 m| (two-sided, sim-host's summary).
        name: "insertion_m",
        bound: 1e-3,
        unit: "m",
        lower_is_better: true,
    },
    ClaimDef {
        // Largest gripper load / its rating (force or moment).
        name: "grasp_rating",
        bound: 1.0,
        unit: "x rating",
        lower_is_better: true,
    },
];

/// One run of one law.
#[derive(Clone, Debug, PartialEq)]
pub struct RunRow {
    /// Run index.
    pub run: u64,
    /// Run seed.
    pub seed: u64,
    /// Law.
    pub controller: String,
    /// Dispersed values, in the campaign's dispersion order.
    pub values: Vec<f64>,
    /// Each claim's figure (NaN when the run stopped early).
    pub figures: Vec<f64>,
    /// Each claim's verdict.
    pub passes: Vec<bool>,
    /// Largest `|tau|` over the run (N m).
    pub peak_torque: f64,
    /// Steps the controller saw outside the funnel.
    pub funnel_measured: u64,
    /// Of those, caused by measurement noise.
    pub funnel_noise: u64,
    /// Why the run stopped early (empty: it finished).
    pub error: String,
}

impl RunRow {
    /// The row of a finished run.
    pub fn finished(run: u64, seed: u64, law: &str, values: Vec<f64>, s: &Summary) -> Self {
        Self {
            run,
            seed,
            controller: law.into(),
            values,
            figures: s.claims.iter().map(|c| c.achieved).collect(),
            passes: s.claims.iter().map(|c| c.pass == Some(true)).collect(),
            peak_torque: s.peak_torques.iter().fold(0.0, |a, b| a.max(*b)),
            funnel_measured: s.funnel_violations_measured as u64,
            funnel_noise: s.funnel_violations_noise as u64,
            error: String::new(),
        }
    }

    /// The row of a run that stopped early: every claim failed.
    pub fn aborted(run: u64, seed: u64, law: &str, values: Vec<f64>, error: String) -> Self {
        Self {
            run,
            seed,
            controller: law.into(),
            values,
            figures: vec![f64::NAN; CLAIMS.len()],
            passes: vec![false; CLAIMS.len()],
            peak_torque: f64::NAN,
            funnel_measured: 0,
            funnel_noise: 0,
            error,
        }
    }

    /// Every claim passed.
    pub fn all_pass(&self) -> bool {
        self.error.is_empty() && self.passes.iter().all(|p| *p)
    }

    /// Largest figure relative to its bound (> 1: a claim failed); inf for an aborted run.
    pub fn score(&self) -> f64 {
        if !self.error.is_empty() {
            return f64::INFINITY;
        }
        CLAIMS
            .iter()
            .zip(&self.figures)
            .map(|(c, f)| {
                if c.lower_is_better {
                    f / c.bound
                } else {
                    // Inserted within 1 mm of the depth passes: 1 at that tolerance.
                    (c.bound - f) / 1e-3
                }
            })
            .fold(f64::NEG_INFINITY, f64::max)
    }

    /// Why it failed: the error, or the failed claims.
    pub fn reason(&self) -> String {
        if !self.error.is_empty() {
            return self.error.clone();
        }
        let failed: Vec<&str> = CLAIMS
            .iter()
            .zip(&self.passes)
            .filter(|(_, p)| !**p)
            .map(|(c, _)| c.name)
            .collect();
        failed.join("+")
    }
}

/// The CSV header for the dispersed `keys`.
pub fn header(keys: &[String]) -> Vec<String> {
    let mut h = vec!["run".to_owned(), "seed".into(), "controller".into()];
    h.extend(keys.iter().cloned());
    for c in &CLAIMS {
        h.push(c.name.into());
        h.push(format!("{}_pass", c.name));
    }
    h.extend(
        [
            "peak_torque_nm",
            "funnel_steps_measured",
            "funnel_steps_noise",
            "all_pass",
            "reason",
        ]
        .map(String::from),
    );
    h
}

/// Writes rows as CSV; the writer is handed back flushed (for the caller to sync).
pub fn write<W: Write>(keys: &[String], rows: &[RunRow], out: W) -> Result<W, csv::Error> {
    let mut w = csv::Writer::from_writer(out);
    w.write_record(header(keys))?;
    for r in rows {
        let mut f = vec![r.run.to_string(), r.seed.to_string(), r.controller.clone()];
        f.extend(r.values.iter().map(|v| format!("{v}")));
        for (v, p) in r.figures.iter().zip(&r.passes) {
            f.push(format!("{v}"));
            f.push(u8::from(*p).to_string());
        }
        f.push(format!("{}", r.peak_torque));
        f.push(r.funnel_measured.to_string());
        f.push(r.funnel_noise.to_string());
        f.push(u8::from(r.all_pass()).to_string());
        f.push(r.reason());
        w.write_record(f)?;
    }
    w.into_inner().map_err(|e| csv::Error::from(e.into_error()))
}

/// Reads rows written by [`write`] for the same keys.
pub fn read<R: Read>(keys: &[String], input: R) -> Result<Vec<RunRow>, RowsError> {
    let mut r = csv::Reader::from_reader(input);
    let expected = header(keys);
    let got: Vec<String> = r
        .headers()
        .map_err(RowsError::Csv)?
        .iter()
        .map(String::from)
        .collect();
    if got != expected {
        return Err(RowsError::Columns);
    }
    let mut rows = Vec::new();
    for (line, rec) in r.records().enumerate() {
        let rec = rec.map_err(RowsError::Csv)?;
        let bad = |what: &str| RowsError::Field {
            row: line + 1,
            column: what.to_owned(),
        };
        let num = |i: usize| -> Result<f64, RowsError> {
            rec.get(i)
                .and_then(|s| s.parse::<f64>().ok())
                .ok_or_else(|| bad(&expected[i]))
        };
        let int = |i: usize| -> Result<u64, RowsError> {
            rec.get(i)
                .and_then(|s| s.parse::<u64>().ok())
                .ok_or_else(|| bad(&expected[i]))
        };
        let k = keys.len();
        let mut figures = Vec::new();
        let mut passes = Vec::new();
        for c in 0..CLAIMS.len() {
            figures.push(num(3 + k + 2 * c)?);
            passes.push(int(4 + k + 2 * c)? == 1);
        }
        let base = 3 + k + 2 * CLAIMS.len();
        let reason = rec.get(base + 4).unwrap_or("").to_owned();
        let all = int(base + 3)? == 1;
        // An aborted run's reason is its error; a finished run's is its failed claims.
        let aborted = figures.iter().all(|f| f.is_nan()) && !reason.is_empty();
        rows.push(RunRow {
            run: int(0)?,
            seed: int(1)?,
            controller: rec.get(2).ok_or_else(|| bad("controller"))?.to_owned(),
            values: (0..k).map(|i| num(3 + i)).collect::<Result<_, _>>()?,
            figures,
            passes,
            peak_torque: num(base)?,
            funnel_measured: int(base + 1)?,
            funnel_noise: int(base + 2)?,
            error: if aborted { reason } else { String::new() },
        });
        let last = rows.last().ok_or_else(|| bad("row"))?;
        if last.all_pass() != all {
            return Err(RowsError::AllPass { row: line + 1 });
        }
    }
    Ok(rows)
}
