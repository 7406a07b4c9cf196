//! SysTick on the processor clock (25 MHz on the MPS2 boards): a 24-bit down-counter.
//!
//! Under `-icount shift=0` QEMU advances virtual time by 1 ns per guest instruction, so
//! the counter moves by one every 40 instructions, deterministically: differences of
//! [`ticks`] count instructions with a resolution of 40.

use cortex_m::peripheral::syst::SystClkSource;
use cortex_m::peripheral::SYST;

/// Full 24-bit range.
const RELOAD: u32 = 0x00FF_FFFF;

/// Starts SysTick free-running over its full range, its interrupt off (nothing but the
/// code under measurement runs between two readings).
pub fn start(mut syst: SYST) {
    syst.disable_counter();
    syst.set_clock_source(SystClkSource::Core);
    syst.set_reload(RELOAD);
    syst.clear_current();
    syst.disable_interrupt();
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

/// A 64-bit monotonic clock extended in software from the 24-bit counter: each reading
/// adds the ticks elapsed since the previous one (modulo 2^24). No interrupt involved, so
/// no race between a wrap and its handler; the only condition is to read it at least once
/// per 2^24 ticks (0.67 s), which the node loop does thousands of times more often.
#[derive(Debug)]
pub struct Monotonic {
    last: u32,
    total: u64,
}

impl Monotonic {
    /// Starts counting from the counter's current value.
    pub fn new() -> Self {
        Self {
            last: ticks(),
            total: 0,
        }
    }

    /// Microseconds since [`Monotonic::new`].
    pub fn now_us(&mut self) -> u64 {
        let t = ticks();
        self.total += u64::from(elapsed(self.last, t));
        self.last = t;
        self.total / u64::from(crate::CORE_HZ / 1_000_000)
    }
}

impl Default for Monotonic {
    fn default() -> Self {
        Self::new()
    }
}
