//! Pass rates with exact (Clopper-Pearson) confidence bounds, and the campaign summary
//! computed from the per-run rows alone (so a merge of shards gives the same bytes).

use serde::Serialize;
use statrs::distribution::{Beta, ContinuousCDF};

use super::record::{RunRow, CLAIMS};

/// One-sided Clopper-Pearson bounds on a success probability from `x` successes in `n`
/// trials at confidence `c`: `P(p >= lower) >= c` and `P(p <= upper) >= c`.
/// `lower = B^-1(1 - c; x, n - x + 1)` (0 when `x = 0`), `upper = B^-1(c; x + 1, n - x)`
/// (1 when `x = n`). With `x = n`, `lower = (1 - c)^(1/n)`: 852 runs without failure
/// give 99.73 % at 90 %.
pub fn clopper_pearson(x: u64, n: u64, c: f64) -> (f64, f64) {
    if n == 0 {
        return (0.0, 1.0);
    }
    let (xf, nf) = (x as f64, n as f64);
    let lower = if x == 0 {
        0.0
    } else {
        Beta::new(xf, nf - xf + 1.0)
            .map(|b| b.inverse_cdf(1.0 - c))
            .unwrap_or(0.0)
    };
    let upper = if x == n {
        1.0
    } else {
        Beta::new(xf + 1.0, nf - xf)
            .map(|b| b.inverse_cdf(c))
            .unwrap_or(1.0)
    };
    (lower, upper)
}

/// A pass rate and its bounds.
#[derive(Clone, Debug, Serialize, PartialEq)]
pub struct Rate {
    /// Runs that passed.
    pub passes: u64,
    /// Runs evaluated.
    pub runs: u64,
    /// `passes / runs`.
    pub rate: f64,
    /// One-sided lower bound at the campaign's confidence.
    pub lower: f64,
    /// One-sided upper bound.
    pub upper: f64,
}

impl Rate {
    fn of(passes: u64, runs: u64, c: f64) -> Self {
        let (lower, upper) = clopper_pearson(passes, runs, c);
        Self {
            passes,
            runs,
            rate: if runs > 0 {
                passes as f64 / runs as f64
            } else {
                0.0
            },
            lower,
            upper,
        }
    }
}

/// One claim over the campaign.
#[derive(Clone, Debug, Serialize, PartialEq)]
pub struct ClaimStats {
    /// Column name.
    pub claim: String,
    /// The bound.
    pub bound: f64,
    /// Unit.
    pub unit: String,
    /// Pass rate.
    pub pass: Rate,
    /// Median of the figure over the runs that finished.
    pub median: Option<f64>,
    /// 99th percentile (nearest rank).
    pub p99: Option<f64>,
    /// Worst figure.
    pub worst: Option<f64>,
}

/// A run among the worst.
#[derive(Clone, Debug, Serialize, PartialEq)]
pub struct Worst {
    /// Run index.
    pub run: u64,
    /// Its seed.
    pub seed: u64,
    /// Its score (largest figure / bound over the claims; inf when the run failed).
    pub score: f64,
    /// Why it failed, if it did.
    pub reason: String,
}

/// One law over the campaign.
#[derive(Clone, Debug, Serialize, PartialEq)]
pub struct LawStats {
    /// `ppc` or `pd`.
    pub controller: String,
    /// Every claim passed.
    pub all_claims: Rate,
    /// Per claim.
    pub claims: Vec<ClaimStats>,
    /// Runs that stopped early (plant or controller error).
    pub aborted: u64,
    /// Failure reasons and their counts (sorted by reason).
    pub failures: Vec<(String, u64)>,
    /// The worst runs, worst first.
    pub worst: Vec<Worst>,
}

/// The campaign summary (`summary.json`).
#[derive(Clone, Debug, Serialize, PartialEq)]
pub struct CampaignSummary {
    /// Campaign name.
    pub name: String,
    /// Runs per law.
    pub runs: u64,
    /// Confidence of the bounds.
    pub confidence: f64,
    /// The dispersed keys.
    pub dispersed: Vec<String>,
    /// Per law.
    pub laws: Vec<LawStats>,
}

fn percentile(sorted: &[f64], p: f64) -> Option<f64> {
    if sorted.is_empty() {
        return None;
    }
    let rank = ((p * sorted.len() as f64).ceil() as usize).clamp(1, sorted.len());
    sorted.get(rank - 1).copied()
}

/// The summary of a complete set of rows (sorted by run within each law).
pub fn summarize(
    name: &str,
    runs: u64,
    confidence: f64,
    dispersed: &[String],
    laws: &[String],
    rows: &[RunRow],
    worst: usize,
) -> CampaignSummary {
    let laws = laws
        .iter()
        .map(|law| {
            let mine: Vec<&RunRow> = rows.iter().filter(|r| &r.controller == law).collect();
            let n = mine.len() as u64;
            let claims = CLAIMS
                .iter()
                .enumerate()
                .map(|(c, def)| {
                    let passes = mine.iter().filter(|r| r.passes[c]).count() as u64;
                    let mut figs: Vec<f64> = mine
                        .iter()
                        .filter(|r| r.error.is_empty())
                        .map(|r| r.figures[c])
                        // A claim not evaluated (no data in its window) has no figure.
                        .filter(|f| f.is_finite())
                        .collect();
                    figs.sort_by(f64::total_cmp);
                    ClaimStats {
                        claim: def.name.into(),
                        bound: def.bound,
                        unit: def.unit.into(),
                        pass: Rate::of(passes, n, confidence),
                        median: percentile(&figs, 0.5),
                        p99: percentile(&figs, 0.99),
                        worst: if def.lower_is_better {
                            figs.last().copied()
                        } else {
                            figs.first().copied()
                        },
                    }
                })
                .collect();
            let all = mine.iter().filter(|r| r.all_pass()).count() as u64;
            let mut failures: std::collections::BTreeMap<String, u64> = Default::default();
            for r in mine.iter().filter(|r| !r.all_pass()) {
                *failures.entry(r.reason()).or_default() += 1;
            }
            let mut ranked: Vec<&RunRow> = mine.clone();
            ranked.sort_by(|a, b| b.score().total_cmp(&a.score()).then(a.run.cmp(&b.run)));
            LawStats {
                controller: law.clone(),
                all_claims: Rate::of(all, n, confidence),
                claims,
                aborted: mine.iter().filter(|r| !r.error.is_empty()).count() as u64,
                failures: failures.into_iter().collect(),
                worst: ranked
                    .iter()
                    .take(worst)
                    .map(|r| Worst {
                        run: r.run,
                        seed: r.seed,
                        score: r.score(),
                        reason: r.reason(),
                    })
                    .collect(),
            }
        })
        .collect();
    CampaignSummary {
        name: name.into(),
        runs,
        confidence,
        dispersed: dispersed.to_vec(),
        laws,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn clopper_pearson_matches_the_closed_forms() {
        // x = n: lower = (1 - c)^(1/n); the example.
        let (lo, hi) = clopper_pearson(852, 852, 0.9);
        assert!((lo - 0.1f64.powf(1.0 / 852.0)).abs() < 1e-9);
        assert!((lo - 0.9973).abs() < 5e-5, "{lo}");
        assert_eq!(hi, 1.0);
        // x = 0: upper = 1 - (1 - c)^(1/n).
        let (lo, hi) = clopper_pearson(0, 100, 0.95);
        assert_eq!(lo, 0.0);
        assert!((hi - (1.0 - 0.05f64.powf(0.01))).abs() < 1e-9);
        // Interior: bounds bracket the estimate, tighter with more runs.
        let (a, b) = clopper_pearson(90, 100, 0.9);
        let (c, d) = clopper_pearson(900, 1000, 0.9);
        assert!(a < 0.9 && 0.9 < b && a < c && d < b);
    }
}
