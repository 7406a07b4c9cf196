//! COBS (Cheshire & Baker, 1999) with a trailing `0x00` delimiter.
//!
//! Written here rather than taken from a crate because the flight binary carries a
//! link-time proof that no panic path survives (firmware/README.md): every access below is
//! checked (`get`/`get_mut`), so a short buffer or a malformed frame is an error value,
//! never a bounds panic. Byte-compatible with the standard encoding (the ICD's test
//! vectors check it).

/// Why a COBS block could not be decoded.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct CobsError;

/// Longest encoding of `n` bytes, delimiter included: one code byte per started block of
/// 254 bytes (at least one), the data, and the delimiter.
pub const fn max_encoded_len(n: usize) -> usize {
    n + n / 254 + 2
}

/// Encodes `src` into `dst` and appends the delimiter; returns the bytes written, or
/// `None` if `dst` is shorter than [`max_encoded_len`]`(src.len())`.
pub fn encode(src: &[u8], dst: &mut [u8]) -> Option<usize> {
    let mut code_at = 0;
    let mut w = 1;
    let mut code: u8 = 1;
    for &b in src {
        if b == 0 {
            *dst.get_mut(code_at)? = code;
            code_at = w;
            w += 1;
            code = 1;
        } else {
            *dst.get_mut(w)? = b;
            w += 1;
            code += 1;
            if code == 0xFF {
                *dst.get_mut(code_at)? = code;
                code_at = w;
                w += 1;
                code = 1;
            }
        }
    }
    *dst.get_mut(code_at)? = code;
    *dst.get_mut(w)? = 0;
    Some(w + 1)
}

/// Decodes one COBS block (without its delimiter) in place; returns the decoded length.
/// A zero byte inside the block or a code pointing past its end is an error.
pub fn decode_in_place(buf: &mut [u8]) -> Result<usize, CobsError> {
    let len = buf.len();
    let (mut r, mut w) = (0usize, 0usize);
    while r < len {
        let code = *buf.get(r).ok_or(CobsError)?;
        if code == 0 {
            return Err(CobsError);
        }
        r += 1;
        let run = usize::from(code) - 1;
        if run > len - r {
            return Err(CobsError);
        }
        for _ in 0..run {
            let b = *buf.get(r).ok_or(CobsError)?;
            if b == 0 {
                return Err(CobsError);
            }
            *buf.get_mut(w).ok_or(CobsError)? = b;
            r += 1;
            w += 1;
        }
        // A block shorter than 254 bytes stands for a zero, except at the very end.
        if code != 0xFF && r < len {
            *buf.get_mut(w).ok_or(CobsError)? = 0;
            w += 1;
        }
    }
    Ok(w)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn roundtrip(data: &[u8]) {
        let mut enc = [0u8; 1200];
        let n = encode(data, &mut enc).unwrap_or(0);
        assert!(n > 0 && n <= max_encoded_len(data.len()));
        assert_eq!(enc[n - 1], 0);
        assert!(!enc[..n - 1].contains(&0));
        let mut buf = enc[..n - 1].to_vec();
        let m = decode_in_place(&mut buf).unwrap_or(usize::MAX);
        assert_eq!(&buf[..m], data);
    }

    #[test]
    fn known_vectors() {
        // From the COBS literature (without the delimiter).
        let cases: [(&[u8], &[u8]); 5] = [
            (&[], &[0x01]),
            (&[0x00], &[0x01, 0x01]),
            (&[0x00, 0x00], &[0x01, 0x01, 0x01]),
            (&[0x11, 0x22, 0x00, 0x33], &[0x03, 0x11, 0x22, 0x02, 0x33]),
            (&[0x11, 0x00, 0x00, 0x00], &[0x02, 0x11, 0x01, 0x01, 0x01]),
        ];
        for (raw, cobs) in cases {
            let mut enc = [0u8; 16];
            let n = encode(raw, &mut enc).unwrap_or(0);
            assert_eq!(&enc[..n - 1], cobs);
            roundtrip(raw);
        }
    }

    #[test]
    fn long_runs_and_errors() {
        let ones = [1u8; 700];
        roundtrip(&ones[..253]);
        roundtrip(&ones[..254]);
        roundtrip(&ones[..255]);
        roundtrip(&ones);
        let mut small = [0u8; 3];
        assert_eq!(encode(&[1, 2, 3], &mut small), None);
        assert_eq!(decode_in_place(&mut [0x05, 0x01]), Err(CobsError));
        assert_eq!(decode_in_place(&mut [0x02, 0x00]), Err(CobsError));
        assert_eq!(decode_in_place(&mut [0x00]), Err(CobsError));
    }
}
