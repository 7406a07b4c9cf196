//! The closed loop: the plant, the sensors, and a controller endpoint (in process here;
//! across a link in `link`), one row of trace per control step.

use std::time::Instant;

use crate::endpoint::{Endpoint, EventLog};
use crate::plant::{CaptureReport, Plant, PlantError};
use crate::scenario::Scenario;
use crate::trace::{NavRow, TraceRow};
use crate::world::actuators::Actuators;
use crate::world::sensors::suite::FlightSuite;
use crate::world::sensors::SensorModel;
use crate::world::timing::Timing;
use controller::model::task_vector;
use controller::Sensors;

/// Why a run stopped early.
#[derive(Debug)]
pub enum RunError {
    /// The plant could not be formed or advanced.
    Plant(PlantError),
    /// The endpoint (the link to the controller) failed.
    Endpoint(crate::error::LinkError),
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
impl std::error::Error for RunError {
    fn source(&self) -> Option<&(dyn std::error::Error + 'static)> {
        match self {
            RunError::Endpoint(e) => Some(e),
            _ => None,
        }
    }
}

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
    /// The controller's events.
    pub events: EventLog,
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

    /// `Ok` when every step was flown, else why not.
    pub fn completed(self) -> Result<(), RunError> {
        match self {
            Ending::Complete => Ok(()),
            Ending::Failed { t, step, cause } => Err(RunError::Stopped(format!(
                "at t = {t:.3} s (step {step}): {cause}"
            ))),
            Ending::Interrupted { step, .. } => {
                Err(RunError::Stopped(format!("interrupted after step {step}")))
            }
        }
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
    flight.ending.completed()?;
    Ok(flight.record)
}

/// What a flight whose rows went only to its observer leaves ([`fly_each`]).
#[derive(Debug)]
pub struct Flown {
    /// Rows made (steps flown).
    pub steps: u64,
    /// The capture.
    pub capture: CaptureReport,
    /// Wall-clock time of the loop (s).
    pub wall_time: f64,
    /// Time since capture at which the controller first reported Active (s).
    pub enabled_at: Option<f64>,
    /// The controller's events.
    pub events: EventLog,
    /// How it ended.
    pub ending: Ending,
}

/// Flies a scenario against an endpoint, handing every row to `on_step(k, steps, row)` as
/// it is made (streaming trace, progress, interruption), and keeping the rows. A plant or
/// link failure ends the flight with [`Ending::Failed`] and the rows flown so far; only a
/// plant that cannot be formed at all is an `Err`.
pub fn fly_observed(
    scenario: &Scenario,
    endpoint: &mut dyn Endpoint,
    mut on_step: impl FnMut(u64, u64, &TraceRow) -> Verdict,
) -> Result<Flight, RunError> {
    let steps = (scenario.duration / scenario.controller.dt).round() as u64;
    let mut rows = Vec::with_capacity((steps as usize).saturating_add(1).min(RESERVE_ROWS));
    let flown = fly_each(scenario, endpoint, |k, n, row| {
        rows.push(*row);
        on_step(k, n, row)
    })?;
    Ok(Flight {
        record: RunRecord {
            rows,
            capture: flown.capture,
            wall_time: flown.wall_time,
            enabled_at: flown.enabled_at,
            events: flown.events,
        },
        ending: flown.ending,
    })
}

/// [`fly_observed`] without keeping the rows: each goes to `on_step` alone (a campaign
/// summarizes its flights as they go, [`crate::summary::Summarizer`]).
pub fn fly_each(
    scenario: &Scenario,
    endpoint: &mut dyn Endpoint,
    mut on_step: impl FnMut(u64, u64, &TraceRow) -> Verdict,
) -> Result<Flown, RunError> {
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
    let flight = &scenario.flight;
    let mut suite = flight.enabled.then(|| {
        FlightSuite::new(
            flight,
            scenario.noise.seed,
            dt,
            scenario.controller.mission.mouth,
        )
    });
    if flight.enabled {
        if let Err(e) =
            endpoint.configure_navigation(&flight.nav_config(&scenario.controller.nav, dt))
        {
            return Err(RunError::Endpoint(e));
        }
    }
    let mut timing = Timing::new(scenario.timing, scenario.noise.seed);
    let mut actuators = Actuators::new(scenario.actuators);
    let mut made = 0u64;
    let mut enabled_at = None;
    let mut events = EventLog::default();
    let mut ending = Ending::Complete;
    let start = Instant::now();
    for k in 0..=steps {
        let t = k as f64 * dt;
        let (q, qd) = (plant.q(), plant.qd());
        let contact = plant.contact_now();
        let fe_meas = force_sensor.read(contact.force);
        let true_x: [f64; 4] = task_vector(&config.params, &q).into();
        let (exchanged, fe_meas) = match suite.as_mut() {
            None => {
                let sensors: Sensors<f64> = sensor_model.measure(t, q.into(), qd.into(), fe_meas);
                (endpoint.exchange(k, &sensors), sensors.fe)
            }
            Some(suite) => {
                let m = suite.measure(t, &q.into(), &qd.into(), &true_x, fe_meas);
                (endpoint.exchange_flight(k, &m), m.fe)
            }
        };
        let reply = match exchanged {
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
        endpoint.take_events(&mut events);
        let out = &reply.output;
        if enabled_at.is_none() && out.status.enabled() {
            enabled_at = Some(t);
        }
        let act = timing.actuate(out.torques);
        // The torques that act over the coming step (the trace's tau columns): the
        // actuators' output once the command has arrived.
        let (first, clipped_first) = if act.split > 0.0 {
            (
                Some(actuators.deliver(&act.before, act.split)),
                actuators.clipped(),
            )
        } else {
            (None, 0)
        };
        let applied = actuators.deliver(&act.after, dt - act.split);
        let clipped = clipped_first | actuators.clipped();
        let mut row = TraceRow::new(t, &plant, true_x, &contact, fe_meas, &reply);
        row.tau = applied;
        // The grasp's loads now, under the torques that act from now (the plant keeps the
        // evaluation for the step's first stage).
        let acting = first.unwrap_or(applied);
        row.grasp = match plant.grasp_loads(&acting) {
            Ok(g) => g,
            Err(_) => crate::trace::unknown_grasp(),
        };
        row.clipped = clipped;
        if let Some(suite) = &suite {
            row.nav = endpoint.navigation().map(|estimate| NavRow {
                estimate,
                x: reply.telemetry.x,
                gyro_bias: suite.gyro_bias(t),
                offsets: suite.offsets(),
                cm_velocity: cm_velocity(&plant, &config.params),
            });
        }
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
        made += 1;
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
    Ok(Flown {
        steps: made,
        capture,
        wall_time: start.elapsed().as_secs_f64(),
        enabled_at,
        events,
        ending,
    })
}

/// The system's centre-of-mass velocity (m/s): the frame the navigation's zero-momentum
/// velocity is expressed in.
fn cm_velocity(plant: &Plant, params: &controller::model::Params<f64>) -> [f64; 2] {
    let p = plant.invariants().linear;
    let m = params.total_mass();
    [p[0] / m, p[1] / m]
}
