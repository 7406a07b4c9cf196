//! The controller behind one `step()`: sensors in, seven torques and a status out, in a
//! bounded number of operations and without allocation; the step's telemetry stays in
//! the controller, read by reference ([`Controller::telemetry`]) when it is sent.
//!
//! Per step: validate the sensor frame; evaluate the nominal model (reduced and task
//! space); advance the impedance outer loop (stages 2-3); transform the error through the
//! prescribed-performance funnel; apply the inner-loop law (PPC with RBF compensation, or
//! PD); distribute the task command over the actuators; update the network.
//!
//! **Safe output.** A refused step (non-finite or implausible sensors, time not advancing
//! or, while driving, jumping by more than `input_limits.time_jump` periods, model or
//! distribution singular, non-finite result) outputs zero torques: the closed chain
//! then drifts freely, conserving momentum, and nothing is commanded from data that cannot
//! be trusted. Internal state is not advanced with such data. After `fault_limit` refused
//! steps in a row the controller latches `Mode::Safe` (zero torques) until `Reset`.
//!
//! **Leaving Standby.** Auto-enable (`Config::auto_enable`) acts only once, from the
//! initial Standby: the one after construction, which a configuration load does not end
//! and which the first activation, `Enable`, `Disable`, `Safe` (commanded or latched) or
//! `Reset` does. After that, and so after every Safe, Reset or configuration load that
//! follows, only an explicit `Enable` (counted: [`Controller::activations`]) starts the
//! motors.

use nalgebra::Vector4;

use crate::config::{Config, ConfigError, LawKind, MissionMode};
use crate::contact::{ContactSample, Estimator, EstimatorFlags, PlanStiffness};
use crate::distribution::distribute;
use crate::faults::{FaultCounters, Faults};
use crate::filter::{coefficient, CoordinateFilter, RateFilter};
use crate::funnel::{initial_mu0, performance, transform, Transformed};
use crate::guidance::{momentum_about_com, transition_time, Shape};
use crate::impedance::{Admittance, Discrete};
use crate::law::{pd_force, ppc_error_acceleration};
use crate::mismatch::Residual;
use crate::mission::{reference, replan, Reference, Stage, STAGE_3_START};
use crate::model::{reduced_model, task_model, ModelError, RobotVector};
use crate::nav::{Measurements, NavConfig, NavConfigError, NavTelemetry, Navigator};
use crate::rbf::{self, Basis, Learning, Weights, INPUTS, NEURONS};
use crate::real::{c, Real};
use crate::squeeze;

/// One sensor frame.
#[derive(Clone, Copy, Debug, PartialEq)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
pub struct Sensors<T> {
    /// Time since capture (s).
    pub t: T,
    /// `q = [x0, y0, th0, th1..th6]` (m, rad).
    pub q: [T; 9],
    /// `q'` (m/s, rad/s).
    pub qd: [T; 9],
    /// Measured contact force of the jack on the plug along the insertion axis (N).
    pub fe: T,
}

/// Operating mode; its discriminant is the code in traces, checksums and the C ABI.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
#[repr(u8)]
pub enum Mode {
    /// Motors off, waiting for the start time (auto) or an Enable command.
    Standby = 0,
    /// Controlling.
    Active = 1,
    /// Latched safe state: zero torques until Reset.
    Safe = 2,
}

/// Mode commands (from the ground segment or the host).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
pub enum Command {
    /// Enable at the next step at or after `motor_start` (from Standby; ignored in Safe).
    Enable,
    /// Motors off (Standby) until the next Enable; the funnel clock restarts then.
    Disable,
    /// Back to Standby with weights and filters zeroed and latched faults cleared; the
    /// motors stay off until an `Enable` (auto-enable is not re-armed).
    Reset,
    /// Latch the safe state.
    Safe,
}

/// Status of one step.
#[derive(Clone, Copy, Debug, PartialEq)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
pub struct Status<T> {
    /// Mission stage.
    pub stage: Stage,
    /// Mode after this step.
    pub mode: Mode,
    /// Smallest fraction of funnel half-width left over the four components (1 at the
    /// centre, 0 at the edge, negative outside).
    pub funnel_margin: T,
    /// Saturation factor applied to the torques (1: not saturated).
    pub saturation: T,
    /// Faults raised in this step.
    pub faults: Faults,
    /// Every fault raised since the last Reset.
    pub latched: Faults,
}

impl<T: Real> Status<T> {
    /// The motors are being driven.
    pub fn enabled(&self) -> bool {
        self.mode == Mode::Active
    }
    /// Some actuator hit its limit.
    pub fn saturated(&self) -> bool {
        self.saturation < T::one()
    }
}

/// Telemetry of one step: what the step computed on the way to its torques, for the
/// ground and for analysis. Kept in the controller and read by reference
/// ([`Controller::telemetry`]): a flight loop that downlinks it every Nth step does not
/// pay for moving it on the others.
#[derive(Clone, Copy, Debug, PartialEq)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
pub struct Telemetry<T> {
    /// Task vector `X` (measured).
    pub x: [T; 4],
    /// `X'`.
    pub x_d: [T; 4],
    /// Planned `Xd`.
    pub x_plan: [T; 4],
    /// Compliant reference `Xc`.
    pub xc: [T; 4],
    /// Tracking error `e = X - Xc`.
    pub e: [T; 4],
    /// `e'`.
    pub e_d: [T; 4],
    /// `mu(t)`.
    pub mu: T,
    /// Sliding surface `S`.
    pub s: [T; 4],
    /// `|W|`.
    pub w_norm: T,
    /// RBF output `rho = W^T phi`.
    pub rho: [T; 4],
    /// Measured contact force `Fe` (N).
    pub fe: T,
    /// Desired force `Fd` (N).
    pub fd: T,
    /// Task-space command `tauX`.
    pub tau_x: [T; 4],
    /// The contact estimator.
    pub contact: ContactTelemetry<T>,
}

/// Telemetry of the contact estimator and the re-planning.
#[derive(Clone, Copy, Debug, PartialEq)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
pub struct ContactTelemetry<T> {
    /// Measured penetration `d = ye - X3` (m).
    pub depth: T,
    /// Raw RLS estimate `[Ke, Be]` (N/m, N s/m).
    pub theta: [T; 2],
    /// Estimated sensor bias `b` (N).
    pub bias: T,
    /// Standard deviations of `[Ke, Be]` and their covariance (`noise_std^2 P`).
    pub std: [T; 3],
    /// The planner's stiffness `Kp` (filtered, projected estimate; N/m).
    pub plan_stiffness: T,
    /// The force the mission asks for now (N); `fd` is what the loops use.
    pub force_target: T,
    /// `EstimatorFlags` bits.
    pub flags: u8,
}

impl<T: Real> ContactTelemetry<T> {
    /// Not known (e.g. across a link whose telemetry does not carry it): NaN.
    pub fn unknown() -> Self {
        let n = crate::real::c::<T>(f64::NAN);
        Self {
            depth: n,
            theta: [n; 2],
            bias: n,
            std: [n; 3],
            plan_stiffness: n,
            force_target: n,
            flags: 0,
        }
    }
}

impl<T: Real> Telemetry<T> {
    fn zero() -> Self {
        let z = [T::zero(); 4];
        Self {
            x: z,
            x_d: z,
            x_plan: z,
            xc: z,
            e: z,
            e_d: z,
            mu: T::zero(),
            s: z,
            w_norm: T::zero(),
            rho: z,
            fe: T::zero(),
            fd: T::zero(),
            tau_x: z,
            contact: ContactTelemetry::unknown(),
        }
    }
}

/// Output of one step: what the actuators and the fault management need at once. The
/// step's telemetry is [`Controller::telemetry`].
#[derive(Clone, Copy, Debug, PartialEq)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
pub struct Output<T> {
    /// `[tau0, tau1..tau6]` (N m).
    pub torques: [T; 7],
    /// Status.
    pub status: Status<T>,
}

/// Why a reconfiguration was refused.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
pub enum ReconfigureError {
    /// The new configuration is invalid.
    Invalid(ConfigError),
    /// Not while Active.
    Busy,
}

impl core::fmt::Display for ReconfigureError {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        match self {
            Self::Invalid(e) => write!(f, "reconfiguration refused: {e}"),
            Self::Busy => f.write_str("reconfiguration refused: not while Active"),
        }
    }
}

impl core::error::Error for ReconfigureError {
    fn source(&self) -> Option<&(dyn core::error::Error + 'static)> {
        match self {
            Self::Invalid(e) => Some(e),
            Self::Busy => None,
        }
    }
}

/// Per-step workspace and memory of the controller (the "Data" to `Config`'s "Model").
#[derive(Clone, Copy, Debug)]
struct State<T: Real> {
    mode: Mode,
    /// Still in the initial Standby, where auto-enable may act (module doc).
    initial: bool,
    enable_requested: bool,
    enabled_at: T,
    mu0: T,
    admittance: Admittance<T>,
    estimator: Estimator<T>,
    plan_stiffness: PlanStiffness<T>,
    weights: Weights<T>,
    /// `|W|`, kept with the weights (they change only in the update).
    w_norm: T,
    last_t: Option<T>,
    refused_in_row: u32,
    counters: FaultCounters,
    latched: Faults,
    /// Standby -> Active transitions since construction (kept over Reset).
    activations: u32,
    /// Of the last step taken (a record, not memory of the loops: kept over Reset).
    telemetry: Telemetry<T>,
    stage: Stage,
    rate_filter: RateFilter<T>,
    coordinate_filter: CoordinateFilter<T>,
    /// Time of the last accepted frame, for the filters' propagation.
    filtered_t: Option<T>,
    /// The start transition in force (shaped guidance).
    shape: Shape<T>,
    /// Momentum the carrier's wheel has taken from the commanded `tau0` (N m s; kept over
    /// Reset: it is the wheel's, not the loops').
    wheel: T,
    /// The dynamics' residual (mismatch detection).
    residual: Residual<T>,
}

impl<T: Real> State<T> {
    fn set_mode(&mut self, mode: Mode) {
        #[cfg(feature = "defmt")]
        if mode != self.mode {
            defmt::info!("controller mode {} -> {}", self.mode, mode);
        }
        if mode != Mode::Standby {
            self.initial = false;
        }
        self.mode = mode;
    }

    fn new(cfg: &Config<T>) -> Self {
        Self {
            mode: Mode::Standby,
            initial: true,
            enable_requested: false,
            enabled_at: T::zero(),
            mu0: cfg.funnel.mu0,
            admittance: Admittance::rest(),
            estimator: Estimator::new(&cfg.contact, cfg.mission.stiffness),
            plan_stiffness: PlanStiffness::at(cfg.mission.stiffness),
            weights: [[T::zero(); NEURONS]; 4],
            w_norm: T::zero(),
            last_t: None,
            refused_in_row: 0,
            counters: FaultCounters::default(),
            latched: Faults::NONE,
            activations: 0,
            telemetry: Telemetry::zero(),
            stage: Stage::Stabilize,
            rate_filter: RateFilter::new(),
            coordinate_filter: CoordinateFilter::new(),
            filtered_t: None,
            shape: Shape::none(),
            wheel: T::zero(),
            residual: Residual::new(),
        }
    }
}

/// Constants of the step derived from the configuration (the Model side, with `Config`):
/// evaluated when a configuration is loaded, not every step.
#[derive(Clone, Copy, Debug)]
struct Derived<T: Real> {
    impedance: Discrete<T>,
    basis: Basis<T>,
    learning: Learning<T>,
}

impl<T: Real> Derived<T> {
    fn new(cfg: &Config<T>) -> Self {
        Self {
            impedance: Discrete::new(&cfg.impedance, cfg.dt),
            basis: Basis::new(&cfg.rbf),
            learning: Learning::new(&cfg.rbf, cfg.dt),
        }
    }
}

/// The flight controller.
#[derive(Clone, Debug)]
pub struct Controller<T: Real> {
    cfg: Config<T>,
    derived: Derived<T>,
    st: State<T>,
    /// The navigation of the flight input ([`Controller::step_flight`]); kept over Reset
    /// and reconfiguration (what it knows of the sensors is not the laws' memory).
    nav: Navigator<T>,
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

impl<T: Real> Controller<T> {
    /// A controller in Standby with a validated configuration.
    pub fn new(cfg: Config<T>) -> Result<Self, ConfigError> {
        let cfg = cfg.validated()?;
        let nav = Navigator::nominal(cfg.dt);
        Ok(Self {
            st: State::new(&cfg),
            derived: Derived::new(&cfg),
            cfg,
            nav,
        })
    }

    /// Replaces the navigation's tuning (not while Active); its memory restarts.
    pub fn set_navigation(&mut self, nav: NavConfig<T>) -> Result<(), NavConfigError> {
        if self.st.mode == Mode::Active {
            return Err(NavConfigError::Busy);
        }
        self.nav = Navigator::new(nav, self.cfg.dt)?;
        Ok(())
    }

    /// The navigation (its tuning and flag counters).
    pub fn navigator(&self) -> &Navigator<T> {
        &self.nav
    }

    /// The navigation's telemetry of the last flight step.
    pub fn navigation(&self) -> NavTelemetry<T> {
        self.nav.telemetry()
    }

    /// The configuration in force.
    pub fn config(&self) -> &Config<T> {
        &self.cfg
    }

    /// Replaces the configuration (not while Active). Memory (weights, filters) is reset;
    /// the mode is kept, and auto-enable is not re-armed (module doc).
    pub fn reconfigure(&mut self, cfg: Config<T>) -> Result<(), ReconfigureError> {
        if self.st.mode == Mode::Active {
            return Err(ReconfigureError::Busy);
        }
        let cfg = cfg.validated().map_err(ReconfigureError::Invalid)?;
        let old = core::mem::replace(&mut self.st, State::new(&cfg));
        self.derived = Derived::new(&cfg);
        self.cfg = cfg;
        self.st.counters = old.counters;
        self.st.latched = old.latched;
        self.st.last_t = old.last_t;
        self.st.mode = old.mode;
        self.st.initial = old.initial;
        self.st.activations = old.activations;
        self.st.telemetry = old.telemetry;
        self.st.wheel = old.wheel;
        Ok(())
    }

    /// Current mode.
    pub fn mode(&self) -> Mode {
        self.st.mode
    }

    /// How many steps raised each fault since construction.
    pub fn counters(&self) -> &FaultCounters {
        &self.st.counters
    }

    /// How many times the motors were started (Standby -> Active, by auto-enable or by an
    /// `Enable`) since construction; Reset and reconfiguration keep the count.
    pub fn activations(&self) -> u32 {
        self.st.activations
    }

    /// The RBF weights.
    pub fn weights(&self) -> &Weights<T> {
        &self.st.weights
    }

    /// Telemetry of the last step taken: a refused step leaves it as it was (its state is
    /// not advanced), Reset and reconfiguration keep it; zeros (contact: NaN, unknown)
    /// before the first.
    pub fn telemetry(&self) -> &Telemetry<T> {
        &self.st.telemetry
    }

    /// Momentum the carrier's wheel has taken, from the commanded carrier torque (N m s).
    pub fn wheel_momentum(&self) -> T {
        self.st.wheel
    }

    /// The start transition in force: `(start, duration)` (s); duration 0: none.
    pub fn transition(&self) -> (T, T) {
        (self.st.shape.start, self.st.shape.duration)
    }

    /// The contact estimator (its state, covariance and flag counters).
    pub fn estimator(&self) -> &Estimator<T> {
        &self.st.estimator
    }

    fn set_mode(&mut self, mode: Mode) {
        self.st.set_mode(mode);
    }

    /// Applies a mode command.
    pub fn command(&mut self, cmd: Command) {
        match cmd {
            Command::Enable => {
                if self.st.mode == Mode::Standby {
                    self.st.enable_requested = true;
                }
            }
            Command::Disable => {
                if self.st.mode == Mode::Active {
                    self.set_mode(Mode::Standby);
                }
                self.st.enable_requested = false;
                self.st.initial = false;
                self.st.admittance = Admittance::rest();
            }
            Command::Reset => {
                self.set_mode(Mode::Standby);
                let old = core::mem::replace(&mut self.st, State::new(&self.cfg));
                self.st.counters = old.counters;
                self.st.activations = old.activations;
                self.st.last_t = old.last_t;
                self.st.telemetry = old.telemetry;
                self.st.wheel = old.wheel;
                // Not the initial Standby: Reset never restarts the motors by itself.
                self.st.initial = false;
            }
            Command::Safe => {
                self.set_mode(Mode::Safe);
                self.st.latched |= Faults::SAFE_MODE;
            }
        }
    }

    /// Plausibility of a sensor frame.
    fn check(&self, s: &Sensors<T>) -> Faults {
        // The range test is false for NaN and infinities too (the limits are finite), so a
        // valid frame needs one comparison per entry; only a refused one is looked at again
        // to tell non-finite from out of range. Folds with `&`: no branch per entry.
        let l = &self.cfg.input_limits;
        let within = |v: &[T], lim: T| v.iter().fold(true, |ok, x| ok & (x.abs() <= lim));
        let ok = within(&s.q[..2], l.position)
            & within(&s.q[2..], l.angle)
            & within(&s.qd[..2], l.speed)
            & within(&s.qd[2..], l.rate)
            & (s.fe.abs() <= l.force);
        if !(ok & s.t.is_finite()) {
            let finite = |a: &[T; 9]| a.iter().fold(true, |ok, v| ok & v.is_finite());
            if !(finite(&s.q) & finite(&s.qd) & s.t.is_finite() & s.fe.is_finite()) {
                return Faults::INPUT_NON_FINITE;
            }
        }
        let mut f = Faults::NONE;
        if !ok {
            f |= Faults::INPUT_OUT_OF_RANGE;
        }
        if let Some(last) = self.st.last_t {
            if !(s.t > last) {
                f |= Faults::TIME_NOT_MONOTONIC;
            } else if self.st.mode == Mode::Active && !(s.t - last <= l.time_jump * self.cfg.dt) {
                // Driving, the reference is a function of time: a clock that jumps would
                // make it jump. In Standby or Safe nothing is commanded and the clock may
                // resynchronize (a pause between frames).
                f |= Faults::TIME_JUMP;
            }
        }
        f
    }

    /// Finishes a step: counts, latches, and returns.
    fn finish(&mut self, torques: [T; 7], faults: Faults, margin: T, saturation: T) -> Output<T> {
        let refused = faults.contains(Faults::REFUSING);
        let mut faults = faults;
        if refused {
            self.st.refused_in_row = self.st.refused_in_row.saturating_add(1);
            if self.st.refused_in_row >= self.cfg.fault_limit && self.st.mode != Mode::Safe {
                self.set_mode(Mode::Safe);
                faults |= Faults::SAFE_MODE;
            }
        } else {
            self.st.refused_in_row = 0;
        }
        self.st.counters.record(faults);
        self.st.latched |= faults;
        Output {
            torques,
            status: Status {
                stage: self.st.stage,
                mode: self.st.mode,
                funnel_margin: margin,
                saturation,
                faults,
                latched: self.st.latched,
            },
        }
    }

    /// A refused step: zero torques, state not advanced.
    fn refuse(&mut self, faults: Faults) -> Output<T> {
        self.finish([T::zero(); 7], faults, T::zero(), T::one())
    }

    /// The measurements after the configured filters (docs/CONTROLLER.md "Measurement
    /// noise"); the frame as measured when both are off.
    fn filtered(&mut self, s: &Sensors<T>) -> ([T; 9], [T; 9]) {
        let f = &self.cfg.filter;
        let dt = self.st.filtered_t.map_or(self.cfg.dt, |t| s.t - t);
        self.st.filtered_t = Some(s.t);
        let q = match coefficient(f.angle_bandwidth, self.cfg.dt) {
            Some(l) => self.st.coordinate_filter.update(l, dt, &s.q, &s.qd),
            None => s.q,
        };
        let qd = match coefficient(f.rate_bandwidth, self.cfg.dt) {
            Some(a) => self.st.rate_filter.update(a, &s.qd),
            None => s.qd,
        };
        (q, qd)
    }

    /// The start transition at enable (guidance.rs); `None`: the start is refused (the
    /// wheel cannot absorb the chain's momentum, or the transition the limits allow does
    /// not end before stage 3).
    #[allow(clippy::too_many_arguments)]
    // Out of line: its temporaries take stack only on the steps that call it (the
    // step's frame would otherwise hold them on every step; docs/PERFORMANCE.md).
    #[inline(never)]
    fn start_shape(
        &self,
        reduced: &crate::model::ReducedModel<T>,
        task: &crate::model::TaskModel<T>,
        qd: &RobotVector<T>,
        x: &[T; 4],
        x_d: &[T; 4],
        plan: &Reference<T>,
        t: T,
    ) -> Option<Shape<T>> {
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
        })
    }

    /// One control step on the full state (the paper's input: every coordinate and rate).
    pub fn step(&mut self, s: &Sensors<T>) -> Output<T> {
        self.step_inner(s, false)
    }

    /// One control step on the flight sensor suite: the navigation estimates the state
    /// (docs/CONTROLLER.md, "Navigation"), the laws act on the estimate, and the
    /// navigation takes back the step's model and torques for its next propagation.
    pub fn step_flight(&mut self, m: &Measurements<T>) -> Output<T> {
        if !m.t.is_finite() {
            return self.refuse(Faults::INPUT_NON_FINITE);
        }
        if let Some(last) = self.st.last_t {
            if !(m.t > last) {
                return self.refuse(Faults::TIME_NOT_MONOTONIC);
            }
        }
        let (q, qd) = self.nav.estimate(m);
        let s = Sensors {
            t: m.t,
            q,
            qd,
            fe: m.fe,
        };
        let out = self.step_inner(&s, true);
        if out.status.faults.contains(Faults::REFUSING) {
            self.nav.no_feedback();
        }
        out
    }

    fn step_inner(&mut self, s: &Sensors<T>, flight: bool) -> Output<T> {
        let input = self.check(s);
        if !input.is_empty() {
            return self.refuse(input);
        }
        self.st.last_t = Some(s.t);
        let (q, qd) = self.filtered(s);
        // Borrowed, not copied: the configuration is read-only during a step.
        let cfg = &self.cfg;
        let reference = reference(&cfg.mission, s.t);
        self.st.stage = reference.stage;
        let (q, qd) = (RobotVector::from(q), RobotVector::from(qd));
        // The model results stay where they were built; the step reads them by reference.
        let reduced = reduced_model(&cfg.model, &q, &qd);
        let reduced = match &reduced {
            Ok(r) => r,
            Err(e) => return self.refuse(model_fault(*e)),
        };
        let task = task_model(&cfg.model, &q, &qd, reduced);
        let task = match &task {
            Ok(t) => t,
            Err(e) => return self.refuse(model_fault(*e)),
        };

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
            cfg.dt,
        );
        let estimate = estimator.estimate(&cfg.contact);
        let mut plan_k = self.st.plan_stiffness;
        plan_k.update(&cfg.contact, estimate.stiffness, cfg.dt);
        let replanned = replan(
            &cfg.mission,
            &reference,
            [plan_k.k, plan_k.k_d, plan_k.k_dd],
            estimate.damping,
        );
        let reference = replanned.reference;
        // The paper's mode uses the reading as it is; the others remove the bias.
        let fe_used = match cfg.mission.mode {
            MissionMode::Planned => s.fe,
            MissionMode::Docking | MissionMode::Pressing => s.fe - estimate.bias,
        };

        let x: [T; 4] = task.x.into();
        let x_d: [T; 4] = task.xd.into();
        let was_active = self.st.mode == Mode::Active;
        let mut faults = Faults::NONE;
        let mut enabled_now = false;
        if self.st.mode == Mode::Standby
            && ((self.st.initial && cfg.auto_enable) || self.st.enable_requested)
            && s.t >= cfg.motor_start
        {
            self.st.enable_requested = false;
            match self.start_shape(reduced, task, &qd, &x, &x_d, &reference, s.t) {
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
        let plan = reference;
        let mut reference = reference;
        if self.st.shape.active(s.t) {
            let [d, d_d, d_dd] = self.st.shape.offset(s.t);
            reference.x = add(&reference.x, &d);
            reference.xd = add(&reference.xd, &d_d);
            reference.xdd = add(&reference.xdd, &d_dd);
        }

        // Impedance outer loop, off in stage 1 and while not driving.
        let fe = [z, z, fe_used, z];
        let fd = [z, z, reference.force, z];
        let mut next_admittance = self.st.admittance;
        if was_active && reference.stage != Stage::Stabilize {
            next_admittance.update_with(
                &cfg.impedance,
                &self.derived.impedance,
                &sub(&fe, &fd),
                cfg.dt,
            );
        } else {
            next_admittance = Admittance::rest();
        }
        let xc = add(&reference.x, &next_admittance.eps);
        let xc_d = add(&reference.xd, &next_admittance.eps_d);
        let xc_dd = add(&reference.xdd, &next_admittance.eps_dd);
        let e = sub(&x, &xc);
        let e_d = sub(&x_d, &xc_d);

        if enabled_now {
            let (mu0, widened) = initial_mu0(&cfg.funnel, &e);
            if widened {
                faults |= Faults::FUNNEL_WIDENED;
            }
            self.st.mu0 = mu0;
        }
        let active = self.st.mode == Mode::Active;
        let elapsed = if active { s.t - self.st.enabled_at } else { z };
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
                e[i],
                e_d[i],
            )
        });
        let margin = tr.iter().fold(T::one(), |m, t| m.min(t.margin));
        let sv: [T; 4] = core::array::from_fn(|i| tr[i].s);

        // The network only where it is used (PPC with the RBF on): its input, activations,
        // output and update are not evaluated otherwise (PD, or disabled).
        let use_rbf = cfg.rbf.enabled && cfg.law == LawKind::Ppc;
        let phi = use_rbf.then(|| {
            let mut y = [z; INPUTS];
            y[..4].copy_from_slice(&e);
            y[4..8].copy_from_slice(&e_d);
            y[8..12].copy_from_slice(&reference.x);
            y[12..16].copy_from_slice(&reference.xd);
            y[16..].copy_from_slice(&reference.xdd);
            rbf::activations_of(&self.derived.basis, &y)
        });
        let rho = phi
            .as_ref()
            .map_or([z; 4], |phi| rbf::output(&self.st.weights, phi));

        let mut torques = [z; 7];
        let mut tau_x = [z; 4];
        let mut saturation = T::one();
        if active {
            let mut expected_ppc = [z; 4];
            tau_x = match cfg.law {
                LawKind::Ppc => {
                    let edd = ppc_error_acceleration(&cfg.ppc, &perf, &tr, &e, &e_d, &rho);
                    expected_ppc = add(&xc_dd, &edd);
                    let xdd = Vector4::from(expected_ppc);
                    (task.mass * xdd + task.bias).into()
                }
                LawKind::Pd => pd_force(&cfg.pd, &e, &e_d),
            };
            let tau_pd = tau_x;
            if cfg.force_feedforward {
                tau_x[2] -= fe_used;
            }
            let tau_c = task.generalized_force(&Vector4::from(tau_x));
            // The squeeze regulator's preference (off: the minimum-norm distribution; a
            // singular step of it leaves the minimum norm too).
            let squeeze = if cfg.squeeze.enabled {
                squeeze::regulate(&cfg.squeeze, &cfg.model, reduced, &tau_c, fe_used)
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
            let Some(d) = distribute(&reduced.actuation, &tau_c, pref, &lo, &hi) else {
                return self.refuse(Faults::DISTRIBUTION_SINGULAR);
            };
            // `t - t` is 0 for a finite torque, NaN otherwise: one test, no branch per entry.
            #[allow(clippy::eq_op)]
            let finite = d.torques.iter().fold(z, |acc, t| acc + (*t - *t)) == z;
            if !finite {
                return self.refuse(Faults::OUTPUT_NON_FINITE);
            }
            torques = d.torques.into();
            saturation = d.scale;
            self.st.wheel -= torques[0] * cfg.dt;
            if a.mismatch_ratio.is_finite() {
                // The acceleration this command should give (mismatch.rs), when it was met.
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
                };
                let gain =
                    (c::<T>(core::f64::consts::TAU) * a.mismatch_bandwidth * cfg.dt).min(T::one());
                let beyond = self.st.residual.update(
                    &x_d,
                    expect,
                    &task.mass,
                    gain,
                    cfg.dt,
                    a.mismatch_ratio,
                    a.mismatch_floor,
                );
                if beyond {
                    faults |= Faults::ACTUATOR_MISMATCH;
                    // Slower from where the robot is (once per transition).
                    if !self.st.shape.active(s.t) {
                        let xc_plan = add(&plan.x, &next_admittance.eps);
                        let xc_plan_d = add(&plan.xd, &next_admittance.eps_d);
                        self.st.shape = Shape {
                            e0: sub(&x, &xc_plan),
                            e0_d: sub(&x_d, &xc_plan_d),
                            start: s.t,
                            duration: (self.st.shape.duration * c::<T>(2.0))
                                .max(a.start_time)
                                .max(c::<T>(0.5)),
                        };
                        self.st.enabled_at = s.t;
                        self.st.mu0 = initial_mu0(&cfg.funnel, &[z; 4]).0;
                        self.st.residual = Residual::new();
                    }
                }
            }
            if tr.iter().any(|t| t.clamped) {
                faults |= Faults::FUNNEL_EDGE;
            }
            // Anti-windup: while the demand is scaled down the sliding variable grows from
            // what the actuators cannot give, not from model error; the network would learn
            // the saturation (and feed it back as more demand).
            if let Some(phi) = phi.as_ref().filter(|_| saturation >= T::one()) {
                let w = &mut self.st.weights;
                self.st.w_norm = rbf::update_with(&self.derived.learning, w, phi, &sv);
            }
            self.st.admittance = next_admittance;
        } else {
            self.st.admittance = Admittance::rest();
        }
        if self.st.mode == Mode::Safe {
            torques = [z; 7];
        }
        let excited =
            estimator.contact_steps > 0 && !estimator.flags.contains(EstimatorFlags::NO_EXCITATION);
        if cfg.mission.mode == MissionMode::Pressing
            && reference.stage == Stage::Dock
            && excited
            && replanned.unreachable
        {
            faults |= Faults::FORCE_UNREACHABLE;
        }
        self.st.estimator = estimator;
        self.st.plan_stiffness = plan_k;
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
                fe_used,
                &torques,
            );
        }

        self.st.telemetry = Telemetry {
            x,
            x_d,
            x_plan: plan.x,
            xc,
            e,
            e_d,
            mu: perf.mu,
            s: sv,
            w_norm: self.st.w_norm,
            rho,
            fe: s.fe,
            fd: reference.force,
            tau_x,
            contact: ContactTelemetry {
                depth,
                theta: estimator.theta,
                bias: estimator.bias,
                std: estimator.std,
                plan_stiffness: plan_k.k,
                force_target: replanned.force_target,
                flags: estimator.flags.0,
            },
        };
        self.finish(torques, faults, margin, saturation)
    }
}
