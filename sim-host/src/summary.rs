//! `summary.json`: per-stage accuracy over documented windows, force accuracy, funnel
//! violations, peak torques, insertion, and the paper's claims with pass or fail.
//!
//! Windows (docs/RESULTS.md):
//! - **converged**: the whole stage once the funnel has converged, i.e. from
//!   `t_enable + ln(100) / alpha` (where `mu - mu_inf` is down to 1 % of `mu0 - mu_inf`).
//!   Stage 1 starts there; stages 2 and 3 lie wholly after it.
//! - **steady**: the last second of each stage.
//!
//! Accuracy is `|X - Xd|` against the plan (what the mission asked for) and `|X - Xc|`
//! against the compliant reference (what the inner loop tracks).

use serde::Serialize;

use crate::closed_loop::RunRecord;
use crate::trace::TraceRow;

/// Stage boundaries (s).
const STAGES: [(f64, f64); 3] = [(0.0, 5.0), (5.0, 15.0), (15.0, 25.0)];

/// Max |error| of the four task components over one window.
#[derive(Clone, Copy, Debug, Default, Serialize)]
pub struct Accuracy {
    /// Window start (s).
    pub from: f64,
    /// Window end (s).
    pub to: f64,
    /// `max |X - Xd|` per component: [th0 (deg), xBt (m), yBt (m), thBt (deg)].
    pub vs_plan: [f64; 4],
    /// `max |X - Xc|` per component, same units.
    pub vs_compliant: [f64; 4],
}

/// One stage.
#[derive(Clone, Copy, Debug, Serialize)]
pub struct StageSummary {
    /// 1-3.
    pub stage: u8,
    /// Over the stage after funnel convergence.
    pub converged: Option<Accuracy>,
    /// Over the last second of the stage.
    pub steady: Option<Accuracy>,
}

/// One of the paper's claims.
#[derive(Clone, Debug, Serialize)]
pub struct Claim {
    /// What the paper claims.
    pub claim: String,
    /// The bound.
    pub bound: f64,
    /// What this run achieved (same unit).
    pub achieved: f64,
    /// Unit.
    pub unit: String,
    /// Pass or fail.
    pub pass: bool,
}

/// The whole summary.
#[derive(Clone, Debug, Serialize)]
pub struct Summary {
    /// Scenario name.
    pub scenario: String,
    /// `ppc` or `pd`.
    pub controller: String,
    /// Per stage.
    pub stages: Vec<StageSummary>,
    /// `max |Fe - Fd|` once `Fd >= 30 N` (N), with the number of samples.
    pub force_error_above_30n: Option<f64>,
    /// Samples with `Fd >= 30 N`.
    pub force_samples_above_30n: usize,
    /// Steps after enable with some true error `|X_i - Xc_i| >= kappa mu` (X from the
    /// plant's state): what the robot did.
    pub funnel_violations: usize,
    /// Largest controller-measured `|e_i| / mu` after enable.
    pub funnel_peak_ratio: f64,
    /// Largest true `|X_i - Xc_i| / mu` after enable.
    pub funnel_peak_ratio_true: f64,
    /// Steps after enable on which the controller's measured error was outside the
    /// funnel (what it saw).
    pub funnel_violations_measured: usize,
    /// Of those, steps on which the true error was inside: violations caused by
    /// measurement noise, not by the robot.
    pub funnel_violations_noise: usize,
    /// Peak `|tau_i|` (N m), `[tau0..tau6]`.
    pub peak_torques: [f64; 7],
    /// Peak `|tau_i|` after the first second of each stage transient... over stage 3 only (N m).
    pub peak_torques_stage3: [f64; 7],
    /// Final insertion depth past the jack mouth (m).
    pub insertion_depth: f64,
    /// Inserted to the full depth (within 1 mm).
    pub inserted: bool,
    /// Steps with any fault flag.
    pub fault_steps: usize,
    /// Steps saturated.
    pub saturated_steps: usize,
    /// Enable time (s).
    pub enabled_at: Option<f64>,
    /// Funnel convergence time used for the windows (s).
    pub converged_from: Option<f64>,
    /// Wall time of the loop (s).
    pub wall_time: f64,
    /// Simulated time / wall time.
    pub real_time_factor: f64,
    /// The paper's claims.
    pub claims: Vec<Claim>,
    /// What the capture did.
    pub capture: crate::plant::CaptureReport,
    /// The controller's per-step cost as its node measured it (processor in the loop).
    pub step_cost: Option<StepCost>,
}

/// Per-step cost reported by the controller node (instructions on the firmware).
#[derive(Clone, Copy, Debug, Serialize)]
pub struct StepCost {
    /// Telemetry frames that carried a cost.
    pub samples: usize,
    /// Smallest.
    pub min: u32,
    /// Median.
    pub median: u32,
    /// Largest.
    pub max: u32,
}

impl StepCost {
    /// Statistics of the reported costs; `None` when there are none.
    pub fn of(costs: &[u32]) -> Option<Self> {
        let mut c = costs.to_vec();
        c.sort_unstable();
        Some(Self {
            samples: c.len(),
            min: *c.first()?,
            median: *c.get(c.len() / 2)?,
            max: *c.last()?,
        })
    }
}

fn accuracy(rows: &[TraceRow], from: f64, to: f64) -> Option<Accuracy> {
    let mut acc = Accuracy {
        from,
        to,
        ..Accuracy::default()
    };
    let mut any = false;
    for r in rows.iter().filter(|r| r.t >= from && r.t < to) {
        any = true;
        for i in 0..4 {
            let scale = if i == 0 || i == 3 {
                180.0 / std::f64::consts::PI
            } else {
                1.0
            };
            acc.vs_plan[i] = acc.vs_plan[i].max((r.x[i] - r.xd[i]).abs() * scale);
            acc.vs_compliant[i] = acc.vs_compliant[i].max((r.x[i] - r.xc[i]).abs() * scale);
        }
    }
    any.then_some(acc)
}

/// Computes the summary of a run.
pub fn summarize(
    scenario: &crate::scenario::Scenario,
    controller: &str,
    run: &RunRecord,
) -> Summary {
    let rows = &run.rows;
    let f = &scenario.controller.funnel;
    let end = rows.last().map_or(0.0, |r| r.t) + 1e-9;
    let converged_from = run.enabled_at.map(|t| t + (100.0f64).ln() / f.alpha);
    let stages = STAGES
        .iter()
        .enumerate()
        .map(|(i, &(a, b))| {
            let b = b.min(end);
            StageSummary {
                stage: i as u8 + 1,
                converged: converged_from.and_then(|c| accuracy(rows, a.max(c), b)),
                steady: accuracy(rows, (b - 1.0).max(a), b),
            }
        })
        .collect::<Vec<_>>();
    let above: Vec<&TraceRow> = rows.iter().filter(|r| r.fd >= 30.0).collect();
    let force_error = above.iter().map(|r| (r.fe - r.fd).abs()).reduce(f64::max);
    let mut violations = 0;
    let mut measured_violations = 0;
    let mut noise_violations = 0;
    let mut peak_ratio: f64 = 0.0;
    let mut peak_ratio_true: f64 = 0.0;
    let ratio = |e: f64, i: usize, mu: f64| {
        let bound = if e >= 0.0 {
            f.kappa_hi[i]
        } else {
            f.kappa_lo[i]
        };
        e.abs() / (bound * mu)
    };
    for r in rows.iter().filter(|r| r.enabled()) {
        let (mut seen, mut real) = (false, false);
        for i in 0..4 {
            let measured = ratio(r.e[i], i, r.mu);
            let truth = ratio(r.x[i] - r.xc[i], i, r.mu);
            peak_ratio = peak_ratio.max(measured);
            peak_ratio_true = peak_ratio_true.max(truth);
            seen |= measured >= 1.0;
            real |= truth >= 1.0;
        }
        violations += usize::from(real);
        measured_violations += usize::from(seen);
        noise_violations += usize::from(seen && !real);
    }
    let mut peak = [0.0f64; 7];
    let mut peak3 = [0.0f64; 7];
    for r in rows {
        for i in 0..7 {
            peak[i] = peak[i].max(r.tau[i].abs());
            if r.t >= 15.0 {
                peak3[i] = peak3[i].max(r.tau[i].abs());
            }
        }
    }
    let depth = rows
        .last()
        .map_or(0.0, |r| scenario.environment.mouth - r.x[2]);
    let inserted = depth >= scenario.environment.depth - 1e-3;

    let mut att: f64 = 0.0;
    let mut pos: f64 = 0.0;
    for s in &stages {
        if let Some(a) = &s.converged {
            att = att.max(a.vs_plan[0]).max(a.vs_plan[3]);
            pos = pos.max(a.vs_plan[1]).max(a.vs_plan[2]);
        }
    }
    let claim = |claim: &str, bound: f64, achieved: f64, unit: &str| Claim {
        claim: claim.into(),
        bound,
        achieved,
        unit: unit.into(),
        pass: achieved < bound,
    };
    let mut claims = vec![
        claim(
            "attitude accuracy (carrier, plug), all stages after funnel convergence",
            0.5,
            att,
            "deg",
        ),
        claim(
            "plug position accuracy, all stages after funnel convergence",
            1e-3,
            pos,
            "m",
        ),
        claim(
            "force accuracy once Fd >= 30 N",
            0.5,
            force_error.unwrap_or(f64::INFINITY),
            "N",
        ),
        claim(
            "errors inside the funnel after enable (steps outside)",
            1.0,
            violations as f64,
            "steps",
        ),
    ];
    claims.push(Claim {
        claim: "plug inserted to full depth".into(),
        bound: scenario.environment.depth,
        achieved: depth,
        unit: "m".into(),
        pass: inserted,
    });
    let sim_time = rows.last().map_or(0.0, |r| r.t);
    Summary {
        scenario: scenario.name.clone(),
        controller: controller.into(),
        stages,
        force_error_above_30n: force_error,
        force_samples_above_30n: above.len(),
        funnel_violations: violations,
        funnel_peak_ratio: peak_ratio,
        funnel_peak_ratio_true: peak_ratio_true,
        funnel_violations_measured: measured_violations,
        funnel_violations_noise: noise_violations,
        peak_torques: peak,
        peak_torques_stage3: peak3,
        insertion_depth: depth,
        inserted,
        fault_steps: rows.iter().filter(|r| r.faults != 0).count(),
        saturated_steps: rows.iter().filter(|r| r.saturation < 1.0).count(),
        enabled_at: run.enabled_at,
        converged_from,
        wall_time: run.wall_time,
        real_time_factor: if run.wall_time > 0.0 {
            sim_time / run.wall_time
        } else {
            0.0
        },
        claims,
        capture: run.capture,
        step_cost: None,
    }
}

impl Summary {
    /// All claims pass.
    pub fn all_pass(&self) -> bool {
        self.claims.iter().all(|c| c.pass)
    }

    /// The one-screen table.
    pub fn table(&self) -> String {
        let mut s = format!("{} — controller {}\n", self.scenario, self.controller);
        s += &format!(
            "{:<72} {:>12} {:>12}  {}\n",
            "claim", "bound", "achieved", ""
        );
        for c in &self.claims {
            s += &format!(
                "{:<72} {:>12} {:>12}  {}\n",
                c.claim,
                format!("{:.4} {}", c.bound, c.unit),
                format!("{:.3e}", c.achieved),
                if c.pass { "PASS" } else { "FAIL" }
            );
        }
        for st in &self.stages {
            for (name, a) in [("converged", &st.converged), ("steady", &st.steady)] {
                if let Some(a) = a {
                    s += &format!(
                        "stage {} {:<9} [{:>5.2}, {:>5.2}) s  |X-Xd| th0 {:.2e} deg  xBt {:.2e} m  yBt {:.2e} m  thBt {:.2e} deg\n",
                        st.stage, name, a.from, a.to, a.vs_plan[0], a.vs_plan[1], a.vs_plan[2], a.vs_plan[3]
                    );
                }
            }
        }
        s += &format!(
            "peak torques [N m]: {}\n",
            self.peak_torques
                .iter()
                .map(|t| format!("{t:.1}"))
                .collect::<Vec<_>>()
                .join(", ")
        );
        s += &format!(
            "funnel: true peak |X-Xc|/mu {:.3}, {} steps out; measured peak |e|/mu {:.3}, {} steps out, {} of them caused by measurement noise\n",
            self.funnel_peak_ratio_true, self.funnel_violations, self.funnel_peak_ratio, self.funnel_violations_measured, self.funnel_violations_noise
        );
        s += &format!(
            "fault steps {}, saturated steps {}, wall {:.1} s ({:.1}x real time)\n",
            self.fault_steps, self.saturated_steps, self.wall_time, self.real_time_factor
        );
        s
    }
}
