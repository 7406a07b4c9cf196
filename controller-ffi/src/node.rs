//! The controller node (HIL link protocol) for C programs.

use core::ffi::c_void;
use core::mem::{align_of, size_of};

use crate::config::{build_config, config_error, report};
use crate::controller::mode_code;
use crate::status::*;
use crate::types::*;

/// Settings of the protocol node around the controller (`controller_node::NodeConfig`).
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct dsr_node_config {
    /// Sensor watchdog (µs of the caller's clock): Safe when no new sensor frame arrived
    /// for this long; 0 = off.
    pub watchdog_us: u64,
    /// Heartbeat period (µs); 0 = only on events.
    pub heartbeat_every_us: u64,
    /// Telemetry frame every N steps; 0 = off.
    pub telemetry_every: u32,
    /// Nonzero: accept the f64 frame variants.
    pub f64_frames: u32,
    /// Build identifier sent in HelloAck.
    pub build_id: u32,
    /// Zero.
    pub reserved: u32,
}

/// What the node did (saturating counters; a subset of `controller_node::NodeCounters`).
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct dsr_node_counters {
    /// Hello frames answered.
    pub hellos: u32,
    /// Controller steps (sensor frames with a new `k`).
    pub steps: u32,
    /// Retransmitted sensor frames answered from the cache.
    pub repeats: u32,
    /// Configurations applied.
    pub commits: u32,
    /// Nack frames sent.
    pub nacks: u32,
    /// Watchdog trips.
    pub watchdog_trips: u32,
    /// Frames received intact.
    pub frames_ok: u32,
    /// Frames rejected by the decoder (CRC, framing, length).
    pub frames_rejected: u32,
    /// Mode after the last event, `DSR_MODE_*`.
    pub mode: u32,
    /// Zero.
    pub reserved: u32,
}

/// Receives each outgoing frame (already COBS-framed, `len` bytes): write it to the link.
/// Called from inside `dsr_node_on_bytes_f64` / `dsr_node_tick_f64`.
pub type dsr_write_fn =
    Option<unsafe extern "C" fn(ctx: *mut c_void, bytes: *const u8, len: usize)>;

/// Opaque protocol node (double-precision controller), in caller storage.
#[derive(Debug)]
#[allow(dead_code)] // only ever reached through the handle pointer
pub struct dsr_node_f64(NodeHandle);

#[repr(C)]
#[derive(Debug)]
struct NodeHandle {
    magic: u64,
    node: controller_node::Node<f64>,
}

/// "DSRNODE" + "6".
const MAGIC_NODE_F64: u64 = 0x4453_524E_4F44_4536;

/// Bytes of storage a protocol node needs.
#[no_mangle]
pub extern "C" fn dsr_node_storage_size_f64() -> usize {
    size_of::<NodeHandle>()
}

/// Alignment (bytes) that node storage must have.
#[no_mangle]
pub extern "C" fn dsr_node_storage_align_f64() -> usize {
    align_of::<NodeHandle>()
}

/// Builds a protocol node (docs/PROTOCOL.md §15) in `storage`: the controller from `cfg`
/// (the host may replace it over the link with ConfigSet/Commit), in Standby.
///
/// # Safety
/// As `dsr_init_f64`; `node_cfg` null or readable.
#[no_mangle]
pub unsafe extern "C" fn dsr_node_init_f64(
    storage: *mut c_void,
    storage_size: usize,
    cfg: *const dsr_config,
    node_cfg: *const dsr_node_config,
    err: *mut dsr_config_error,
    out: *mut *mut dsr_node_f64,
) -> dsr_status {
    let run = || -> Result<dsr_status, dsr_status> {
        check_ptr(out)?;
        check_ptr(cfg)?;
        check_ptr(node_cfg)?;
        let h = storage.cast::<NodeHandle>();
        check_ptr(h)?;
        if storage_size < size_of::<NodeHandle>() {
            return Err(DSR_E_STORAGE_TOO_SMALL);
        }
        // SAFETY: non-null and aligned (checked), readable per the contract.
        let (cfg, ncfg) = unsafe { (&*cfg, *node_cfg) };
        let config = match build_config::<f64>(cfg) {
            Ok(c) => c,
            Err((code, e)) => {
                // SAFETY: `err` is null or writable per the contract.
                unsafe { report(err, e) };
                return Err(code);
            }
        };
        let settings = controller_node::NodeConfig {
            watchdog_us: ncfg.watchdog_us,
            telemetry_every: ncfg.telemetry_every,
            heartbeat_every_us: ncfg.heartbeat_every_us,
            // Not in the C struct (v1): the built-in bound; a host's upload may set it
            // (node key 0xF003).
            max_step_jump: controller_node::DEFAULT_MAX_STEP_JUMP,
            // Not in the C struct (v1) either: the built-in rate; node key 0xF004.
            housekeeping_every: controller_node::DEFAULT_HOUSEKEEPING_EVERY,
            f64_frames: ncfg.f64_frames != 0,
            build_id: ncfg.build_id,
        };
        let node = match controller_node::Node::new(config, settings) {
            Ok(n) => n,
            Err(e) => {
                // SAFETY: as above.
                unsafe { report(err, config_error(&e)) };
                return Err(DSR_E_INVALID_CONFIG);
            }
        };
        // SAFETY: storage non-null, aligned and large enough (checked), owned by the caller.
        unsafe {
            core::ptr::write(
                h,
                NodeHandle {
                    magic: MAGIC_NODE_F64,
                    node,
                },
            );
            core::ptr::write(out, storage.cast::<dsr_node_f64>());
        }
        Ok(DSR_OK)
    };
    status_of(run())
}

/// # Safety
/// `n` null or pointing to at least `dsr_node_storage_size_f64()` readable bytes.
unsafe fn node_handle<'a>(n: *mut dsr_node_f64) -> Result<&'a mut NodeHandle, dsr_status> {
    let h = n.cast::<NodeHandle>();
    check_ptr(h)?;
    // SAFETY: non-null and aligned (checked); the tag is read before the rest is trusted.
    if unsafe { core::ptr::read(h.cast::<u64>()) } != MAGIC_NODE_F64 {
        return Err(DSR_E_NOT_INITIALIZED);
    }
    // SAFETY: the tag says dsr_node_init_f64 wrote a NodeHandle here.
    Ok(unsafe { &mut *h })
}

/// Feeds `len` received bytes (any split: a whole read, or one byte from a UART
/// interrupt); `now_us` is the caller's monotonic clock (µs). Answers go to `write`.
/// Also runs `dsr_node_tick_f64`.
///
/// # Safety
/// `n` as for `node_handle`; `bytes` null or `len` readable bytes; `write` called with
/// `ctx` unchanged.
#[no_mangle]
pub unsafe extern "C" fn dsr_node_on_bytes_f64(
    n: *mut dsr_node_f64,
    now_us: u64,
    bytes: *const u8,
    len: usize,
    write: dsr_write_fn,
    ctx: *mut c_void,
) -> dsr_status {
    let run = || -> Result<dsr_status, dsr_status> {
        check_ptr(bytes)?;
        let write = write.ok_or(DSR_E_NULL)?;
        // SAFETY: contract above.
        let h = unsafe { node_handle(n) }?;
        // SAFETY: `bytes` non-null with `len` readable bytes per the contract.
        let input = unsafe { core::slice::from_raw_parts(bytes, len) };
        // SAFETY: the slice is valid for the call; `write` is the caller's function.
        let mut out = |b: &[u8]| unsafe { write(ctx, b.as_ptr(), b.len()) };
        h.node.on_bytes(now_us, input, &mut out);
        Ok(DSR_OK)
    };
    status_of(run())
}

/// Runs the watchdog and the periodic heartbeat; call it periodically (e.g. every 1 ms)
/// when no byte arrives.
///
/// # Safety
/// As `dsr_node_on_bytes_f64`.
#[no_mangle]
pub unsafe extern "C" fn dsr_node_tick_f64(
    n: *mut dsr_node_f64,
    now_us: u64,
    write: dsr_write_fn,
    ctx: *mut c_void,
) -> dsr_status {
    let run = || -> Result<dsr_status, dsr_status> {
        let write = write.ok_or(DSR_E_NULL)?;
        // SAFETY: contract above.
        let h = unsafe { node_handle(n) }?;
        // SAFETY: the slice is valid for the call; `write` is the caller's function.
        let mut out = |b: &[u8]| unsafe { write(ctx, b.as_ptr(), b.len()) };
        h.node.tick(now_us, &mut out);
        Ok(DSR_OK)
    };
    status_of(run())
}

/// What the node did so far.
///
/// # Safety
/// `n` as for `dsr_node_on_bytes_f64`; `out` null or writable.
#[no_mangle]
pub unsafe extern "C" fn dsr_node_counters_f64(
    n: *mut dsr_node_f64,
    out: *mut dsr_node_counters,
) -> dsr_status {
    let run = || -> Result<dsr_status, dsr_status> {
        check_ptr(out)?;
        // SAFETY: contract above.
        let h = unsafe { node_handle(n) }?;
        let c = h.node.counters();
        let d = h.node.decoder_counters();
        let counters = dsr_node_counters {
            hellos: c.hellos,
            steps: c.steps,
            repeats: c.repeats,
            commits: c.commits,
            nacks: c.nacks,
            watchdog_trips: c.watchdog_trips,
            frames_ok: d.frames_ok,
            frames_rejected: d.rejected(),
            mode: mode_code(h.node.controller().mode()),
            reserved: 0,
        };
        // SAFETY: non-null and aligned (checked), writable per the contract.
        unsafe { core::ptr::write(out, counters) };
        Ok(DSR_OK)
    };
    status_of(run())
}
