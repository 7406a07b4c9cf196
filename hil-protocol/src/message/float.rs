//! The two wire precisions of the periodic frames and their encoding.

use crate::wire::{Overflow, Reader, Underflow, Writer};

/// Floating-point precision of the periodic frames: `f32` (UART) or `f64`
/// (bit-exact links). Sealed: only these two implement it.
pub trait WireFloat: sealed::Sealed + Copy + Default + PartialEq + core::fmt::Debug {
    /// Bytes on the wire.
    const SIZE: usize;
}

impl WireFloat for f32 {
    const SIZE: usize = 4;
}

impl WireFloat for f64 {
    const SIZE: usize = 8;
}

mod sealed {
    use crate::wire::{Overflow, Reader, Underflow, Writer};

    pub trait Sealed: Sized {
        fn put(self, w: &mut Writer<'_>) -> Result<(), Overflow>;
        fn get(r: &mut Reader<'_>) -> Result<Self, Underflow>;
    }

    impl Sealed for f32 {
        fn put(self, w: &mut Writer<'_>) -> Result<(), Overflow> {
            w.f32(self)
        }
        fn get(r: &mut Reader<'_>) -> Result<Self, Underflow> {
            r.f32()
        }
    }

    impl Sealed for f64 {
        fn put(self, w: &mut Writer<'_>) -> Result<(), Overflow> {
            w.f64(self)
        }
        fn get(r: &mut Reader<'_>) -> Result<Self, Underflow> {
            r.f64()
        }
    }
}

pub(super) fn put_all<T: WireFloat>(w: &mut Writer<'_>, values: &[T]) -> Result<(), Overflow> {
    values.iter().try_for_each(|v| v.put(w))
}

pub(super) fn get_array<T: WireFloat, const N: usize>(
    r: &mut Reader<'_>,
) -> Result<[T; N], Underflow> {
    let mut out = [T::default(); N];
    for slot in &mut out {
        *slot = T::get(r)?;
    }
    Ok(out)
}
