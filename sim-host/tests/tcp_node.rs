//! `controller-node --tcp-listen`: each connection its own session (a new connection must
//! Hello before anything is answered, whatever the previous one did) and an idle timeout,
//! so that one silent client cannot hold the node (issue 17, docs/PROTOCOL.md §15).

use std::io::{BufRead, BufReader, Read, Write};
use std::net::TcpStream;
use std::process::{Child, Command, Stdio};
use std::time::{Duration, Instant};

use hil_protocol::{
    ConfigCommit, Decoder, Encoder, Hello, Message, Mode as WireMode, NackReason, Role,
    SensorFrame, MAX_WIRE_FRAME_LEN, PROTOCOL_VERSION,
};

const NODE: &str = env!("CARGO_BIN_EXE_controller-node");

type R = Result<(), String>;

/// The node on a port the OS chose; killed on drop.
struct NodeProc(Child, u16);

impl Drop for NodeProc {
    fn drop(&mut self) {
        let _ = self.0.kill();
        let _ = self.0.wait();
    }
}

/// Starts the node on `127.0.0.1:0` and reads the port it bound from its log line
/// ("listening on ADDR"): no port is released for it and no probe connection is made, so
/// neither another test nor the probe itself can take the node's first session.
fn start_node(extra: &[&str]) -> Result<NodeProc, String> {
    let mut child = Command::new(NODE)
        .args([
            "--tcp-listen",
            "127.0.0.1:0",
            "--heartbeat-ms",
            "0",
            "--telemetry-every",
            "0",
        ])
        .args(extra)
        .stdin(Stdio::null())
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .map_err(|e| e.to_string())?;
    let stderr = child.stderr.take().ok_or("no stderr")?;
    let (tx, rx) = std::sync::mpsc::channel::<u16>();
    // Reads the log to its end, so that the node never blocks on a full pipe.
    std::thread::spawn(move || {
        for line in BufReader::new(stderr).lines().map_while(Result::ok) {
            if let Some(port) = line
                .split("listening on ")
                .nth(1)
                .and_then(|a| a.rsplit(':').next())
                .and_then(|p| p.trim().parse().ok())
            {
                let _ = tx.send(port);
            }
        }
    });
    match rx.recv_timeout(Duration::from_secs(20)) {
        Ok(port) => Ok(NodeProc(child, port)),
        Err(_) => {
            let _ = child.kill();
            let _ = child.wait();
            Err("the node never said where it listens".into())
        }
    }
}

struct Client {
    s: TcpStream,
    enc: Encoder,
    dec: Decoder,
}

impl Client {
    fn connect(port: u16) -> Result<Self, String> {
        let s = TcpStream::connect(("127.0.0.1", port)).map_err(|e| e.to_string())?;
        s.set_read_timeout(Some(Duration::from_millis(50)))
            .map_err(|e| e.to_string())?;
        Ok(Self {
            s,
            enc: Encoder::new(),
            dec: Decoder::new(),
        })
    }
    fn send(&mut self, m: &Message) -> R {
        let mut buf = [0u8; MAX_WIRE_FRAME_LEN];
        let n = self.enc.encode(m, &mut buf).map_err(|e| format!("{e:?}"))?;
        self.s.write_all(&buf[..n]).map_err(|e| e.to_string())
    }
    /// Every message received within `wait`.
    fn receive(&mut self, wait: Duration) -> Vec<Message> {
        let mut out = Vec::new();
        let start = Instant::now();
        let mut buf = [0u8; 4096];
        while start.elapsed() < wait {
            match self.s.read(&mut buf) {
                Ok(0) => break,
                Ok(n) => out.extend(
                    self.dec
                        .push(&buf[..n])
                        .filter_map(Result::ok)
                        .map(|f| f.message),
                ),
                Err(_) => {}
            }
        }
        out
    }
    fn hello(&mut self) -> R {
        self.send(&Message::Hello(Hello {
            protocol_version: PROTOCOL_VERSION,
            role: Role::Host,
            capabilities: 0,
            build_id: 0,
            dictionary: Some(hil_protocol::DICTIONARY_HASH),
        }))
    }
}

fn sensor(k: u32) -> Message {
    let q0 = sim_core::scenario::Scenario::default().initial.q();
    Message::SensorFrameF64(SensorFrame {
        k,
        q: q0.into(),
        qd: [0.0; 9],
        fe: 0.0,
    })
}

#[test]
fn a_new_connection_starts_a_fresh_session_and_must_hello_first() -> R {
    let node = start_node(&["--watchdog-ms", "0"])?;
    // The first host opens a session, commits and enables the controller.
    let mut a = Client::connect(node.1)?;
    a.hello()?;
    a.send(&Message::ConfigCommit(ConfigCommit { count: 0 }))?;
    let m = a.receive(Duration::from_millis(500));
    if !matches!(m.as_slice(), [Message::HelloAck(_), Message::ConfigAck(_)]) {
        return Err(format!("first session: {m:?}"));
    }
    a.send(&sensor(0))?;
    let m = a.receive(Duration::from_millis(300));
    // The answer, then what the line allows (docs/PROTOCOL.md 9): the telemetry when due,
    // the housekeeping of step k = 0 (every 1000 steps by default), an event if room is left.
    let records = |m: &Message| {
        matches!(
            m,
            Message::Event(_) | Message::Housekeeping(_) | Message::Telemetry(_)
        )
    };
    if !matches!(m.first(), Some(Message::ActuatorCommandF64(_)))
        || !m[1..].iter().all(records)
        || !m
            .iter()
            .any(|x| matches!(x, Message::Housekeeping(h) if h.steps == 1))
    {
        return Err(format!("first session's frame: {m:?}"));
    }
    drop(a);
    // The next connection, with no Hello: its mode command and its frames are refused.
    let mut b = Client::connect(node.1)?;
    b.send(&Message::ModeCommand(WireMode::Enable))?;
    b.send(&sensor(1))?;
    let m = b.receive(Duration::from_millis(800));
    let refused =
        |m: &Message| matches!(m, Message::Nack(n) if n.reason == NackReason::NotInThisMode);
    if m.len() != 2 || !m.iter().all(refused) {
        return Err(format!(
            "a connection without Hello was answered: {m:?} (expected two Nack NotInThisMode)"
        ));
    }
    // After its own Hello and commit it is served from step 0.
    b.hello()?;
    b.send(&Message::ConfigCommit(ConfigCommit { count: 0 }))?;
    b.send(&sensor(0))?;
    let mut m = b.receive(Duration::from_millis(500));
    m.retain(|x| !records(x));
    if !matches!(
        m.as_slice(),
        [Message::HelloAck(_), Message::ConfigAck(_), Message::ActuatorCommandF64(a)] if a.k == 0
    ) {
        return Err(format!("second session: {m:?}"));
    }
    Ok(())
}

#[test]
fn a_silent_client_is_dropped_after_the_idle_timeout() -> R {
    let node = start_node(&["--idle-timeout-ms", "500"])?;
    // The node's idle clock starts when it accepts the silent client, never before this.
    let silent_at = Instant::now();
    let _silent = Client::connect(node.1)?;
    std::thread::sleep(Duration::from_millis(100));
    // A real host behind it gets its HelloAck once the silent one is dropped.
    let mut host = Client::connect(node.1)?;
    let start = Instant::now();
    let mut answered = false;
    while start.elapsed() < Duration::from_secs(5) && !answered {
        host.hello()?;
        answered = host
            .receive(Duration::from_millis(200))
            .iter()
            .any(|m| matches!(m, Message::HelloAck(_)));
    }
    if !answered {
        return Err("a silent client held the node for 5 s".into());
    }
    // A lower bound no scheduling delay can break: the silent client is dropped 500 ms or
    // more after it connected, and only then is the host served.
    let waited = silent_at.elapsed();
    if waited < Duration::from_millis(500) {
        return Err(format!(
            "answered {waited:?} after the silent client connected: before the idle timeout"
        ));
    }
    Ok(())
}
