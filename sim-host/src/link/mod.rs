//! The closed loop across a link: the controller at the other end of a byte stream
//! (another process, a TCP peer, a serial device, QEMU), speaking `hil-protocol`.

use std::path::PathBuf;

use crate::closed_loop::Endpoint;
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
}

impl std::str::FromStr for LinkSpec {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, String> {
        match s {
            "inproc" => Ok(LinkSpec::InProcess),
            "loopback" => Ok(LinkSpec::Loopback),
            "pipe" => Ok(LinkSpec::Pipe),
            _ => {
                if let Some(addr) = s.strip_prefix("tcp:") {
                    Ok(LinkSpec::Tcp(addr.to_owned()))
                } else if let Some(path) = s.strip_prefix("serial:") {
                    Ok(LinkSpec::Serial(PathBuf::from(path)))
                } else {
                    Err(format!(
                        "--link `{s}`: expected inproc, loopback, pipe, tcp:HOST:PORT or serial:PATH"
                    ))
                }
            }
        }
    }
}

/// Link options from the command line.
#[derive(Clone, Debug)]
pub struct LinkOptions {
    /// Where the controller is.
    pub spec: LinkSpec,
    /// Record the raw bytes of both directions to this file.
    pub record: Option<PathBuf>,
    /// Fault injection specification (e.g. `corrupt=0.01,seed=7`).
    pub inject: Option<String>,
    /// Paced real time instead of lockstep.
    pub paced: bool,
}

/// An open link to a controller: an [`Endpoint`] plus what it saw.
pub trait Link: Endpoint {
    /// A human-readable report of the link (frames, errors, injected faults).
    fn report(&self) -> String;
}

/// Opens the link for a scenario (uploading its controller configuration).
pub fn open(options: &LinkOptions, scenario: &Scenario) -> Result<Option<Box<dyn Link>>, String> {
    let _ = scenario;
    match options.spec {
        LinkSpec::InProcess => Ok(None),
        _ => Err(format!("--link {:?} is not available yet", options.spec)),
    }
}
