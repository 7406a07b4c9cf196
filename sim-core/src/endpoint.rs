//! The controller endpoint of the closed loop: what answers a sensor frame ([`Endpoint`]),
//! its [`Reply`], and the controller in this process in `f64` ([`InProcess`]) and `f32`
//! ([`InProcessF32`]). Across a link the endpoint is `link::HostLink`.

use controller::{Event, Measurements, NavConfig, NavTelemetry, Output, Sensors, Telemetry};

use crate::error::{F32ConfigError, LinkError};

/// What an endpoint answers for one step: the controller's output, and the telemetry of
/// that step (in process: `Controller::telemetry` after the step; across a link: what the
/// link carries, held between its frames, NaN where it carries nothing).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Reply {
    /// Torques and status.
    pub output: Output<f64>,
    /// The step's telemetry.
    pub telemetry: Telemetry<f64>,
}

/// The controller's events of a flight, as its endpoint delivered them: in process
/// drained from the controller after each step, across a link as the node sent them.
/// Bounded: beyond [`EventLog::CAPACITY`] events are counted, not kept.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct EventLog {
    /// The events, oldest first.
    pub events: Vec<Event<f64>>,
    /// Events not kept (the log was full).
    pub lost: u64,
}

impl EventLog {
    /// Events kept at most (a flight of hours raises a few per minute).
    pub const CAPACITY: usize = 1 << 16;

    /// Keeps `e`, or counts it when full.
    pub fn push(&mut self, e: Event<f64>) {
        if self.events.len() < Self::CAPACITY {
            self.events.push(e);
        } else {
            self.lost += 1;
        }
    }
}

/// An `f32` controller's event widened.
pub fn widen(e: Event<f32>) -> Event<f64> {
    Event {
        id: e.id,
        severity: e.severity,
        step: e.step,
        t: f64::from(e.t),
        arg: e.arg,
    }
}

/// Something that turns a sensor frame into an actuator output: the controller in this
/// process, or a controller at the other end of a link.
pub trait Endpoint {
    /// One lockstep exchange for control step `k`.
    /// An in-process controller never fails; a link fails when it is lost ([`LinkError`]).
    fn exchange(&mut self, k: u64, sensors: &Sensors<f64>) -> Result<Reply, LinkError>;

    /// One lockstep exchange of the flight sensor suite's frame (the controller's
    /// navigation estimates the state). Endpoints that do not carry it refuse.
    fn exchange_flight(&mut self, k: u64, m: &Measurements<f64>) -> Result<Reply, LinkError> {
        let _ = (k, m);
        Err(LinkError::NoFlightFrame)
    }

    /// The navigation's telemetry of the last flight exchange (`None`: not known).
    fn navigation(&self) -> Option<NavTelemetry<f64>> {
        None
    }

    /// Tunes the controller's navigation before a flight on the suite.
    fn configure_navigation(&mut self, nav: &NavConfig<f64>) -> Result<(), LinkError> {
        let _ = nav;
        Err(LinkError::NoFlightFrame)
    }

    /// Moves the controller's events that arrived since the last call into `log`.
    fn take_events(&mut self, log: &mut EventLog);
}

/// The controller in this process.
#[derive(Debug)]
pub struct InProcess(pub controller::Controller<f64>);

impl Endpoint for InProcess {
    fn exchange(&mut self, k: u64, sensors: &Sensors<f64>) -> Result<Reply, LinkError> {
        // Step count `k` as a node calls it (its time `k dt`: `sensors.t` exactly).
        let output = self.0.step_at(k, sensors);
        Ok(Reply {
            output,
            telemetry: *self.0.telemetry(),
        })
    }

    fn exchange_flight(&mut self, k: u64, m: &Measurements<f64>) -> Result<Reply, LinkError> {
        let output = self.0.step_flight_at(k, m);
        Ok(Reply {
            output,
            telemetry: *self.0.telemetry(),
        })
    }

    fn navigation(&self) -> Option<NavTelemetry<f64>> {
        Some(self.0.navigation())
    }

    fn configure_navigation(&mut self, nav: &NavConfig<f64>) -> Result<(), LinkError> {
        self.0.set_navigation(*nav).map_err(LinkError::Navigation)
    }

    fn take_events(&mut self, log: &mut EventLog) {
        while let Some(e) = self.0.pop_event() {
            log.push(e);
        }
    }
}

/// The controller in this process in single precision (the Cortex-M4F's FPU arithmetic):
/// sensors rounded to `f32`, the configuration converted, outputs widened back.
#[derive(Debug)]
pub struct InProcessF32(pub controller::Controller<f32>);

impl InProcessF32 {
    /// The `f32` controller of a configuration.
    pub fn new(cfg: &controller::Config<f64>) -> Result<Self, F32ConfigError> {
        Ok(Self(
            controller::Controller::new(config_f32(cfg)?).map_err(F32ConfigError::Config)?,
        ))
    }
}

/// Converts a configuration to `f32` through the configuration key table (every scalar).
pub fn config_f32(
    cfg: &controller::Config<f64>,
) -> Result<controller::Config<f32>, F32ConfigError> {
    use controller::config_keys::{get, set, KEYS};
    let mut out = controller::Config::<f32>::paper();
    for key in KEYS {
        let v = get(cfg, key).ok_or(F32ConfigError::Missing { key })?;
        set(&mut out, key, v).map_err(|reason| F32ConfigError::Refused { key, reason })?;
    }
    Ok(out)
}

impl Endpoint for InProcessF32 {
    fn take_events(&mut self, log: &mut EventLog) {
        while let Some(e) = self.0.pop_event() {
            log.push(widen(e));
        }
    }

    fn exchange(&mut self, _k: u64, s: &Sensors<f64>) -> Result<Reply, LinkError> {
        let o = self.0.step(&Sensors {
            t: s.t as f32,
            q: s.q.map(|v| v as f32),
            qd: s.qd.map(|v| v as f32),
            fe: s.fe as f32,
        });
        Ok(self.reply(&o))
    }

    fn exchange_flight(&mut self, k: u64, m: &Measurements<f64>) -> Result<Reply, LinkError> {
        // Counted, as the node and the firmware step it (a float time of f32 precision is
        // too coarse for a long flight).
        let o = self.0.step_flight_at(
            k,
            &Measurements {
                t: m.t as f32,
                gyro: m.gyro as f32,
                star: m.star as f32,
                encoders: m.encoders.map(|v| v as f32),
                camera: m.camera.map(|v| v as f32),
                fe: m.fe as f32,
                fresh: m.fresh,
            },
        );
        Ok(self.reply(&o))
    }

    fn navigation(&self) -> Option<NavTelemetry<f64>> {
        let n = self.0.navigation();
        let f = f64::from;
        Some(NavTelemetry {
            attitude: n.attitude.map(f),
            gyro_bias: f(n.gyro_bias),
            attitude_std: n.attitude_std.map(f),
            joints: n.joints.map(f),
            joint_rates: n.joint_rates.map(f),
            joint_std: n.joint_std.map(f),
            velocity: n.velocity.map(f),
            offsets: n.offsets.map(f),
            offset_std: n.offset_std.map(f),
            flags: n.flags,
            refused: n.refused,
        })
    }

    fn configure_navigation(&mut self, nav: &NavConfig<f64>) -> Result<(), LinkError> {
        let cfg = config_f32(&controller::Config {
            nav: *nav,
            ..controller::Config::paper()
        })
        .map_err(|_| LinkError::Invariant("the navigation tuning has no f32 form"))?;
        self.0
            .set_navigation(cfg.nav)
            .map_err(LinkError::Navigation)
    }
}

impl InProcessF32 {
    /// The reply of a step: its output and telemetry widened.
    fn reply(&self, o: &Output<f32>) -> Reply {
        let w = |a: [f32; 4]| a.map(f64::from);
        let t = self.0.telemetry();
        Reply {
            output: Output {
                torques: o.torques.map(f64::from),
                status: controller::Status {
                    stage: o.status.stage,
                    mode: o.status.mode,
                    funnel_margin: f64::from(o.status.funnel_margin),
                    saturation: f64::from(o.status.saturation),
                    faults: o.status.faults,
                    latched: o.status.latched,
                },
            },
            telemetry: controller::Telemetry {
                x: w(t.x),
                x_d: w(t.x_d),
                x_plan: w(t.x_plan),
                xc: w(t.xc),
                e: w(t.e),
                e_d: w(t.e_d),
                mu: f64::from(t.mu),
                s: w(t.s),
                w_norm: f64::from(t.w_norm),
                rho: w(t.rho),
                fe: f64::from(t.fe),
                fd: f64::from(t.fd),
                tau_x: w(t.tau_x),
                contact: controller::ContactTelemetry {
                    depth: f64::from(t.contact.depth),
                    theta: t.contact.theta.map(f64::from),
                    bias: f64::from(t.contact.bias),
                    std: t.contact.std.map(f64::from),
                    plan_stiffness: f64::from(t.contact.plan_stiffness),
                    force_target: f64::from(t.contact.force_target),
                    flags: t.contact.flags,
                },
            },
        }
    }
}
