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

use controller::mission::{MISSION_END, STAGE_2_START, STAGE_3_START};

use crate::closed_loop::RunRecord;
use crate::trace::TraceRow;

/// Stage boundaries (s): the mission's (`controller::mission`), not retyped.
const STAGES: [(f64, f64); 3] = [
    (0.0, STAGE_2_START),
    (STAGE_2_START, STAGE_3_START),
    (STAGE_3_START, MISSION_END),
];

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
    /// Pass (`true`), fail (`false`), or not evaluated (`null`: no data in its window).
    pub pass: Option<bool>,
    /// `"pass"`, `"fail"` or `"not evaluated"`.
    pub status: String,
    /// Samples in the claim's window.
    pub samples: usize,
}

impl Claim {
    /// A claim over `samples` values whose worst is `achieved`; `pass` is only decided
    /// when the window had data.
    pub fn evaluated(
        claim: &str,
        bound: f64,
        achieved: Option<f64>,
        unit: &str,
        samples: usize,
        pass: impl FnOnce(f64) -> bool,
    ) -> Self {
        let pass = achieved.filter(|_| samples > 0).map(pass);
        Self {
            claim: claim.into(),
            bound,
            achieved: achieved.unwrap_or(f64::NAN),
            unit: unit.into(),
            pass,
            status: match pass {
                Some(true) => "pass",
                Some(false) => "fail",
                None => "not evaluated",
            }
            .into(),
            samples,
        }
    }
}

/// The contact: the estimator against the plant's truth, and the mission mode's outcome.
#[derive(Clone, Debug, Serialize)]
pub struct ContactSummary {
    /// `planned`, `docking` or `pressing`.
    pub mode: String,
    /// The plant's jack stiffness `Ke` (N/m) and damping `Be` (N s/m).
    pub true_stiffness: f64,
    /// True `Be`.
    pub true_damping: f64,
    /// The force sensor's bias (N).
    pub true_bias: f64,
    /// What the mission assumed (N/m).
    pub assumed_stiffness: f64,
    /// First step with the plug past the mouth (s).
    pub first_contact: Option<f64>,
    /// Final raw estimate `[Ke, Be]`, bias, and the stiffness std (N/m).
    pub final_estimate: [f64; 4],
    /// Final relative stiffness error `|Ke^ - Ke| / Ke`.
    pub stiffness_error: Option<f64>,
    /// Contact time after which `|Ke^ - Ke| <= 5 %` of `Ke` for good (ms).
    pub converged_5pct_ms: Option<f64>,
    /// Same for 1 %.
    pub converged_1pct_ms: Option<f64>,
    /// Steps with `FORCE_UNREACHABLE` and the first such time (s).
    pub force_unreachable_steps: usize,
    /// First `FORCE_UNREACHABLE` (s).
    pub force_unreachable_from: Option<f64>,
    /// Largest load on the hard bottom (N): 0 means it was never touched.
    pub peak_bottom_force: f64,
    /// Final true depth (m) and its margin to the bottom (m).
    pub bottom_margin: f64,
    /// Steps with each estimator flag (contact, no excitation, out of range, non-finite,
    /// bias limit).
    pub estimator_flag_steps: [usize; 5],
}

/// The internal (squeeze) load over one window: `|f_int|` (N) and `|m_int|` (N m).
#[derive(Clone, Copy, Debug, Default, Serialize)]
pub struct GraspWindow {
    /// Window start (s).
    pub from: f64,
    /// Window end (s).
    pub to: f64,
    /// Steps in the window.
    pub samples: usize,
    /// Largest `|f_int|` (N).
    pub peak_force: f64,
    /// Root mean square of `|f_int|` (N).
    pub rms_force: f64,
    /// Largest `|m_int|` (N m).
    pub peak_moment: f64,
    /// Root mean square of `m_int` (N m).
    pub rms_moment: f64,
}

/// The grasp's loads (docs/MODEL.md "Grasp loads"): the grippers' peaks against their
/// rating, and the internal load at the start transient and per stage.
#[derive(Clone, Debug, Serialize)]
pub struct GraspSummary {
    /// Each gripper's force rating (N).
    pub force_rating: f64,
    /// Each gripper's moment rating (N m).
    pub moment_rating: f64,
    /// Largest `|F_i|` of either gripper (N) and when (s).
    pub peak_gripper_force: f64,
    /// When the largest force was carried (s).
    pub peak_gripper_force_at: Option<f64>,
    /// Largest `|M_i|` of either gripper (N m).
    pub peak_gripper_moment: f64,
    /// When the largest moment was carried (s).
    pub peak_gripper_moment_at: Option<f64>,
    /// The start transient: from enable to funnel convergence (`converged_from`).
    pub start_transient: Option<GraspWindow>,
    /// Per stage (1-3), the whole stage.
    pub stages: Vec<Option<GraspWindow>>,
    /// Per stage, after the start transient (the stage's converged window).
    pub stages_settled: Vec<Option<GraspWindow>>,
}

/// The force claim's window, by the plan: the nominal plan's depth at or beyond this
/// fraction of the full depth (the last 10 % of the planned insertion).
pub const FORCE_WINDOW_FRACTION: f64 = 0.9;

/// The actuators over the flight (issue 17 item 22, issue 19).
#[derive(Clone, Debug, Default, PartialEq, Serialize)]
pub struct ActuatorSummary {
    /// Steps in which the plant's actuators clipped the command (any actuator).
    pub plant_saturated_steps: usize,
    /// Of those, per actuator `[tau0, tau1..tau6]`, and the wheel full (last).
    pub plant_saturated_by: [usize; 8],
    /// Steps with `ACTUATOR_MISMATCH` (an actuator not following, seen by the controller).
    pub mismatch_steps: usize,
    /// First `ACTUATOR_MISMATCH` (s).
    pub mismatch_from: Option<f64>,
    /// The start was refused (`START_REFUSED`), first at (s).
    pub start_refused_at: Option<f64>,
    /// The shaped start: the last step (s) whose reference was off the plan in stage 1.
    pub transition_until: Option<f64>,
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
    /// `max |Fe - Fd|` over the force claim's window (the last 10 % of the planned
    /// insertion; `Fd` the mission's target), with its samples and start.
    pub force_error: Option<f64>,
    /// Samples in the force window.
    pub force_samples: usize,
    /// Start of the force window (s).
    pub force_window_from: Option<f64>,
    /// Steps after enable with some `|e_i| >= kappa mu`, `e = X - Xc` with the plant's
    /// TRUE `X` (the claim).
    pub funnel_violations: usize,
    /// Largest true `|e_i| / mu` after enable.
    pub funnel_peak_ratio: f64,
    /// Same with the controller's measured `e` (telemetry).
    pub funnel_violations_measured: usize,
    /// Largest measured `|e_i| / mu`.
    pub funnel_peak_ratio_measured: f64,
    /// Steps on which the controller's measured error was outside the funnel while the
    /// true error was inside: violations caused by measurement noise, not by the robot.
    pub funnel_violations_noise: usize,
    /// Peak `|tau_i|` (N m), `[tau0..tau6]`.
    pub peak_torques: [f64; 7],
    /// Peak `|tau_i|` after the first second of each stage transient... over stage 3 only (N m).
    pub peak_torques_stage3: [f64; 7],
    /// Final insertion depth past the jack mouth (m).
    pub insertion_depth: f64,
    /// Docking: at full depth within 1 mm, either side. Pressing: the final force within
    /// 0.5 N of the target and the bottom never loaded.
    pub inserted: bool,
    /// The contact and its estimate.
    pub contact: ContactSummary,
    /// The grasp's loads.
    pub grasp: GraspSummary,
    /// Lines for the report (faults of the mission mode).
    pub notes: Vec<String>,
    /// Steps with any fault flag.
    pub fault_steps: usize,
    /// Steps the controller's distribution could not meet within its limits (it scaled
    /// the demand).
    pub saturated_steps: usize,
    /// The actuators as the plant saw them: clipping, the wheel, the start.
    pub actuators: ActuatorSummary,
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
    /// Whether the run flew to the end, and if not where and why it stopped.
    pub run: RunStatus,
}

/// How far a run got (a summary of a partial run describes the steps flown only).
#[derive(Clone, Debug, Serialize)]
pub struct RunStatus {
    /// `complete`, `failed` or `interrupted`.
    pub status: &'static str,
    /// Steps flown (rows in `trace.csv`).
    pub steps_flown: usize,
    /// Steps the scenario asked for.
    pub steps_planned: u64,
    /// Simulated time of the last step flown (s).
    pub t_end: Option<f64>,
    /// Why it stopped early.
    pub cause: Option<String>,
}

impl RunStatus {
    /// The status of a flight.
    pub fn of(ending: &crate::closed_loop::Ending, rows: &[TraceRow], planned: u64) -> Self {
        use crate::closed_loop::Ending;
        let (status, cause) = match ending {
            Ending::Complete => ("complete", None),
            Ending::Failed { t, step, cause } => (
                "failed",
                Some(format!("at t = {t:.3} s (step {step}): {cause}")),
            ),
            Ending::Interrupted { t, step } => (
                "interrupted",
                Some(format!("by a signal at t = {t:.3} s (step {step})")),
            ),
        };
        Self {
            status,
            steps_flown: rows.len(),
            steps_planned: planned,
            t_end: rows.last().map(|r| r.t),
            cause,
        }
    }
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

mod stream;
pub use stream::Summarizer;

/// Computes the summary of a run.
pub fn summarize(
    scenario: &crate::scenario::Scenario,
    controller: &str,
    run: &RunRecord,
) -> Summary {
    let mut s = Summarizer::new(scenario);
    for r in &run.rows {
        s.push(r);
    }
    s.finish(controller, run.capture, run.wall_time)
}

impl Summary {
    /// All claims pass (a claim not evaluated is not a pass).
    pub fn all_pass(&self) -> bool {
        self.run.status == "complete" && self.claims.iter().all(|c| c.pass == Some(true))
    }

    /// The one-screen table.
    pub fn table(&self) -> String {
        let mut s = format!("{} — controller {}\n", self.scenario, self.controller);
        if let Some(cause) = &self.run.cause {
            s += &format!(
                "RUN {}: {} steps of {} flown, stopped {cause}; figures below cover the steps flown\n",
                self.run.status.to_uppercase(),
                self.run.steps_flown,
                self.run.steps_planned
            );
        }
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
                match c.pass {
                    Some(true) => "PASS",
                    Some(false) => "FAIL",
                    None => "NOT EVALUATED (no data in its window)",
                }
            );
        }
        for n in &self.notes {
            s += &format!("note: {n}\n");
        }
        let g = &self.grasp;
        let internal = |w: &Option<GraspWindow>| {
            w.map_or("-".into(), |w| {
                format!("{:.2} N / {:.2} N m", w.peak_force, w.peak_moment)
            })
        };
        s += &format!(
            "grasp: peak gripper load {:.1} N, {:.1} N m (rating {:.0} N, {:.0} N m); internal peak start transient {}, after it by stage {}\n",
            g.peak_gripper_force,
            g.peak_gripper_moment,
            g.force_rating,
            g.moment_rating,
            internal(&g.start_transient),
            g.stages_settled
                .iter()
                .map(internal)
                .collect::<Vec<_>>()
                .join(", ")
        );
        let c = &self.contact;
        s += &format!(
            "contact ({}): jack {:.1} N/m (assumed {:.1}); estimate Ke^ {:.2} N/m, Be^ {:.2} N s/m, bias^ {:.3} N (std {:.2} N/m); within 5 % after {} ms, 1 % after {} ms of contact\n",
            c.mode,
            c.true_stiffness,
            c.assumed_stiffness,
            c.final_estimate[0],
            c.final_estimate[1],
            c.final_estimate[2],
            c.final_estimate[3],
            c.converged_5pct_ms.map_or("-".into(), |v| format!("{v:.0}")),
            c.converged_1pct_ms.map_or("-".into(), |v| format!("{v:.0}")),
        );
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
            self.funnel_peak_ratio, self.funnel_violations, self.funnel_peak_ratio_measured, self.funnel_violations_measured, self.funnel_violations_noise
        );
        s += &format!(
            "fault steps {}, saturated steps {}, wall {:.1} s ({:.1}x real time)\n",
            self.fault_steps, self.saturated_steps, self.wall_time, self.real_time_factor
        );
        s
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::scenario::Scenario;
    use crate::trace::ContactRow;

    /// A row at `t` whose `|X2 - Xd2|` is `t` (m) and whose stiffness estimate is `ke`.
    fn row(t: f64, enabled: bool, depth: f64, ke: f64) -> TraceRow {
        let mut contact = ContactRow {
            depth,
            ..ContactRow::default()
        };
        contact.est.theta[0] = ke;
        TraceRow {
            t,
            q: [0.0; 9],
            qd: [0.0; 9],
            qt: [0.0; 3],
            x: [0.0, t, 0.0, 0.0],
            xd: [0.0; 4],
            xc: [0.0; 4],
            e: [0.0; 4],
            s: [0.0; 4],
            mu: 1.0,
            fe: 0.0,
            fd: 0.0,
            tau: [0.0; 7],
            stage: 1,
            faults: 0,
            w_norm: 0.0,
            funnel_margin: 1.0,
            saturation: 1.0,
            mode: u8::from(enabled),
            contact,
            grasp: Default::default(),
            clipped: 0,
            nav: None,
        }
    }

    #[test]
    fn windows_of_a_flight_that_stops_inside_a_stage() {
        let scenario = Scenario::default();
        let ke = scenario.environment.stiffness;
        let mut s = Summarizer::new(&scenario);
        for k in 0..=6500u32 {
            let t = f64::from(k) * 1e-3;
            // Enabled from 0.5 s; in contact from 1 s; the estimate off until 2 s and at
            // 3 s once.
            let off = t < 2.0 || k == 3000;
            s.push(&row(t, t >= 0.5, if t >= 1.0 { 0.01 } else { 0.0 }, {
                if off {
                    2.0 * ke
                } else {
                    ke
                }
            }));
        }
        let stages = s.stages();
        let steady = |i: usize| stages[i].steady;
        // Stage 1 whole: its last second.
        let s1 = steady(0).map(|a| (a.from, a.to, a.vs_plan[1]));
        assert_eq!(s1, Some((4.0, 5.0, 4.999)));
        // Stage 2 stopped at 6.5 s: the flight's own last second.
        let s2 = steady(1).map(|a| (a.from, a.vs_plan[1]));
        assert_eq!(s2, Some((6.5 + 1e-9 - 1.0, 6.5)));
        assert!(steady(2).is_none() && stages[2].converged.is_none());
        let converged = stages[1].converged.map(|a| (a.from, a.vs_plan[1]));
        assert_eq!(converged, Some((5.0, 6.5)));
        let c = s.contact();
        assert_eq!(c.first_contact, Some(1.0));
        // Within 5 % for good from the step after 3 s: 2.001 s of contact.
        let after = c.converged_5pct_ms.unwrap_or(f64::NAN);
        assert!((after - 2001.0).abs() < 1e-6, "{after}");
    }
}
