//! What the node did: one saturating counter per event.

/// What the node did, one saturating counter per event.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct NodeCounters {
    /// Hello frames answered with HelloAck.
    pub hellos: u32,
    /// Hello frames refused (version mismatch).
    pub version_mismatches: u32,
    /// Hello frames refused for another dictionary (hash differs from
    /// [`hil_protocol::DICTIONARY_HASH`]): answered HelloAck with this node's hash, no
    /// session opened.
    pub dictionary_mismatches: u32,
    /// Sensor frames with a new `k`: controller steps.
    pub steps: u32,
    /// Sensor frames repeating the last `k`: the cached answer was sent again.
    pub repeats: u32,
    /// Sensor frames older than the last `k`: ignored.
    pub stale: u32,
    /// Sensor frames refused before Hello and a committed configuration (Nack NotInThisMode).
    pub unconfigured: u32,
    /// Sensor frames refused for an implausible step index (Nack OutOfRange).
    pub implausible_k: u32,
    /// Frames repeating the previous sequence number (link duplicates): ignored.
    pub duplicates: u32,
    /// Configuration entries staged.
    pub config_entries: u32,
    /// ConfigAck sent.
    pub config_acks: u32,
    /// Nack sent (any reason).
    pub nacks: u32,
    /// Configurations applied.
    pub commits: u32,
    /// Mode commands applied.
    pub mode_commands: u32,
    /// Frames of a type the node does not accept (Nack Unsupported or ignored).
    pub unsupported: u32,
    /// ActuatorCommand frames sent (repeats included).
    pub actuator_sent: u32,
    /// Telemetry frames sent.
    pub telemetry_sent: u32,
    /// Heartbeat frames sent.
    pub heartbeats_sent: u32,
    /// Housekeeping frames sent.
    pub housekeeping_sent: u32,
    /// Event frames sent (each drained from the controller's queue).
    pub events_sent: u32,
    /// Navigation frames sent (after a flight step's telemetry).
    pub navigation_sent: u32,
    /// Watchdog trips.
    pub watchdog_trips: u32,
    /// Frames that could not be encoded (a defect if non-zero).
    pub encode_errors: u32,
}

pub(crate) fn inc(c: &mut u32) {
    *c = c.saturating_add(1);
}
