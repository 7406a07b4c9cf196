//! The scalar type. Everything is generic over `f64` (host, reference) and `f32` (the
//! Cortex-M4F has a single-precision FPU only).

use nalgebra::RealField;

/// A real scalar usable in the model and the controller: `f32` or `f64`.
pub trait Real: RealField + Copy {}
impl<T: RealField + Copy> Real for T {}

/// Converts an `f64` constant to `T` (exact for `f64`, rounded for `f32`; never panics).
#[inline(always)]
pub fn c<T: Real>(x: f64) -> T {
    nalgebra::convert(x)
}

/// Wraps an angle to `(-pi, pi]`.
#[inline]
pub fn wrap_angle<T: Real>(a: T) -> T {
    let s = a.sin();
    let co = a.cos();
    s.atan2(co)
}
