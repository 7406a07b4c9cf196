//! What a panic does, in two builds.
//!
//! **Default:** actuators to the safe state, then halt. The actuators are on the far side
//! of UART0 (the host plant in the loop), so "safe" is one ActuatorCommand of zero torques
//! with the SAFE_MODE flag, answering the step in progress; then the panic location goes
//! to the log and the run ends (semihosting exit, failure).
//!
//! **`no-panic-proof`:** the handler calls [`firmware_panic_is_unreachable`], which is
//! defined nowhere. With fat LTO the handler is only kept if some panic call survives
//! optimization, so the binary links if and only if no panic path is reachable.

use core::sync::atomic::{AtomicU32, Ordering};

/// `k` of the last sensor frame the node answered (kept up to date by the node loop), so
/// that the safe-state command answers the step that was in progress.
pub static LAST_K: AtomicU32 = AtomicU32::new(0);

#[cfg(feature = "no-panic-proof")]
#[panic_handler]
fn panic(_: &core::panic::PanicInfo<'_>) -> ! {
    extern "C" {
        /// Deliberately never defined: see the module documentation.
        fn firmware_panic_is_unreachable() -> !;
    }
    // SAFETY: never executed: if this call survives optimization the link fails with
    // "undefined symbol: firmware_panic_is_unreachable", which is the proof's verdict.
    unsafe { firmware_panic_is_unreachable() }
}

#[cfg(not(feature = "no-panic-proof"))]
#[panic_handler]
fn panic(info: &core::panic::PanicInfo<'_>) -> ! {
    static PANICKING: core::sync::atomic::AtomicBool = core::sync::atomic::AtomicBool::new(false);
    cortex_m::interrupt::disable();
    // Safe state first: it must not depend on anything that might have panicked.
    safe_state();
    // A panic inside the logger (or a second panic) must not recurse into it.
    if !PANICKING.swap(true, Ordering::AcqRel) {
        match info.location() {
            Some(l) => defmt::error!(
                "PANIC at {=str}:{=u32}: torques zeroed, halting",
                l.file(),
                l.line()
            ),
            None => defmt::error!("PANIC: torques zeroed, halting"),
        }
    }
    crate::exit(101)
}

/// Sends zero torques with SAFE_MODE set on UART0, for the step after [`LAST_K`].
#[cfg_attr(feature = "no-panic-proof", allow(dead_code))]
fn safe_state() {
    use hil_protocol::message::status_flags;
    use hil_protocol::{encode_frame, ActuatorCommand, Message, MAX_WIRE_FRAME_LEN};

    let k = LAST_K.load(Ordering::Acquire).wrapping_add(1);
    // The same precision as the build's scalar (the host usually speaks it too).
    #[cfg(feature = "f32")]
    let msg = Message::ActuatorCommandF32(ActuatorCommand {
        k,
        tau: [0.0; 7],
        stage: 0,
        flags: status_flags::SAFE_MODE,
        faults: controller::Faults::SAFE_MODE.0,
        funnel_margin: 0.0,
    });
    #[cfg(not(feature = "f32"))]
    let msg = Message::ActuatorCommandF64(ActuatorCommand {
        k,
        tau: [0.0; 7],
        stage: 0,
        flags: status_flags::SAFE_MODE,
        faults: controller::Faults::SAFE_MODE.0,
        funnel_margin: 0.0,
    });
    let mut buf = [0u8; MAX_WIRE_FRAME_LEN];
    // SAFETY: the panic handler never returns, so the node loop's UART0 handle is never
    // used again; interrupts are off, so nothing else can interleave.
    let mut uart = unsafe { crate::uart::Uart::steal() };
    // A leading 0x00 flushes whatever partial frame was on the line (PROTOCOL.md §2).
    uart.write(0);
    // Sequence number 0xFFFF marks the frame as out of the node's sequence.
    if let Ok(n) = encode_frame(&msg, 0xFFFF, &mut buf) {
        if let Some(frame) = buf.get(..n) {
            uart.write_all(frame);
        }
    }
}
