//! One test per decoder outcome: each drives exactly one counter.
#![allow(clippy::unwrap_used, clippy::expect_used)]

mod common;

use common::*;
use hil_protocol::*;

/// Decodes `wire` and checks the single outcome and the full counter set.
fn expect_one(wire: &[u8], expected: Counters) -> Result<Frame, DecodeError> {
    let (out, counters) = decode_all(wire);
    assert_eq!(out.len(), 1, "{out:?}");
    assert_eq!(counters, expected);
    out.into_iter().next().unwrap()
}

fn mode_payload(m: u8) -> Vec<u8> {
    vec![m]
}

#[test]
fn frames_ok() {
    let r = expect_one(
        &raw_wire(PROTOCOL_VERSION, 0x20, 0, 1, &mode_payload(0)),
        Counters {
            frames_ok: 1,
            ..Counters::default()
        },
    );
    assert_eq!(r.unwrap().message, Message::ModeCommand(Mode::Enable));
}

#[test]
fn cobs_error() {
    // Code byte 0x05 promises 4 data bytes, only 2 follow before the delimiter.
    let r = expect_one(
        &[0x05, 0x11, 0x22, 0x00],
        Counters {
            cobs_errors: 1,
            ..Counters::default()
        },
    );
    assert_eq!(r, Err(DecodeError::Cobs));
}

#[test]
fn overlong() {
    let mut wire = vec![0x55u8; MAX_WIRE_FRAME_LEN];
    wire.push(0);
    let r = expect_one(
        &wire,
        Counters {
            overlong: 1,
            ..Counters::default()
        },
    );
    assert_eq!(r, Err(DecodeError::Overlong));
    // The longest legal frame still fits the buffer.
    let batch = ConfigSetBatch {
        entries: heapless::Vec::from_slice(
            &[ConfigEntry {
                key: 0xFFFF,
                value: f64::from_bits(u64::MAX),
            }; 16],
        )
        .unwrap(),
    };
    let wire = encode(&Message::ConfigSetBatch(batch), 0xFFFF);
    assert_eq!(wire.len(), MAX_WIRE_FRAME_LEN);
    assert!(expect_one(
        &wire,
        Counters {
            frames_ok: 1,
            ..Counters::default()
        }
    )
    .is_ok());
}

#[test]
fn too_short() {
    let wire = ref_cobs(&[1, 0x20, 0, 0, 1, 0, 1, 2, 3]); // 9 < header + CRC
    let r = expect_one(
        &wire,
        Counters {
            too_short: 1,
            ..Counters::default()
        },
    );
    assert_eq!(r, Err(DecodeError::TooShort { len: 9 }));
}

#[test]
fn crc_error() {
    let good = encode(&Message::ModeCommand(Mode::Safe), 3);
    let mut raw = good.clone();
    // Flip one bit of the payload byte (COBS byte 0 is overhead, 1..=6 header).
    raw[7] ^= 0x01;
    let r = expect_one(
        &raw,
        Counters {
            crc_errors: 1,
            ..Counters::default()
        },
    );
    assert!(matches!(r, Err(DecodeError::Crc { .. })), "{r:?}");
}

#[test]
fn length_mismatch() {
    let r = expect_one(
        &raw_wire(PROTOCOL_VERSION, 0x20, 0, 2, &mode_payload(1)),
        Counters {
            length_mismatch: 1,
            ..Counters::default()
        },
    );
    assert_eq!(
        r,
        Err(DecodeError::LengthMismatch {
            header: 2,
            actual: 1
        })
    );
}

#[test]
fn version_mismatch_rejects_non_handshake() {
    let r = expect_one(
        &raw_wire(1, 0x20, 0, 1, &mode_payload(1)),
        Counters {
            version_mismatch: 1,
            ..Counters::default()
        },
    );
    assert_eq!(r, Err(DecodeError::VersionMismatch { received: 1 }));
}

#[test]
fn version_mismatch_delivers_handshake() {
    // A version-1 peer says Hello (no dictionary hash): delivered (so we can Nack it) and
    // counted.
    let hello = [1u8, 1, 0xAA, 0, 0, 0, 0x78, 0x56, 0x34, 0x12];
    let r = expect_one(
        &raw_wire(1, 0x01, 0, 10, &hello),
        Counters {
            frames_ok: 1,
            handshake_version_mismatch: 1,
            ..Counters::default()
        },
    );
    let Message::Hello(h) = r.unwrap().message else {
        unreachable!()
    };
    assert_eq!(
        h,
        Hello {
            protocol_version: 1,
            role: Role::Host,
            capabilities: 0xAA,
            build_id: 0x1234_5678,
            dictionary: None,
        }
    );
    assert!(!h.is_compatible());
}

#[test]
fn unknown_type() {
    let r = expect_one(
        &raw_wire(PROTOCOL_VERSION, 0x99, 0, 1, &[1]),
        Counters {
            unknown_type: 1,
            ..Counters::default()
        },
    );
    assert_eq!(r, Err(DecodeError::UnknownType(0x99)));
}

#[test]
fn bad_length() {
    let r = expect_one(
        &raw_wire(PROTOCOL_VERSION, 0x20, 0, 2, &[1, 1]),
        Counters {
            bad_length: 1,
            ..Counters::default()
        },
    );
    assert_eq!(
        r,
        Err(DecodeError::BadLength {
            msg_type: MessageType::ModeCommand,
            len: 2
        })
    );
    // A batch whose length is not 1 + 10 n.
    let r = expect_one(
        &raw_wire(PROTOCOL_VERSION, 0x11, 0, 12, &[1; 12]),
        Counters {
            bad_length: 1,
            ..Counters::default()
        },
    );
    assert!(matches!(
        r,
        Err(DecodeError::BadLength {
            msg_type: MessageType::ConfigSetBatch,
            len: 12
        })
    ));
}

#[test]
fn invalid_field() {
    let cases: [(u8, Vec<u8>); 4] = [
        (0x20, vec![9]),                            // mode 9
        (0x01, vec![1, 3, 0, 0, 0, 0, 0, 0, 0, 0]), // role 3
        (0x7F, vec![0x20, 1, 0, 0]),                // reason 0
        (0x11, {
            let mut v = vec![2];
            v.extend([0u8; 10]);
            v
        }), // count 2, one entry
    ];
    for (ty, payload) in cases {
        let wire = raw_wire(PROTOCOL_VERSION, ty, 0, payload.len() as u16, &payload);
        let r = expect_one(
            &wire,
            Counters {
                invalid_field: 1,
                ..Counters::default()
            },
        );
        assert_eq!(
            r,
            Err(DecodeError::InvalidField {
                msg_type: MessageType::from_u8(ty).unwrap()
            })
        );
    }
}

#[test]
fn sequence_gaps_and_duplicates_are_counted_not_rejected() {
    let msg = Message::ModeCommand(Mode::Enable);
    let seqs = [65534u16, 65535, 0, 0, 1, 5, 4];
    let stream: Vec<u8> = seqs.iter().flat_map(|&s| encode(&msg, s)).collect();
    let (out, c) = decode_all(&stream);
    let checks: Vec<SeqCheck> = out.into_iter().map(|r| r.unwrap().seq).collect();
    assert_eq!(
        checks,
        [
            SeqCheck::First,
            SeqCheck::InOrder,
            SeqCheck::InOrder, // wraps
            SeqCheck::Duplicate,
            SeqCheck::InOrder,
            SeqCheck::Gap { expected: 2 },
            SeqCheck::Gap { expected: 6 }, // backwards is a gap too
        ]
    );
    assert_eq!(
        c,
        Counters {
            frames_ok: 7,
            seq_gaps: 2,
            seq_duplicates: 1,
            ..Counters::default()
        }
    );
}

#[test]
fn hello_restarts_sequence_tracking() {
    let hello = Message::Hello(Hello {
        protocol_version: PROTOCOL_VERSION,
        role: Role::Host,
        capabilities: 0,
        build_id: 0,
        dictionary: Some(DICTIONARY_HASH),
    });
    let mode = Message::ModeCommand(Mode::Enable);
    let stream: Vec<u8> = [encode(&mode, 100), encode(&hello, 0), encode(&mode, 1)].concat();
    let (out, c) = decode_all(&stream);
    let checks: Vec<SeqCheck> = out.into_iter().map(|r| r.unwrap().seq).collect();
    assert_eq!(
        checks,
        [SeqCheck::First, SeqCheck::First, SeqCheck::InOrder]
    );
    assert_eq!(c.seq_gaps, 0);
}

#[test]
fn empty_frames_are_ignored_and_reset_keeps_counters() {
    let mut d = Decoder::new();
    assert_eq!(d.push(&[0, 0, 0]).count(), 0);
    assert_eq!(d.counters(), &Counters::default());
    // Partial frame, then reset: the partial bytes are gone.
    let wire = encode(&Message::ModeCommand(Mode::Reset), 9);
    assert_eq!(d.push(&wire[..5]).count(), 0);
    d.reset();
    let out: Vec<_> = d.push(&wire).collect();
    assert_eq!(out.len(), 1);
    assert!(out[0].is_ok());
    let _ = d.push(&[1, 0]).count(); // too short
    d.reset();
    assert_eq!(d.counters().too_short, 1);
    assert_eq!(d.counters().rejected(), 1);
}

#[test]
fn heartbeat_snapshots_counters() {
    let c = Counters {
        frames_ok: 10,
        crc_errors: 2,
        cobs_errors: 1,
        seq_gaps: 3,
        seq_duplicates: 4,
        ..Counters::default()
    };
    let hb = Heartbeat::from_counters(77, &c);
    assert_eq!(
        hb,
        Heartbeat {
            uptime_ms: 77,
            frames_ok: 10,
            frames_rejected: 3,
            seq_gaps: 3,
            seq_duplicates: 4
        }
    );
}
