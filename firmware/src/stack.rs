//! Stack painting: fill the free stack below the caller with a pattern, run the code under
//! test, then find the lowest word that no longer holds the pattern. The distance from
//! the caller's stack pointer to that word is the code's peak stack use (exact to a word,
//! unless the code happened to write the pattern itself, which would under-count by the
//! words above it: the pattern is an unlikely value).
//!
//! Only a window of [`WINDOW`] bytes below the caller is painted: painting the whole 4 MiB
//! before every step would cost ~1 M stores. A use that reaches the window's bottom is
//! reported as saturated ([`Usage::saturated`]).

/// The fill pattern.
pub const PATTERN: u32 = 0xC0FF_EE5A;
/// Bytes painted below the caller's stack pointer.
pub const WINDOW: usize = 48 * 1024;
/// Bytes right below the caller's stack pointer left unpainted: the painting function's
/// own frame lives there. They count as used (every call uses them anyway).
pub const GUARD: usize = 256;

extern "C" {
    // cortex-m-rt's linker script: the first address after .bss/.uninit, i.e. the lowest
    // address the stack may ever reach (there is no heap).
    static __sheap: u32;
}

/// A painted window.
#[derive(Clone, Copy, Debug)]
pub struct Painted {
    top: usize,
    bottom: usize,
}

/// Peak stack use found after a painted run.
#[derive(Clone, Copy, Debug)]
pub struct Usage {
    /// Bytes below the caller's stack pointer that were written.
    pub bytes: usize,
    /// The use reached the bottom of the window: the true peak may be larger.
    pub saturated: bool,
}

/// Paints the window below the stack pointer `sp` of the caller, which must make the call
/// under test next and must not have interrupts that use the stack enabled.
#[inline(never)]
pub fn paint(sp: usize) -> Painted {
    // Only the address of the linker symbol is taken; it is never read.
    let floor = core::ptr::addr_of!(__sheap) as usize;
    let top = sp.saturating_sub(GUARD) & !3;
    let bottom = top.saturating_sub(WINDOW).max(floor);
    let mut a = bottom;
    while a < top {
        // SAFETY: [bottom, top) lies between the end of static data (`__sheap`) and this
        // function's own frame (above `top`, inside the guard): free stack that no live
        // object occupies, and no interrupt handler runs meanwhile.
        unsafe { core::ptr::write_volatile(a as *mut u32, PATTERN) };
        a += 4;
    }
    Painted { top, bottom }
}

/// Measures the use since [`paint`], relative to the same caller stack pointer `sp`.
#[inline(never)]
pub fn usage(p: Painted, sp: usize) -> Usage {
    let mut a = p.bottom;
    while a < p.top {
        // SAFETY: inside the window painted by `paint`, still free stack (see there).
        if unsafe { core::ptr::read_volatile(a as *const u32) } != PATTERN {
            break;
        }
        a += 4;
    }
    Usage {
        bytes: sp.saturating_sub(a),
        saturated: a == p.bottom,
    }
}

/// The current stack pointer.
#[inline(always)]
pub fn sp() -> usize {
    cortex_m::register::msp::read() as usize
}
