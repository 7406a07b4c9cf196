//! Capture-file format: round trip, error cases, and replay of a recording.
#![allow(clippy::unwrap_used)]

mod common;

use common::*;
use hil_protocol::capture::*;
use hil_protocol::*;

fn write_capture(records: &[Record<'_>]) -> Vec<u8> {
    let mut file = vec![0u8; FILE_HEADER_LEN];
    let header = FileHeader {
        protocol_version: PROTOCOL_VERSION,
        link_baud: 2_000_000,
    };
    assert_eq!(header.encode(&mut file).unwrap(), FILE_HEADER_LEN);
    for r in records {
        let mut buf = vec![0u8; r.encoded_len()];
        assert_eq!(r.encode(&mut buf).unwrap(), buf.len());
        file.extend_from_slice(&buf);
    }
    file
}

#[test]
fn header_layout_is_the_documented_one() {
    let mut buf = [0u8; FILE_HEADER_LEN];
    FileHeader {
        protocol_version: 1,
        link_baud: 2_000_000,
    }
    .encode(&mut buf)
    .unwrap();
    assert_eq!(&buf, b"HIL-CAP\n\x01\x00\x01\x00\x80\x84\x1e\x00");
    let mut rec = [0u8; RECORD_HEADER_LEN + 2];
    Record {
        timestamp_ns: 0x0102_0304_0506_0708,
        direction: Direction::ControllerToHost,
        data: &[0xAB, 0x00],
    }
    .encode(&mut rec)
    .unwrap();
    assert_eq!(rec, [8, 7, 6, 5, 4, 3, 2, 1, 1, 0, 2, 0, 0xAB, 0x00]);
}

#[test]
fn recording_replays_through_the_decoder() {
    let mut rng = XorShift::new(9);
    let tx: Vec<Vec<u8>> = (0..50)
        .map(|i| encode(&sample_message(&mut rng, i), i as u16))
        .collect();
    // Split frames across records, as a UART read loop would.
    let stream: Vec<u8> = tx.concat();
    let chunks: Vec<&[u8]> = stream.chunks(37).collect();
    let records: Vec<Record<'_>> = chunks
        .iter()
        .enumerate()
        .map(|(i, c)| Record {
            timestamp_ns: i as u64 * 1_000_000,
            direction: if i % 2 == 0 {
                Direction::HostToController
            } else {
                Direction::ControllerToHost
            },
            data: c,
        })
        .collect();
    let file = write_capture(&records);

    let header = FileHeader::decode(&file).unwrap();
    assert_eq!(
        header,
        FileHeader {
            protocol_version: PROTOCOL_VERSION,
            link_baud: 2_000_000
        }
    );
    let read: Vec<Record<'_>> = records_of(&file);
    assert_eq!(read, records);
    let mut d = Decoder::new();
    let frames = read
        .iter()
        .flat_map(|r| d.push(r.data).collect::<Vec<_>>())
        .filter(Result::is_ok)
        .count();
    assert_eq!(frames, 50);
}

fn records_of(file: &[u8]) -> Vec<Record<'_>> {
    records(&file[FILE_HEADER_LEN..])
        .map(Result::unwrap)
        .collect()
}

#[test]
fn errors() {
    let file = write_capture(&[Record {
        timestamp_ns: 5,
        direction: Direction::HostToController,
        data: &[1, 2, 3],
    }]);
    // Truncated record: reported with the total length needed.
    let cut = &file[FILE_HEADER_LEN..file.len() - 1];
    let got: Vec<_> = records(cut).collect();
    assert_eq!(
        got,
        [Err(CaptureError::Truncated {
            needed: RECORD_HEADER_LEN + 3
        })]
    );
    assert_eq!(
        RecordHeader::decode(&cut[..4]),
        Err(CaptureError::Truncated {
            needed: RECORD_HEADER_LEN
        })
    );
    // Bad magic, version, direction.
    let mut bad = file.clone();
    bad[0] = b'X';
    assert_eq!(FileHeader::decode(&bad), Err(CaptureError::BadMagic));
    let mut bad = file.clone();
    bad[8] = 9;
    assert_eq!(
        FileHeader::decode(&bad),
        Err(CaptureError::UnsupportedVersion(9))
    );
    assert_eq!(
        FileHeader::decode(&file[..10]),
        Err(CaptureError::Truncated {
            needed: FILE_HEADER_LEN
        })
    );
    let mut bad = file.clone();
    bad[FILE_HEADER_LEN + 8] = 2;
    assert_eq!(
        records(&bad[FILE_HEADER_LEN..]).next(),
        Some(Err(CaptureError::BadDirection(2)))
    );
    // Encoder limits.
    let big = vec![0u8; MAX_RECORD_DATA + 1];
    let r = Record {
        timestamp_ns: 0,
        direction: Direction::HostToController,
        data: &big,
    };
    assert_eq!(
        r.encode(&mut [0u8; 16]),
        Err(CaptureError::TooLong(MAX_RECORD_DATA + 1))
    );
    let r = Record {
        timestamp_ns: 0,
        direction: Direction::HostToController,
        data: &[1, 2],
    };
    assert_eq!(
        r.encode(&mut [0u8; 13]),
        Err(CaptureError::BufferTooSmall { needed: 14 })
    );
    assert_eq!(
        FileHeader {
            protocol_version: 1,
            link_baud: 0
        }
        .encode(&mut [0u8; 15]),
        Err(CaptureError::BufferTooSmall {
            needed: FILE_HEADER_LEN
        })
    );
}

proptest::proptest! {
    #[test]
    fn capture_reader_never_panics(bytes in proptest::collection::vec(proptest::prelude::any::<u8>(), 0..300)) {
        let _ = FileHeader::decode(&bytes);
        let mut total = 0usize;
        for r in records(&bytes) {
            match r {
                Ok(rec) => total += rec.encoded_len(),
                Err(_) => break,
            }
        }
        proptest::prop_assert!(total <= bytes.len());
    }
}
