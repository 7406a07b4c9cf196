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
use controller::{Output, Sensors};

/// Something that turns a sensor frame into an actuator output: the controller in this
/// process, or a controller at the other end of a link.
pub trait Endpoint {
    /// One lockstep exchange for control step `k`.
    fn exchange(&mut self, k: u64, sensors: &Sensors<f64>) -> Result<Output<f64>, String>;
}

/// The controller in this process.
#[derive(Debug)]
pub struct InProcess(pub controller::Controller<f64>);

impl Endpoint for InProcess {
    fn exchange(&mut self, _k: u64, sensors: &Sensors<f64>) -> Result<Output<f64>, String> {
        Ok(self.0.step(sensors))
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
    fn exchange(&mut self, _k: u64, s: &Sensors<f64>) -> Result<Output<f64>, String> {
        let o = self.0.step(&Sensors {
            t: s.t as f32,
            q: s.q.map(|v| v as f32),
            qd: s.qd.map(|v| v as f32),
            fe: s.fe as f32,
        });
        let w = |a: [f32; 4]| a.map(f64::from);
        let t = &o.telemetry;
        Ok(Output {
            torques: o.torques.map(f64::from),
            status: controller::Status {
                stage: o.status.stage,
                mode: o.status.mode,
                funnel_margin: f64::from(o.status.funnel_margin),
                saturation: f64::from(o.status.saturation),
                faults: o.status.faults,
                latched: o.status.latched,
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
}

impl std::fmt::Display for RunError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            RunError::Plant(e) => write!(f, "plant: {e}"),
            RunError::Endpoint(e) => write!(f, "controller link: {e}"),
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

/// Flies a scenario against an endpoint. `on_step` is called after every step (progress).
pub fn fly(
    scenario: &Scenario,
    endpoint: &mut dyn Endpoint,
    mut on_step: impl FnMut(u64, u64),
) -> Result<RunRecord, RunError> {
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
    let mut sensor_model = SensorModel::new(scenario.noise, scenario.sensors, dt);
    let mut timing = Timing::new(scenario.timing, scenario.noise.seed);
    let mut actuators = Actuators::new(scenario.actuators);
    let mut rows = Vec::with_capacity(steps as usize + 1);
    let mut enabled_at = None;
    let start = Instant::now();
    for k in 0..=steps {
        let t = k as f64 * dt;
        let (q, qd) = (plant.q(), plant.qd());
        let contact = plant.contact(plant.z(), plant.zd());
        let sensors: Sensors<f64> = sensor_model.measure(t, q.into(), qd.into(), contact.force);
        let out = endpoint.exchange(k, &sensors).map_err(RunError::Endpoint)?;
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
            contact.force,
            &out,
        );
        row.tau = applied;
        // The plan is the host's to know: over a link the controller's telemetry is
        // decimated and held, and would lag the ramp.
        let plan = controller::mission::reference(&scenario.controller.mission, t);
        row.xd = plan.x;
        row.fd = plan.force;
        rows.push(row);
        if k < steps {
            match first {
                Some(before) => {
                    plant.advance(&before, act.split).map_err(RunError::Plant)?;
                    plant
                        .advance(&applied, dt - act.split)
                        .map_err(RunError::Plant)?;
                }
                None => plant.step(&applied).map_err(RunError::Plant)?,
            }
        }
        on_step(k, steps);
    }
    Ok(RunRecord {
        rows,
        capture,
        wall_time: start.elapsed().as_secs_f64(),
        enabled_at,
    })
}
