//! Property tests: every message round-trips bit-exactly; the decoder never
//! panics and accounts for every frame on arbitrary input.
#![allow(clippy::unwrap_used, clippy::expect_used)]

mod common;

use common::*;
use hil_protocol::*;
use proptest::prelude::*;

fn payload_bytes(msg: &Message) -> Vec<u8> {
    let mut buf = [0u8; MAX_PAYLOAD_LEN];
    let n = msg.encode_payload(&mut buf).unwrap();
    buf[..n].to_vec()
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(2000))]

    #[test]
    fn every_message_roundtrips(msg in any_message(), seq in any::<u16>()) {
        let wire = encode(&msg, seq);
        prop_assert_eq!(wire.len(), wire_len(msg.payload_len()));
        prop_assert_eq!(wire.iter().position(|&b| b == 0), Some(wire.len() - 1));
        let (out, counters) = decode_all(&wire);
        prop_assert_eq!(out.len(), 1);
        let frame = out.into_iter().next().unwrap().unwrap();
        prop_assert_eq!(frame.header.seq, seq);
        prop_assert_eq!(frame.header.msg_type, msg.msg_type() as u8);
        prop_assert_eq!(frame.seq, SeqCheck::First);
        // Bit identity (NaN payloads included), then value equality where defined.
        prop_assert_eq!(payload_bytes(&frame.message), payload_bytes(&msg));
        if !format!("{msg:?}").contains("NaN") {
            prop_assert_eq!(&frame.message, &msg);
        }
        prop_assert_eq!(counters.frames_ok, 1);
        prop_assert_eq!(counters.rejected(), 0);
    }

    #[test]
    fn crate_matches_reference_crc_and_cobs(msg in any_message(), seq in any::<u16>()) {
        let payload = payload_bytes(&msg);
        let expected = raw_wire(PROTOCOL_VERSION, msg.msg_type() as u8, seq, payload.len() as u16, &payload);
        prop_assert_eq!(encode(&msg, seq), expected);
    }

    #[test]
    fn decoder_never_panics_and_accounts_for_everything(
        stream in proptest::collection::vec(any::<u8>(), 0..4096),
        chunk in 1usize..300,
    ) {
        let mut d = Decoder::new();
        let (mut ok, mut err) = (0u32, 0u32);
        for c in stream.chunks(chunk) {
            for r in d.push(c) {
                match r { Ok(_) => ok += 1, Err(_) => err += 1 }
            }
        }
        prop_assert_eq!(d.counters().frames_ok, ok);
        prop_assert_eq!(d.counters().rejected(), err);
    }

    #[test]
    fn valid_frames_interleaved_with_noise_survive(
        msgs in proptest::collection::vec(any_message(), 1..8),
        noise in proptest::collection::vec(proptest::collection::vec(1u8..=255, 0..400), 8),
        chunk in 1usize..64,
    ) {
        // Noise without delimiters, then a delimiter, then a frame: each frame
        // must come through regardless of the garbage before it.
        let mut stream = Vec::new();
        for (i, m) in msgs.iter().enumerate() {
            stream.extend_from_slice(&noise[i]);
            stream.push(0);
            stream.extend_from_slice(&encode(m, i as u16));
        }
        let mut d = Decoder::new();
        let mut got = Vec::new();
        for c in stream.chunks(chunk) {
            got.extend(d.push(c).filter_map(Result::ok));
        }
        prop_assert_eq!(got.len(), msgs.len());
        for (f, m) in got.iter().zip(&msgs) {
            prop_assert_eq!(payload_bytes(&f.message), payload_bytes(m));
        }
    }

    #[test]
    fn payload_decoder_total_on_any_bytes(ty in proptest::sample::select(MessageType::ALL.to_vec()),
                                          payload in proptest::collection::vec(any::<u8>(), 0..200)) {
        // Never panics; accepts exactly the valid lengths (or flags a field).
        match Message::decode_payload(ty, &payload) {
            Ok(m) => {
                prop_assert!(ty.accepts_len(payload.len()));
                prop_assert_eq!(payload_bytes(&m), payload);
            }
            Err(DecodeError::BadLength { .. }) => prop_assert!(!ty.accepts_len(payload.len())),
            Err(DecodeError::InvalidField { msg_type }) => prop_assert_eq!(msg_type, ty),
            Err(e) => prop_assert!(false, "unexpected {:?}", e),
        }
    }
}

#[test]
fn byte_by_byte_equals_one_chunk() {
    let mut rng = XorShift::new(7);
    let stream: Vec<u8> = (0..200)
        .flat_map(|i| encode(&sample_message(&mut rng, i), i as u16))
        .collect();
    let (chunked, c1) = decode_all(&stream);
    let mut d = Decoder::new();
    let bytewise: Vec<_> = stream.iter().filter_map(|&b| d.feed(b)).collect();
    assert_eq!(chunked, bytewise);
    assert_eq!(&c1, d.counters());
    assert_eq!(c1.frames_ok, 200);
}

#[test]
fn encoder_sequence_wraps_and_advances_only_on_success() {
    let mut enc = Encoder::new();
    let mut buf = [0u8; MAX_WIRE_FRAME_LEN];
    let msg = Message::ModeCommand(Mode::Safe);
    let mut d = Decoder::new();
    for i in 0..70_000u32 {
        let n = enc.encode(&msg, &mut buf).unwrap();
        let f = d.push(&buf[..n]).next().unwrap().unwrap();
        assert_eq!(f.header.seq, i as u16);
        assert_eq!(
            f.seq,
            if i == 0 {
                SeqCheck::First
            } else {
                SeqCheck::InOrder
            }
        );
    }
    let before = enc.next_seq();
    assert_eq!(
        enc.encode(&msg, &mut buf[..3]),
        Err(EncodeError::BufferTooSmall {
            needed: wire_len(1)
        })
    );
    assert_eq!(enc.next_seq(), before);
    assert_eq!(d.counters().seq_gaps, 0);
}

#[test]
fn empty_batch_does_not_encode() {
    let msg = Message::ConfigSetBatch(ConfigSetBatch::default());
    let mut buf = [0u8; MAX_WIRE_FRAME_LEN];
    assert_eq!(
        encode_frame(&msg, 0, &mut buf),
        Err(EncodeError::EmptyBatch)
    );
}

#[test]
fn crc_check_value() {
    assert_eq!(crc32c(b"123456789"), 0xE306_9283);
    assert_eq!(ref_crc32c(b"123456789"), 0xE306_9283);
}
