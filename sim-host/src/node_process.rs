//! The controller node as a std process (`controller-node`, and `sim-host node`): the
//! no_std controller behind the HIL link protocol, the same `controller_node::Node` the
//! firmware runs, minus the UART driver.
//!
//! Transports: `--stdio` (stdin/stdout: `sim-host run --link pipe` starts it so),
//! `--tcp-listen ADDR` (one host at a time, each connection its own session on a fresh
//! node, dropped after `--idle-timeout-ms` of silence) or `--serial PATH`. Logs go to
//! stderr only.
//!
//! Input is read through a bounded queue ([`sim_core::link::transport::QUEUED_CHUNKS`]) and
//! handed to the node at most [`sim_core::link::transport::RECV_MAX`] bytes per turn, so a
//! flood (`/dev/zero` on stdin) holds the memory to that and the watchdog still ticks.

use std::io::Write;
use std::sync::mpsc::{Receiver, RecvTimeoutError};
use std::time::{Duration, Instant};

use controller::{Config, Mode};
use controller_node::{Node, NodeConfig};

use crate::console::warn;
use crate::error::NodeError;
use sim_core::link::transport::{drain_bounded, reader_thread};

/// The longest watchdog or heartbeat period (ms): one hour.
pub const MAX_PERIOD_MS: f64 = 3_600_000.0;

/// Runs the controller behind the HIL link protocol (docs/PROTOCOL.md).
#[derive(clap::Args, Debug, Clone)]
pub struct NodeArgs {
    /// Talk over stdin/stdout.
    #[arg(long)]
    pub stdio: bool,
    /// Listen on TCP (e.g. 127.0.0.1:5000) and serve one host at a time.
    #[arg(long)]
    pub tcp_listen: Option<String>,
    /// Talk over a serial device (set to raw mode with stty when available).
    #[arg(long)]
    pub serial: Option<std::path::PathBuf>,
    /// Serial line rate.
    #[arg(long, default_value_t = 2_000_000)]
    pub baud: u32,
    /// Sensor watchdog (ms of wall-clock time, 0 to 3600000; 0 = off). This and the next
    /// three are the node's built-in settings: a host uploads its own with the
    /// configuration (PROTOCOL.md §15.2), each Hello restores these.
    #[arg(long, default_value_t = 5.0)]
    pub watchdog_ms: f64,
    /// Telemetry every N steps (0 = off).
    #[arg(long, default_value_t = 10)]
    pub telemetry_every: u32,
    /// Heartbeat period (ms, 0 to 3600000; 0 = on events only).
    #[arg(long, default_value_t = 1000.0)]
    pub heartbeat_ms: f64,
    /// Largest accepted advance of the sensor step index (steps; PROTOCOL.md §15.3).
    #[arg(long, default_value_t = controller_node::DEFAULT_MAX_STEP_JUMP)]
    pub max_step_jump: u32,
    /// The controller's housekeeping record every N steps (0 = off).
    #[arg(long, default_value_t = controller_node::DEFAULT_HOUSEKEEPING_EVERY)]
    pub housekeeping_every: u32,
    /// Refuse the f64 frames (as a UART build would).
    #[arg(long)]
    pub f32_only: bool,
    /// TCP: exit after the first session.
    #[arg(long)]
    pub once: bool,
    /// TCP: close a connection that sent nothing for this long (ms, 0 to 3600000; 0 =
    /// never), so that a silent client cannot hold the node from the next host.
    #[arg(long, default_value_t = 5000.0)]
    pub idle_timeout_ms: f64,
}

struct Logger {
    mode: Mode,
    trips: u32,
    commits: u32,
    nacks: u32,
    hellos: u32,
    dictionary_mismatches: u32,
    refused: u32,
}

impl Logger {
    fn new() -> Self {
        Self {
            mode: Mode::Standby,
            trips: 0,
            commits: 0,
            nacks: 0,
            hellos: 0,
            dictionary_mismatches: 0,
            refused: 0,
        }
    }
    fn log(&mut self, node: &Node<f64>) {
        let c = node.counters();
        if c.hellos != self.hellos {
            self.hellos = c.hellos;
            warn("controller-node: session started (Hello)");
        }
        if c.dictionary_mismatches != self.dictionary_mismatches {
            self.dictionary_mismatches = c.dictionary_mismatches;
            warn(&format!(
                "controller-node: Hello refused: the host's dictionary differs from this node's {:#010x} (dictionary/dsr.toml; {} refused so far)",
                hil_protocol::DICTIONARY_HASH,
                c.dictionary_mismatches
            ));
        }
        if c.commits != self.commits {
            self.commits = c.commits;
            let n = node.node_config();
            warn(&format!(
                "controller-node: configuration committed (watchdog {} ms, telemetry every {} steps, heartbeat {} ms, max step jump {}, housekeeping every {} steps)",
                n.watchdog_us as f64 / 1000.0,
                n.telemetry_every,
                n.heartbeat_every_us as f64 / 1000.0,
                n.max_step_jump,
                n.housekeeping_every
            ));
        }
        let refused = c.unconfigured.saturating_add(c.implausible_k);
        if c.nacks != self.nacks {
            // Nacks other than refused sensor frames: a configuration was refused.
            if c.nacks - self.nacks > refused - self.refused {
                if let Some(e) = node.last_config_error() {
                    warn(&format!("controller-node: refused: {e}"));
                }
            }
            self.nacks = c.nacks;
        }
        if refused != self.refused {
            // The first refusal, then at 10, 100, 1000 ...: a refusing stream cannot flood the log.
            let decade = |n: u32| n.checked_ilog10();
            if self.refused == 0 || decade(refused) != decade(self.refused) {
                warn(&format!(
                    "controller-node: {refused} sensor frames refused ({} before Hello and a committed configuration, {} with an implausible step index; last step served {:?}, max step jump {})",
                    c.unconfigured,
                    c.implausible_k,
                    node.last_k(),
                    node.node_config().max_step_jump
                ));
            }
            self.refused = refused;
        }
        if c.watchdog_trips != self.trips {
            self.trips = c.watchdog_trips;
            warn(&format!(
                "controller-node: WATCHDOG: no sensor frame for {} ms after step {:?}: safe mode",
                node.node_config().watchdog_us as f64 / 1000.0,
                node.last_k()
            ));
        }
        let mode = node.controller().mode();
        if mode != self.mode {
            warn(&format!(
                "controller-node: mode {:?} -> {mode:?}",
                self.mode
            ));
            self.mode = mode;
        }
    }
}

/// Why [`serve`] stopped.
#[derive(Debug, PartialEq, Eq)]
enum End {
    /// The stream closed.
    Closed,
    /// Nothing was received for the idle timeout.
    Idle,
}

/// Serves one byte stream until it closes or, with `idle`, until it has been silent that
/// long.
fn serve(
    node: &mut Node<f64>,
    start: Instant,
    rx: &Receiver<Vec<u8>>,
    tx: &mut dyn Write,
    log: &mut Logger,
    idle: Option<Duration>,
) -> Result<End, NodeError> {
    let mut out: Vec<u8> = Vec::with_capacity(4096);
    let mut input: Vec<u8> = Vec::new();
    let mut heard = Instant::now();
    loop {
        let now = || start.elapsed().as_micros() as u64;
        if idle.is_some_and(|d| heard.elapsed() >= d) {
            return Ok(End::Idle);
        }
        match rx.recv_timeout(Duration::from_millis(1)) {
            Ok(bytes) => {
                heard = Instant::now();
                input.clear();
                input.extend_from_slice(&bytes);
                drain_bounded(rx, &mut input);
                node.on_bytes(now(), &input, &mut |b: &[u8]| out.extend_from_slice(b));
                // A flood must not starve the watchdog and heartbeats.
                node.tick(now(), &mut |b: &[u8]| out.extend_from_slice(b));
            }
            Err(RecvTimeoutError::Timeout) => {
                node.tick(now(), &mut |b: &[u8]| out.extend_from_slice(b));
            }
            Err(RecvTimeoutError::Disconnected) => return Ok(End::Closed),
        }
        if !out.is_empty() {
            tx.write_all(&out)
                .and_then(|()| tx.flush())
                .map_err(|source| NodeError::Io {
                    what: "write".into(),
                    source,
                })?;
            out.clear();
        }
        log.log(node);
    }
}

fn period_us(flag: &'static str, ms: f64) -> Result<u64, NodeError> {
    if (0.0..=MAX_PERIOD_MS).contains(&ms) {
        Ok((ms * 1000.0).round() as u64)
    } else {
        Err(NodeError::Flag {
            flag,
            value: ms.to_string(),
            expected: "milliseconds in [0, 3600000]",
        })
    }
}

/// Runs the node until its stream closes (stdio, serial) or for good (TCP).
pub fn run(cli: &NodeArgs) -> Result<(), NodeError> {
    let node_cfg = NodeConfig {
        watchdog_us: period_us("--watchdog-ms", cli.watchdog_ms)?,
        telemetry_every: cli.telemetry_every,
        heartbeat_every_us: period_us("--heartbeat-ms", cli.heartbeat_ms)?,
        max_step_jump: cli.max_step_jump,
        housekeeping_every: cli.housekeeping_every,
        f64_frames: !cli.f32_only,
        build_id: 0,
    };
    if cli.baud == 0 {
        return Err(NodeError::Flag {
            flag: "--baud",
            value: "0".into(),
            expected: "a rate > 0",
        });
    }
    let chosen = [cli.stdio, cli.tcp_listen.is_some(), cli.serial.is_some()]
        .iter()
        .filter(|b| **b)
        .count();
    if chosen != 1 {
        return Err(NodeError::Transport);
    }
    let idle = period_us("--idle-timeout-ms", cli.idle_timeout_ms)?;
    let idle = (idle > 0).then(|| Duration::from_micros(idle));
    let fresh = || Node::new(Config::<f64>::paper(), node_cfg).map_err(NodeError::Config);
    let mut node = fresh()?;
    let start = Instant::now();
    let mut log = Logger::new();
    warn(&format!(
        "controller-node: watchdog {} ms, telemetry every {} steps, heartbeat {} ms",
        cli.watchdog_ms, cli.telemetry_every, cli.heartbeat_ms
    ));
    if cli.stdio {
        let rx = reader_thread(std::io::stdin());
        let mut stdout = std::io::stdout().lock();
        serve(&mut node, start, &rx, &mut stdout, &mut log, None)?;
    } else if let Some(addr) = &cli.tcp_listen {
        let listener = std::net::TcpListener::bind(addr).map_err(|source| NodeError::Bind {
            addr: addr.clone(),
            source,
        })?;
        // The bound address, so that a caller may ask for port 0 and read the port the OS
        // chose (no probe connection, no race for a released port).
        let bound = listener
            .local_addr()
            .map_or_else(|_| addr.clone(), |a| a.to_string());
        warn(&format!("controller-node: listening on {bound}"));
        loop {
            // A connection that fails before it is served (reset before accept, out of file
            // descriptors) ends that connection, never the node: logged, and the next one is
            // awaited after a pause that bounds the retry rate.
            let accepted = listener
                .accept()
                .and_then(|(s, peer)| s.try_clone().map(|r| (s, r, peer)));
            let (stream, reader, peer) = match accepted {
                Ok(c) => c,
                Err(e) => {
                    warn(&format!("controller-node: accept failed: {e}"));
                    std::thread::sleep(Duration::from_millis(10));
                    continue;
                }
            };
            warn(&format!("controller-node: host {peer} connected"));
            let _ = stream.set_nodelay(true);
            let rx = reader_thread(reader);
            // Each connection its own session: a fresh node (Closed, the built-in
            // settings), so a new connection must Hello before anything is answered and
            // cannot fly on with what the previous one set up (PROTOCOL.md §15).
            node = fresh()?;
            log = Logger::new();
            let mut w = stream;
            match serve(&mut node, start, &rx, &mut w, &mut log, idle) {
                Ok(End::Closed) => warn(&format!("controller-node: host {peer} disconnected")),
                Ok(End::Idle) => warn(&format!(
                    "controller-node: host {peer} silent for {} ms: disconnected",
                    cli.idle_timeout_ms
                )),
                Err(e) => warn(&format!("controller-node: host {peer}: {e}")),
            }
            // Unblocks the reader thread, which ends with the connection.
            let _ = w.shutdown(std::net::Shutdown::Both);
            if cli.once {
                break;
            }
        }
    } else if let Some(path) = &cli.serial {
        sim_core::link::transport::configure_serial(path, cli.baud);
        let f = std::fs::OpenOptions::new()
            .read(true)
            .write(true)
            .open(path)
            .map_err(|source| NodeError::Io {
                what: path.display().to_string(),
                source,
            })?;
        let rx = reader_thread(f.try_clone().map_err(|source| NodeError::Io {
            what: path.display().to_string(),
            source,
        })?);
        let mut w = f;
        serve(&mut node, start, &rx, &mut w, &mut log, None)?;
    }
    let c = node.counters();
    let d = node.decoder_counters();
    warn(&format!(
        "controller-node: done: {} steps, {} repeats, {} stale, {} refused, {} watchdog trips; rx {} frames ok, {} rejected",
        c.steps,
        c.repeats,
        c.stale,
        c.unconfigured.saturating_add(c.implausible_k),
        c.watchdog_trips,
        d.frames_ok,
        d.rejected()
    ));
    Ok(())
}
