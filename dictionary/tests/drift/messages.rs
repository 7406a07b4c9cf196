//! The messages: types, every field as the encoder writes it, channels and enumerations.

use super::*;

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
        // Exact for the samples' values (below 2^53).
        "u64" => u64::from_le_bytes(b(8).try_into().expect("8")) as f64,
        "f32" => f64::from(f32::from_le_bytes(b(4).try_into().expect("4"))),
        "f64" => f64::from_le_bytes(b(8).try_into().expect("8")),
        other => panic!("unknown field type {other}"),
    }
}

/// One message of each type with a distinct value in every field, and those values by
/// the dictionary's field names.
pub(super) fn samples() -> Vec<(Message, Vec<(String, f64)>)> {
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
    let flight_vals = [
        n("k", 2000.0),
        n("gyro", 0.25),
        n("star", -0.5),
        arr("encoders", &[1.0, 2.0, 3.0, -1.0, -2.0, -3.0]),
        arr("camera", &[0.125, 0.375, -0.0625]),
        n("fe", 30.5),
        n("fresh", f64::from(0x03F5u16)),
    ]
    .concat();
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
            Message::FlightFrameF32(FlightFrame {
                k: 2000,
                gyro: 0.25,
                star: -0.5,
                encoders: [1.0, 2.0, 3.0, -1.0, -2.0, -3.0],
                camera: [0.125, 0.375, -0.0625],
                fe: 30.5,
                fresh: 0x03F5,
            }),
            flight_vals.clone(),
        ),
        (
            Message::FlightFrameF64(FlightFrame {
                k: 2000,
                gyro: 0.25,
                star: -0.5,
                encoders: [1.0, 2.0, 3.0, -1.0, -2.0, -3.0],
                camera: [0.125, 0.375, -0.0625],
                fe: 30.5,
                fresh: 0x03F5,
            }),
            flight_vals,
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
            Message::Housekeeping(Housekeeping {
                steps: 25_001,
                refused: 2,
                t: 25.0,
                faults: 0x10,
                latched: 0x31,
                refused_in_row: 3,
                activations: 1,
                nav_flags: 0x4,
                events_pending: 5,
                events_raised: 9,
                events_dropped: 6,
                mode: 1,
                stage: 3,
                contact_flags: 0x11,
                wheel_momentum: -0.5,
                contact_theta: [1000.0, 20.0],
                contact_bias: 0.25,
                plan_stiffness: 999.0,
                gyro_bias: 0.125,
                attitude_std: 0.0625,
            }),
            [
                n("steps", 25_001.0),
                n("refused", 2.0),
                n("t", 25.0),
                n("faults", 16.0),
                n("latched", 49.0),
                n("refused_in_row", 3.0),
                n("activations", 1.0),
                n("nav_flags", 4.0),
                n("events_pending", 5.0),
                n("events_raised", 9.0),
                n("events_dropped", 6.0),
                n("mode", 1.0),
                n("stage", 3.0),
                n("contact_flags", 17.0),
                n("wheel_momentum", -0.5),
                arr("contact_theta", &[1000.0, 20.0]),
                n("contact_bias", 0.25),
                n("plan_stiffness", 999.0),
                n("gyro_bias", 0.125),
                n("attitude_std", 0.0625),
            ]
            .concat(),
        ),
        (
            Message::Navigation(Navigation {
                k: 4000,
                flags: 0x2001,
                attitude: [0.5, -0.25],
                gyro_bias: 1e-4,
                attitude_std: [2e-5, 3e-6],
                joints: [1.5, 1.0, 0.5, -1.5, -1.0, -0.5],
                joint_rates: [0.01, 0.02, 0.03, -0.01, -0.02, -0.03],
                velocity: [0.001, -0.002],
                offsets: [1e-4, -1e-4, 2e-4, -2e-4, 3e-4, -3e-4],
                offset_std: [1e-5, 2e-5, 3e-5, 4e-5, 5e-5, 6e-5],
            }),
            [
                n("k", 4000.0),
                n("flags", 8193.0),
                arr("attitude", &[0.5, -0.25]),
                n("gyro_bias", f64::from(1e-4f32)),
                arr("attitude_std", &[f64::from(2e-5f32), f64::from(3e-6f32)]),
                arr("joints", &[1.5, 1.0, 0.5, -1.5, -1.0, -0.5]),
                arr(
                    "joint_rates",
                    &[0.01f32, 0.02, 0.03, -0.01, -0.02, -0.03].map(f64::from),
                ),
                arr("velocity", &[0.001f32, -0.002].map(f64::from)),
                arr(
                    "offsets",
                    &[1e-4f32, -1e-4, 2e-4, -2e-4, 3e-4, -3e-4].map(f64::from),
                ),
                arr(
                    "offset_std",
                    &[1e-5f32, 2e-5, 3e-5, 4e-5, 5e-5, 6e-5].map(f64::from),
                ),
            ]
            .concat(),
        ),
        (
            Message::Event(Event {
                step: 15_001,
                t: 15.0,
                id: 0x0102,
                severity: 2,
                arg: 0x8000_0004,
            }),
            [
                n("step", 15_001.0),
                n("t", 15.0),
                n("id", 258.0),
                n("severity", 2.0),
                n("arg", f64::from(0x8000_0004u32)),
            ]
            .concat(),
        ),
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
        "modes",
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
