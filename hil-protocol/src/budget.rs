//! UART link budget at the 1 kHz control rate.
//!
//! Each direction of the full-duplex 2 Mbaud 8N1 UART carries 200 bytes per
//! 1 ms step; a periodic frame may use at most 70 % of that (30 % margin).
//! COBS adds exactly one byte to every frame of this protocol and the
//! delimiter one more, so wire lengths are constants; on the line each frame
//! also costs the flush `0x00` sent before it ([`FLUSH_LEN`]).

use crate::frame::wire_len;
use crate::message::{
    ACTUATOR_F32_LEN, ACTUATOR_F64_LEN, HEARTBEAT_LEN, SENSOR_F32_LEN, SENSOR_F64_LEN,
    TELEMETRY_LEN,
};

/// UART line rate (bit/s).
pub const UART_BAUD: usize = 2_000_000;
/// Bits per byte on the line: start + 8 data + stop (8N1).
pub const BITS_PER_BYTE: usize = 10;
/// Control step rate (Hz).
pub const STEP_RATE_HZ: usize = 1_000;
/// Line capacity per direction per step (bytes).
pub const BYTES_PER_STEP: usize = UART_BAUD / BITS_PER_BYTE / STEP_RATE_HZ;
/// Required margin (percent of the line capacity kept free).
pub const MARGIN_PERCENT: usize = 30;
/// Bytes per direction per step that periodic traffic may use.
pub const BUDGET_BYTES_PER_STEP: usize = BYTES_PER_STEP * (100 - MARGIN_PERCENT) / 100;

/// The `0x00` both ends send before every frame (PROTOCOL.md §2), so a frame whose
/// delimiter was lost costs only itself.
pub const FLUSH_LEN: usize = 1;

/// Bytes a frame of `payload_len` occupies on the line: its wire length and the flush.
pub const fn line_len(payload_len: usize) -> usize {
    wire_len(payload_len) + FLUSH_LEN
}

/// SensorFrameF32 on the wire (bytes).
pub const SENSOR_F32_WIRE_LEN: usize = wire_len(SENSOR_F32_LEN);
/// SensorFrameF64 on the wire (bytes).
pub const SENSOR_F64_WIRE_LEN: usize = wire_len(SENSOR_F64_LEN);
/// ActuatorCommandF32 on the wire (bytes).
pub const ACTUATOR_F32_WIRE_LEN: usize = wire_len(ACTUATOR_F32_LEN);
/// ActuatorCommandF64 on the wire (bytes).
pub const ACTUATOR_F64_WIRE_LEN: usize = wire_len(ACTUATOR_F64_LEN);
/// Telemetry on the wire (bytes).
pub const TELEMETRY_WIRE_LEN: usize = wire_len(TELEMETRY_LEN);
/// Heartbeat on the wire (bytes).
pub const HEARTBEAT_WIRE_LEN: usize = wire_len(HEARTBEAT_LEN);

/// Whether a per-step load of `bytes` keeps the 30 % margin.
pub const fn fits_budget(bytes: usize) -> bool {
    bytes <= BUDGET_BYTES_PER_STEP
}

/// Smallest telemetry decimation (one Telemetry every N steps) for which the
/// controller -> host average load (ActuatorCommandF32 every step plus
/// Telemetry every N) stays within the budget.
pub const MIN_TELEMETRY_DECIMATION: usize =
    line_len(TELEMETRY_LEN).div_ceil(BUDGET_BYTES_PER_STEP - line_len(ACTUATOR_F32_LEN));

// The f32 periodic frames are the UART configuration: refuse to build otherwise.
const _: () = assert!(fits_budget(line_len(SENSOR_F32_LEN)));
const _: () = assert!(fits_budget(line_len(ACTUATOR_F32_LEN)));
const _: () = assert!(fits_budget(line_len(crate::message::FLIGHT_F32_LEN)));
// The navigation's estimate follows an f32 answer within one step of line time.
const _: () = assert!(
    line_len(ACTUATOR_F32_LEN) + line_len(crate::message::NAVIGATION_LEN) <= BYTES_PER_STEP
);
