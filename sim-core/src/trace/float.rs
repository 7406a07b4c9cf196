//! `f64` as text, exactly as `format!("{x}")` writes it (shortest round-trip digits, no
//! exponent: `0.0000001`, `1`, `-0`, `NaN`, `inf`), but from `ryu`'s digits, about ten
//! times faster than `core::fmt` and without a `String` per value.
//!
//! `ryu` and `core::fmt` choose the same shortest digits except at an exact midpoint
//! between two candidates of that length (a value with few significant bits, e.g. an
//! `f32` widened to `f64`), which `ryu` rounds to even and `core::fmt` away from zero;
//! [`is_upper_tie`] finds those by exact integer arithmetic. Checked against `core::fmt`
//! on every value of the baseline traces (f64 and f32 controller) and on 80 million
//! random bit patterns, decimals and widened `f32`s (docs/PERFORMANCE.md); the tests
//! below keep a sample of that.

/// Appends `x` as `format!("{x}")` would.
pub fn push(out: &mut Vec<u8>, x: f64, buf: &mut ryu::Buffer) {
    if !x.is_finite() {
        out.extend_from_slice(if x.is_nan() {
            b"NaN"
        } else if x > 0.0 {
            b"inf"
        } else {
            b"-inf"
        });
        return;
    }
    let text = buf.format_finite(x).as_bytes();
    if push_positional(out, x, text) {
        return;
    }
    let (negative, text) = match text.split_first() {
        Some((b'-', rest)) => (true, rest),
        _ => (false, text),
    };
    let (mantissa, exponent) = match text.iter().position(|&c| c == b'e') {
        Some(i) => (&text[..i], parse_exponent(&text[i + 1..])),
        None => (text, 0),
    };
    // The digits `d` and the place of the decimal point: the value is 0.d * 10^point.
    let mut digits = [0u8; 32];
    let mut n = 0;
    let mut integer_digits = mantissa.len() as i32;
    for (i, &c) in mantissa.iter().enumerate() {
        if c == b'.' {
            integer_digits = i as i32;
        } else if let Some(slot) = digits.get_mut(n) {
            *slot = c;
            n += 1;
        }
    }
    let mut d = &digits[..n];
    let mut point = integer_digits + exponent;
    while let Some((b'0', rest)) = d.split_first() {
        d = rest;
        point -= 1;
    }
    while let Some((b'0', rest)) = d.split_last() {
        d = rest;
    }
    if negative {
        out.push(b'-');
    }
    if d.is_empty() {
        out.push(b'0');
        return;
    }
    let mut bumped = [0u8; 33];
    if is_upper_tie(x.abs(), d, point) {
        // The next decimal of as many digits (a carry may add one in front).
        let len = d.len();
        bumped[1..=len].copy_from_slice(d);
        let mut i = len;
        while i > 0 && bumped[i] == b'9' {
            bumped[i] = b'0';
            i -= 1;
        }
        let start = if i == 0 {
            bumped[0] = b'1';
            point += 1;
            0
        } else {
            bumped[i] += 1;
            1
        };
        let mut end = len + 1;
        while end > start + 1 && bumped[end - 1] == b'0' {
            end -= 1;
        }
        d = &bumped[start..end];
    }
    render(out, d, point);
}

/// The common case, without taking the digits apart: `ryu` wrote positional notation (no
/// exponent, no trailing zero after the point but its `.0` on integers) and `x` cannot be
/// a midpoint ([`may_be_tie`]), so `core::fmt`'s text is `ryu`'s without the `.0`. Writes
/// nothing and returns false otherwise (then [`push`] takes the digits apart).
fn push_positional(out: &mut Vec<u8>, x: f64, text: &[u8]) -> bool {
    let body = text.strip_prefix(b"-").unwrap_or(text);
    if body.contains(&b'e') {
        return false;
    }
    let Some(dot) = body.iter().position(|&c| c == b'.') else {
        return false;
    };
    let (int, frac) = (&body[..dot], &body[dot + 1..]);
    let integer = frac == b"0";
    if frac.is_empty() || (!integer && frac.ends_with(b"0")) {
        return false;
    }
    // The digits' count and the point, as `push` finds them: the value is 0.d * 10^point.
    let (len, point) = if int == b"0" {
        let zeros = frac.iter().take_while(|&&c| c == b'0').count();
        (frac.len() - zeros, -(zeros as i32))
    } else if integer {
        let trailing = int.iter().rev().take_while(|&&c| c == b'0').count();
        (int.len() - trailing, int.len() as i32)
    } else {
        (int.len() + frac.len(), int.len() as i32)
    };
    if len == 0 || may_be_tie(x.abs(), len, point) {
        return false;
    }
    let keep = if integer { text.len() - 2 } else { text.len() };
    out.extend_from_slice(&text[..keep]);
    true
}

/// Whether [`is_upper_tie`] can hold for digits of length `len` with this point: false
/// when the midpoint's exponent is not `x`'s binary exponent (almost every value).
fn may_be_tie(x: f64, len: usize, point: i32) -> bool {
    if len > 17 {
        return false;
    }
    match odd_significand(x) {
        Some((_, e)) => e == point - len as i32 - 1,
        None => false,
    }
}

/// `x = m 2^e` with `m` odd (`None` for zero).
fn odd_significand(x: f64) -> Option<(u64, i32)> {
    let bits = x.to_bits();
    let biased = ((bits >> 52) & 0x7ff) as i32;
    let fraction = bits & ((1u64 << 52) - 1);
    let (m, e) = if biased == 0 {
        (fraction, -1074)
    } else {
        (fraction | (1u64 << 52), biased - 1075)
    };
    if m == 0 {
        return None;
    }
    let zeros = m.trailing_zeros();
    Some((m >> zeros, e + zeros as i32))
}

/// Writes 0.d * 10^point in positional notation.
fn render(out: &mut Vec<u8>, d: &[u8], point: i32) {
    let len = d.len() as i32;
    if point <= 0 {
        out.extend_from_slice(b"0.");
        out.extend(std::iter::repeat_n(b'0', point.unsigned_abs() as usize));
        out.extend_from_slice(d);
    } else if point >= len {
        out.extend_from_slice(d);
        out.extend(std::iter::repeat_n(b'0', (point - len) as usize));
    } else {
        let (int, frac) = d.split_at(point as usize);
        out.extend_from_slice(int);
        out.push(b'.');
        out.extend_from_slice(frac);
    }
}

fn parse_exponent(s: &[u8]) -> i32 {
    let (negative, s) = match s.split_first() {
        Some((b'-', rest)) => (true, rest),
        _ => (false, s),
    };
    let v = s
        .iter()
        .fold(0i32, |a, &c| a * 10 + i32::from(c.wrapping_sub(b'0')));
    if negative {
        -v
    } else {
        v
    }
}

/// Whether `x > 0` is exactly the midpoint between `0.d * 10^point` and the next decimal
/// of as many digits (where `ryu` rounds to even and `core::fmt` up).
///
/// With `x = m 2^e` (`m` odd) and the midpoint `N 10^q` (`N = 10 d + 5`, odd), they are
/// equal iff `e = q` and `m = N 5^q` (`q >= 0`) or `m 5^-q = N` (`q < 0`).
fn is_upper_tie(x: f64, d: &[u8], point: i32) -> bool {
    if d.len() > 17 {
        return false;
    }
    let Some((m, e)) = odd_significand(x) else {
        return false;
    };
    let q = point - d.len() as i32 - 1;
    if e != q {
        return false;
    }
    let n = d
        .iter()
        .fold(0u128, |a, &c| a * 10 + u128::from(c.wrapping_sub(b'0')))
        * 10
        + 5;
    let (mut lhs, mut rhs) = (u128::from(m), n);
    for _ in 0..q.unsigned_abs() {
        if q < 0 {
            lhs *= 5;
            if lhs > rhs {
                return false;
            }
        } else {
            rhs *= 5;
            if rhs > lhs {
                return false;
            }
        }
    }
    lhs == rhs
}

#[cfg(test)]
mod tests {
    use super::*;

    fn same(x: f64, buf: &mut ryu::Buffer, out: &mut Vec<u8>) {
        out.clear();
        push(out, x, buf);
        assert_eq!(
            std::str::from_utf8(out).unwrap_or("?"),
            format!("{x}"),
            "{x:e} ({:#x})",
            x.to_bits()
        );
    }

    #[test]
    fn writes_what_display_writes() {
        let (mut buf, mut out) = (ryu::Buffer::new(), Vec::new());
        for x in [
            0.0,
            -0.0,
            1.0,
            -1.0,
            0.1,
            0.1 + 0.2,
            1e-7,
            1e15,
            1e16,
            1e21,
            1e23,
            123456789012345680.0,
            9007199254740993.0,
            f64::MIN_POSITIVE,
            f64::MAX,
            f64::MIN,
            5e-324,
            -5e-324,
            f64::NAN,
            f64::INFINITY,
            f64::NEG_INFINITY,
            // Exact midpoints (an f32 widened): ryu alone gives ...812.
            -2.1648635864257813,
            0.000020265579223632813,
            0.00007104873657226563,
        ] {
            same(x, &mut buf, &mut out);
        }
        for e in -1074..1024 {
            same(2f64.powi(e), &mut buf, &mut out);
        }
    }

    #[test]
    fn writes_what_display_writes_on_random_values() {
        let (mut buf, mut out) = (ryu::Buffer::new(), Vec::new());
        let mut s: u64 = 0x9E37_79B9_7F4A_7C15;
        let mut next = move || {
            s ^= s << 13;
            s ^= s >> 7;
            s ^= s << 17;
            s
        };
        for _ in 0..50_000 {
            same(f64::from_bits(next()), &mut buf, &mut out);
            same(f64::from(f32::from_bits(next() as u32)), &mut buf, &mut out);
            let decimal = (next() % 2_000_000) as f64 * 10f64.powi((next() % 40) as i32 - 20);
            same(decimal, &mut buf, &mut out);
        }
    }
}
