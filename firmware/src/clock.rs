//! SysTick on the processor clock (25 MHz on the MPS2 boards): a 24-bit down-counter.
//!
//! Under `-icount shift=0` QEMU advances virtual time by 1 ns per guest instruction, so
//! the counter moves by one every 40 instructions, deterministically: differences of
//! [`ticks`] count instructions with a resolution of 40.

use core::sync::atomic::{AtomicU32, Ordering};

use cortex_m::peripheral::syst::SystClkSource;
use cortex_m::peripheral::SYST;

/// Full 24-bit range.
const RELOAD: u32 = 0x00FF_FFFF;

static WRAPS: AtomicU32 = AtomicU32::new(0);

/// Starts SysTick free-running over its full range. With `wrap_interrupt`, the SysTick
/// exception counts wrap-arounds so that [`now_us`] is a 64-bit monotonic clock; without
/// it no interrupt ever runs (the step-cost harness: nothing but the step is counted).
pub fn start(mut syst: SYST, wrap_interrupt: bool) {
    syst.disable_counter();
    syst.set_clock_source(SystClkSource::Core);
    syst.set_reload(RELOAD);
    syst.clear_current();
    if wrap_interrupt {
        syst.enable_interrupt();
    } else {
        syst.disable_interrupt();
    }
    syst.enable_counter();
}

/// Ticks elapsed modulo 2^24 (the counter counts down; this counts up).
#[inline(always)]
pub fn ticks() -> u32 {
    RELOAD - SYST::get_current()
}

/// Ticks from `from` to `to` (both from [`ticks`]), modulo 2^24: valid for intervals
/// under 2^24 ticks (0.67 s of virtual time, 671 M instructions).
#[inline(always)]
pub fn elapsed(from: u32, to: u32) -> u32 {
    to.wrapping_sub(from) & RELOAD
}

/// Monotonic microseconds since [`start`] (needs `wrap_interrupt`).
pub fn now_us() -> u64 {
    loop {
        let w = WRAPS.load(Ordering::Acquire);
        let t = ticks();
        // The counter may have wrapped after `t`'s reload but before the SysTick handler
        // ran (pending): a small `t` with the exception pending belongs to the next wrap.
        let pending = cortex_m::peripheral::SCB::is_pendst_pending();
        // Re-read until no wrap was counted in between, so the two halves belong together.
        if WRAPS.load(Ordering::Acquire) == w {
            let w = if pending && t < RELOAD / 2 {
                w.wrapping_add(1)
            } else {
                w
            };
            let total = (u64::from(w) << 24) | u64::from(t);
            return total / u64::from(crate::CORE_HZ / 1_000_000);
        }
    }
}

#[cortex_m_rt::exception]
fn SysTick() {
    WRAPS.fetch_add(1, Ordering::AcqRel);
}
