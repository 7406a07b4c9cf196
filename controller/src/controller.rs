//! The controller behind one `step()`: sensors in, seven torques and a status out, in a
//! bounded number of operations and without allocation; the step's telemetry stays in
//! the controller, read by reference ([`Controller::telemetry`]) when it is sent.
//!
//! Per step: validate the sensor frame; evaluate the nominal model (reduced and task
//! space); advance the impedance outer loop (stages 2-3); transform the error through the
//! prescribed-performance funnel; apply the inner-loop law (PPC with RBF compensation, or
//! PD); distribute the task command over the actuators; update the network.
//!
//! **Time.** A step's time is a float time (`step`: `Sensors::t`, s) or a step count
//! (`step_at`: `k dt`, checked on exact integers). Its interval since the last taken step
//! is checked against the period (cadence.rs): one period within
//! `input_limits.period_tolerance` advances every discrete state by the nominal `dt`;
//! another interval is flagged `OFF_PERIOD` and integrated as it is (capped at
//! `input_limits.time_jump` periods).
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

mod housekeeping;
mod step;
mod workspace;

pub use housekeeping::Housekeeping;

use crate::cadence::{self, Interval, Period};
use crate::config::{Config, ConfigError};
use crate::contact::{Estimator, PlanStiffness};
use crate::events::{latch_events, Event, EventId, EventQueue, Severity};
use crate::faults::{FaultCounters, Faults};
use crate::filter::{CoordinateFilter, RateFilter, RateTracker};
use crate::guidance::Shape;
use crate::impedance::{Admittance, Discrete};
use crate::mismatch::Residual;
use crate::mission::Stage;
use crate::nav::propagation::Propagation;
use crate::nav::{NavConfig, NavConfigError, NavTelemetry, Navigator};
use crate::rbf::{Basis, Learning, Weights, NEURONS};
use crate::real::{c, Real};
use workspace::Workspace;

/// One sensor frame.
#[derive(Clone, Copy, Debug, PartialEq)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
pub struct Sensors<T> {
    /// Time since capture (s); not read by the counted step (`Controller::step_at`).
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
    Enable = 0,
    /// Motors off (Standby) until the next Enable; the funnel clock restarts then.
    Disable = 1,
    /// Back to Standby with weights and filters zeroed and latched faults cleared; the
    /// motors stay off until an `Enable` (auto-enable is not re-armed).
    Reset = 2,
    /// Latch the safe state.
    Safe = 3,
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
    /// Saturation factor: the share of the demand the torques meet (1: not saturated;
    /// the last resort's scale, times a relieved carrier's bound over what it was asked).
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
    /// Time of the last step whose time was accepted (s).
    last_t: Option<T>,
    /// Its step count, when it was a counted step (`step_at`); a float step clears it, and a
    /// counted step after a float one compares times.
    last_k: Option<u64>,
    /// The carrier torque `tau0` last output (N m): what the wheel held over the interval
    /// until this step.
    tau0: T,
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
    /// The full state's rates (and coordinates) tracked with the model, and that model's
    /// acceleration.
    rate_tracker: RateTracker<T>,
    propagation: Propagation<T>,
    /// The start transition in force (shaped guidance).
    shape: Shape<T>,
    /// Momentum the carrier's wheel has taken from the commanded `tau0` (N m s; kept over
    /// Reset: it is the wheel's, not the loops').
    wheel: T,
    /// The dynamics' residual (mismatch detection).
    residual: Residual<T>,
    /// Steps called since construction, refused ones included (kept over Reset, like
    /// everything below: the record, not the loops' memory).
    steps: u64,
    /// Of those, refused.
    refused: u64,
    /// The last step's faults.
    last_faults: Faults,
    /// Events not yet drained.
    events: EventQueue<T>,
}

impl<T: Real> State<T> {
    fn set_mode(&mut self, mode: Mode) {
        if mode != self.mode {
            #[cfg(feature = "defmt")]
            defmt::info!("controller mode {} -> {}", self.mode, mode);
            let severity = if mode == Mode::Safe {
                Severity::Critical
            } else {
                Severity::Info
            };
            self.raise(
                EventId::MODE_CHANGED,
                severity,
                self.mode as u32 | (mode as u32) << 8,
            );
        }
        if mode != Mode::Standby {
            self.initial = false;
        }
        self.mode = mode;
    }

    /// What an event is stamped with: the last taken step's time (NaN before the first).
    fn event_time(&self) -> T {
        self.last_t.unwrap_or(crate::real::c(f64::NAN))
    }

    /// Queues an event stamped with the step count and the last taken step's time.
    fn raise(&mut self, id: EventId, severity: Severity, arg: u32) {
        self.events.push(Event {
            id,
            severity,
            step: self.steps,
            t: self.event_time(),
            arg,
        });
    }

    /// Latches `faults`, raising the event of each one not latched before.
    fn latch(&mut self, faults: Faults) {
        let t = self.event_time();
        latch_events(faults, self.latched, self.steps, t, &mut self.events);
        self.latched |= faults;
    }

    /// Carries the record (counters, latched faults, step counts, events, the last
    /// telemetry, the wheel) from `old`, the state a Reset or reconfiguration replaces.
    fn keep_record(&mut self, old: &Self) {
        self.counters = old.counters;
        self.activations = old.activations;
        self.last_t = old.last_t;
        self.last_k = old.last_k;
        self.tau0 = old.tau0;
        self.telemetry = old.telemetry;
        self.wheel = old.wheel;
        self.steps = old.steps;
        self.refused = old.refused;
        self.last_faults = old.last_faults;
        self.events = old.events;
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
            last_k: None,
            tau0: T::zero(),
            refused_in_row: 0,
            counters: FaultCounters::default(),
            latched: Faults::NONE,
            activations: 0,
            telemetry: Telemetry::zero(),
            stage: Stage::Stabilize,
            rate_filter: RateFilter::new(),
            coordinate_filter: CoordinateFilter::new(),
            rate_tracker: RateTracker::new(),
            propagation: Propagation::new(&cfg.nav, cfg.dt),
            shape: Shape::none(),
            wheel: T::zero(),
            residual: Residual::new(),
            steps: 0,
            refused: 0,
            last_faults: Faults::NONE,
            events: EventQueue::new(),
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
    ws: Workspace<T>,
    /// The navigation of the flight input ([`Controller::step_flight`]); kept over Reset
    /// and reconfiguration (what it knows of the sensors is not the laws' memory).
    nav: Navigator<T>,
}

impl<T: Real> Controller<T> {
    /// A controller in Standby with a validated configuration.
    pub fn new(cfg: Config<T>) -> Result<Self, ConfigError> {
        let cfg = cfg.validated()?;
        let nav = Navigator::of_valid(cfg.nav, cfg.dt);
        Ok(Self {
            st: State::new(&cfg),
            derived: Derived::new(&cfg),
            ws: Workspace::new(&cfg),
            cfg,
            nav,
        })
    }

    /// Replaces the navigation's tuning, `nav` of the configuration (not while Active);
    /// its memory restarts. [`Controller::reconfigure`] does the same for the whole
    /// configuration.
    pub fn set_navigation(&mut self, nav: NavConfig<T>) -> Result<(), NavConfigError> {
        if self.st.mode == Mode::Active {
            return Err(NavConfigError::Busy);
        }
        self.nav = Navigator::new(nav, self.cfg.dt)?;
        self.cfg.nav = nav;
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
            self.st.raise(
                EventId::CONFIG_REFUSED,
                Severity::Warning,
                crate::events::CONFIG_REFUSED_BUSY,
            );
            return Err(ReconfigureError::Busy);
        }
        let cfg = match cfg.validated() {
            Ok(cfg) => cfg,
            Err(e) => {
                self.st.raise(
                    EventId::CONFIG_REFUSED,
                    Severity::Warning,
                    crate::events::CONFIG_REFUSED_INVALID,
                );
                return Err(ReconfigureError::Invalid(e));
            }
        };
        let old = core::mem::replace(&mut self.st, State::new(&cfg));
        self.derived = Derived::new(&cfg);
        self.nav = Navigator::of_valid(cfg.nav, cfg.dt);
        self.cfg = cfg;
        self.st.keep_record(&old);
        self.st.latched = old.latched;
        self.st.mode = old.mode;
        self.st.initial = old.initial;
        self.st.raise(EventId::CONFIG_LOADED, Severity::Info, 0);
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

    /// The full state's rate tracker (`filter.rate_noise`; at rest when off).
    pub fn rate_tracker(&self) -> &RateTracker<T> {
        &self.st.rate_tracker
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

    /// The oldest event not yet drained, removed ([`crate::events`]).
    pub fn pop_event(&mut self) -> Option<Event<T>> {
        self.st.events.pop()
    }

    /// The event queue (what waits, what was raised and dropped).
    pub fn events(&self) -> &EventQueue<T> {
        &self.st.events
    }

    /// Applies a mode command.
    pub fn command(&mut self, cmd: Command) {
        let code = cmd as u32;
        if cmd == Command::Enable && self.st.mode != Mode::Standby {
            self.st
                .raise(EventId::COMMAND_IGNORED, Severity::Warning, code);
        } else {
            self.st
                .raise(EventId::COMMAND_ACCEPTED, Severity::Info, code);
        }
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
                self.st.keep_record(&old);
                // Not the initial Standby: Reset never restarts the motors by itself.
                self.st.initial = false;
            }
            Command::Safe => {
                self.set_mode(Mode::Safe);
                self.st.latch(Faults::SAFE_MODE);
            }
        }
    }

    /// The period and its limits, for the time checks (cadence.rs).
    fn period(&self) -> Period<T> {
        let l = &self.cfg.input_limits;
        Period {
            dt: self.cfg.dt,
            tolerance: l.period_tolerance,
            jump: l.time_jump,
        }
    }

    /// The time of step `k`: `k dt` (as the protocol node computes it).
    fn time_of(&self, k: u64) -> T {
        c::<T>(k as f64) * self.cfg.dt
    }

    /// The interval of a step at time `t` (step count `k` for a counted step) since the
    /// last accepted one: counts when both are counted, else times.
    fn interval(&self, t: T, k: Option<u64>) -> Interval<T> {
        let (p, driving) = (self.period(), self.st.mode == Mode::Active);
        // Driving, the reference is a function of time: a clock that jumps would make it
        // jump. In Standby or Safe nothing is commanded and the clock may resynchronize
        // (a pause between frames).
        match (k, self.st.last_k) {
            (Some(k), Some(last)) => cadence::counts(&p, Some(last), k, driving),
            _ => cadence::seconds(&p, self.st.last_t, t, driving),
        }
    }

    /// Plausibility of a sensor frame (its values; its time: [`Controller::interval`]).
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
        if ok {
            Faults::NONE
        } else {
            Faults::INPUT_OUT_OF_RANGE
        }
    }

    /// Finishes a step: counts, latches, and returns.
    fn finish(&mut self, torques: [T; 7], faults: Faults, margin: T, saturation: T) -> Output<T> {
        let refused = faults.contains(Faults::REFUSING);
        let mut faults = faults;
        if refused {
            self.st.refused = self.st.refused.saturating_add(1);
            self.st.refused_in_row = self.st.refused_in_row.saturating_add(1);
            if self.st.refused_in_row >= self.cfg.fault_limit && self.st.mode != Mode::Safe {
                self.set_mode(Mode::Safe);
                faults |= Faults::SAFE_MODE;
            }
        } else {
            self.st.refused_in_row = 0;
        }
        self.st.counters.record(faults);
        self.st.latch(faults);
        self.st.last_faults = faults;
        self.st.tau0 = torques[0];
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
}
