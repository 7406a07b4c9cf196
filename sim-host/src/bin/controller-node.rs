//! `controller-node`: the no_std controller behind the HIL link protocol, as a std
//! process: the same `controller_node::Node` the firmware runs, minus the UART driver.
//!
//! Transports: `--stdio` (stdin/stdout: `sim-host run --link pipe` starts it so),
//! `--tcp-listen ADDR` (one host at a time; the node survives disconnects, its watchdog
//! trips meanwhile) or `--serial PATH`. Logs go to stderr only.

use std::io::Write;
use std::process::ExitCode;
use std::sync::mpsc::{Receiver, RecvTimeoutError};
use std::time::{Duration, Instant};

use clap::Parser;
use controller::{Config, Mode};
use controller_node::{Node, NodeConfig};

/// Runs the controller behind the HIL link protocol (docs/PROTOCOL.md).
#[derive(Parser, Debug)]
#[command(version, about)]
struct Cli {
    /// Talk over stdin/stdout.
    #[arg(long)]
    stdio: bool,
    /// Listen on TCP (e.g. 127.0.0.1:5000) and serve one host at a time.
    #[arg(long)]
    tcp_listen: Option<String>,
    /// Talk over a serial device (set to raw mode with stty when available).
    #[arg(long)]
    serial: Option<std::path::PathBuf>,
    /// Serial line rate.
    #[arg(long, default_value_t = 2_000_000)]
    baud: u32,
    /// Sensor watchdog (ms of wall-clock time; 0 = off).
    #[arg(long, default_value_t = 5.0)]
    watchdog_ms: f64,
    /// Telemetry every N steps (0 = off).
    #[arg(long, default_value_t = 10)]
    telemetry_every: u32,
    /// Heartbeat period (ms; 0 = on events only).
    #[arg(long, default_value_t = 1000.0)]
    heartbeat_ms: f64,
    /// Refuse the f64 frames (as a UART build would).
    #[arg(long)]
    f32_only: bool,
    /// TCP: exit after the first session.
    #[arg(long)]
    once: bool,
}

struct Logger {
    mode: Mode,
    trips: u32,
    commits: u32,
    nacks: u32,
    hellos: u32,
}

impl Logger {
    fn new() -> Self {
        Self {
            mode: Mode::Standby,
            trips: 0,
            commits: 0,
            nacks: 0,
            hellos: 0,
        }
    }
    fn log(&mut self, node: &Node<f64>) {
        let c = node.counters();
        if c.hellos != self.hellos {
            self.hellos = c.hellos;
            eprintln!("controller-node: session started (Hello)");
        }
        if c.commits != self.commits {
            self.commits = c.commits;
            eprintln!("controller-node: configuration committed");
        }
        if c.nacks != self.nacks {
            self.nacks = c.nacks;
            if let Some(e) = node.last_config_error() {
                eprintln!("controller-node: refused: {e}");
            }
        }
        if c.watchdog_trips != self.trips {
            self.trips = c.watchdog_trips;
            eprintln!(
                "controller-node: WATCHDOG: no sensor frame for {} ms after step {:?}: safe mode",
                node.node_config().watchdog_us as f64 / 1000.0,
                node.last_k()
            );
        }
        let mode = node.controller().mode();
        if mode != self.mode {
            eprintln!("controller-node: mode {:?} -> {mode:?}", self.mode);
            self.mode = mode;
        }
    }
}

/// Serves one byte stream until it closes.
fn serve(
    node: &mut Node<f64>,
    start: Instant,
    rx: &Receiver<Vec<u8>>,
    tx: &mut dyn Write,
    log: &mut Logger,
) -> Result<(), String> {
    let mut out: Vec<u8> = Vec::with_capacity(4096);
    loop {
        let now = || start.elapsed().as_micros() as u64;
        match rx.recv_timeout(Duration::from_millis(1)) {
            Ok(bytes) => {
                node.on_bytes(now(), &bytes, &mut |b: &[u8]| out.extend_from_slice(b));
                while let Ok(more) = rx.try_recv() {
                    node.on_bytes(now(), &more, &mut |b: &[u8]| out.extend_from_slice(b));
                }
            }
            Err(RecvTimeoutError::Timeout) => {
                node.tick(now(), &mut |b: &[u8]| out.extend_from_slice(b));
            }
            Err(RecvTimeoutError::Disconnected) => return Ok(()),
        }
        if !out.is_empty() {
            // One write per batch: a pipe write of <= 4096 bytes is atomic.
            tx.write_all(&out)
                .and_then(|()| tx.flush())
                .map_err(|e| format!("write: {e}"))?;
            out.clear();
        }
        log.log(node);
    }
}

fn run(cli: Cli) -> Result<(), String> {
    let node_cfg = NodeConfig {
        watchdog_us: (cli.watchdog_ms.max(0.0) * 1000.0).round() as u64,
        telemetry_every: cli.telemetry_every,
        heartbeat_every_us: (cli.heartbeat_ms.max(0.0) * 1000.0).round() as u64,
        f64_frames: !cli.f32_only,
        build_id: 0,
    };
    let mut node = Node::new(Config::<f64>::paper(), node_cfg).map_err(|e| e.to_string())?;
    let start = Instant::now();
    let mut log = Logger::new();
    let chosen = [cli.stdio, cli.tcp_listen.is_some(), cli.serial.is_some()]
        .iter()
        .filter(|b| **b)
        .count();
    if chosen != 1 {
        return Err("give exactly one of --stdio, --tcp-listen ADDR, --serial PATH".into());
    }
    eprintln!(
        "controller-node: watchdog {} ms, telemetry every {} steps, heartbeat {} ms",
        cli.watchdog_ms, cli.telemetry_every, cli.heartbeat_ms
    );
    if cli.stdio {
        let rx = sim_host::link::transport::reader_thread(std::io::stdin());
        let mut stdout = std::io::stdout().lock();
        serve(&mut node, start, &rx, &mut stdout, &mut log)?;
    } else if let Some(addr) = &cli.tcp_listen {
        let listener =
            std::net::TcpListener::bind(addr).map_err(|e| format!("bind {addr}: {e}"))?;
        eprintln!("controller-node: listening on {addr}");
        loop {
            let (stream, peer) = listener.accept().map_err(|e| e.to_string())?;
            eprintln!("controller-node: host {peer} connected");
            let _ = stream.set_nodelay(true);
            let rx = sim_host::link::transport::reader_thread(
                stream.try_clone().map_err(|e| e.to_string())?,
            );
            let mut w = stream;
            if let Err(e) = serve(&mut node, start, &rx, &mut w, &mut log) {
                eprintln!("controller-node: {e}");
            }
            eprintln!("controller-node: host {peer} disconnected");
            if cli.once {
                break;
            }
        }
    } else if let Some(path) = &cli.serial {
        sim_host::link::transport::configure_serial(path, cli.baud);
        let f = std::fs::OpenOptions::new()
            .read(true)
            .write(true)
            .open(path)
            .map_err(|e| format!("{}: {e}", path.display()))?;
        let rx =
            sim_host::link::transport::reader_thread(f.try_clone().map_err(|e| e.to_string())?);
        let mut w = f;
        serve(&mut node, start, &rx, &mut w, &mut log)?;
    }
    let c = node.counters();
    let d = node.decoder_counters();
    eprintln!(
        "controller-node: done: {} steps, {} repeats, {} stale, {} watchdog trips; rx {} frames ok, {} rejected",
        c.steps,
        c.repeats,
        c.stale,
        c.watchdog_trips,
        d.frames_ok,
        d.rejected()
    );
    Ok(())
}

fn main() -> ExitCode {
    match run(Cli::parse()) {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("controller-node: {e}");
            ExitCode::from(2)
        }
    }
}
