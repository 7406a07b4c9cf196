//! The scalar type. Everything is generic over `f64` (host, reference) and `f32` (the
//! Cortex-M4F has a single-precision FPU only).
//!
//! Elementary functions: `exp`, `ln`, `atan2`, `acos` and `sqrt` are the `libm` crate's
//! (through nalgebra's `RealField`); its `f32` versions of those compute in `f32`. Its
//! `sinf`/`cosf` do not: they reduce and evaluate in `f64`, which is software double
//! precision on an FPU without doubles (~1,270 instructions a call on the M4F). So the
//! model takes its rotations from [`Real::sincos`]: `libm::sincos` in `f64`, and in `f32`
//! [`sincosf`], single precision throughout (accuracy stated and tested there).

use nalgebra::RealField;

/// A real scalar usable in the model and the controller: `f32` or `f64`.
pub trait Real: RealField + Copy + Default {
    /// `e^self`: for `f64` the `RealField` exponential; for `f32` on bare metal [`expf`]
    /// (`libm`'s `expf`, which `RealField` uses there, bit for bit, with fewer branches),
    /// hosted the `RealField` exponential.
    fn exponential(self) -> Self;
    /// `(sin a, cos a)` with one argument reduction, in the type's own precision.
    fn sincos(self) -> (Self, Self);
}

impl Real for f64 {
    #[inline]
    fn exponential(self) -> f64 {
        nalgebra::ComplexField::exp(self)
    }
    #[inline]
    fn sincos(self) -> (f64, f64) {
        libm::sincos(self)
    }
}

impl Real for f32 {
    #[inline]
    fn exponential(self) -> f32 {
        // Bare metal (no `std`): `RealField::exp` is `libm::expf`, which `expf` reproduces
        // bit for bit with fewer branches. Hosted, it is the platform's `expf` (`std`), kept
        // so that a host's results do not change with this choice.
        #[cfg(target_os = "none")]
        return expf(self);
        #[cfg(not(target_os = "none"))]
        return nalgebra::ComplexField::exp(self);
    }
    #[inline]
    fn sincos(self) -> (f32, f32) {
        sincosf(self)
    }
}

/// Largest `|x|` for which [`sincosf`] uses its own reduction (`k = round(x 2/pi)` must
/// stay below 2^13 for `k * PIO2_2` to be exact); beyond it `libm` (rare, slow, correct).
pub const SINCOSF_REDUCED_RANGE: f32 = 8192.0;

/// `pi/2` in four parts: `PIO2_1` (8 significant bits), `PIO2_2` and `PIO2_3` (11 bits
/// each) are short enough that `k * PIO2_i` is exact for `|k| < 2^13`; `PIO2_4` is the rest
/// rounded to f32 (`pi/2 - sum = 8.3e-20`). Cody & Waite's reduction.
const PIO2_1: f32 = 1.570_312_5;
const PIO2_2: f32 = 4.837_513e-4;
const PIO2_3: f32 = 7.549_533_6e-8;
const PIO2_4: f32 = 2.563_344e-12;
const TWO_OVER_PI: f32 = core::f32::consts::FRAC_2_PI;

/// `(sin x, cos x)` in single precision arithmetic only (f32 FPU instructions, no f64).
///
/// Cody-Waite reduction `r = x - k pi/2` (`|r| <= pi/4`), then the minimax polynomials of
/// Cephes' `sinf`/`cosf` (S. Moshier) on `[-pi/4, pi/4]`, and the quadrant `k mod 4` picks
/// and signs them. No branches on data except the quadrant select and the out-of-range
/// fallback. Accuracy against `f64` (test `sincosf_accuracy_against_f64` below, 4 million
/// points per range, every 97th float of `(0, 0.8)` and the floats nearest to each
/// `k pi/2`): within **2 ulp** of the exact value for `|x| <= 512` (measured 1.56 ulp; every
/// angle the model sees: inputs are limited to `|q_i| <= 100` rad, absolute angles are
/// sums of four) and within 2.5 ulp for `|x| <= 8192` (measured 2.29); absolute error below
/// 1.0e-7. Beyond 8192, NaN and infinities: `libm` (NaN for the latter two).
pub fn sincosf(x: f32) -> (f32, f32) {
    if !(x.abs() <= SINCOSF_REDUCED_RANGE) {
        // Also NaN and infinities: libm returns NaN for them.
        return (libm::sinf(x), libm::cosf(x));
    }
    let kf = round_half_away(x * TWO_OVER_PI);
    let r = (((x - kf * PIO2_1) - kf * PIO2_2) - kf * PIO2_3) - kf * PIO2_4;
    let z = r * r;
    let s = r + r * z * (-1.666_665_5e-1 + z * (8.332_161e-3 + z * -1.951_529_6e-4));
    let c = 1.0 - 0.5 * z + z * z * (4.166_664_6e-2 + z * (-1.388_731_6e-3 + z * 2.443_315_7e-5));
    // |kf| < 2^13: the cast is exact; the quadrant is k mod 4 in two's complement.
    match (kf as i32) & 3 {
        0 => (s, c),
        1 => (c, -s),
        2 => (-s, -c),
        _ => (-c, s),
    }
}

/// `x` rounded to the nearest integer, halves away from zero (`|x| < 2^23`).
/// `e^x` in single precision, bit for bit `libm::expf` (FreeBSD's `e_expf.c`, 1 ulp):
/// the same reduction `x = k ln2 + r` (`ln2` in two parts), the same rational
/// approximation on `r` and the same `y 2^k`, with the scaling by `2^k` one multiply
/// (exact for the `|k| <= 126` of this range: `libm`'s `scalbnf` multiplies once there
/// too) and `k` selected without a branch per case. `libm::expf` itself, on `libm`'s
/// own bounds, for the rest: `|x| <= 2^-14`, `|x| >= 87.34` (underflow and overflow),
/// NaN and infinities. Checked against `libm::expf` bit for bit (tests below).
pub fn expf(x: f32) -> f32 {
    const LN2_HI: f32 = 6.931_457_5e-1;
    const LN2_LO: f32 = 1.428_606_8e-6;
    const INV_LN2: f32 = 1.442_695_1;
    const P1: f32 = 1.666_662_5e-1;
    const P2: f32 = -2.766_733_3e-3;
    let bits = x.to_bits();
    let hx = bits & 0x7fff_ffff;
    if !(hx > 0x3900_0000 && hx < 0x42ae_ac50) {
        return libm::expf(x);
    }
    let sign = bits >> 31;
    // libm's three reductions: `k = round(x / ln2)` beyond 1.5 ln2, `+-1` beyond 0.5 ln2,
    // 0 below (where its `hi = x, lo = 0` are this formula's at `k = 0`).
    let far = (INV_LN2 * x + f32::from_bits(0x3f00_0000 | (sign << 31))) as i32;
    let near = 1 - 2 * (sign as i32);
    let k = if hx > 0x3f85_1592 {
        far
    } else if hx > 0x3eb1_7218 {
        near
    } else {
        0
    };
    let kf = k as f32;
    let hi = x - kf * LN2_HI;
    let lo = kf * LN2_LO;
    let r = hi - lo;
    let rr = r * r;
    let c = r - rr * (P1 + rr * P2);
    let y = 1.0 + (r * c / (2.0 - c) - lo + hi);
    // 2^k for |k| <= 126: a normal number, built from its exponent bits.
    y * f32::from_bits(((0x7f + k) as u32) << 23)
}

#[inline]
fn round_half_away(x: f32) -> f32 {
    // Truncation by an int cast is a single VCVT on the FPU (libm's roundf is integer code).
    // `copysign` is a bit operation: no branch on the sign.
    let h = x + 0.5f32.copysign(x);
    (h as i32) as f32
}

/// Converts an `f64` constant to `T` (exact for `f64`, rounded for `f32`; never panics).
#[inline(always)]
pub fn c<T: Real>(x: f64) -> T {
    nalgebra::convert(x)
}

/// Wraps an angle to `(-pi, pi]`.
#[inline]
pub fn wrap_angle<T: Real>(a: T) -> T {
    let (s, co) = a.sincos();
    s.atan2(co)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Distance in units in the last place of f32 at the exact value `want`.
    fn ulps(got: f32, want: f64) -> f64 {
        let w = want as f32;
        let ulp = if w == 0.0 {
            f32::MIN_POSITIVE as f64
        } else {
            let b = w.abs().to_bits();
            (f32::from_bits(b + 1) - f32::from_bits(b)) as f64
        };
        ((got as f64) - want).abs() / ulp
    }

    fn check(range: f32, n: u32, max_ulp: f64, max_abs: f64) {
        let (mut worst_ulp, mut worst_abs) = (0.0f64, 0.0f64);
        for i in 0..=n {
            let x = -range + 2.0 * range * (i as f32) / (n as f32);
            let (s, c) = sincosf(x);
            let (ws, wc) = (x as f64).sin_cos();
            worst_ulp = worst_ulp.max(ulps(s, ws)).max(ulps(c, wc));
            worst_abs = worst_abs
                .max(((s as f64) - ws).abs())
                .max(((c as f64) - wc).abs());
        }
        assert!(
            worst_ulp <= max_ulp && worst_abs <= max_abs,
            "|x| <= {range}: {worst_ulp} ulp, {worst_abs:e} absolute"
        );
    }

    #[test]
    fn expf_is_libm_expf_bit_for_bit() {
        let same = |x: f32| {
            let (a, b) = (expf(x), libm::expf(x));
            assert!(
                a.to_bits() == b.to_bits() || (a.is_nan() && b.is_nan()),
                "{x:e}: {a:e} {b:e}"
            );
        };
        // Every 257th float of both signs up to 128 (the fast path and both fallbacks), and
        // each bound of libm's cases with its neighbours.
        for b in (0..0x4300_0000u32).step_by(257) {
            same(f32::from_bits(b));
            same(-f32::from_bits(b));
        }
        for b in [
            0x3900_0000u32,
            0x3eb1_7218,
            0x3f85_1592,
            0x42ae_ac50,
            0x42b1_7218,
        ] {
            for v in b - 2..=b + 2 {
                same(f32::from_bits(v));
                same(-f32::from_bits(v));
            }
        }
        for x in [
            0.0,
            f32::INFINITY,
            f32::NEG_INFINITY,
            f32::NAN,
            f32::MAX,
            f32::MIN,
        ] {
            same(x);
        }
    }

    #[test]
    fn sincosf_accuracy_against_f64() {
        // Every f32 in the primary interval around zero (where the ulp is smallest).
        let mut x = 1e-30f32;
        while x < 0.8 {
            for v in [x, -x] {
                let (s, c) = sincosf(v);
                let (ws, wc) = (v as f64).sin_cos();
                assert!(ulps(s, ws) <= 2.0 && ulps(c, wc) <= 2.0, "x = {v}");
            }
            x = f32::from_bits(x.to_bits() + 97);
        }
        check(512.0, 4_000_000, 2.0, 1.2e-7);
        check(8192.0, 4_000_000, 2.5, 1.2e-7);
        // The hard cases of the reduction: the floats nearest to k pi/2 (tiny results).
        for k in (-5215i32..=5215).filter(|&k| k != 0) {
            let x0 = ((k as f64) * core::f64::consts::FRAC_PI_2) as f32;
            for d in -4i32..=4 {
                let x = f32::from_bits((x0.to_bits() as i32 + d) as u32);
                let (s, c) = sincosf(x);
                let (ws, wc) = (x as f64).sin_cos();
                assert!(ulps(s, ws) <= 2.5 && ulps(c, wc) <= 2.5, "x = {x}");
            }
        }
        // Beyond the reduced range and non-finite: libm.
        assert_eq!(sincosf(1e6), (libm::sinf(1e6), libm::cosf(1e6)));
        assert!(sincosf(f32::NAN).0.is_nan() && sincosf(f32::INFINITY).1.is_nan());
        assert_eq!(sincosf(0.0), (0.0, 1.0));
    }

    #[test]
    fn f64_sincos_is_libm() {
        for x in [0.0, 0.3, -2.0, 100.0, 1e6] {
            assert_eq!(x.sincos(), (libm::sin(x), libm::cos(x)));
        }
    }
}
