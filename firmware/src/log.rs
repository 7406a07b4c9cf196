//! The global defmt logger: rzCOBS-framed defmt data to the host's stdout through
//! semihosting (SYS_OPEN ":tt", SYS_WRITE), decoded there by `defmt-print -e <elf>`.
//!
//! Ours rather than `defmt-semihosting`'s because that one panics (a reentrant acquire, a
//! failed open), which the no-panic link proof refuses: here a reentrant frame is dropped
//! and a failed open or write loses the log, never the control loop.

use core::sync::atomic::{AtomicBool, AtomicU32, AtomicUsize, Ordering};

use cortex_m_semihosting::nr;

#[defmt::global_logger]
struct Logger;

/// A frame is being written.
static TAKEN: AtomicBool = AtomicBool::new(false);
/// Frames started while one was in progress (only from a fault or panic handler, since a
/// frame runs with interrupts off): their bytes are dropped.
static NESTED: AtomicU32 = AtomicU32::new(0);
/// Whether `acquire` found interrupts enabled (restored by `release`).
static RESTORE_INTERRUPTS: AtomicBool = AtomicBool::new(false);
/// Semihosting handle of the host's stdout: 0 not opened yet, `usize::MAX` unavailable.
static STDOUT: AtomicUsize = AtomicUsize::new(0);
const NO_STDOUT: usize = usize::MAX;

static mut ENCODER: defmt::Encoder = defmt::Encoder::new();

fn stdout() -> Option<usize> {
    match STDOUT.load(Ordering::Relaxed) {
        NO_STDOUT => None,
        0 => {
            const TT: &[u8] = b":tt\0";
            // Mode 4 = "w" (ISO C fopen modes, semihosting spec): ":tt" opened for writing is
            // the host's stdout.
            let args = [TT.as_ptr() as usize, 4, TT.len() - 1];
            // SAFETY: SYS_OPEN reads the three-word block and the NUL-terminated name,
            // both alive for the call.
            let fd = unsafe { cortex_m_semihosting::syscall(nr::OPEN, &args) };
            // -1 is failure; 0 is never returned for ":tt" by the hosts we use, and would
            // collide with "not opened": treat it as unavailable too.
            let fd = if fd == usize::MAX || fd == 0 {
                NO_STDOUT
            } else {
                fd
            };
            STDOUT.store(fd, Ordering::Relaxed);
            (fd != NO_STDOUT).then_some(fd)
        }
        fd => Some(fd),
    }
}

fn host_write(bytes: &[u8]) {
    let Some(fd) = stdout() else { return };
    let mut rest = bytes;
    while !rest.is_empty() {
        let args = [fd, rest.as_ptr() as usize, rest.len()];
        // SAFETY: SYS_WRITE reads `rest.len()` bytes at `rest.as_ptr()`, alive for the call.
        let not_written = unsafe { cortex_m_semihosting::syscall(nr::WRITE, &args) };
        // Returns the number of bytes NOT written; anything out of range is an error.
        match rest.get(rest.len().wrapping_sub(not_written)..) {
            Some(tail) if not_written < rest.len() => rest = tail,
            _ => return, // done (0 left) or failed: drop the rest
        }
        if not_written == 0 {
            return;
        }
    }
}

// SAFETY (of the impl): `acquire`/`release` bracket every frame with interrupts disabled
// and `TAKEN` set, so the encoder is only ever used by one frame at a time; nested frames
// (from a fault in the middle of one) never touch it.
unsafe impl defmt::Logger for Logger {
    fn acquire() {
        let enabled = cortex_m::register::primask::read().is_inactive();
        cortex_m::interrupt::disable();
        if TAKEN.swap(true, Ordering::Acquire) {
            NESTED.fetch_add(1, Ordering::Relaxed);
            return;
        }
        RESTORE_INTERRUPTS.store(enabled, Ordering::Relaxed);
        // SAFETY: TAKEN was clear and interrupts are off: this frame owns the encoder.
        unsafe { (*core::ptr::addr_of_mut!(ENCODER)).start_frame(host_write) }
    }

    unsafe fn flush() {}

    unsafe fn release() {
        if NESTED.load(Ordering::Relaxed) > 0 {
            NESTED.fetch_sub(1, Ordering::Relaxed);
            return;
        }
        // SAFETY: called after `acquire` by the frame that owns the encoder.
        unsafe { (*core::ptr::addr_of_mut!(ENCODER)).end_frame(host_write) };
        TAKEN.store(false, Ordering::Release);
        if RESTORE_INTERRUPTS.load(Ordering::Relaxed) {
            // SAFETY: interrupts were enabled when this frame began.
            unsafe { cortex_m::interrupt::enable() };
        }
    }

    unsafe fn write(bytes: &[u8]) {
        if NESTED.load(Ordering::Relaxed) > 0 {
            return;
        }
        // SAFETY: between `acquire` and `release` of the frame that owns the encoder.
        unsafe { (*core::ptr::addr_of_mut!(ENCODER)).write(bytes, host_write) }
    }
}
