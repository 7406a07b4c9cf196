//! 10^6 randomly corrupted frames: none may be accepted unless the corruption
//! reproduced the original frame exactly; and resynchronisation after garbage.
#![allow(clippy::unwrap_used, clippy::expect_used)]

mod common;

use common::*;
use hil_protocol::*;

const TRIALS: usize = 1_000_000;

#[derive(Debug, Default)]
struct Tally {
    unchanged: usize,
    accepted_identical: usize,
    accepted_corrupt: usize,
    rejections: u64,
}

/// Applies one of four corruption models to `frame` (delimiter included).
fn corrupt(rng: &mut XorShift, frame: &[u8], out: &mut Vec<u8>) {
    out.clear();
    out.extend_from_slice(frame);
    match rng.below(4) {
        // 1..=8 independent bit flips anywhere (delimiter included).
        0 => {
            for _ in 0..1 + rng.below(8) {
                let i = rng.below(out.len());
                out[i] ^= 1 << rng.below(8);
            }
        }
        // Truncation: drop the tail (the test re-terminates the frame).
        1 => out.truncate(rng.below(out.len())),
        // Insertion of 1..=8 random bytes.
        2 => {
            let at = rng.below(out.len() + 1);
            let n = 1 + rng.below(8);
            let ins: Vec<u8> = (0..n).map(|_| rng.byte()).collect();
            out.splice(at..at, ins);
        }
        // Burst: overwrite up to 32 consecutive bytes with random values.
        _ => {
            let at = rng.below(out.len());
            let n = (1 + rng.below(32)).min(out.len() - at);
            for b in &mut out[at..at + n] {
                *b = rng.byte();
            }
        }
    }
}

#[test]
fn a_million_corrupted_frames_none_accepted() {
    let mut rng = XorShift::new(0x5EED_CAFE);
    let originals: Vec<(Message, Vec<u8>)> = (0..512)
        .map(|i| {
            let m = sample_message(&mut rng, i);
            let w = encode(&m, i as u16);
            (m, w)
        })
        .collect();
    let mut d = Decoder::new();
    let mut t = Tally::default();
    let mut buf = Vec::with_capacity(MAX_WIRE_FRAME_LEN + 16);
    for _ in 0..TRIALS {
        let (_, wire) = &originals[rng.below(originals.len())];
        corrupt(&mut rng, wire, &mut buf);
        if buf == *wire {
            t.unchanged += 1;
        }
        // Flush before, terminate after: each trial is judged on its own.
        d.feed(0);
        let mut outcomes: Vec<_> = d.push(&buf).collect();
        outcomes.extend(d.feed(0));
        for r in outcomes {
            match r {
                Ok(f) if encode(&f.message, f.header.seq) == *wire => t.accepted_identical += 1,
                Ok(_) => t.accepted_corrupt += 1,
                Err(_) => t.rejections += 1,
            }
        }
    }
    println!("{t:?}\n{:#?}", d.counters());
    assert_eq!(t.accepted_corrupt, 0, "corrupted frames accepted: {t:?}");
    // The corruption really corrupted (identical acceptances come from damage
    // confined to the delimiter or to bytes after it), and every rejection was
    // counted under one of the decoder's error kinds.
    assert!(t.unchanged < TRIALS / 100, "{t:?}");
    assert!(t.accepted_identical < TRIALS / 10, "{t:?}");
    assert!(t.rejections >= (TRIALS - TRIALS / 10) as u64, "{t:?}");
    assert_eq!(u64::from(d.counters().rejected()), t.rejections);
    let c = d.counters();
    assert!(
        c.crc_errors > 0 && c.cobs_errors > 0 && c.too_short > 0,
        "{c:?}"
    );
}

#[test]
fn resync_after_garbage_bursts() {
    let mut rng = XorShift::new(42);
    let mut d = Decoder::new();
    for round in 0..2_000 {
        // Random garbage (zeros included, so it also forms bogus frames),
        // sometimes longer than the largest frame.
        let n = rng.below(if round % 10 == 0 { 2_000 } else { 300 });
        let garbage: Vec<u8> = (0..n).map(|_| rng.byte()).collect();
        for r in d.push(&garbage) {
            assert!(r.is_err(), "garbage accepted in round {round}: {r:?}");
        }
        let msg = sample_message(&mut rng, round);
        let mut stream = vec![0u8];
        stream.extend_from_slice(&encode(&msg, round as u16));
        let got: Vec<_> = d.push(&stream).collect();
        // The delimiter may close the garbage (one error), then the frame.
        let last = got
            .last()
            .expect("frame outcome")
            .as_ref()
            .expect("valid frame after resync");
        assert_eq!(
            encode(&last.message, last.header.seq),
            encode(&msg, round as u16)
        );
        assert!(got.len() <= 2);
    }
    assert_eq!(d.counters().frames_ok, 2_000);
    assert!(d.counters().overlong > 0);
}
