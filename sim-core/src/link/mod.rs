//! The closed loop across a link: the controller at the other end of a byte stream
//! (another process, a TCP peer, a serial device, QEMU), speaking `hil-protocol`.

pub mod host;
pub mod inject;
pub mod transport;

use std::path::PathBuf;
use std::time::Duration;

use controller_node::{NodeConfig, DEFAULT_MAX_STEP_JUMP};

pub use host::{HostLink, Stats, Wire};
use inject::Injector;
pub use transport::{Loopback, Stream, Transport};

use crate::endpoint::Endpoint;
pub use crate::error::LinkError;
use crate::scenario::Scenario;

/// How to reach the controller, from `--link`.
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum LinkSpec {
    /// The controller in this process, no bytes (the reference).
    InProcess,
    /// Through the protocol's encoder and decoder inside this process (no transport).
    Loopback,
    /// A `controller-node` child process over its stdin/stdout.
    Pipe,
    /// A controller node listening on TCP.
    Tcp(String),
    /// A serial device.
    Serial(PathBuf),
    /// Processor in the loop: the firmware ELF under QEMU, over its emulated UART.
    Qemu(PathBuf),
}

impl std::str::FromStr for LinkSpec {
    type Err = LinkError;
    fn from_str(s: &str) -> Result<Self, LinkError> {
        match s {
            "inproc" => Ok(LinkSpec::InProcess),
            "loopback" => Ok(LinkSpec::Loopback),
            "pipe" => Ok(LinkSpec::Pipe),
            _ => {
                if let Some(addr) = s.strip_prefix("tcp:") {
                    Ok(LinkSpec::Tcp(addr.to_owned()))
                } else if let Some(path) = s.strip_prefix("serial:") {
                    Ok(LinkSpec::Serial(PathBuf::from(path)))
                } else if let Some(path) = s.strip_prefix("qemu:") {
                    Ok(LinkSpec::Qemu(PathBuf::from(path)))
                } else {
                    Err(LinkError::Spec {
                        value: s.to_owned(),
                    })
                }
            }
        }
    }
}

/// Link options from the command line.
///
/// `inject` is a comma-separated list of `key=value` (PROTOCOL.md §15.6). Fault keys:
/// `corrupt=P` (bit flip per byte), `drop=P` (per byte), `frame_drop=P`, `duplicate=P`,
/// `delay=P` and `delay_ms=D` (per frame, wall clock), `cut_at=T` and `cut_for=D`
/// (simulated seconds; no `cut_for` = for good), `seed=S`; applied on the host side of
/// the byte stream in both directions. Link keys: `wire=f32|f64`, `retry_ms`,
/// `step_timeout_ms`, `attempts`, `dead_ms` (0 = never abort), `telemetry_every`,
/// `telemetry_wait_ms`, `watchdog_ms`, `heartbeat_ms`, `max_step_jump`, `housekeeping_every`,
/// `setup_timeout_ms`, `baud`, `node=PATH` (the `controller-node` executable for `pipe`). The
/// node settings (`telemetry_every`, `watchdog_ms`, `heartbeat_ms`, `max_step_jump`,
/// `housekeeping_every`) are uploaded to the
/// node with the configuration on every link, so both ends agree (PROTOCOL.md §15.2).
#[derive(Clone, Debug)]
pub struct LinkOptions {
    /// Where the controller is.
    pub spec: LinkSpec,
    /// Record the raw bytes of both directions to this file.
    pub record: Option<PathBuf>,
    /// Fault injection and link settings (e.g. `corrupt=0.01,seed=7`).
    pub inject: Option<String>,
    /// Paced real time instead of lockstep.
    pub paced: bool,
}

/// An open link to a controller: an [`Endpoint`] plus what it saw.
pub trait Link: Endpoint {
    /// A human-readable report of the link (frames, errors, injected faults).
    fn report(&self) -> String;
    /// The controller step costs the node measured and sent in telemetry (instructions on
    /// the firmware); empty when the node does not measure.
    fn step_costs(&self) -> Vec<u32> {
        Vec::new()
    }
    /// Flushes the `--record-link` capture to the disk and returns the first error of its
    /// writes (a full disk, `/dev/full`), so that a capture cut short is never taken for
    /// a whole one. `Ok` without a capture.
    fn finish_capture(&mut self) -> std::io::Result<()> {
        Ok(())
    }
}

/// The longest time a link setting may name (one hour, in ms).
pub const MAX_LINK_MS: f64 = 3_600_000.0;

/// Link tuning (defaults per transport; overridable through `--inject`).
#[derive(Clone, Debug, PartialEq)]
pub struct Settings {
    /// Precision of the periodic frames.
    pub wire: Wire,
    /// Lockstep: silence after which a sensor frame is sent again.
    pub retry: Duration,
    /// Lockstep: give a step up (zero torques) after this long.
    pub step_timeout: Duration,
    /// Lockstep: most transmissions of one sensor frame.
    pub attempts: u32,
    /// Abort when the link has been dead this long (ms; 0 = never): wall clock, or the
    /// simulated clock for `loopback`.
    pub dead_ms: f64,
    /// Telemetry decimation, uploaded to the node (0 = off).
    pub telemetry_every: u32,
    /// Lockstep: how long to wait for a due Telemetry frame after its command.
    pub telemetry_wait: Duration,
    /// Node watchdog (ms; 0 = off), uploaded to the node.
    pub watchdog_ms: f64,
    /// Node heartbeat period (ms; 0 = on events only), uploaded to the node.
    pub heartbeat_ms: f64,
    /// The node's plausible step jump (steps), uploaded to the node.
    pub max_step_jump: u32,
    /// The controller's housekeeping record every N steps (0 = off), uploaded to the node.
    pub housekeeping_every: u32,
    /// Handshake and upload: give up after this long.
    pub setup_timeout: Duration,
    /// Handshake and upload: most transmissions of one request.
    pub setup_attempts: u32,
    /// Full configuration uploads tried before giving up.
    pub uploads: u32,
    /// Serial line rate.
    pub baud: u32,
    /// The `controller-node` executable (pipe).
    pub node: Option<PathBuf>,
    /// Steps of the run (the final heartbeat is requested after the last).
    pub steps: u64,
}

impl Settings {
    /// Defaults for a transport and timing mode.
    pub fn defaults(spec: &LinkSpec, paced: bool) -> Self {
        // A UART (real or emulated): the f32 wire fits its budget, telemetry decimated.
        let serial = matches!(spec, LinkSpec::Serial(_) | LinkSpec::Qemu(_));
        let qemu = matches!(spec, LinkSpec::Qemu(_));
        Self {
            wire: if serial { Wire::F32 } else { Wire::F64 },
            // An emulated processor answers in milliseconds of wall time, not microseconds.
            retry: Duration::from_millis(if qemu { 200 } else { 10 }),
            step_timeout: Duration::from_millis(if qemu {
                1000
            } else if serial {
                100
            } else {
                50
            }),
            attempts: 1000,
            dead_ms: 2000.0,
            telemetry_every: if serial { 10 } else { 1 },
            telemetry_wait: Duration::from_millis(50),
            watchdog_ms: match spec {
                LinkSpec::Loopback => 5.0,
                _ if paced => 5.0,
                // Lockstep under QEMU `-icount shift=0`: the SysTick clock runs at the
                // emulated instruction rate, milliseconds of it pass while the host is
                // descheduled (the PIL CI run builds its firmware with the same 1 s).
                LinkSpec::Qemu(_) => 1000.0,
                // Lockstep over a process boundary: the host may be descheduled for
                // milliseconds on a loaded machine; a trip would end the mission.
                _ => 250.0,
            },
            heartbeat_ms: 100.0,
            max_step_jump: DEFAULT_MAX_STEP_JUMP,
            housekeeping_every: controller_node::DEFAULT_HOUSEKEEPING_EVERY,
            setup_timeout: Duration::from_secs(10),
            setup_attempts: 10_000,
            uploads: 20,
            baud: hil_protocol::budget::UART_BAUD as u32,
            node: None,
            steps: 0,
        }
    }

    /// Applies one link key; `Ok(false)` when `key` is not a link key.
    pub fn parse_pair(&mut self, key: &str, value: &str) -> Result<bool, LinkError> {
        // Every time is a number of milliseconds in [0, MAX_LINK_MS]: what a Duration and
        // the node's microsecond clock hold without overflow.
        let num = |v: &str| -> Result<f64, LinkError> {
            match v.parse::<f64>() {
                Ok(x) if (0.0..=MAX_LINK_MS).contains(&x) => Ok(x),
                _ => Err(LinkError::inject(
                    key,
                    v,
                    format!("expected milliseconds in [0, {MAX_LINK_MS}]"),
                )),
            }
        };
        let ms = |v: &str| num(v).map(|x| Duration::from_secs_f64(x / 1000.0));
        let int = |v: &str| -> Result<u32, LinkError> {
            v.parse::<u32>()
                .map_err(|_| LinkError::inject(key, v, "expected an integer"))
        };
        match key {
            "wire" => {
                self.wire = match value {
                    "f32" => Wire::F32,
                    "f64" => Wire::F64,
                    _ => return Err(LinkError::inject(key, value, "expected f32 or f64")),
                }
            }
            "retry_ms" => self.retry = ms(value)?,
            "step_timeout_ms" => self.step_timeout = ms(value)?,
            "attempts" => self.attempts = int(value)?.max(1),
            "dead_ms" => self.dead_ms = num(value)?,
            "telemetry_every" => self.telemetry_every = int(value)?,
            "telemetry_wait_ms" => self.telemetry_wait = ms(value)?,
            "watchdog_ms" => self.watchdog_ms = num(value)?,
            "heartbeat_ms" => self.heartbeat_ms = num(value)?,
            "max_step_jump" => self.max_step_jump = int(value)?,
            "housekeeping_every" => self.housekeeping_every = int(value)?,
            "setup_timeout_ms" => self.setup_timeout = ms(value)?,
            "baud" => self.baud = int(value)?,
            "node" => self.node = Some(PathBuf::from(value)),
            _ => return Ok(false),
        }
        Ok(true)
    }

    /// Node settings for a node this host starts (the same values are uploaded).
    pub fn node_config(&self) -> NodeConfig {
        NodeConfig {
            watchdog_us: (self.watchdog_ms * 1000.0).round() as u64,
            telemetry_every: self.telemetry_every,
            heartbeat_every_us: (self.heartbeat_ms * 1000.0).round() as u64,
            max_step_jump: self.max_step_jump,
            housekeeping_every: self.housekeeping_every,
            f64_frames: true,
            build_id: 0,
        }
    }
}

/// Parses `--inject` into link settings and faults.
pub fn parse_inject(
    inject: Option<&str>,
    spec: &LinkSpec,
    paced: bool,
) -> Result<(Settings, inject::Faults), LinkError> {
    let mut settings = Settings::defaults(spec, paced);
    let mut faults = inject::Faults::default();
    for item in inject.unwrap_or("").split(',').map(str::trim) {
        if item.is_empty() {
            continue;
        }
        let (k, v) = item
            .split_once('=')
            .ok_or_else(|| LinkError::InjectSyntax {
                item: item.to_owned(),
            })?;
        if !faults.parse_pair(k, v)? && !settings.parse_pair(k, v)? {
            return Err(LinkError::InjectUnknown { key: k.to_owned() });
        }
    }
    // The node settings are uploaded as the node keys (PROTOCOL.md §14.1): a value the node
    // would refuse is invalid input here, before anything is flown, not a failed setup.
    use controller_node::node_keys;
    let uploaded = [
        (
            "watchdog_ms",
            node_keys::WATCHDOG,
            settings.watchdog_ms / 1000.0,
            "0 (off) or 1 to 10000 ms",
        ),
        (
            "telemetry_every",
            node_keys::TELEMETRY_EVERY,
            f64::from(settings.telemetry_every),
            "0 (off) or more steps",
        ),
        (
            "heartbeat_ms",
            node_keys::HEARTBEAT_PERIOD,
            settings.heartbeat_ms / 1000.0,
            "0 (on events only) or 10 to 3600000 ms",
        ),
        (
            "max_step_jump",
            node_keys::MAX_STEP_JUMP,
            f64::from(settings.max_step_jump),
            "1 or more steps",
        ),
        (
            "housekeeping_every",
            node_keys::HOUSEKEEPING_EVERY,
            f64::from(settings.housekeeping_every),
            "0 (off) or more steps",
        ),
    ];
    let mut scratch = settings.node_config();
    for (name, key, value, range) in uploaded {
        if node_keys::set(&mut scratch, key, value).is_err() {
            let shown = if name.ends_with("_ms") {
                value * 1000.0
            } else {
                value
            };
            return Err(LinkError::Inject {
                key: name.to_owned(),
                value: shown.to_string(),
                expected: format!("what the node accepts: {range}"),
            });
        }
    }
    Ok((settings, faults))
}

/// The program that runs the node for `--link pipe`, and the arguments that select it:
/// `$CONTROLLER_NODE` when set; else this very executable when it is `sim-host` (its `node`
/// subcommand: nothing else to build or find); else a `controller-node` executable next to
/// the running one or in its parent folder (test executables live in `deps/`).
pub fn find_node() -> Result<(PathBuf, Vec<String>), LinkError> {
    if let Some(p) = std::env::var_os("CONTROLLER_NODE") {
        return Ok((PathBuf::from(p), Vec::new()));
    }
    let exe = std::env::current_exe().map_err(|e| LinkError::io("this executable", e))?;
    if exe.file_stem().is_some_and(|s| s == "sim-host") {
        return Ok((exe, vec!["node".to_owned()]));
    }
    let name = format!("controller-node{}", std::env::consts::EXE_SUFFIX);
    let mut dir = exe.parent();
    for _ in 0..2 {
        if let Some(d) = dir {
            let candidate = d.join(&name);
            if candidate.is_file() {
                return Ok((candidate, Vec::new()));
            }
            dir = d.parent();
        }
    }
    Err(LinkError::NodeNotFound { name, next_to: exe })
}

fn steps_of(scenario: &Scenario) -> u64 {
    (scenario.duration / scenario.controller.dt).round() as u64 + 1
}

/// Opens a loopback link (a [`controller_node::Node`] in this process on the simulated
/// clock), with explicit settings.
pub fn open_loopback(
    options: &LinkOptions,
    mut settings: Settings,
    faults: inject::Faults,
    scenario: &Scenario,
) -> Result<HostLink<Loopback>, LinkError> {
    settings.steps = steps_of(scenario);
    if faults.delay > 0.0 && faults.delay_ms > 0.0 {
        // Refused rather than run meaninglessly: every request would be answered only
        // after the host had given it up.
        return Err(LinkError::DelayOnLoopback);
    }
    let transport = Loopback::new(settings.node_config())?;
    connect("loopback", transport, options, settings, faults, scenario)
}

/// Opens a byte-stream link (pipe, tcp, serial), with explicit settings.
pub fn open_stream(
    options: &LinkOptions,
    mut settings: Settings,
    faults: inject::Faults,
    scenario: &Scenario,
) -> Result<HostLink<Stream>, LinkError> {
    settings.steps = steps_of(scenario);
    let (name, transport) = match &options.spec {
        LinkSpec::Pipe => {
            let (node, mut args) = match &settings.node {
                Some(p) => (p.clone(), Vec::new()),
                None => find_node()?,
            };
            args.extend([
                "--stdio".to_owned(),
                "--watchdog-ms".to_owned(),
                settings.watchdog_ms.to_string(),
                "--telemetry-every".to_owned(),
                settings.telemetry_every.to_string(),
                "--heartbeat-ms".to_owned(),
                settings.heartbeat_ms.to_string(),
            ]);
            ("pipe".to_owned(), Stream::spawn(&node, &args)?)
        }
        LinkSpec::Tcp(addr) => (format!("tcp:{addr}"), Stream::tcp(addr)?),
        LinkSpec::Serial(path) => (
            format!("serial:{}", path.display()),
            Stream::serial(path, settings.baud)?,
        ),
        LinkSpec::Qemu(elf) => (
            format!("qemu:{}", elf.display()),
            Stream::qemu(
                elf,
                options
                    .record
                    .as_ref()
                    .map(|r| r.with_extension("defmt"))
                    .as_deref(),
            )?,
        ),
        other => {
            return Err(LinkError::NotAStream {
                spec: format!("{other:?}"),
            })
        }
    };
    connect(&name, transport, options, settings, faults, scenario)
}

/// Wraps a transport in a host link and runs the handshake and configuration upload.
fn connect<T: Transport>(
    name: &str,
    transport: T,
    options: &LinkOptions,
    settings: Settings,
    faults: inject::Faults,
    scenario: &Scenario,
) -> Result<HostLink<T>, LinkError> {
    // The flight suite's navigation tuning goes up with the rest of the configuration.
    let mut config = scenario.controller;
    if scenario.flight.enabled {
        config.nav = scenario.flight.nav_config(&config.nav, config.dt);
    }
    let mut link = HostLink::new(
        name,
        transport,
        settings,
        options.paced,
        Injector::new(faults),
        options.record.as_deref(),
        config,
    )?;
    link.setup()?;
    Ok(link)
}

/// Opens the link for a scenario (uploading its controller configuration).
pub fn open(
    options: &LinkOptions,
    scenario: &Scenario,
) -> Result<Option<Box<dyn Link>>, LinkError> {
    let (settings, faults) = parse_inject(options.inject.as_deref(), &options.spec, options.paced)?;
    match options.spec {
        LinkSpec::InProcess => {
            if options.inject.is_some() || options.record.is_some() || options.paced {
                return Err(LinkError::NeedsLink);
            }
            Ok(None)
        }
        LinkSpec::Loopback => Ok(Some(Box::new(open_loopback(
            options, settings, faults, scenario,
        )?))),
        _ => Ok(Some(Box::new(open_stream(
            options, settings, faults, scenario,
        )?))),
    }
}
