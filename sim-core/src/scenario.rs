//! Scenario files (TOML): the true plant, the controller's nominal model and gains, the
//! initial state and capture velocity, the environment, the reference profile, torque
//! limits and seeded sensor noise. The paper's mission is [`Scenario::default`];
//! `sim-host scenario --print-default` writes it out.

use std::path::Path;

use controller::config::Config;
use controller::model::{Params, RobotVector, TargetVector};
use serde::{Deserialize, Serialize};

use crate::error::WorldError;
use crate::plant::{Environment, PlantConfig};
use crate::world::actuators::ActuatorConfig;
use crate::world::force_sensor::ForceSensorConfig;
use crate::world::gripper::GripperConfig;
use crate::world::sensors::suite::FlightConfig;
use crate::world::sensors::{Noise, SensorConfig};
use crate::world::timing::TimingConfig;

pub mod keys;
pub mod layers;

/// Initial state at capture.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Initial {
    /// Carrier centroid `[x0, y0]` (m).
    pub carrier_position: [f64; 2],
    /// `[th0, th1..th6]` (deg).
    pub angles_deg: [f64; 7],
    /// Target velocity just before capture `[xt', yt']` (m/s). **Ours**.
    pub target_velocity: [f64; 2],
    /// Target rate just before capture `tht'` (rad/s). **Ours**.
    pub target_rate: f64,
}

impl Default for Initial {
    fn default() -> Self {
        Self {
            carrier_position: [0.3, 0.3],
            angles_deg: [10.0, 120.0, -60.0, -60.0, 60.0, 60.0, 60.0],
            target_velocity: [0.02, -0.05],
            target_rate: 0.01,
        }
    }
}

impl Initial {
    /// `q` in SI units.
    pub fn q(&self) -> RobotVector<f64> {
        let mut q = RobotVector::zeros();
        q[0] = self.carrier_position[0];
        q[1] = self.carrier_position[1];
        for (i, a) in self.angles_deg.iter().enumerate() {
            q[2 + i] = a.to_radians();
        }
        q
    }
    /// Pre-capture target velocity `[xt', yt', tht']`.
    pub fn target_velocity(&self) -> TargetVector<f64> {
        TargetVector::new(
            self.target_velocity[0],
            self.target_velocity[1],
            self.target_rate,
        )
    }
}

/// The true plant.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PlantSection {
    /// True physical parameters.
    pub params: Params<f64>,
    /// RK4 substeps per control step.
    pub substeps: u32,
}

/// One simulation scenario.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Scenario {
    /// Name, for reports.
    pub name: String,
    /// Simulated time (s).
    pub duration: f64,
    /// Initial state at capture.
    pub initial: Initial,
    /// The true plant.
    pub plant: PlantSection,
    /// The jack.
    pub environment: Environment,
    /// The controller's configuration, including its nominal model.
    pub controller: Config<f64>,
    /// Group white noise on the sensor frame (and the seed of every random stream).
    pub noise: Noise,
    /// The contact force sensor (bias, seeded noise).
    #[serde(default)]
    pub force_sensor: ForceSensorConfig,
    /// Sensor models: bias, drift, per-channel noise, star tracker, encoders, rate source.
    #[serde(default)]
    pub sensors: SensorConfig,
    /// Measurement-to-actuation delay and jitter.
    #[serde(default)]
    pub timing: TimingConfig,
    /// Actuator lag, limits, friction, the carrier's wheel.
    #[serde(default)]
    pub actuators: ActuatorConfig,
    /// The grippers' rating (the grasp-load claim).
    #[serde(default)]
    pub gripper: GripperConfig,
    /// The flight sensor suite and navigation (off: the full-state path above).
    #[serde(default)]
    pub flight: FlightConfig,
}

/// Our default model error: the controller believes the target is 10 % lighter and 10 %
/// less inertial than it is (notes Section 8).
pub const MODEL_ERROR: f64 = 0.9;

/// Most control steps in one run (1000 s at 1 kHz): the record and trace grow by about
/// 0.5 kB a step, so this bounds a run's memory near 0.5 GB.
pub const MAX_STEPS: u64 = 1_000_000;

/// Most RK4 substeps per control step (the plant's cost grows linearly with them).
pub const MAX_SUBSTEPS: u32 = 1000;

impl Default for Scenario {
    fn default() -> Self {
        let mut controller = Config::paper();
        controller.model.target_mass *= MODEL_ERROR;
        controller.model.target_inertia *= MODEL_ERROR;
        Self {
            name: "paper mission, 10 % target model error".into(),
            duration: 25.0,
            initial: Initial::default(),
            plant: PlantSection {
                params: Params::paper(),
                substeps: 1,
            },
            environment: Environment::default(),
            controller,
            noise: Noise::default(),
            force_sensor: ForceSensorConfig::default(),
            sensors: SensorConfig::default(),
            timing: TimingConfig::default(),
            actuators: ActuatorConfig::default(),
            gripper: GripperConfig::default(),
            flight: FlightConfig::default(),
        }
    }
}

/// Why a scenario was refused.
#[derive(Debug)]
#[non_exhaustive]
pub enum ScenarioError {
    /// The file could not be read.
    Io(String, std::io::Error),
    /// TOML syntax, or a value the scenario's types do not take (the message names the
    /// file, the key and, for syntax, the line).
    Parse(String),
    /// A value is invalid (the message names the field).
    Invalid(String),
    /// A key the scenario does not have.
    UnknownKey {
        /// The file (or `--set`).
        origin: String,
        /// The key, dotted.
        key: String,
        /// Its line in the file.
        line: Option<usize>,
    },
    /// A value of another type than its key's.
    WrongType {
        /// The file.
        origin: String,
        /// The key, dotted.
        key: String,
        /// The key's type.
        expected: &'static str,
        /// The value's.
        found: &'static str,
        /// Its line in the file.
        line: Option<usize>,
    },
    /// An array of another length than its key's (every scenario array has a fixed
    /// size: extra values are refused, never ignored).
    Length {
        /// The file.
        origin: String,
        /// The key, dotted.
        key: String,
        /// The key's length.
        expected: usize,
        /// The values given.
        found: usize,
        /// Its line in the file.
        line: Option<usize>,
    },
    /// A chain of `base` files that comes back to one of its files.
    BaseCycle(Vec<String>),
    /// A chain of `base` files longer than [`layers::MAX_BASE_DEPTH`].
    BaseDepth {
        /// The file whose base is one too many.
        origin: String,
        /// The bound.
        max: usize,
    },
    /// A `--set KEY=VALUE` refused.
    Set(keys::KeyError),
    /// The scenario cannot be written as TOML.
    Serialize(String),
    /// A world model's setting is invalid.
    World(WorldError),
    /// The initial pose from which the closed chain cannot be formed (an arm cannot
    /// reach the target, or sits at a singularity): nothing could fly.
    Unreachable(crate::plant::PlantError),
    /// A file larger than [`MAX_FILE_BYTES`] (`/dev/zero`, a wrong file).
    TooLarge {
        /// The file.
        origin: String,
        /// The bound (bytes).
        limit: u64,
    },
}

/// The largest scenario (or campaign) file read: far above a real one (the default
/// scenario written whole is about 12 kB), so that `--scenario /dev/zero` is refused
/// after 1 MiB instead of filling the memory.
pub const MAX_FILE_BYTES: u64 = 1 << 20;

/// Why a bounded input file could not be read.
#[derive(Debug)]
pub enum ReadError {
    /// Opening or reading it (or it is not UTF-8).
    Io(std::io::Error),
    /// Larger than the bound.
    TooLarge {
        /// The bound (bytes).
        limit: u64,
    },
}

/// Reads a text file of at most [`MAX_FILE_BYTES`], never more of it.
pub fn read_bounded(path: &Path) -> Result<String, ReadError> {
    use std::io::Read;
    let f = std::fs::File::open(path).map_err(ReadError::Io)?;
    let mut text = String::new();
    f.take(MAX_FILE_BYTES + 1)
        .read_to_string(&mut text)
        .map_err(ReadError::Io)?;
    if text.len() as u64 > MAX_FILE_BYTES {
        return Err(ReadError::TooLarge {
            limit: MAX_FILE_BYTES,
        });
    }
    Ok(text)
}

impl ScenarioError {
    /// The error of reading the scenario file `origin`.
    pub(crate) fn read(origin: &str, e: ReadError) -> Self {
        match e {
            ReadError::Io(e) => ScenarioError::Io(origin.to_owned(), e),
            ReadError::TooLarge { limit } => ScenarioError::TooLarge {
                origin: origin.to_owned(),
                limit,
            },
        }
    }
}

impl From<WorldError> for ScenarioError {
    fn from(e: WorldError) -> Self {
        ScenarioError::World(e)
    }
}

impl std::fmt::Display for ScenarioError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let at = |line: &Option<usize>| line.map(|l| format!(" (line {l})")).unwrap_or_default();
        match self {
            ScenarioError::Io(p, e) => write!(f, "cannot read scenario {p}: {e}"),
            ScenarioError::Parse(m) => write!(f, "scenario: {m}"),
            ScenarioError::Invalid(m) => write!(f, "scenario: {m}"),
            ScenarioError::UnknownKey { origin, key, line } => write!(
                f,
                "scenario {origin}: unknown key `{key}`{} (`sim-host scenario --print-default` lists every key)",
                at(line)
            ),
            ScenarioError::WrongType {
                origin,
                key,
                expected,
                found,
                line,
            } => write!(
                f,
                "scenario {origin}: `{key}`{} is {found}, expected {expected}",
                at(line)
            ),
            ScenarioError::Length {
                origin,
                key,
                expected,
                found,
                line,
            } => write!(
                f,
                "scenario {origin}: `{key}`{} holds {found} values, expected {expected}",
                at(line)
            ),
            ScenarioError::BaseCycle(files) => {
                write!(f, "scenario: `base` files form a cycle: {}", files.join(" -> "))
            }
            ScenarioError::BaseDepth { origin, max } => write!(
                f,
                "scenario {origin}: more than {max} files in its chain of `base`s"
            ),
            ScenarioError::Set(e) => write!(f, "--set: {e}"),
            ScenarioError::Serialize(m) => write!(f, "scenario cannot be written as TOML: {m}"),
            ScenarioError::World(e) => write!(f, "scenario: {e}"),
            ScenarioError::Unreachable(e) => write!(
                f,
                "scenario: `initial`: the capture cannot be formed from this pose ({e})"
            ),
            ScenarioError::TooLarge { origin, limit } => write!(
                f,
                "scenario {origin}: larger than {limit} bytes (the bound on an input file)"
            ),
        }
    }
}

impl std::error::Error for ScenarioError {
    fn source(&self) -> Option<&(dyn std::error::Error + 'static)> {
        match self {
            ScenarioError::Io(_, e) => Some(e),
            ScenarioError::Set(e) => Some(e),
            ScenarioError::World(e) => Some(e),
            ScenarioError::Unreachable(e) => Some(e),
            _ => None,
        }
    }
}

impl Scenario {
    /// Parses and validates a scenario from TOML text: the keys it holds over the
    /// built-in default (a `base` is found relative to the working folder).
    pub fn from_toml(text: &str) -> Result<Self, ScenarioError> {
        let table = layers::table_of(text, "(text)", Path::new("."), &mut Vec::new())?;
        Self::from_table(table, "(text)")
    }

    /// Reads a scenario file: its keys over its `base` (relative to the file) or over the
    /// built-in default.
    pub fn load(path: &Path) -> Result<Self, ScenarioError> {
        Self::load_with(Some(path), &[])
    }

    /// [`Scenario::load`] (the built-in default when `path` is `None`), then each
    /// `KEY=VALUE` of `sets` in order (the campaign's key syntax), validated.
    pub fn load_with(path: Option<&Path>, sets: &[String]) -> Result<Self, ScenarioError> {
        if path.is_none() && sets.is_empty() {
            let s = Scenario::default();
            s.validate()?;
            return Ok(s);
        }
        let (mut table, origin) = match path {
            Some(p) => {
                let origin = p.display().to_string();
                let text = read_bounded(p).map_err(|e| ScenarioError::read(&origin, e))?;
                let dir = p.parent().unwrap_or(Path::new("."));
                let mut chain = vec![p
                    .canonicalize()
                    .map_err(|e| ScenarioError::Io(origin.clone(), e))?];
                (layers::table_of(&text, &origin, dir, &mut chain)?, origin)
            }
            None => (layers::default_table()?, "(default)".to_owned()),
        };
        if !sets.is_empty() {
            let mut tree = toml::Value::Table(table);
            for arg in sets {
                keys::assign(&mut tree, arg).map_err(ScenarioError::Set)?;
            }
            table = match tree {
                toml::Value::Table(t) => t,
                _ => return Err(ScenarioError::Serialize("not a table".into())),
            };
        }
        Self::from_table(table, &origin)
    }

    /// Checks `KEY=VALUE`s against the scenario's keys and types (not their values, which
    /// may depend on the scenario they are applied to).
    pub fn check_sets(sets: &[String]) -> Result<(), ScenarioError> {
        let mut tree = toml::Value::Table(layers::default_table()?);
        for arg in sets {
            keys::assign(&mut tree, arg).map_err(ScenarioError::Set)?;
        }
        Ok(())
    }

    fn from_table(table: toml::Table, origin: &str) -> Result<Self, ScenarioError> {
        let s: Scenario = toml::Value::Table(table)
            .try_into()
            .map_err(|e: toml::de::Error| ScenarioError::Parse(format!("{origin}: {e}")))?;
        s.validate()?;
        Ok(s)
    }

    /// The whole scenario as TOML (lossless: floats round-trip, a seed beyond `i64` is
    /// written as hex); an error, never an empty text, when it cannot be written.
    pub fn to_toml(&self) -> Result<String, ScenarioError> {
        let text =
            toml::to_string_pretty(self).map_err(|e| ScenarioError::Serialize(e.to_string()))?;
        if text.trim().is_empty() {
            return Err(ScenarioError::Serialize("empty".into()));
        }
        Ok(text)
    }

    /// Checks every value.
    pub fn validate(&self) -> Result<(), ScenarioError> {
        let bad = |m: String| Err(ScenarioError::Invalid(m));
        if !(self.duration.is_finite() && self.duration > 0.0) {
            return bad("`duration` must be > 0".into());
        }
        let steps = self.duration / self.controller.dt;
        if !(steps <= MAX_STEPS as f64) {
            return bad(format!(
                "`duration` / `controller.dt` = {steps:.3e} steps: at most {MAX_STEPS} (each step is a row of trace.csv and of the run's record, about 0.5 kB)"
            ));
        }
        self.plant
            .params
            .validated()
            .map_err(|e| ScenarioError::Invalid(format!("plant.params: {e}")))?;
        if !(1..=MAX_SUBSTEPS).contains(&self.plant.substeps) {
            return bad(format!(
                "`plant.substeps` = {}: must be 1 to {MAX_SUBSTEPS}",
                self.plant.substeps
            ));
        }
        self.environment.validate()?;
        self.force_sensor.validate()?;
        self.controller
            .validated()
            .map_err(|e| ScenarioError::Invalid(format!("controller: {e}")))?;
        let i = &self.initial;
        if !(i
            .carrier_position
            .iter()
            .chain(&i.angles_deg)
            .chain(&i.target_velocity)
            .all(|v| v.is_finite())
            && i.target_rate.is_finite())
        {
            return bad("`initial`: values must be finite".into());
        }
        let n = &self.noise;
        if ![n.position, n.angle, n.speed, n.rate, n.force]
            .iter()
            .all(|v| v.is_finite() && *v >= 0.0)
        {
            return bad("`noise`: standard deviations must be finite and >= 0".into());
        }
        self.sensors.validate()?;
        self.timing.validate(self.controller.dt)?;
        self.actuators.validate()?;
        self.gripper.validate()?;
        self.flight.validate(self.controller.dt)?;
        Ok(())
    }

    /// Checks that the closed chain can be formed from the initial pose (the flight's
    /// first act), so that an unreachable pose is refused as invalid input before
    /// anything is written, not found when the run starts. Not part of
    /// [`Scenario::validate`]: in a campaign such a draw is an aborted run, counted.
    pub fn check_capture(&self) -> Result<(), ScenarioError> {
        crate::plant::Plant::capture(
            self.plant_config(),
            &self.initial.q(),
            &RobotVector::zeros(),
            &self.initial.target_velocity(),
        )
        .map(|_| ())
        .map_err(ScenarioError::Unreachable)
    }

    /// The plant configuration.
    pub fn plant_config(&self) -> PlantConfig {
        PlantConfig {
            params: self.plant.params,
            environment: self.environment,
            dt: self.controller.dt,
            substeps: self.plant.substeps,
            friction: self.actuators.friction,
        }
    }
}
