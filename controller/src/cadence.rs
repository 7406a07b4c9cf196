//! The step's interval against the control period (docs/CONTROLLER.md, "Time"): whether
//! time advanced, jumped, or advanced by one period `dt` within the tolerance, and the
//! interval the discrete states integrate.
//!
//! Two time bases. **Counted** ([`counts`]): the step index `k` of a loop that runs every
//! `dt`; the checks are exact integer comparisons at any `k` (no precision cliff in
//! `f32`), and one period is exactly `k - last = 1` (the tolerance is below one period).
//! **Seconds** ([`seconds`]): a float time; checked to the precision of the type (in
//! `f32` from 16,384 s one period is below one ulp, and its steps fail the checks).
//!
//! On period (`|interval - dt| <= tolerance dt`) the states advance by the nominal `dt`:
//! jitter within the tolerance is not integrated, and the result does not depend on the
//! time's rounding. Off period (a missed cycle, a frame early) the step is flagged
//! [`Faults::OFF_PERIOD`] and the states integrate the true interval, capped at `jump`
//! periods (a pause in Standby does not integrate hours). Straight-line code: no loop.

use crate::faults::Faults;
use crate::real::{c, Real};

/// The period and its limits (from the configuration).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Period<T> {
    /// Control period `dt` (s).
    pub dt: T,
    /// Relative tolerance on one period (`input_limits.period_tolerance`, in (0, 1)).
    pub tolerance: T,
    /// Largest advance while driving, in periods (`input_limits.time_jump`, >= 1); also
    /// the cap of an integrated interval.
    pub jump: T,
}

/// The verdict on one step's time.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Interval<T> {
    /// The interval the discrete states integrate (s): `dt` on period (and at the first
    /// step), else the true interval capped at `jump` periods.
    pub dt: T,
    /// `TIME_NOT_MONOTONIC` or `TIME_JUMP` (refusing), or `OFF_PERIOD`, or none.
    pub faults: Faults,
}

impl<T: Real> Interval<T> {
    /// One nominal period, nothing flagged (the first step; no earlier time to compare).
    pub fn nominal(p: &Period<T>) -> Self {
        Self {
            dt: p.dt,
            faults: Faults::NONE,
        }
    }

    /// Whether the step is off period (the states integrate `self.dt`, not the nominal).
    pub fn off_period(&self) -> bool {
        self.faults.contains(Faults::OFF_PERIOD)
    }
}

/// The interval from time `last` to `t` (s, both finite); `driving`: the motors are on
/// (only then is a jump refused).
pub fn seconds<T: Real>(p: &Period<T>, last: Option<T>, t: T, driving: bool) -> Interval<T> {
    let Some(last) = last else {
        return Interval::nominal(p);
    };
    if !(t > last) {
        return refused(p, Faults::TIME_NOT_MONOTONIC);
    }
    let elapsed = t - last;
    let cap = p.jump * p.dt;
    if driving && !(elapsed <= cap) {
        return refused(p, Faults::TIME_JUMP);
    }
    if (elapsed - p.dt).abs() <= p.tolerance * p.dt {
        Interval::nominal(p)
    } else {
        off(elapsed.min(cap))
    }
}

/// The interval from step `last` to step `k` (counts of `dt`); `driving` as [`seconds`].
pub fn counts<T: Real>(p: &Period<T>, last: Option<u64>, k: u64, driving: bool) -> Interval<T> {
    let Some(last) = last else {
        return Interval::nominal(p);
    };
    if k <= last {
        return refused(p, Faults::TIME_NOT_MONOTONIC);
    }
    let n = k - last;
    if n == 1 {
        // `|n - 1| <= tolerance < 1`: one period is exactly one count.
        return Interval::nominal(p);
    }
    // Exact below 2^53 counts; beyond, far past any cap.
    let periods = c::<T>(n as f64);
    if driving && periods > p.jump {
        return refused(p, Faults::TIME_JUMP);
    }
    off(periods.min(p.jump) * p.dt)
}

fn refused<T: Real>(p: &Period<T>, f: Faults) -> Interval<T> {
    Interval {
        dt: p.dt,
        faults: f,
    }
}

fn off<T: Real>(dt: T) -> Interval<T> {
    Interval {
        dt,
        faults: Faults::OFF_PERIOD,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const P: Period<f64> = Period {
        dt: 1e-3,
        tolerance: 0.25,
        jump: 20.0,
    };

    #[test]
    fn the_first_step_and_one_period_within_the_tolerance_are_nominal() {
        assert_eq!(seconds(&P, None, 5.0, true), Interval::nominal(&P));
        assert_eq!(counts::<f64>(&P, None, 5, true), Interval::nominal(&P));
        for jitter in [0.76, 0.9, 1.0, 1.1, 1.24] {
            let iv = seconds(&P, Some(1.0), 1.0 + jitter * 1e-3, true);
            assert_eq!(iv, Interval::nominal(&P), "{jitter}");
        }
        assert_eq!(counts::<f64>(&P, Some(7), 8, true), Interval::nominal(&P));
    }

    #[test]
    fn a_missed_cycle_or_an_early_frame_is_off_period_with_its_true_interval() {
        let iv = seconds(&P, Some(1.0), 1.002, true);
        assert!(iv.off_period());
        assert!((iv.dt - 2e-3).abs() < 1e-15);
        let iv = seconds(&P, Some(1.0), 1.0 + 0.7e-3, true);
        assert!(iv.off_period());
        assert!((iv.dt - 0.7e-3).abs() < 1e-15);
        let iv = counts::<f64>(&P, Some(7), 9, true);
        assert_eq!(iv.faults, Faults::OFF_PERIOD);
        assert_eq!(iv.dt, 2.0 * 1e-3);
        // Exactly 20 periods is within the jump limit while driving.
        assert_eq!(counts::<f64>(&P, Some(0), 20, true).dt, 20.0 * 1e-3);
    }

    #[test]
    fn time_going_back_or_jumping_while_driving_is_refused_and_a_pause_is_capped() {
        let back = seconds(&P, Some(1.0), 1.0, false);
        assert_eq!(back.faults, Faults::TIME_NOT_MONOTONIC);
        assert_eq!(
            counts::<f64>(&P, Some(7), 7, false).faults,
            Faults::TIME_NOT_MONOTONIC
        );
        assert_eq!(
            counts::<f64>(&P, Some(7), 3, false).faults,
            Faults::TIME_NOT_MONOTONIC
        );
        assert_eq!(seconds(&P, Some(1.0), 1.03, true).faults, Faults::TIME_JUMP);
        assert_eq!(
            counts::<f64>(&P, Some(0), 21, true).faults,
            Faults::TIME_JUMP
        );
        // Not driving: taken, the interval capped at 20 periods.
        let pause = counts::<f64>(&P, Some(0), u64::MAX, false);
        assert_eq!((pause.faults, pause.dt), (Faults::OFF_PERIOD, 20.0 * 1e-3));
        let pause = seconds(&P, Some(1.0), 3600.0, false);
        assert_eq!((pause.faults, pause.dt), (Faults::OFF_PERIOD, 20.0 * 1e-3));
    }

    #[test]
    fn counts_stay_exact_in_f32_where_seconds_do_not() {
        let p = Period::<f32> {
            dt: 1e-3,
            tolerance: 0.25,
            jump: 20.0,
        };
        let k0 = 16_384_000u64;
        let (mut refused, mut off) = (0, 0);
        for k in k0 + 1..k0 + 3001 {
            assert_eq!(
                counts::<f32>(&p, Some(k - 1), k, true),
                Interval::nominal(&p)
            );
            let t = |k: u64| c::<f32>(k as f64) * p.dt;
            let iv = seconds(&p, Some(t(k - 1)), t(k), true);
            refused += usize::from(iv.faults.contains(Faults::REFUSING));
            off += usize::from(iv.off_period());
        }
        // One ulp of 16,384 s in f32 is 1.95 ms: the float time advances by 0 or 1 ulp.
        assert!(
            refused > 1000 && off > 1000,
            "{refused} refused, {off} off period"
        );
    }
}
