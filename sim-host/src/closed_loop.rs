//! The closed loop: the plant, the sensors, and a controller endpoint (in process here;
//! across a link in `link`), one row of trace per control step.

use std::time::Instant;

use crate::plant::{CaptureReport, Plant, PlantError};
use crate::scenario::Scenario;
use crate::trace::TraceRow;
use crate::world::actuators::Actuators;
use crate::world::sensors::SensorModel;
use crate::world::timing::Timing;
use controller::model::task_vector;
use controller::{Output, Sensors, Telemetry};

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

/// Something that turns a sensor frame into an actuator output: the controller in this
/// process, or a controller at the other end of a link.
pub trait Endpoint {
    /// One lockstep exchange for control step `k`.
    fn exchange(&mut self, k: u64, sensors: &Sensors<f64>) -> Result<Reply, String>;
}

/// The controller in this process.
#[derive(Debug)]
pub struct InProcess(pub controller::Controller<f64>);

impl Endpoint for InProcess {
    fn exchange(&mut self, _k: u64, sensors: &Sensors<f64>) -> Result<Reply, String> {
        let output = self.0.step(sensors);
        Ok(Reply {
            output,
            telemetry: *self.0.telemetry(),
        })
    }
}

/// The controller in this process in single precision (the Cortex-M4F's FPU arithmetic):
/// sensors rounded to `f32`, the configuration converted, outputs widened back.
#[derive(Debug)]
pub struct InProcessF32(pub controller::Controller<f32>);

impl InProcessF32 {
    /// The `f32` controller of a configuration.
    pub fn new(cfg: &controller::Config<f64>) -> Result<Self, String> {
        Ok(Self(
            controller::Controller::new(config_f32(cfg)?).map_err(|e| e.to_string())?,
        ))
    }
}

/// Converts a configuration to `f32` through the configuration key table (every scalar).
pub fn config_f32(cfg: &controller::Config<f64>) -> Result<controller::Config<f32>, String> {
    use controller::config_keys::{get, set, KEYS};
    let mut out = controller::Config::<f32>::paper();
    for key in KEYS {
        let v = get(cfg, key).ok_or_else(|| format!("config key {key} missing"))?;
        set(&mut out, key, v).map_err(|e| format!("config key {key}: {e:?}"))?;
    }
    Ok(out)
}

impl Endpoint for InProcessF32 {
    fn exchange(&mut self, _k: u64, s: &Sensors<f64>) -> Result<Reply, String> {
        let o = self.0.step(&Sensors {
            t: s.t as f32,
            q: s.q.map(|v| v as f32),
            qd: s.qd.map(|v| v as f32),
            fe: s.fe as f32,
        });
        let w = |a: [f32; 4]| a.map(f64::from);
        let t = self.0.telemetry();
        Ok(Reply {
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
        })
    }
}

/// Why a run stopped early.
#[derive(Debug)]
pub enum RunError {
    /// The plant could not be formed or advanced.
    Plant(PlantError),
    /// The endpoint failed.
    Endpoint(String),
    /// The flight stopped early (the cause as [`Ending`] states it).
    Stopped(String),
}

impl std::fmt::Display for RunError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            RunError::Plant(e) => write!(f, "plant: {e}"),
            RunError::Endpoint(e) => write!(f, "controller link: {e}"),
            RunError::Stopped(e) => f.write_str(e),
        }
    }
}
impl std::error::Error for RunError {}

/// The record of one closed-loop run.
#[derive(Debug)]
pub struct RunRecord {
    /// One row per control step.
    pub rows: Vec<TraceRow>,
    /// The capture.
    pub capture: CaptureReport,
    /// Wall-clock time of the loop (s).
    pub wall_time: f64,
    /// Time since capture at which the controller first reported Active (s).
    pub enabled_at: Option<f64>,
}

/// How a flight ended.
#[derive(Clone, Debug, PartialEq)]
pub enum Ending {
    /// Every step flown.
    Complete,
    /// Stopped at step `step` (time `t`) because of `cause` (plant, link, output).
    Failed {
        /// Simulated time of the step that failed (s).
        t: f64,
        /// Its index.
        step: u64,
        /// Why.
        cause: String,
    },
    /// Stopped by a signal or by the caller after step `step`.
    Interrupted {
        /// Simulated time of the last step flown (s).
        t: f64,
        /// Its index.
        step: u64,
    },
}

impl Ending {
    /// Whether every step was flown.
    pub fn is_complete(&self) -> bool {
        matches!(self, Ending::Complete)
    }
}

/// What the caller says after each step.
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum Verdict {
    /// Go on.
    Continue,
    /// Stop here (a signal).
    Interrupt,
    /// Stop here: the step's record could not be kept (e.g. the trace file failed).
    Fail(String),
}

/// A flight: the record of the steps flown (all of them, or up to where it ended) and
/// how it ended.
#[derive(Debug)]
pub struct Flight {
    /// The steps flown.
    pub record: RunRecord,
    /// How it ended.
    pub ending: Ending,
}

/// The most rows reserved up front (a long run grows its record as it goes).
const RESERVE_ROWS: usize = 1 << 16;

/// Flies a scenario against an endpoint. `on_step` is called after every step (progress).
/// A flight that stops early is an error here; [`fly_observed`] keeps its partial record.
pub fn fly(
    scenario: &Scenario,
    endpoint: &mut dyn Endpoint,
    mut on_step: impl FnMut(u64, u64),
) -> Result<RunRecord, RunError> {
    let flight = fly_observed(scenario, endpoint, |k, n, _| {
        on_step(k, n);
        Verdict::Continue
    })?;
    match flight.ending {
        Ending::Complete => Ok(flight.record),
        Ending::Failed { t, step, cause } => Err(RunError::Stopped(format!(
            "at t = {t:.3} s (step {step}): {cause}"
        ))),
        Ending::Interrupted { step, .. } => {
            Err(RunError::Stopped(format!("interrupted after step {step}")))
        }
    }
}

/// Flies a scenario against an endpoint, handing every row to `on_step(k, steps, row)` as
/// it is made (streaming trace, progress, interruption). A plant or link failure ends the
/// flight with [`Ending::Failed`] and the rows flown so far; only a plant that cannot be
/// formed at all is an `Err`.
pub fn fly_observed(
    scenario: &Scenario,
    endpoint: &mut dyn Endpoint,
    mut on_step: impl FnMut(u64, u64, &TraceRow) -> Verdict,
) -> Result<Flight, RunError> {
    let config = scenario.plant_config();
    let (mut plant, capture) = Plant::capture(
        config,
        &scenario.initial.q(),
        &controller::model::RobotVector::zeros(),
        &scenario.initial.target_velocity(),
    )
    .map_err(RunError::Plant)?;
    let dt = config.dt;
    let steps = (scenario.duration / dt).round() as u64;
    let mut force_sensor = crate::world::force_sensor::ForceSensor::new(scenario.force_sensor);
    let mut sensor_model = SensorModel::new(scenario.noise, scenario.sensors, dt);
    let mut timing = Timing::new(scenario.timing, scenario.noise.seed);
    let mut actuators = Actuators::new(scenario.actuators);
    let mut rows = Vec::with_capacity((steps as usize).saturating_add(1).min(RESERVE_ROWS));
    let mut enabled_at = None;
    let mut ending = Ending::Complete;
    let start = Instant::now();
    for k in 0..=steps {
        let t = k as f64 * dt;
        let (q, qd) = (plant.q(), plant.qd());
        let contact = plant.contact(plant.z(), plant.zd());
        let sensors: Sensors<f64> =
            sensor_model.measure(t, q.into(), qd.into(), force_sensor.read(contact.force));
        let reply = match endpoint.exchange(k, &sensors) {
            Ok(reply) => reply,
            Err(e) => {
                ending = Ending::Failed {
                    t,
                    step: k,
                    cause: RunError::Endpoint(e).to_string(),
                };
                break;
            }
        };
        let out = &reply.output;
        if enabled_at.is_none() && out.status.enabled() {
            enabled_at = Some(t);
        }
        let act = timing.actuate(out.torques);
        // The torques that act over the coming step (the trace's tau columns): the
        // actuators' output once the command has arrived.
        let first = if act.split > 0.0 {
            Some(actuators.deliver(&act.before, act.split))
        } else {
            None
        };
        let applied = actuators.deliver(&act.after, dt - act.split);
        let mut row = TraceRow::new(
            t,
            &plant,
            task_vector(&config.params, &q).into(),
            &contact,
            sensors.fe,
            &reply,
        );
        row.tau = applied;
        // The nominal plan is the host's to know: over a link the controller's telemetry
        // is decimated and held, and would lag the ramp. What the controller re-planned
        // for its estimate of the jack only it knows: Fd in docking, Xd3 and Fd in
        // pressing come from its telemetry (when the link carries them).
        let plan = controller::mission::reference(&scenario.controller.mission, t);
        row.contact.fd_plan = plan.force;
        row.xd = plan.x;
        row.fd = plan.force;
        let tel = &reply.telemetry;
        match scenario.controller.mission.mode {
            controller::MissionMode::Planned => {}
            controller::MissionMode::Docking => {
                if tel.fd.is_finite() {
                    row.fd = tel.fd;
                }
            }
            controller::MissionMode::Pressing => {
                row.contact.fd_plan = scenario.controller.mission.stiffness
                    * (scenario.controller.mission.mouth - plan.x[2]).max(0.0);
                if tel.fd.is_finite() && tel.x_plan[2].is_finite() {
                    row.fd = tel.fd;
                    row.xd = tel.x_plan;
                }
            }
        }
        rows.push(row);
        match on_step(k, steps, &row) {
            Verdict::Continue => {}
            Verdict::Interrupt => {
                ending = Ending::Interrupted { t, step: k };
                break;
            }
            Verdict::Fail(cause) => {
                ending = Ending::Failed { t, step: k, cause };
                break;
            }
        }
        if k < steps {
            let advanced = match first {
                Some(before) => plant
                    .advance(&before, act.split)
                    .and_then(|()| plant.advance(&applied, dt - act.split)),
                None => plant.step(&applied),
            };
            if let Err(e) = advanced {
                ending = Ending::Failed {
                    t,
                    step: k,
                    cause: RunError::Plant(e).to_string(),
                };
                break;
            }
        }
    }
    Ok(Flight {
        record: RunRecord {
            rows,
            capture,
            wall_time: start.elapsed().as_secs_f64(),
            enabled_at,
        },
        ending,
    })
}
