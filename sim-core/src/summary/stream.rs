//! The summary made one trace row at a time (`Summarizer`): the campaign summarizes a
//! flight as it flies, without keeping its rows; `summarize` feeds it a whole record.

use super::*;

/// `|X - Xd|` and `|X - Xc|` of one row, in the summary's units (deg for th0 and thBt).
type Deviation = ([f64; 4], [f64; 4]);

fn deviation(r: &TraceRow) -> Deviation {
    let mut d = ([0.0; 4], [0.0; 4]);
    for i in 0..4 {
        let scale = if i == 0 || i == 3 {
            180.0 / std::f64::consts::PI
        } else {
            1.0
        };
        d.0[i] = (r.x[i] - r.xd[i]).abs() * scale;
        d.1[i] = (r.x[i] - r.xc[i]).abs() * scale;
    }
    d
}

/// The largest deviations over one window, as the rows come.
#[derive(Clone, Copy, Debug, Default)]
struct Window {
    any: bool,
    plan: [f64; 4],
    compliant: [f64; 4],
}

impl Window {
    fn add(&mut self, d: &Deviation) {
        self.any = true;
        for i in 0..4 {
            self.plan[i] = self.plan[i].max(d.0[i]);
            self.compliant[i] = self.compliant[i].max(d.1[i]);
        }
    }
    fn accuracy(&self, from: f64, to: f64) -> Option<Accuracy> {
        self.any.then_some(Accuracy {
            from,
            to,
            vs_plan: self.plan,
            vs_compliant: self.compliant,
        })
    }
}

/// Steps outside the funnel `|e_i| >= kappa mu` and the peak `|e_i| / (kappa mu)`.
#[derive(Clone, Copy, Debug, Default)]
struct Funnel {
    violations: usize,
    peak: f64,
    samples: usize,
}

impl Funnel {
    fn add(&mut self, f: &controller::config::FunnelConfig<f64>, e: &[f64; 4], mu: f64) {
        if !e.iter().all(|v| v.is_finite()) || !mu.is_finite() {
            return;
        }
        self.samples += 1;
        let mut violated = false;
        for i in 0..4 {
            let ratio = e[i].abs() / (bound(f, e[i], i) * mu);
            self.peak = self.peak.max(ratio);
            violated |= ratio >= 1.0;
        }
        self.violations += usize::from(violated);
    }
}

/// The funnel's bound on the side of `e_i`.
fn bound(f: &controller::config::FunnelConfig<f64>, e: f64, i: usize) -> f64 {
    if e >= 0.0 {
        f.kappa_hi[i]
    } else {
        f.kappa_lo[i]
    }
}

fn outside(f: &controller::config::FunnelConfig<f64>, e: &[f64; 4], mu: f64) -> bool {
    (0..4).any(|i| e[i].abs() >= bound(f, e[i], i) * mu)
}

/// The largest of some values (`None` before the first), as `Iterator::reduce(f64::max)`.
fn fold_max(acc: &mut Option<f64>, v: f64) {
    *acc = Some(acc.map_or(v, |a| a.max(v)));
}

/// Contact time after which the stiffness estimate stays within `tol` of the truth (ms),
/// as the contact steps come: `None` while the last step is off.
#[derive(Clone, Copy, Debug)]
struct Settling {
    tol: f64,
    after: Option<f64>,
    pending: bool,
}

impl Settling {
    fn new(tol: f64) -> Self {
        Self {
            tol,
            after: None,
            pending: false,
        }
    }
    /// Step at `t` of a contact that began at `first`.
    fn add(&mut self, t: f64, first: f64, estimate: f64, ke: f64) {
        if !((estimate - ke).abs() <= self.tol * ke) {
            self.after = None;
            self.pending = true;
        } else if self.pending {
            // The first good step after the last bad one.
            self.after = Some((t - first) * 1e3);
            self.pending = false;
        } else if self.after.is_none() {
            // The contact's first step, good.
            self.after = Some(0.0);
        }
    }
}

/// The internal load's peak and mean square over one window, as the rows come.
#[derive(Clone, Copy, Debug, Default)]
struct GraspAcc {
    samples: usize,
    peak_force: f64,
    sum_force2: f64,
    peak_moment: f64,
    sum_moment2: f64,
}

impl GraspAcc {
    fn add(&mut self, g: &controller::model::grasp::GraspLoads<f64>) {
        let (f, m) = (g.internal_force(), g.internal_moment());
        if !(f.is_finite() && m.is_finite()) {
            return;
        }
        self.samples += 1;
        self.peak_force = self.peak_force.max(f);
        self.peak_moment = self.peak_moment.max(m);
        self.sum_force2 += f * f;
        self.sum_moment2 += m * m;
    }
    fn window(&self, from: f64, to: f64) -> Option<GraspWindow> {
        let n = self.samples as f64;
        (self.samples > 0).then(|| GraspWindow {
            from,
            to,
            samples: self.samples,
            peak_force: self.peak_force,
            rms_force: (self.sum_force2 / n).sqrt(),
            peak_moment: self.peak_moment,
            rms_moment: (self.sum_moment2 / n).sqrt(),
        })
    }
}

/// The grasp's loads over a flight: the grippers' peaks and their ratio to the rating,
/// the internal load over the start transient and per stage.
#[derive(Clone, Copy, Debug, Default)]
struct Grasp {
    /// Rows with the loads known.
    samples: usize,
    peak_force: (f64, Option<f64>),
    peak_moment: (f64, Option<f64>),
    transient: GraspAcc,
    stages: [GraspAcc; 3],
    settled: [GraspAcc; 3],
}

impl Grasp {
    fn add(&mut self, r: &TraceRow, converged_from: Option<f64>) {
        let g = &r.grasp;
        let force = |w: &[f64; 3]| w[0].hypot(w[1]);
        let f = force(&g.left).max(force(&g.right));
        let m = g.left[2].abs().max(g.right[2].abs());
        if !(f.is_finite() && m.is_finite()) {
            return;
        }
        self.samples += 1;
        if f > self.peak_force.0 {
            self.peak_force = (f, Some(r.t));
        }
        if m > self.peak_moment.0 {
            self.peak_moment = (m, Some(r.t));
        }
        let settled = converged_from.is_some_and(|c| r.t >= c);
        if r.enabled() && !settled {
            self.transient.add(g);
        }
        for (i, &(a, b)) in STAGES.iter().enumerate() {
            if r.t >= a && r.t < b {
                self.stages[i].add(g);
                if settled {
                    self.settled[i].add(g);
                }
            }
        }
    }
}

/// The summary's running state over the rows of a flight, one row at a time: a flight is
/// summarized without keeping its rows (the campaign keeps none). [`summarize`] feeds it
/// a record's rows.
#[derive(Debug)]
pub struct Summarizer<'a> {
    scenario: &'a crate::scenario::Scenario,
    /// From enable to funnel convergence (s): `ln(100) / alpha`.
    settle: f64,
    enabled_at: Option<f64>,
    converged: [Window; 3],
    /// Over `[max(b - 1, a), b)` of each stage `[a, b)`.
    steady: [Window; 3],
    /// The last second of rows, for a flight that stops inside a stage (its steady window
    /// is its own last second).
    recent: std::collections::VecDeque<(f64, Deviation)>,
    above_30n: (usize, Option<f64>),
    force_window: (usize, Option<f64>, Option<f64>),
    funnel_true: Funnel,
    funnel_measured: Funnel,
    noise_violations: usize,
    peak: [f64; 7],
    peak3: [f64; 7],
    first_contact: Option<f64>,
    settling: [Settling; 2],
    unreachable: (usize, Option<f64>),
    flag_steps: [usize; 5],
    peak_bottom: f64,
    grasp: Grasp,
    steps: usize,
    fault_steps: usize,
    saturated_steps: usize,
    actuators: super::ActuatorSummary,
    refused: Option<TraceRow>,
    last: Option<TraceRow>,
}

impl<'a> Summarizer<'a> {
    /// Nothing flown yet.
    pub fn new(scenario: &'a crate::scenario::Scenario) -> Self {
        Self {
            scenario,
            settle: (100.0f64).ln() / scenario.controller.funnel.alpha,
            enabled_at: None,
            converged: [Window::default(); 3],
            steady: [Window::default(); 3],
            recent: std::collections::VecDeque::new(),
            above_30n: (0, None),
            force_window: (0, None, None),
            funnel_true: Funnel::default(),
            funnel_measured: Funnel::default(),
            noise_violations: 0,
            peak: [0.0; 7],
            peak3: [0.0; 7],
            first_contact: None,
            settling: [Settling::new(0.05), Settling::new(0.01)],
            unreachable: (0, None),
            flag_steps: [0; 5],
            peak_bottom: 0.0,
            grasp: Grasp::default(),
            steps: 0,
            fault_steps: 0,
            saturated_steps: 0,
            actuators: super::ActuatorSummary::default(),
            refused: None,
            last: None,
        }
    }

    /// The next row of the flight.
    pub fn push(&mut self, r: &TraceRow) {
        let s = self.scenario;
        let f = &s.controller.funnel;
        if self.enabled_at.is_none() && r.enabled() {
            self.enabled_at = Some(r.t);
        }
        let d = deviation(r);
        let converged_from = self.enabled_at.map(|t| t + self.settle);
        let a = &s.controller.actuators;
        let mut off = false;
        if (a.shaped_start || a.mismatch_ratio.is_finite())
            && (r.stage == 1 || r.stage == 2)
            && r.enabled()
        {
            // The shaped start (controller guidance, stages 1-2, before any contact: there
            // the compliant reference is the plan): the claims' window of the stage begins
            // where the reference has joined the plan (f32 telemetry: within 1e-5).
            off = (0..4).any(|i| (r.xc[i] - r.xd[i]).abs() > 1e-5);
            if off {
                self.converged[usize::from(r.stage - 1)] = Window::default();
                self.actuators.transition_until = Some(r.t);
            }
        }
        for (i, &(a, b)) in STAGES.iter().enumerate() {
            if !off && converged_from.is_some_and(|c| r.t >= a.max(c)) && r.t < b {
                self.converged[i].add(&d);
            }
            if r.t >= (b - 1.0).max(a) && r.t < b {
                self.steady[i].add(&d);
            }
        }
        while self.recent.front().is_some_and(|(t, _)| *t < r.t - 1.0) {
            self.recent.pop_front();
        }
        self.recent.push_back((r.t, d));
        if r.fd >= 30.0 {
            self.above_30n.0 += 1;
            fold_max(&mut self.above_30n.1, (r.fe - r.fd).abs());
        }
        // The force window by the plan: the nominal plan's last 10 % of insertion.
        let mission = &s.controller.mission;
        let plan = controller::mission::reference(mission, r.t);
        if mission.mouth - plan.x[2] >= FORCE_WINDOW_FRACTION * controller::mission::FULL_DEPTH {
            let pressing = mission.mode == controller::MissionMode::Pressing;
            let target = if pressing { r.contact.fd_plan } else { r.fd };
            let w = &mut self.force_window;
            w.0 += 1;
            fold_max(&mut w.1, (r.fe - target).abs());
            w.2.get_or_insert(r.t);
        }
        if r.enabled() {
            let truth = [0, 1, 2, 3].map(|i| r.x[i] - r.xc[i]);
            self.funnel_true.add(f, &truth, r.mu);
            self.funnel_measured.add(f, &r.e, r.mu);
            // Measured out, truly in: the noise's doing.
            if r.mu.is_finite() && outside(f, &r.e, r.mu) && !outside(f, &truth, r.mu) {
                self.noise_violations += 1;
            }
        }
        for i in 0..7 {
            self.peak[i] = self.peak[i].max(r.tau[i].abs());
            if r.t >= STAGE_3_START {
                self.peak3[i] = self.peak3[i].max(r.tau[i].abs());
            }
        }
        self.push_contact(r);
        self.grasp.add(r, converged_from);
        self.steps += 1;
        self.fault_steps += usize::from(r.faults != 0);
        self.saturated_steps += usize::from(r.saturation < 1.0);
        let act = &mut self.actuators;
        act.plant_saturated_steps += usize::from(r.clipped != 0);
        for (bit, n) in act.plant_saturated_by.iter_mut().enumerate() {
            *n += usize::from(r.clipped & (1 << bit) != 0);
        }
        if r.faults & controller::Faults::ACTUATOR_MISMATCH.0 != 0 {
            act.mismatch_steps += 1;
            act.mismatch_from.get_or_insert(r.t);
        }
        if r.faults & controller::Faults::START_REFUSED.0 != 0 {
            act.start_refused_at.get_or_insert(r.t);
            self.refused.get_or_insert(*r);
        }
        self.last = Some(*r);
    }

    fn push_contact(&mut self, r: &TraceRow) {
        if self.first_contact.is_none() && r.contact.depth > 0.0 {
            self.first_contact = Some(r.t);
        }
        if let Some(first) = self.first_contact {
            let ke = self.scenario.environment.stiffness;
            for s in &mut self.settling {
                s.add(r.t, first, r.contact.est.theta[0], ke);
            }
        }
        if r.faults & controller::Faults::FORCE_UNREACHABLE.0 != 0 {
            self.unreachable.0 += 1;
            self.unreachable.1.get_or_insert(r.t);
        }
        for (bit, n) in self.flag_steps.iter_mut().enumerate() {
            *n += usize::from(r.contact.est.flags & (1 << bit) != 0);
        }
        self.peak_bottom = self.peak_bottom.max(r.contact.parts.bottom);
    }

    /// Per stage: the converged and steady windows up to the last row.
    pub(super) fn stages(&self) -> Vec<StageSummary> {
        let end = self.last.map_or(0.0, |r| r.t) + 1e-9;
        let converged_from = self.enabled_at.map(|t| t + self.settle);
        STAGES
            .iter()
            .enumerate()
            .map(|(i, &(a, stage_end))| {
                let b = stage_end.min(end);
                let steady = if b == stage_end {
                    self.steady[i].accuracy((b - 1.0).max(a), b)
                } else {
                    // The flight stopped inside the stage: its own last second.
                    let from = (b - 1.0).max(a);
                    let mut w = Window::default();
                    for (t, d) in &self.recent {
                        if *t >= from && *t < b {
                            w.add(d);
                        }
                    }
                    w.accuracy(from, b)
                };
                // The window starts where a shaped start joined the plan.
                let joined = match self.actuators.transition_until {
                    Some(t) if t >= a && t < b => t + self.scenario.controller.dt,
                    _ => a,
                };
                StageSummary {
                    stage: i as u8 + 1,
                    converged: converged_from
                        .and_then(|c| self.converged[i].accuracy(a.max(c).max(joined), b)),
                    steady,
                }
            })
            .collect()
    }

    pub(super) fn contact(&self) -> ContactSummary {
        let scenario = self.scenario;
        let env = &scenario.environment;
        let last = self.last.map(|r| r.contact.est);
        let final_estimate = last.map_or([f64::NAN; 4], |e| {
            [e.theta[0], e.theta[1], e.bias, e.std[0]]
        });
        let final_depth = self.last.map_or(0.0, |r| r.contact.depth);
        ContactSummary {
            mode: match scenario.controller.mission.mode {
                controller::MissionMode::Planned => "planned",
                controller::MissionMode::Docking => "docking",
                controller::MissionMode::Pressing => "pressing",
            }
            .into(),
            true_stiffness: env.stiffness,
            true_damping: env.damping,
            true_bias: scenario.force_sensor.bias,
            assumed_stiffness: scenario.controller.mission.stiffness,
            first_contact: self.first_contact,
            final_estimate,
            stiffness_error: final_estimate[0]
                .is_finite()
                .then(|| (final_estimate[0] - env.stiffness).abs() / env.stiffness),
            converged_5pct_ms: self.settling[0].after,
            converged_1pct_ms: self.settling[1].after,
            force_unreachable_steps: self.unreachable.0,
            force_unreachable_from: self.unreachable.1,
            peak_bottom_force: self.peak_bottom,
            bottom_margin: env.bottom - final_depth,
            estimator_flag_steps: self.flag_steps,
        }
    }

    pub(super) fn grasp(&self) -> GraspSummary {
        let g = &self.grasp;
        let end = self.last.map_or(0.0, |r| r.t) + 1e-9;
        let converged_from = self.enabled_at.map(|t| t + self.settle);
        let rating = &self.scenario.gripper;
        GraspSummary {
            force_rating: rating.force_rating,
            moment_rating: rating.moment_rating,
            peak_gripper_force: g.peak_force.0,
            peak_gripper_force_at: g.peak_force.1,
            peak_gripper_moment: g.peak_moment.0,
            peak_gripper_moment_at: g.peak_moment.1,
            start_transient: self
                .enabled_at
                .zip(converged_from)
                .and_then(|(a, b)| g.transient.window(a, b.min(end))),
            stages: STAGES
                .iter()
                .zip(&g.stages)
                .map(|(&(a, b), w)| w.window(a, b.min(end)))
                .collect(),
            stages_settled: STAGES
                .iter()
                .zip(&g.settled)
                .map(|(&(a, b), w)| converged_from.and_then(|c| w.window(a.max(c), b.min(end))))
                .collect(),
        }
    }

    /// The summary of the rows pushed (`capture` and `wall_time`: the flight's).
    pub fn finish(
        self,
        controller: &str,
        capture: crate::plant::CaptureReport,
        wall_time: f64,
    ) -> Summary {
        let scenario = self.scenario;
        let stages = self.stages();
        let contact = self.contact();
        let grasp = self.grasp();
        let mission = &scenario.controller.mission;
        let pressing = mission.mode == controller::MissionMode::Pressing;
        let full = scenario.environment.depth;
        let last = self.last;
        let depth = last.map_or(0.0, |r| scenario.environment.mouth - r.x[2]);
        let final_target = mission.stiffness * controller::mission::FULL_DEPTH;
        let bottomed = contact.peak_bottom_force > 0.0;
        // The insertion is judged at the end of the plan's insertion: a run that stops before
        // it has no data for the claim (not evaluated, never a pass or a fail).
        let end_of_plan = STAGES[2].1 - 0.5 * scenario.controller.dt;
        let insertion_samples = if last.is_some_and(|r| r.t >= end_of_plan) {
            self.steps
        } else {
            0
        };
        let (inserted, insertion_claim) = if pressing {
            let err = last.map(|r| (r.fe - final_target).abs());
            let ok = err.is_some_and(|e| e < 0.5) && !bottomed;
            (
                ok,
                Claim::evaluated(
                    "pressing: final force within 0.5 N of the target, bottom never loaded",
                    0.5,
                    err.map(|e| if bottomed { f64::INFINITY } else { e }),
                    "N",
                    insertion_samples,
                    |_| ok,
                ),
            )
        } else {
            let ok = (depth - full).abs() <= 1e-3;
            (
                ok,
                Claim::evaluated(
                    "plug inserted to full depth (|depth - 0.4 m| <= 1 mm)",
                    1e-3,
                    (self.steps > 0).then_some((depth - full).abs()),
                    "m",
                    insertion_samples,
                    |a| a <= 1e-3,
                ),
            )
        };
        let mut att: Option<f64> = None;
        let mut pos: Option<f64> = None;
        let mut acc_samples = 0;
        for s in &stages {
            if let Some(a) = &s.converged {
                acc_samples += 1;
                att = Some(att.unwrap_or(0.0).max(a.vs_plan[0]).max(a.vs_plan[3]));
                pos = Some(pos.unwrap_or(0.0).max(a.vs_plan[1]).max(a.vs_plan[2]));
            }
        }
        let force_claim = if pressing {
            "force |Fe - Fd| over the last 10 % of the planned insertion (Fd: the plan's ramp)"
        } else {
            "force |Fe - Fd| over the last 10 % of the planned insertion"
        };
        let (window_samples, force_error, window_from) = self.force_window;
        let claims = vec![
            Claim::evaluated(
                "attitude accuracy (carrier, plug), all stages after funnel convergence",
                0.5,
                att,
                "deg",
                acc_samples,
                |a| a < 0.5,
            ),
            Claim::evaluated(
                "plug position accuracy, all stages after funnel convergence",
                1e-3,
                pos,
                "m",
                acc_samples,
                |a| a < 1e-3,
            ),
            Claim::evaluated(force_claim, 0.5, force_error, "N", window_samples, |a| {
                a < 0.5
            }),
            Claim::evaluated(
                "errors (true X - Xc) inside the funnel after enable (steps outside)",
                1.0,
                Some(self.funnel_true.violations as f64),
                "steps",
                self.funnel_true.samples,
                |a| a < 1.0,
            ),
            insertion_claim,
            Claim::evaluated(
                "grasp loads within the gripper rating (largest |F| / F_rated, |M| / M_rated of either gripper)",
                1.0,
                (self.grasp.samples > 0).then(|| {
                    (grasp.peak_gripper_force / grasp.force_rating)
                        .max(grasp.peak_gripper_moment / grasp.moment_rating)
                }),
                "x rating",
                self.grasp.samples,
                |a| a <= 1.0,
            ),
        ];
        let mut notes = Vec::new();
        if let Some(t) = contact.force_unreachable_from {
            notes.push(format!(
                "FORCE_UNREACHABLE from t = {t:.3} s: the estimated jack (Ke^ = {:.1} N/m) cannot give {:.1} N before its bottom; the plug stopped at {:.4} m, {:.2} mm short of the bottom",
                contact.final_estimate[0],
                final_target,
                depth,
                contact.bottom_margin * 1e3
            ));
        }
        if bottomed {
            notes.push(format!(
                "the plug loaded the jack's hard bottom (peak {:.2} N)",
                contact.peak_bottom_force
            ));
        }
        let act = &self.actuators;
        if act.plant_saturated_steps > 0 {
            let names = [
                "tau0",
                "tau1",
                "tau2",
                "tau3",
                "tau4",
                "tau5",
                "tau6",
                "wheel full",
            ];
            let by: Vec<String> = act
                .plant_saturated_by
                .iter()
                .zip(names)
                .filter(|(n, _)| **n > 0)
                .map(|(n, name)| format!("{name} {n}"))
                .collect();
            notes.push(format!(
                "plant actuator saturation: {} steps clipped ({})",
                act.plant_saturated_steps,
                by.join(", ")
            ));
        }
        if let Some(t) = act.mismatch_from {
            notes.push(format!(
                "ACTUATOR_MISMATCH from t = {t:.3} s ({} steps): an actuator did not follow its command; the start was shaped again, slower",
                act.mismatch_steps
            ));
        }
        if let Some(t) = act.start_refused_at {
            notes.push(format!(
                "START_REFUSED at t = {t:.3} s: {}",
                start_bound(scenario, self.refused.as_ref())
            ));
        }
        if let Some(t) = act.transition_until {
            notes.push(format!(
                "shaped start: the reference joined the plan at t = {t:.3} s; the accuracy window of that stage starts there"
            ));
        }
        let sim_time = last.map_or(0.0, |r| r.t);
        Summary {
            scenario: scenario.name.clone(),
            controller: controller.into(),
            stages,
            force_error_above_30n: self.above_30n.1,
            force_samples_above_30n: self.above_30n.0,
            force_error,
            force_samples: window_samples,
            force_window_from: window_from,
            funnel_violations: self.funnel_true.violations,
            funnel_peak_ratio: self.funnel_true.peak,
            funnel_violations_measured: self.funnel_measured.violations,
            funnel_peak_ratio_measured: self.funnel_measured.peak,
            funnel_violations_noise: self.noise_violations,
            peak_torques: self.peak,
            peak_torques_stage3: self.peak3,
            insertion_depth: depth,
            inserted,
            contact,
            grasp,
            notes,
            fault_steps: self.fault_steps,
            saturated_steps: self.saturated_steps,
            actuators: self.actuators.clone(),
            enabled_at: self.enabled_at,
            converged_from: self.enabled_at.map(|t| t + self.settle),
            wall_time,
            real_time_factor: if wall_time > 0.0 {
                sim_time / wall_time
            } else {
                0.0
            },
            claims,
            capture,
            step_cost: None,
            run: RunStatus {
                status: "complete",
                steps_flown: self.steps,
                steps_planned: self.steps as u64,
                t_end: last.map(|r| r.t),
                cause: None,
            },
        }
    }
}

/// The physical bound behind a refused start: the chain's angular momentum about its
/// centre of mass at the refusal (from the true state and the plant's parameters, the
/// controller's own model equations), the wheel's capacity and the time the carrier's
/// torque needs to absorb it.
fn start_bound(scenario: &crate::scenario::Scenario, first: Option<&TraceRow>) -> String {
    let a = &scenario.controller.actuators;
    let limit0 = scenario.controller.torque_limit[0];
    let Some(r) = first else {
        return "no state recorded".into();
    };
    let p = &scenario.plant.params;
    let (q, qd) = (
        controller::model::RobotVector::from(r.q),
        controller::model::RobotVector::from(r.qd),
    );
    let h = controller::model::reduced_model(p, &q, &qd)
        .map(|m| controller::guidance::momentum_about_com(&m, &qd));
    let c = &scenario.controller;
    let needed = controller::model::reduced_model(p, &q, &qd).and_then(|m| {
        let task = controller::model::task_model(p, &q, &qd, &m)?;
        let plan = controller::mission::reference(&c.mission, r.t);
        let x: [f64; 4] = task.x.into();
        let x_d: [f64; 4] = task.xd.into();
        let e0: [f64; 4] = std::array::from_fn(|i| x[i] - plan.x[i]);
        let e0_d: [f64; 4] = std::array::from_fn(|i| x_d[i] - plan.xd[i]);
        let hm = controller::guidance::momentum_about_com(&m, &qd);
        Ok(controller::guidance::transition_time(
            &m,
            &task,
            &e0,
            &e0_d,
            if a.dumping { 0.0 } else { hm },
            &c.torque_limit,
            a.start_authority,
            a.start_time,
        ))
    });
    let available = controller::mission::STAGE_3_START - r.t;
    match (h, needed) {
        (Ok(h), Ok(t)) => format!(
            "momentum to absorb {:.2} N m s (wheel {:.2} N m s{}); at {:.2} N m ({:.0} % of it for the start) the transition to the plan needs {} s, {:.2} s are left before stage 3 (absorbing the momentum alone: {:.2} s at the full torque)",
            h.abs(),
            a.wheel_momentum,
            if a.dumping { ", unloaded by thrusters" } else { "" },
            limit0,
            a.start_authority * 100.0,
            t.map_or("no finite".into(), |t| format!("{t:.2}")),
            available,
            h.abs() / limit0
        ),
        (Err(e), _) | (_, Err(e)) => format!("momentum not evaluated ({e:?})"),
    }
}
