//! The dictionary against every table of the product: each test fails when one side
//! changes without the other (docs/PROTOCOL.md, section 16).

#![allow(clippy::expect_used, clippy::panic)]

use std::collections::BTreeMap;

use controller::config_keys::{self, KeyKind};
use controller::{Config, Faults, Stage};
use controller_node::node_keys;
use controller_node::NodeConfig;
use dsr_dictionary::{Dictionary, Range};
use hil_protocol::message::status_flags;
use hil_protocol::{
    ActuatorCommand, ConfigAck, ConfigCommit, ConfigEntry, ConfigSetBatch, Event, FlightFrame,
    Heartbeat, Hello, Housekeeping, Message, MessageType, Mode, Nack, NackReason, Navigation, Role,
    SensorFrame, Telemetry,
};

mod codes;
mod header;
mod keys;
mod messages;

use messages::samples;

fn dict() -> Dictionary {
    Dictionary::load().expect("dictionary/dsr.toml parses")
}

fn by_name<T>(items: &[T], name: impl Fn(&T) -> &str) -> BTreeMap<String, &T> {
    items.iter().map(|i| (name(i).to_owned(), i)).collect()
}

// ---- identity ----

#[test]
fn hash_is_the_crc_of_the_committed_bytes_in_canonical_form() {
    let bytes = dsr_dictionary::SOURCE.as_bytes();
    assert_eq!(hil_protocol::dictionary::DICTIONARY, bytes, "one file");
    assert_eq!(hil_protocol::DICTIONARY_HASH, hil_protocol::crc32c(bytes));
    assert!(!bytes.contains(&b'\r'), "CR in the dictionary (LF only)");
    assert!(!bytes.contains(&b'\t'), "tab in the dictionary");
    for (i, line) in dsr_dictionary::SOURCE.lines().enumerate() {
        assert_eq!(line, line.trim_end(), "trailing blank on line {}", i + 1);
    }
    assert!(bytes.ends_with(b"\n") && !bytes.ends_with(b"\n\n"));
    let d = dict();
    assert_eq!(d.dictionary.name, "dsr");
    assert_eq!(
        d.dictionary.protocol_version,
        hil_protocol::PROTOCOL_VERSION
    );
}

// ---- the ICD ----

#[test]
fn icd_tables_are_the_dictionarys() {
    let path = concat!(env!("CARGO_MANIFEST_DIR"), "/../docs/PROTOCOL.md");
    let doc = std::fs::read_to_string(path).expect("docs/PROTOCOL.md");
    let (updated, stale) = dsr_dictionary::render::update(&doc, &dict());
    if std::env::var_os("UPDATE_ICD").is_some() && !stale.is_empty() {
        std::fs::write(path, &updated).expect("write docs/PROTOCOL.md");
        return;
    }
    assert!(
        stale.is_empty(),
        "docs/PROTOCOL.md differs from dictionary/dsr.toml in {stale:?}; \
         `UPDATE_ICD=1 cargo test -p dsr-dictionary --test drift` rewrites those tables"
    );
}

/// A field with a `range` is one the decoder validates: every value of the field outside
/// it is `InvalidField`, every one inside decodes (byte fields, and the u16 bit sets).
#[test]
fn field_ranges_are_what_the_decoder_accepts() {
    let d = dict();
    let mut checked = 0;
    for (msg, _) in samples() {
        let ty = msg.msg_type();
        let def = d.message(&format!("{ty:?}")).expect("listed");
        let mut payload = [0u8; hil_protocol::MAX_PAYLOAD_LEN];
        let len = msg.encode_payload(&mut payload).expect("encodes");
        for f in def.fields.iter().filter(|f| f.range.is_some()) {
            let max: u32 = match f.ty.as_str() {
                "u8" => 0xFF,
                "u16" => 0xFFFF,
                other => panic!("{}.{}: a range on a {other} field", def.name, f.name),
            };
            let range = Range::parse(f.range.as_deref().unwrap_or_default()).expect("range");
            for v in 0..=max {
                let mut p = payload;
                p[f.offset..f.offset + f.size].copy_from_slice(&v.to_le_bytes()[..f.size]);
                let r = Message::decode_payload(ty, &p[..len]);
                let invalid = matches!(r, Err(hil_protocol::DecodeError::InvalidField { .. }));
                assert_eq!(
                    !invalid,
                    range.contains(f64::from(v)),
                    "{}.{} = {v}",
                    def.name,
                    f.name
                );
                checked += 1;
            }
        }
    }
    // role (Hello, HelloAck), mode, reason; Housekeeping's mode and stage, Event's severity;
    // the flight frames' `fresh`.
    assert_eq!(checked, 7 * 256 + 2 * 65_536);
}
