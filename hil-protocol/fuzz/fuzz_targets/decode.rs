//! Feeds arbitrary bytes to the streaming decoder, in chunks whose sizes come
//! from the input, and checks the invariants that must hold for any input.
#![no_main]

use hil_protocol::{encode_frame, Decoder, MAX_WIRE_FRAME_LEN};
use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    let (split, stream) = match data.split_first() {
        Some((&s, rest)) => (usize::from(s).max(1), rest),
        None => return,
    };
    let mut dec = Decoder::new();
    let mut delivered = 0u32;
    let mut errors = 0u32;
    for chunk in stream.chunks(split) {
        for outcome in dec.push(chunk) {
            match outcome {
                Ok(frame) => {
                    delivered += 1;
                    // Anything accepted must re-encode to a frame that decodes
                    // to the same message.
                    let mut buf = [0u8; MAX_WIRE_FRAME_LEN];
                    let n = encode_frame(&frame.message, frame.header.seq, &mut buf)
                        .expect("a decoded message re-encodes");
                    let mut again = Decoder::new();
                    let back: Vec<_> = again.push(&buf[..n]).collect();
                    assert_eq!(back.len(), 1);
                    let back = back.into_iter().next().unwrap().expect("re-encoded frame decodes");
                    // Compare encodings: NaN payloads make PartialEq unusable.
                    let mut buf2 = [0u8; MAX_WIRE_FRAME_LEN];
                    let n2 = encode_frame(&back.message, back.header.seq, &mut buf2).unwrap();
                    assert_eq!(&buf[..n], &buf2[..n2]);
                }
                Err(_) => errors += 1,
            }
        }
    }
    let c = dec.counters();
    assert_eq!(c.frames_ok, delivered);
    assert_eq!(c.rejected(), errors);
});
