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
    ActuatorCommand, ConfigAck, ConfigCommit, ConfigEntry, ConfigSetBatch, Heartbeat, Hello,
    Message, MessageType, Mode, Nack, NackReason, Role, SensorFrame, Telemetry,
};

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

// ---- configuration keys ----

fn kind(ty: &str, values: Option<&Vec<String>>) -> String {
    match values {
        Some(v) => format!(
            "enum: {}",
            v.iter()
                .enumerate()
                .map(|(i, n)| format!("{i} {n}"))
                .collect::<Vec<_>>()
                .join(", ")
        ),
        None => ty.to_owned(),
    }
}

fn rust_kind(k: KeyKind) -> String {
    match k {
        KeyKind::Real => "real".to_owned(),
        KeyKind::Limit => "limit".to_owned(),
        KeyKind::Bool => "bool".to_owned(),
        KeyKind::Count => "u32".to_owned(),
        // "enum: 0 ppc, 1 pd" and the like.
        enumeration => enumeration.name().to_owned(),
    }
}

#[test]
fn config_keys_are_the_controllers_table() {
    let d = dict();
    let paper = Config::<f64>::paper();
    let rust: Vec<(u16, &str, String, f64)> = config_keys::KEYS
        .iter()
        .zip(config_keys::NAMES)
        .zip(config_keys::KINDS)
        .map(|((&k, n), kind)| {
            let v = config_keys::get(&paper, k).expect("every key has a value");
            (k, n, rust_kind(kind), v)
        })
        .collect();
    let ours: Vec<(u16, &str, String, f64)> = d
        .config_keys
        .iter()
        .map(|k| {
            (
                k.id,
                k.name.as_str(),
                kind(&k.ty, k.values.as_ref()),
                k.default,
            )
        })
        .collect();
    assert_eq!(ours.len(), rust.len(), "number of keys");
    for (o, r) in ours.iter().zip(&rust) {
        assert_eq!(
            o, r,
            "key 0x{:04X}: dictionary vs controller::config_keys",
            r.0
        );
    }
}

/// Values just outside each finite bound of a key's range are refused by
/// `Config::validated` naming that key; values just inside are never refused for the key
/// alone (only `Inconsistent`, a rule over several keys).
#[test]
fn config_key_ranges_are_what_the_controller_validates() {
    let d = dict();
    let outside = |x: f64, up: bool| {
        let step = (x.abs() * 1e-9).max(1e-12);
        if up {
            x + step
        } else {
            x - step
        }
    };
    let mut checked = 0;
    for k in &d.config_keys {
        let range = Range::parse(&k.range).expect("range notation");
        let mut probes = Vec::new();
        for i in &range.0 {
            if i.lo.is_finite() {
                probes.push((
                    if i.lo_closed {
                        outside(i.lo, false)
                    } else {
                        i.lo
                    },
                    false,
                ));
                probes.push((
                    if i.lo_closed {
                        i.lo
                    } else {
                        outside(i.lo, true)
                    },
                    true,
                ));
            }
            if i.hi.is_finite() {
                probes.push((
                    if i.hi_closed {
                        outside(i.hi, true)
                    } else {
                        i.hi
                    },
                    false,
                ));
                probes.push((
                    if i.hi_closed {
                        i.hi
                    } else {
                        outside(i.hi, false)
                    },
                    true,
                ));
            }
            if i.hi == f64::INFINITY {
                probes.push((f64::INFINITY, i.hi_closed));
            }
        }
        if k.ty == "bool" || k.ty == "enum" || k.ty == "u32" {
            // Carried as integers: the key table refuses a non-integer or out-of-range
            // value at set(); the bound itself is checked by the probes below.
            probes.retain(|(v, _)| v.fract() == 0.0);
        }
        for (v, accepted) in probes {
            let mut cfg = Config::<f64>::paper();
            let set = config_keys::set(&mut cfg, k.id, v);
            let verdict = set
                .map_err(|_| None)
                .and_then(|()| cfg.validated().map(|_| ()).map_err(Some));
            let refused_for_key = match &verdict {
                Ok(()) => false,
                Err(None) => true,
                Err(Some(e)) => {
                    e.field == k.name
                        && e.reason != controller::config::ConfigErrorReason::Inconsistent
                }
            };
            assert_eq!(
                !refused_for_key,
                accepted,
                "{} = {v:e}: range {} says {}, the controller says {verdict:?}",
                k.name,
                k.range,
                if accepted { "accepted" } else { "refused" }
            );
            checked += 1;
        }
    }
    assert!(checked > 300, "only {checked} probes");
}

#[test]
fn node_keys_are_the_nodes_table() {
    let d = dict();
    let built_in = NodeConfig::default();
    assert_eq!(d.node_keys.len(), node_keys::KEYS.len());
    for ((k, &id), name) in d
        .node_keys
        .iter()
        .zip(&node_keys::KEYS)
        .zip(node_keys::NAMES)
    {
        assert_eq!((k.id, k.name.as_str()), (id, name));
        assert_eq!(
            Some(k.default),
            node_keys::get(&built_in, id),
            "{name} default"
        );
        let range = Range::parse(&k.range).expect("range");
        let mut probes = vec![
            -1.0, 0.0, 1e-4, 5e-4, 0.001, 0.0099, 0.01, 0.5, 1.0, 9.99, 10.0,
        ];
        probes.extend([10.001, 3600.0, 3600.5, 4294967295.0, 4294967296.0, 1.5]);
        for v in probes {
            let mut cfg = NodeConfig::default();
            let ok = node_keys::set(&mut cfg, id, v).is_ok();
            let integral = k.ty != "u32" || v.fract() == 0.0;
            assert_eq!(
                ok,
                range.contains(v) && integral,
                "{name} = {v}: range {}",
                k.range
            );
        }
    }
}

// ---- faults, flags, stages, commands, reasons ----

const FAULTS: [(Faults, &str); 14] = [
    (Faults::INPUT_NON_FINITE, "INPUT_NON_FINITE"),
    (Faults::INPUT_OUT_OF_RANGE, "INPUT_OUT_OF_RANGE"),
    (Faults::TIME_NOT_MONOTONIC, "TIME_NOT_MONOTONIC"),
    (Faults::MODEL_SINGULAR, "MODEL_SINGULAR"),
    (Faults::FUNNEL_EDGE, "FUNNEL_EDGE"),
    (Faults::FUNNEL_WIDENED, "FUNNEL_WIDENED"),
    (Faults::DISTRIBUTION_SINGULAR, "DISTRIBUTION_SINGULAR"),
    (Faults::OUTPUT_NON_FINITE, "OUTPUT_NON_FINITE"),
    (Faults::SAFE_MODE, "SAFE_MODE"),
    (Faults::WATCHDOG, "WATCHDOG"),
    (Faults::FORCE_UNREACHABLE, "FORCE_UNREACHABLE"),
    (Faults::TIME_JUMP, "TIME_JUMP"),
    (Faults::ACTUATOR_MISMATCH, "ACTUATOR_MISMATCH"),
    (Faults::START_REFUSED, "START_REFUSED"),
];

#[test]
fn faults_are_the_controllers() {
    use dsr_dictionary::Severity;
    let d = dict();
    assert_eq!(d.faults.len(), Faults::COUNT, "Faults::COUNT");
    assert_eq!(FAULTS.len(), Faults::COUNT, "this test's list");
    for (f, (bits, name)) in d.faults.iter().zip(FAULTS) {
        assert_eq!(bits.0.count_ones(), 1);
        assert_eq!((f.bit, f.name.as_str()), (bits.0.trailing_zeros(), name));
        assert_eq!(
            f.refusing,
            Faults::REFUSING.contains(bits),
            "{name} refusing"
        );
        // A refused step is an error; the safe mode (commanded or by the watchdog) critical.
        if f.refusing {
            assert_eq!(f.severity, Severity::Error, "{name}");
        }
        if bits == Faults::SAFE_MODE || bits == Faults::WATCHDOG {
            assert_eq!(f.severity, Severity::Critical, "{name}");
        }
    }
}

#[test]
fn status_flags_stages_and_reasons_are_the_protocols() {
    let d = dict();
    let flags = [
        (status_flags::ENABLED, "ENABLED"),
        (status_flags::SATURATED, "SATURATED"),
        (status_flags::SAFE_MODE, "SAFE_MODE"),
        (status_flags::WATCHDOG, "WATCHDOG"),
        (status_flags::CONFIG_PENDING, "CONFIG_PENDING"),
    ];
    let ours: Vec<_> = d
        .status_flags
        .iter()
        .map(|b| (b.bit, b.name.as_str()))
        .collect();
    let rust: Vec<_> = flags
        .iter()
        .map(|(b, n)| (b.trailing_zeros(), *n))
        .collect();
    assert_eq!(ours, rust, "status flags");

    let stages: Vec<_> = [Stage::Stabilize, Stage::Close, Stage::Dock]
        .iter()
        .map(|s| (*s as u32, format!("{s:?}").to_uppercase()))
        .collect();
    let ours: Vec<_> = d.stages.iter().map(|s| (s.code, s.name.clone())).collect();
    assert_eq!(ours, stages, "stages");

    let reasons: Vec<_> = (0..=u8::MAX)
        .filter_map(|c| NackReason::from_u8(c).map(|r| (u32::from(c), format!("{r:?}"))))
        .collect();
    let ours: Vec<_> = d
        .nack_reasons
        .iter()
        .map(|r| (r.code, r.name.clone()))
        .collect();
    assert_eq!(ours, reasons, "Nack reasons");
}

#[test]
fn one_code_per_mode_command_on_the_wire_and_in_the_c_abi() {
    let d = dict();
    let wire: Vec<_> = (0..=u8::MAX)
        .filter_map(|c| Mode::from_u8(c).map(|m| (u32::from(c), format!("{m:?}").to_uppercase())))
        .collect();
    let ours: Vec<_> = d
        .commands
        .iter()
        .map(|c| (c.code, c.name.clone()))
        .collect();
    assert_eq!(ours, wire, "ModeCommand codes");
    for m in Mode::ALL {
        assert_eq!(Mode::from_u8(m as u8), Some(m));
    }
    let c_abi = [
        (controller_ffi::DSR_COMMAND_ENABLE, "ENABLE"),
        (controller_ffi::DSR_COMMAND_DISABLE, "DISABLE"),
        (controller_ffi::DSR_COMMAND_RESET, "RESET"),
        (controller_ffi::DSR_COMMAND_SAFE, "SAFE"),
    ];
    let c_abi: Vec<_> = c_abi.iter().map(|(c, n)| (*c, (*n).to_owned())).collect();
    assert_eq!(ours, c_abi, "DSR_COMMAND_*");
    let modes = [
        (controller_ffi::DSR_MODE_STANDBY, "STANDBY"),
        (controller_ffi::DSR_MODE_ACTIVE, "ACTIVE"),
        (controller_ffi::DSR_MODE_SAFE, "SAFE"),
    ];
    let modes: Vec<_> = modes.iter().map(|(c, n)| (*c, (*n).to_owned())).collect();
    let ours: Vec<_> = d.modes.iter().map(|c| (c.code, c.name.clone())).collect();
    assert_eq!(ours, modes, "DSR_MODE_*");
}

// ---- the C header ----

/// `#define NAME VALUE` of the header, VALUE evaluated (`3u`, `0x0100u`, `(1u << 4)`).
fn header_defines() -> BTreeMap<String, u64> {
    let text = include_str!("../../controller-ffi/include/dsr_controller.h");
    let int = |s: &str| {
        let s = s.trim_end_matches('u');
        match s.strip_prefix("0x") {
            Some(h) => u64::from_str_radix(h, 16).ok(),
            None => s.parse().ok(),
        }
    };
    text.lines()
        .filter_map(|l| {
            let mut w = l.splitn(3, ' ');
            (w.next()? == "#define").then_some(())?;
            let (name, rest) = (w.next()?, w.next()?.trim());
            let value = match rest.find(')') {
                Some(end) if rest.starts_with('(') => &rest[..=end],
                _ => rest.split_whitespace().next()?,
            };
            let v = match value
                .strip_prefix("(1u << ")
                .and_then(|v| v.strip_suffix(')'))
            {
                Some(shift) => 1u64 << int(shift)?,
                None => int(value)?,
            };
            Some((name.to_owned(), v))
        })
        .collect()
}

fn prefixed(defs: &BTreeMap<String, u64>, prefix: &str) -> BTreeMap<String, u64> {
    defs.iter()
        .filter_map(|(n, v)| Some((n.strip_prefix(prefix)?.to_owned(), *v)))
        .collect()
}

/// `model.links[0].mass` -> `MODEL_LINKS_0_MASS`: the header's `DSR_KEY_*` names.
fn c_name(key: &str) -> String {
    let mut s: String = key
        .chars()
        .map(|c| {
            if c.is_ascii_alphanumeric() {
                c.to_ascii_uppercase()
            } else {
                '_'
            }
        })
        .collect();
    while s.contains("__") {
        s = s.replace("__", "_");
    }
    s.trim_matches('_').to_owned()
}

#[test]
fn header_constants_are_the_dictionarys() {
    let d = dict();
    let defs = header_defines();
    let expect = |items: Vec<(String, u64)>| items.into_iter().collect::<BTreeMap<_, _>>();
    assert_eq!(
        prefixed(&defs, "DSR_COMMAND_"),
        expect(
            d.commands
                .iter()
                .map(|c| (c.name.clone(), u64::from(c.code)))
                .collect()
        )
    );
    assert_eq!(
        prefixed(&defs, "DSR_MODE_"),
        expect(
            d.modes
                .iter()
                .map(|c| (c.name.clone(), u64::from(c.code)))
                .collect()
        )
    );
    assert_eq!(
        prefixed(&defs, "DSR_STAGE_"),
        expect(
            d.stages
                .iter()
                .map(|c| (c.name.clone(), u64::from(c.code)))
                .collect()
        )
    );
    let mut faults = expect(
        d.faults
            .iter()
            .map(|f| (f.name.clone(), 1u64 << f.bit))
            .collect(),
    );
    faults.insert("COUNT".to_owned(), d.faults.len() as u64);
    assert_eq!(prefixed(&defs, "DSR_FAULT_"), faults);
    let keys = prefixed(&defs, "DSR_KEY_");
    let ours = expect(
        d.config_keys
            .iter()
            .map(|k| (c_name(&k.name), u64::from(k.id)))
            .collect(),
    );
    assert_eq!(
        keys.len(),
        d.config_keys.len(),
        "one DSR_KEY_* per key, names unique"
    );
    assert_eq!(keys, ours, "DSR_KEY_*");
}

// ---- messages ----

fn read(payload: &[u8], offset: usize, ty: &str) -> f64 {
    let b = |n: usize| {
        payload
            .get(offset..offset + n)
            .expect("field inside the payload")
    };
    match ty {
        "u8" => f64::from(b(1)[0]),
        "u16" => f64::from(u16::from_le_bytes(b(2).try_into().expect("2"))),
        "u32" => f64::from(u32::from_le_bytes(b(4).try_into().expect("4"))),
        "f32" => f64::from(f32::from_le_bytes(b(4).try_into().expect("4"))),
        "f64" => f64::from_le_bytes(b(8).try_into().expect("8")),
        other => panic!("unknown field type {other}"),
    }
}

/// One message of each type with a distinct value in every field, and those values by
/// the dictionary's field names.
fn samples() -> Vec<(Message, Vec<(String, f64)>)> {
    fn arr(name: &str, v: &[f64]) -> Vec<(String, f64)> {
        v.iter()
            .enumerate()
            .map(|(i, x)| (format!("{name}[{i}]"), *x))
            .collect()
    }
    let n = |s: &str, v: f64| vec![(s.to_owned(), v)];
    let hello = Hello {
        protocol_version: 2,
        role: Role::Host,
        capabilities: 0x0102_0304,
        build_id: 0x0A0B_0C0D,
        dictionary: Some(0x1122_3344),
    };
    let hello_vals = [
        n("protocol_version", 2.0),
        n("role", 1.0),
        n("capabilities", f64::from(0x0102_0304u32)),
        n("build_id", f64::from(0x0A0B_0C0Du32)),
        n("dictionary", f64::from(0x1122_3344u32)),
    ]
    .concat();
    let q: [f64; 9] = core::array::from_fn(|i| 0.5 + i as f64);
    let qd: [f64; 9] = core::array::from_fn(|i| -0.25 - i as f64);
    let sensor_vals = [n("k", 1000.0), arr("q", &q), arr("qd", &qd), n("fe", 12.5)].concat();
    let tau: [f64; 7] = core::array::from_fn(|i| i as f64 - 3.5);
    let act_vals = [
        n("k", 77.0),
        arr("tau", &tau),
        n("stage", 2.0),
        n("flags", f64::from(0x0103u16)),
        n("faults", f64::from(0x8000_0001u32)),
        n("funnel_margin", 0.75),
    ]
    .concat();
    let f4 = |b: f32| -> [f32; 4] { core::array::from_fn(|i| b + i as f32) };
    let as64 = |v: [f32; 4]| v.map(f64::from);
    let tel = Telemetry {
        k: 9,
        e: f4(0.125),
        mu: 0.5,
        s: f4(10.0),
        w_norm: 0.25,
        x: f4(20.0),
        xc: f4(30.0),
        fe: 9.5,
        fd: 10.0,
        step_cost: 12345,
    };
    let tel_vals = [
        n("k", 9.0),
        arr("e", &as64(tel.e)),
        n("mu", 0.5),
        arr("s", &as64(tel.s)),
        n("w_norm", 0.25),
        arr("x", &as64(tel.x)),
        arr("xc", &as64(tel.xc)),
        n("fe", 9.5),
        n("fd", 10.0),
        n("step_cost", 12345.0),
    ]
    .concat();
    let mut batch = ConfigSetBatch::default();
    batch
        .entries
        .push(ConfigEntry {
            key: 0x0102,
            value: 1.5,
        })
        .expect("room");
    batch
        .entries
        .push(ConfigEntry {
            key: 0x0A0B,
            value: -2.0,
        })
        .expect("room");
    vec![
        (Message::Hello(hello), hello_vals.clone()),
        (Message::HelloAck(hello), hello_vals),
        (
            Message::ConfigSet(ConfigEntry {
                key: 0x0A0B,
                value: 1.5,
            }),
            [n("key", f64::from(0x0A0Bu16)), n("value", 1.5)].concat(),
        ),
        (
            Message::ConfigSetBatch(batch),
            [
                n("count", 2.0),
                n("key[0]", 258.0),
                n("value[0]", 1.5),
                n("key[1]", 2571.0),
                n("value[1]", -2.0),
            ]
            .concat(),
        ),
        (
            Message::ConfigCommit(ConfigCommit { count: 0x1234 }),
            n("count", 4660.0),
        ),
        (
            Message::ConfigAck(ConfigAck {
                ref_type: 0x12,
                ref_seq: 0x3456,
            }),
            [n("ref_type", 18.0), n("ref_seq", 13398.0)].concat(),
        ),
        (
            Message::ModeCommand(Mode::Safe),
            n("mode", f64::from(Mode::Safe as u8)),
        ),
        (
            Message::SensorFrameF32(SensorFrame {
                k: 1000,
                q: q.map(|x| x as f32),
                qd: qd.map(|x| x as f32),
                fe: 12.5,
            }),
            sensor_vals.clone(),
        ),
        (
            Message::SensorFrameF64(SensorFrame {
                k: 1000,
                q,
                qd,
                fe: 12.5,
            }),
            sensor_vals,
        ),
        (
            Message::ActuatorCommandF32(ActuatorCommand {
                k: 77,
                tau: tau.map(|x| x as f32),
                stage: 2,
                flags: 0x0103,
                faults: 0x8000_0001,
                funnel_margin: 0.75,
            }),
            act_vals.clone(),
        ),
        (
            Message::ActuatorCommandF64(ActuatorCommand {
                k: 77,
                tau,
                stage: 2,
                flags: 0x0103,
                faults: 0x8000_0001,
                funnel_margin: 0.75,
            }),
            act_vals,
        ),
        (Message::Telemetry(tel), tel_vals),
        (
            Message::Heartbeat(Heartbeat {
                uptime_ms: 1,
                frames_ok: 2,
                frames_rejected: 3,
                seq_gaps: 4,
                seq_duplicates: 5,
            }),
            [
                n("uptime_ms", 1.0),
                n("frames_ok", 2.0),
                n("frames_rejected", 3.0),
                n("seq_gaps", 4.0),
                n("seq_duplicates", 5.0),
            ]
            .concat(),
        ),
        (
            Message::Nack(Nack {
                ref_type: 0x10,
                ref_seq: 0x0102,
                reason: NackReason::OutOfRange,
            }),
            [
                n("ref_type", 16.0),
                n("ref_seq", 258.0),
                n("reason", f64::from(NackReason::OutOfRange as u8)),
            ]
            .concat(),
        ),
    ]
}

#[test]
fn message_types_are_the_protocols() {
    let d = dict();
    let ours: Vec<_> = d
        .messages
        .iter()
        .map(|m| (m.type_code, m.name.clone()))
        .collect();
    let rust: Vec<_> = MessageType::ALL
        .iter()
        .map(|t| (*t as u8, format!("{t:?}")))
        .collect();
    assert_eq!(ours, rust, "type codes and names");
    for t in MessageType::ALL {
        let m = d.message(&format!("{t:?}")).expect("listed");
        assert_eq!(m.payload, t.max_payload_len(), "{t:?} payload");
        let min = m.payload_min.unwrap_or(m.payload);
        assert!(
            t.accepts_len(min) && t.accepts_len(m.payload),
            "{t:?} lengths"
        );
        assert!(
            !t.accepts_len(min - 1) && !t.accepts_len(m.payload + 1),
            "{t:?} bounds"
        );
    }
}

/// Every field of the dictionary is where the encoder writes it, with its type, and the
/// fields tile the payload.
#[test]
fn message_layouts_are_the_encoders() {
    let d = dict();
    let all = samples();
    assert_eq!(all.len(), MessageType::ALL.len(), "a sample of every type");
    for (msg, values) in all {
        let name = format!("{:?}", msg.msg_type());
        let def = d.message(&name).expect("listed");
        let mut payload = [0u8; hil_protocol::MAX_PAYLOAD_LEN];
        let len = msg.encode_payload(&mut payload).expect("encodes");
        let payload = &payload[..len];
        // The fields as laid out: fixed ones, then the repeated entries there are.
        let mut fields: Vec<(String, usize, usize, String)> = def
            .fields
            .iter()
            .map(|f| (f.name.clone(), f.offset, f.size, f.ty.clone()))
            .collect();
        if let (Some(rep), Some(entries)) = (&def.repeat, &def.entries) {
            let count_field = def.field(&rep.count).expect("count field");
            let count = read(payload, count_field.offset, &count_field.ty) as usize;
            assert!(count <= rep.max);
            for i in 0..count {
                for e in entries {
                    let at = rep.offset + i * rep.stride + e.offset;
                    fields.push((format!("{}[{i}]", e.name), at, e.size, e.ty.clone()));
                }
            }
        }
        let mut end = 0;
        for (field, offset, size, ty) in &fields {
            assert_eq!(*offset, end, "{name}.{field}: fields tile the payload");
            let width = match ty.as_str() {
                "u8" => 1,
                "u16" => 2,
                "u32" | "f32" => 4,
                _ => 8,
            };
            assert_eq!(*size, width, "{name}.{field}: size of {ty}");
            end = offset + size;
        }
        assert_eq!(end, len, "{name}: fields cover the encoded payload");
        let got: Vec<(String, f64)> = fields
            .iter()
            .map(|(f, offset, _, ty)| (f.clone(), read(payload, *offset, ty)))
            .collect();
        assert_eq!(
            got, values,
            "{name}: field values at the dictionary's offsets"
        );
    }
}

#[test]
fn channels_and_enumerations_resolve() {
    let d = dict();
    let tables = [
        "commands",
        "stages",
        "nack_reasons",
        "status_flags",
        "faults",
    ];
    for m in &d.messages {
        for f in &m.fields {
            for t in [&f.enumeration, &f.bits].into_iter().flatten() {
                assert!(
                    tables.contains(&t.as_str()),
                    "{}.{}: table {t}",
                    m.name,
                    f.name
                );
            }
        }
    }
    let names = by_name(&d.telemetry.channels, |c| c.name.as_str());
    assert_eq!(
        names.len(),
        d.telemetry.channels.len(),
        "channel names unique"
    );
    for c in &d.telemetry.channels {
        let variants: Vec<_> = ["", "F32", "F64"]
            .iter()
            .filter_map(|s| d.message(&format!("{}{s}", c.message)))
            .collect();
        assert!(
            !variants.is_empty(),
            "channel {}: message {}",
            c.name,
            c.message
        );
        for m in variants {
            assert!(
                m.field(&c.field).is_some(),
                "channel {}: {}.{}",
                c.name,
                m.name,
                c.field
            );
            assert!(m.direction.starts_with("controller") || m.direction == "either");
        }
    }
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

/// A field with a `range` is one the decoder validates: every byte value outside it is
/// `InvalidField`, every one inside decodes.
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
            assert_eq!(f.ty, "u8", "{}.{}: ranges on byte fields", def.name, f.name);
            let range = Range::parse(f.range.as_deref().unwrap_or_default()).expect("range");
            for v in 0..=u8::MAX {
                let mut p = payload;
                p[f.offset] = v;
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
    // role (Hello, HelloAck), mode, reason.
    assert_eq!(checked, 4 * 256);
}
