//! One control step, in stages that hand on through the workspace (workspace.rs):
//! prepare (sensors, models, references, the impedance outer loop), act (funnel, law,
//! distribution, network) and record (commit, navigation feedback, telemetry). Each
//! stage is out of line, so the step's stack is its deepest stage's, not the sum of all
//! their temporaries (docs/PERFORMANCE.md, "Stack").

use nalgebra::Vector4;

use super::{ContactTelemetry, Controller, Mode, Output, Sensors};
use crate::cadence::Interval;
use crate::config::{LawKind, MissionMode};
use crate::contact::{ContactSample, EstimatorFlags};
use crate::distribution::distribute;
use crate::events::{EventId, Severity};
use crate::faults::Faults;
use crate::filter::{coefficient, Reading};
use crate::funnel::{initial_mu0, performance, transform, Transformed};
use crate::guidance::{momentum_about_com, transition_time, Shape};
use crate::impedance::{Admittance, Discrete};
use crate::law::{pd_force, ppc_error_acceleration};
use crate::mismatch::{noise_variance, Residual};
use crate::mission::{reference, replan, Reference, Stage, STAGE_3_START};
use crate::model::{ModelError, RobotVector};
use crate::nav::Measurements;
use crate::rbf::{self, Learning, INPUTS};
use crate::real::{c, Real};
use crate::squeeze;

use super::workspace::{Commanded, Prepared};

impl<T: Real> Controller<T> {
    /// One control step on the full state (the paper's input: every coordinate and rate)
    /// at the float time `s.t` (s), checked to the type's precision: in `f32` from
    /// 16,384 s one period is below one ulp of `t` and steps are refused; a loop with a
    /// step count calls [`Controller::step_at`].
    pub fn step(&mut self, s: &Sensors<T>) -> Output<T> {
        self.st.steps = self.st.steps.saturating_add(1);
        let iv = self.interval(s.t, None);
        self.step_inner(s, None, &iv, false)
    }

    /// One control step at step count `k`: its time is `k dt` (`s.t` is not read), and the
    /// time checks compare counts exactly, at any `k` and in either precision
    /// (docs/CONTROLLER.md "Time"). In `f64` the same outputs, bit for bit, as
    /// [`Controller::step`] with `t = k dt`; a counted step after a float one compares
    /// times.
    pub fn step_at(&mut self, k: u64, s: &Sensors<T>) -> Output<T> {
        let s = Sensors {
            t: self.time_of(k),
            ..*s
        };
        self.st.steps = self.st.steps.saturating_add(1);
        let iv = self.interval(s.t, Some(k));
        self.step_inner(&s, Some(k), &iv, false)
    }

    /// One control step on the flight sensor suite: the navigation estimates the state
    /// (docs/CONTROLLER.md, "Navigation"), the laws act on the estimate, and the
    /// navigation takes back the step's model and torques for its next propagation. Time:
    /// `m.t` as [`Controller::step`].
    pub fn step_flight(&mut self, m: &Measurements<T>) -> Output<T> {
        self.step_flight_inner(m.t, None, m)
    }

    /// [`Controller::step_flight`] at step count `k`, as [`Controller::step_at`] (`m.t`
    /// is not read).
    pub fn step_flight_at(&mut self, k: u64, m: &Measurements<T>) -> Output<T> {
        self.step_flight_inner(self.time_of(k), Some(k), m)
    }

    fn step_flight_inner(&mut self, t: T, k: Option<u64>, m: &Measurements<T>) -> Output<T> {
        self.st.steps = self.st.steps.saturating_add(1);
        if !t.is_finite() {
            return self.refuse(Faults::INPUT_NON_FINITE);
        }
        let iv = self.interval(t, k);
        if iv.faults.contains(Faults::TIME_NOT_MONOTONIC) {
            return self.refuse(Faults::TIME_NOT_MONOTONIC);
        }
        // Propagated over the step's interval (a jump refused later: the nominal period).
        let (q, qd) = self.nav.estimate(m, iv.dt);
        let s = Sensors { t, q, qd, fe: m.fe };
        let out = self.step_inner(&s, k, &iv, true);
        if out.status.faults.contains(Faults::REFUSING) {
            self.nav.no_feedback();
        }
        out
    }

    fn step_inner(
        &mut self,
        s: &Sensors<T>,
        k: Option<u64>,
        iv: &Interval<T>,
        flight: bool,
    ) -> Output<T> {
        if let Err(f) = self.prepare(s, k, iv, flight) {
            self.st.propagation.clear();
            return self.refuse(f);
        }
        // The variances of the rates `qc'` the laws are given: the navigation's on the
        // sensor suite, the tracker's on a tracked full state; none on the full state as
        // measured (the configured floor covers its noise).
        let rate_noise = if flight {
            Some(self.nav.rate_noise())
        } else {
            self.tracking(flight)
                .then(|| self.st.rate_tracker.variances())
        };
        if let Err(f) = self.act(s.t, iv, rate_noise.as_ref()) {
            self.st.propagation.clear();
            return self.refuse(f);
        }
        self.record(s, flight)
    }

    /// The sensors checked and filtered, the models built, the contact estimated and the
    /// references re-planned for it, the start decided, and the impedance outer loop
    /// advanced (off in stage 1 and while not driving): the errors the laws act on.
    /// `iv`: the step's interval (its time faults refuse it unless the frame is already
    /// refused as non-finite; `OFF_PERIOD` goes on with the step).
    #[inline(never)]
    fn prepare(
        &mut self,
        s: &Sensors<T>,
        k: Option<u64>,
        iv: &Interval<T>,
        flight: bool,
    ) -> Result<(), Faults> {
        let input = self.check(s);
        if input.contains(Faults::INPUT_NON_FINITE) {
            return Err(input);
        }
        let input = input | Faults(iv.faults.0 & Faults::REFUSING.0);
        if !input.is_empty() {
            return Err(input);
        }
        self.st.last_t = Some(s.t);
        self.st.last_k = k;
        let dt = iv.dt;
        let (q, qd) = self.filtered(s, dt, flight);
        // Borrowed, not copied: the configuration is read-only during a step.
        let cfg = &self.cfg;
        let mission = reference(&cfg.mission, s.t);
        if mission.stage != self.st.stage {
            let code = mission.stage as u32;
            self.st.raise(EventId::STAGE_CHANGED, Severity::Info, code);
        }
        self.st.stage = mission.stage;
        let (q, qd) = (RobotVector::from(q), RobotVector::from(qd));
        self.ws.build(&cfg.model, &q, &qd).map_err(model_fault)?;
        let task = &self.ws.task;

        // Contact estimate from the measured penetration and force, and the references
        // re-planned for it (docs/CONTROLLER.md). Committed only with a taken step.
        let z = T::zero();
        let depth = cfg.mission.mouth - task.x[2];
        let mut estimator = self.st.estimator;
        estimator.update(
            &cfg.contact,
            [cfg.mission.stiffness, cfg.mission.bottom],
            &ContactSample {
                depth,
                rate: -task.xd[2],
                force: s.fe,
            },
            dt,
        );
        let estimate = estimator.estimate(&cfg.contact);
        let mut plan_k = self.st.plan_stiffness;
        plan_k.update(&cfg.contact, estimate.stiffness, dt);
        let replanned = replan(
            &cfg.mission,
            &mission,
            [plan_k.k, plan_k.k_d, plan_k.k_dd],
            estimate.damping,
        );
        let plan = replanned.reference;
        // The paper's mode uses the reading as it is; the others remove the bias.
        let fe_used = match cfg.mission.mode {
            MissionMode::Planned => s.fe,
            MissionMode::Docking | MissionMode::Pressing => s.fe - estimate.bias,
        };

        let x: [T; 4] = task.x.into();
        let x_d: [T; 4] = task.xd.into();
        let was_active = self.st.mode == Mode::Active;
        let mut faults = iv.faults;
        let mut enabled_now = false;
        if self.st.mode == Mode::Standby
            && ((self.st.initial && cfg.auto_enable) || self.st.enable_requested)
            && s.t >= cfg.motor_start
        {
            self.st.enable_requested = false;
            match self.start_shape(&qd, &x, &x_d, &plan, s.t) {
                Some(shape) => {
                    self.st.shape = shape;
                    self.st.enabled_at = s.t;
                    self.st.activations = self.st.activations.saturating_add(1);
                    self.st.residual = Residual::new();
                    self.st.set_mode(Mode::Active);
                    enabled_now = true;
                }
                None => {
                    // Refused: the motors stay off; an Enable may try again.
                    self.st.initial = false;
                    faults |= Faults::START_REFUSED;
                }
            }
        }
        let cfg = &self.cfg;
        // The shaped start: the plan plus the offset that joins it (guidance.rs).
        let mut reference = plan;
        if self.st.shape.active(s.t) {
            let [d, d_d, d_dd] = self.st.shape.offset(s.t);
            reference.x = add(&reference.x, &d);
            reference.xd = add(&reference.xd, &d_d);
            reference.xdd = add(&reference.xdd, &d_dd);
        }

        // Impedance outer loop, off in stage 1 and while not driving.
        let fe = [z, z, fe_used, z];
        let fd = [z, z, reference.force, z];
        let mut admittance = self.st.admittance;
        if was_active && reference.stage != Stage::Stabilize {
            // Off period, the backward-Euler constants of the true interval (a branch).
            let discrete = if iv.off_period() {
                Discrete::new(&cfg.impedance, dt)
            } else {
                self.derived.impedance
            };
            admittance.update_with(&cfg.impedance, &discrete, &sub(&fe, &fd), dt);
        } else {
            admittance = Admittance::rest();
        }
        let xc = add(&reference.x, &admittance.eps);
        let xc_d = add(&reference.xd, &admittance.eps_d);
        let xc_dd = add(&reference.xdd, &admittance.eps_dd);
        let e = sub(&x, &xc);
        let e_d = sub(&x_d, &xc_d);

        if enabled_now {
            let (mu0, widened) = initial_mu0(&cfg.funnel, &e);
            if widened {
                faults |= Faults::FUNNEL_WIDENED;
            }
            self.st.mu0 = mu0;
        }
        self.ws.prepared = Prepared {
            plan,
            reference,
            estimator,
            plan_k,
            force_target: replanned.force_target,
            unreachable: replanned.unreachable,
            fe_used,
            depth,
            x,
            x_d,
            admittance,
            xc,
            xc_dd,
            e,
            e_d,
            faults,
        };
        Ok(())
    }

    /// The funnel, the inner-loop law, the distribution over the actuators (bounded, with
    /// the squeeze regulator's preference), the mismatch monitor and the network update.
    /// `rate_noise`: the variances of the rates `qc'` given (`None`: the full state).
    #[inline(never)]
    fn act(&mut self, t: T, iv: &Interval<T>, rate_noise: Option<&[T; 4]>) -> Result<(), Faults> {
        let cfg = &self.cfg;
        let dt = iv.dt;
        if iv.off_period() {
            // The wheel held the last carrier torque over the whole interval; the last
            // step booked one period of it.
            self.st.wheel -= self.st.tau0 * (dt - cfg.dt);
        }
        let (reduced, task, p) = (&self.ws.reduced, &self.ws.task, &self.ws.prepared);
        let z = T::zero();
        let active = self.st.mode == Mode::Active;
        let elapsed = if active { t - self.st.enabled_at } else { z };
        let perf = performance(&cfg.funnel, self.st.mu0, elapsed);
        let f = &cfg.funnel;
        let tr: [Transformed<T>; 4] = core::array::from_fn(|i| {
            transform(
                &perf,
                f.kappa_lo[i],
                f.kappa_hi[i],
                f.edge,
                f.gain_edge,
                cfg.ppc.slope[i],
                p.e[i],
                p.e_d[i],
            )
        });
        let margin = tr.iter().fold(T::one(), |m, t| m.min(t.margin));
        let sv: [T; 4] = core::array::from_fn(|i| tr[i].s);

        // The network only where it is used (PPC with the RBF on): its input, activations,
        // output and update are not evaluated otherwise (PD, or disabled).
        let use_rbf = cfg.rbf.enabled && cfg.law == LawKind::Ppc;
        let rho = if use_rbf {
            let mut y = [z; INPUTS];
            y[..4].copy_from_slice(&p.e);
            y[4..8].copy_from_slice(&p.e_d);
            y[8..12].copy_from_slice(&p.reference.x);
            y[12..16].copy_from_slice(&p.reference.xd);
            y[16..].copy_from_slice(&p.reference.xdd);
            self.ws.phi = rbf::activations_of(&self.derived.basis, &y);
            rbf::output(&self.st.weights, &self.ws.phi)
        } else {
            [z; 4]
        };

        let mut faults = p.faults;
        let mut torques = [z; 7];
        let mut tau_x = [z; 4];
        let mut saturation = T::one();
        if active {
            let mut expected_ppc = [z; 4];
            tau_x = match cfg.law {
                LawKind::Ppc => {
                    let edd = ppc_error_acceleration(&cfg.ppc, &perf, &tr, &p.e, &p.e_d, &rho);
                    expected_ppc = add(&p.xc_dd, &edd);
                    let xdd = Vector4::from(expected_ppc);
                    (task.mass * xdd + task.bias).into()
                }
                LawKind::Pd => pd_force(&cfg.pd, &p.e, &p.e_d),
            };
            let tau_pd = tau_x;
            if cfg.force_feedforward {
                tau_x[2] -= p.fe_used;
            }
            let tau_c = task.generalized_force(&Vector4::from(tau_x));
            // The squeeze regulator's preference (off: the minimum-norm distribution; a
            // singular step of it leaves the minimum norm too).
            let squeeze = if cfg.squeeze.enabled {
                squeeze::regulate(&cfg.squeeze, &cfg.model, reduced, &tau_c, p.fe_used)
            } else {
                None
            };
            let pref = squeeze.as_ref().map(|s| &s.tau_pref);
            let hi = cfg.torque_limit;
            let mut lo = hi.map(|l| -l);
            let mut hi = hi;
            let a = &cfg.actuators;
            if a.wheel_momentum.is_finite() && !a.dumping {
                // The wheel takes -tau0 dt: within its capacity on either side.
                let (cap, h) = (a.wheel_momentum, self.st.wheel);
                hi[0] = hi[0].min(((cap + h) / cfg.dt).max(z));
                lo[0] = lo[0].max(((h - cap) / cfg.dt).min(z));
            }
            // Beyond the carrier's bound its attitude acceleration gives way, not the
            // plug's (distribution.rs "Relief of the carrier"): `JBt^T MX e0`.
            let relief = task.carrier_relief();
            let Some(d) = distribute(&reduced.actuation, &tau_c, pref, &lo, &hi, Some(&relief))
            else {
                return Err(Faults::DISTRIBUTION_SINGULAR);
            };
            // `t - t` is 0 for a finite torque, NaN otherwise: one test, no branch per entry.
            #[allow(clippy::eq_op)]
            let finite = d.torques.iter().fold(z, |acc, t| acc + (*t - *t)) == z;
            if !finite {
                return Err(Faults::OUTPUT_NON_FINITE);
            }
            torques = d.torques.into();
            // The share of the demand met: a relieved carrier's too (docs/CONTROLLER.md).
            saturation = d.scale * d.carrier_share;
            // Booked for the coming period (the next step corrects a longer one).
            self.st.wheel -= torques[0] * cfg.dt;
            if a.mismatch_ratio.is_finite() {
                // The acceleration this command should give (mismatch.rs), when it was met.
                // A relieved command gives the carrier's attitude `relief` less.
                let expect = if d.scale < T::one() {
                    None
                } else {
                    match cfg.law {
                        LawKind::Ppc => Some(expected_ppc),
                        LawKind::Pd => task
                            .mass
                            .cholesky()
                            .map(|m| m.solve(&(Vector4::from(tau_pd) - task.bias)).into()),
                    }
                    .map(|mut e: [T; 4]| {
                        e[0] += d.relief;
                        e
                    })
                };
                let gain =
                    (c::<T>(core::f64::consts::TAU) * a.mismatch_bandwidth * dt).min(T::one());
                let noise = rate_noise.map_or([z; 4], |v| {
                    noise_variance(&task.mass, &task.jacobian, v, gain / dt)
                });
                let beyond = self.st.residual.update(
                    &p.x_d,
                    expect,
                    &task.mass,
                    gain,
                    dt,
                    a.mismatch_ratio,
                    a.mismatch_floor,
                    &noise,
                );
                if beyond {
                    faults |= Faults::ACTUATOR_MISMATCH;
                    // Slower from where the robot is: after the transition, or during
                    // one not yet slowed (the shaped start planned on the authority the
                    // controller was told of). Once per transition.
                    if !(self.st.shape.active(t) && self.st.shape.slowed) {
                        let xc_plan = add(&p.plan.x, &p.admittance.eps);
                        let xc_plan_d = add(&p.plan.xd, &p.admittance.eps_d);
                        self.st.shape = Shape {
                            e0: sub(&p.x, &xc_plan),
                            e0_d: sub(&p.x_d, &xc_plan_d),
                            start: t,
                            duration: (self.st.shape.duration * c::<T>(2.0))
                                .max(a.start_time)
                                .max(c::<T>(0.5)),
                            slowed: true,
                        };
                        self.st.enabled_at = t;
                        self.st.mu0 = initial_mu0(&cfg.funnel, &[z; 4]).0;
                        self.st.residual = Residual::new();
                    }
                }
            }
            if tr.iter().any(|t| t.clamped) {
                faults |= Faults::FUNNEL_EDGE;
            }
            // Anti-windup: while the demand is scaled down (or relieved) the sliding variable
            // grows from what the actuators cannot give, not from model error; the network
            // would learn the saturation (and feed it back as more demand).
            if use_rbf && saturation >= T::one() {
                let learning = if iv.off_period() {
                    Learning::new(&cfg.rbf, dt)
                } else {
                    self.derived.learning
                };
                let w = &mut self.st.weights;
                self.st.w_norm = rbf::update_with(&learning, w, &self.ws.phi, &sv);
            }
            self.st.admittance = p.admittance;
        } else {
            self.st.admittance = Admittance::rest();
        }
        if self.st.mode == Mode::Safe {
            torques = [z; 7];
        }
        self.ws.commanded = Commanded {
            torques,
            tau_x,
            saturation,
            margin,
            mu: perf.mu,
            s: sv,
            rho,
            faults,
        };
        Ok(())
    }

    /// The taken step committed (contact estimate, planner), the navigation fed back (on
    /// the flight input), the telemetry recorded, and the step finished.
    #[inline(never)]
    fn record(&mut self, s: &Sensors<T>, flight: bool) -> Output<T> {
        let cfg = &self.cfg;
        let (reduced, task) = (&self.ws.reduced, &self.ws.task);
        let (p, cmd) = (&self.ws.prepared, &self.ws.commanded);
        let mut faults = cmd.faults;
        let estimator = &p.estimator;
        let excited =
            estimator.contact_steps > 0 && !estimator.flags.contains(EstimatorFlags::NO_EXCITATION);
        if cfg.mission.mode == MissionMode::Pressing
            && p.reference.stage == Stage::Dock
            && excited
            && p.unreachable
        {
            faults |= Faults::FORCE_UNREACHABLE;
        }
        self.st.estimator = p.estimator;
        self.st.plan_stiffness = p.plan_k;
        if flight {
            self.nav.feedback(
                &cfg.model,
                &reduced.mc,
                &reduced.bc,
                &reduced.actuation,
                &reduced.schur,
                &reduced.kinematics,
                &task.x,
                &task.jacobian.row(2).transpose(),
                p.fe_used,
                &cmd.torques,
            );
        } else if self.tracking(flight) {
            let jy = task.jacobian.row(2).transpose();
            let (mc, bc, b) = (&reduced.mc, &reduced.bc, &reduced.actuation);
            let _ = self
                .st
                .propagation
                .feed(mc, bc, b, &jy, p.fe_used, &cmd.torques);
        }

        // Field by field: the record built whole on the stack and moved is a 144-byte
        // `memcpy` on the Cortex-M4F (about 180 instructions a step).
        let t = &mut self.st.telemetry;
        t.x = p.x;
        t.x_d = p.x_d;
        t.x_plan = p.plan.x;
        t.xc = p.xc;
        t.e = p.e;
        t.e_d = p.e_d;
        t.mu = cmd.mu;
        t.s = cmd.s;
        t.w_norm = self.st.w_norm;
        t.rho = cmd.rho;
        t.fe = s.fe;
        t.fd = p.reference.force;
        t.tau_x = cmd.tau_x;
        t.contact = ContactTelemetry {
            depth: p.depth,
            theta: estimator.theta,
            bias: estimator.bias,
            std: estimator.std,
            plan_stiffness: p.plan_k.k,
            force_target: p.force_target,
            flags: estimator.flags.0,
        };
        let (torques, margin, saturation) = (cmd.torques, cmd.margin, cmd.saturation);
        self.finish(torques, faults, margin, saturation)
    }

    /// The full state's rates `qc'` are tracked with the model (`filter.rate_noise`).
    fn tracking(&self, flight: bool) -> bool {
        !flight && self.cfg.filter.rate_noise > T::zero()
    }

    /// The measurements after the configured filters (docs/CONTROLLER.md "Measurement
    /// noise") over the step's interval `dt`; the frame as measured when all are off. A
    /// tracked `qc'` replaces the low-pass's on those four rates and feeds the
    /// complementary filter (else the rates as measured do).
    fn filtered(&mut self, s: &Sensors<T>, dt: T, flight: bool) -> ([T; 9], [T; 9]) {
        let tracking = self.tracking(flight);
        let f = &self.cfg.filter;
        let mut qd = match coefficient(f.rate_bandwidth, dt) {
            Some(a) => self.st.rate_filter.update(a, &s.qd),
            None => s.qd,
        };
        let mut angles_tracked = false;
        if tracking {
            let nav = &self.cfg.nav;
            let accel = core::array::from_fn(|i| self.st.propagation.take(i, nav));
            let reading = Reading {
                x: &[s.q[2], s.q[3], s.q[4], s.q[5]],
                u: &[s.qd[2], s.qd[3], s.qd[4], s.qd[5]],
                angle_sigma: f.angle_noise,
                rate_sigma: f.rate_noise,
            };
            angles_tracked = reading.reads_angle();
            let tracked = self
                .st
                .rate_tracker
                .update(&reading, &accel, f.accel_walk, dt);
            for (i, r) in tracked.iter().enumerate() {
                qd[2 + i] = *r;
            }
        }
        let rates = if tracking { &qd } else { &s.qd };
        let mut q = match coefficient(f.angle_bandwidth, dt) {
            Some(l) => self.st.coordinate_filter.update(l, dt, &s.q, rates),
            None => s.q,
        };
        // The coordinates read by the tracker are its own (the complementary filter's on
        // the other five).
        if angles_tracked {
            for (i, x) in self.st.rate_tracker.angle.iter().enumerate() {
                q[2 + i] = *x;
            }
        }
        (q, qd)
    }

    /// The start transition at enable (guidance.rs); `None`: the start is refused (the
    /// wheel cannot absorb the chain's momentum, or the transition the limits allow does
    /// not end before stage 3).
    // Out of line: its temporaries take stack only on the steps that call it (the
    // step's frame would otherwise hold them on every step; docs/PERFORMANCE.md).
    #[inline(never)]
    fn start_shape(
        &self,
        qd: &RobotVector<T>,
        x: &[T; 4],
        x_d: &[T; 4],
        plan: &Reference<T>,
        t: T,
    ) -> Option<Shape<T>> {
        let (reduced, task) = (&self.ws.reduced, &self.ws.task);
        let a = &self.cfg.actuators;
        let bounded_wheel = a.wheel_momentum.is_finite() && !a.dumping;
        if !a.shaped_start && !bounded_wheel {
            return Some(Shape::none());
        }
        let momentum = momentum_about_com(reduced, qd);
        if bounded_wheel && !(momentum.abs() <= a.wheel_momentum) {
            return None;
        }
        if !a.shaped_start {
            return Some(Shape::none());
        }
        let e0 = sub(x, &plan.x);
        let e0_d = sub(x_d, &plan.xd);
        let duration = transition_time(
            reduced,
            task,
            &e0,
            &e0_d,
            if a.dumping { T::zero() } else { momentum },
            &self.cfg.torque_limit,
            a.start_authority,
            a.start_time,
        )?;
        // It must end before stage 3 (contact): the stages' windows are the paper's.
        (t + duration <= c::<T>(STAGE_3_START)).then_some(Shape {
            e0,
            e0_d,
            start: t,
            duration,
            slowed: false,
        })
    }
}

/// The fault a model error raises.
fn model_fault(e: ModelError) -> Faults {
    match e {
        ModelError::NonFinite => Faults::INPUT_NON_FINITE,
        _ => Faults::MODEL_SINGULAR,
    }
}

fn add<T: Real>(a: &[T; 4], b: &[T; 4]) -> [T; 4] {
    core::array::from_fn(|i| a[i] + b[i])
}
fn sub<T: Real>(a: &[T; 4], b: &[T; 4]) -> [T; 4] {
    core::array::from_fn(|i| a[i] - b[i])
}
