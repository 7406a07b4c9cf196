//! The node's own settings, around the controller's.

/// Settings of the node around the controller.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct NodeConfig {
    /// Sensor watchdog: Safe when no new sensor frame arrived for this long (µs of
    /// [`Clock`](crate::Clock)); 0 = off. Armed by the first sensor frame after Hello or Reset.
    pub watchdog_us: u64,
    /// Telemetry every N steps (on `k % N == 0`); 0 = off.
    pub telemetry_every: u32,
    /// Heartbeat period (µs of [`Clock`](crate::Clock)); 0 = only on events (rejected frames, watchdog,
    /// a heartbeat from the host).
    pub heartbeat_every_us: u64,
    /// Plausible step index: a sensor frame is served only when its `k` is at most this
    /// many steps ahead of the last `k` served (of −1 for the first frame of a session, so
    /// the first `k` must be below it). A bigger jump means a host bug or a foreign
    /// stream, never a loss the host rides through: the controller's time is `k · dt`, and
    /// a jump to `k = 2³² − 1` would put it at the end of the mission in one step.
    pub max_step_jump: u32,
    /// The controller's housekeeping record every N steps (on `k % N == 0`); 0 = off.
    /// Events are sent as they come, at most [`crate::EVENTS_PER_STEP`] after each step.
    pub housekeeping_every: u32,
    /// Accept the f64 frame variants (a UART build may refuse them: Nack Unsupported).
    pub f64_frames: bool,
    /// Build identifier sent in HelloAck.
    pub build_id: u32,
}

impl Default for NodeConfig {
    fn default() -> Self {
        Self {
            watchdog_us: 5_000,
            telemetry_every: 10,
            heartbeat_every_us: 1_000_000,
            max_step_jump: DEFAULT_MAX_STEP_JUMP,
            housekeeping_every: DEFAULT_HOUSEKEEPING_EVERY,
            f64_frames: true,
            build_id: 0,
        }
    }
}

/// Default [`NodeConfig::housekeeping_every`]: 1000 steps (1 Hz at the paper's 1 kHz, the
/// rate of a cFS housekeeping request).
pub const DEFAULT_HOUSEKEEPING_EVERY: u32 = 1000;

/// Default [`NodeConfig::max_step_jump`]: 1000 steps (1 s at the paper's 1 kHz), ten
/// times the longest link cut the system tests ride through, far below a stage of the
/// mission (the first frame must have `k < 1000`: before the paper's motor start at 1.5 s).
pub const DEFAULT_MAX_STEP_JUMP: u32 = 1000;
