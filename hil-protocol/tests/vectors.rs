//! Test vectors of docs/PROTOCOL.md: the encoder produces exactly these bytes (frozen
//! here, so a wire change cannot pass unnoticed), they decode to the listed messages, and
//! section 10 of the document is generated from them: `document_section_10_is_current`
//! fails when it is stale; `UPDATE_ICD=1 cargo test -p hil-protocol --test vectors`
//! rewrites it.
#![allow(clippy::unwrap_used, clippy::panic)]

mod common;

use common::*;
use hil_protocol::*;

fn batch() -> ConfigSetBatch {
    ConfigSetBatch {
        entries: heapless::Vec::from_slice(&[
            ConfigEntry {
                key: 0x0102,
                value: 1.5,
            },
            ConfigEntry {
                key: 0x0103,
                value: -0.25,
            },
        ])
        .unwrap(),
    }
}

fn sensor<T: WireFloat + From<f32>>() -> SensorFrame<T> {
    let mut s = SensorFrame::<T> {
        k: 1000,
        fe: T::from(12.5),
        ..Default::default()
    };
    for i in 0..9 {
        s.q[i] = T::from(0.125 * i as f32);
        s.qd[i] = T::from(-0.5 * i as f32);
    }
    s
}

fn actuator<T: WireFloat + From<f32>>() -> ActuatorCommand<T> {
    let mut a = ActuatorCommand::<T> {
        k: 1000,
        stage: 2,
        flags: message::status_flags::ENABLED | message::status_flags::SATURATED,
        faults: 0x8000_0001,
        funnel_margin: T::from(0.75),
        ..Default::default()
    };
    for i in 0..7 {
        a.tau[i] = T::from(i as f32 - 3.0);
    }
    a
}

fn flight<T: WireFloat + From<f32>>() -> FlightFrame<T> {
    FlightFrame::<T> {
        k: 1000,
        gyro: T::from(0.001),
        star: T::from(0.5),
        encoders: core::array::from_fn(|j| T::from(0.25 * j as f32)),
        camera: [T::from(0.1), T::from(0.2), T::from(-0.05)],
        fe: T::from(12.5),
        fresh: 0x03FB,
    }
}

/// (name, seq, message, wire hex, content as the document describes it).
fn vectors() -> Vec<(&'static str, u16, Message, &'static str, &'static str)> {
    vec![
        (
            "Hello",
            0,
            Message::Hello(Hello {
                protocol_version: 4,
                role: Role::Host,
                capabilities: 0b111,
                build_id: 0xDEAD_BEEF,
                dictionary: Some(0x1234_5678),
            }),
            HELLO,
            "version 4, role host, capabilities `0b111`, build_id `0xDEADBEEF`, dictionary `0x12345678`",
        ),
        (
            "HelloAck",
            0,
            Message::HelloAck(Hello {
                protocol_version: 4,
                role: Role::Controller,
                capabilities: 0b011,
                build_id: 0x0102_0304,
                dictionary: Some(0x1234_5678),
            }),
            HELLO_ACK,
            "version 4, role controller, capabilities `0b011`, build_id `0x01020304`, dictionary `0x12345678`",
        ),
        (
            "ConfigSet",
            1,
            Message::ConfigSet(ConfigEntry {
                key: 0x0101,
                value: 2.0,
            }),
            CONFIG_SET,
            "key `0x0101`, value 2.0",
        ),
        (
            "ConfigSetBatch",
            2,
            Message::ConfigSetBatch(batch()),
            CONFIG_SET_BATCH,
            "(`0x0102`, 1.5), (`0x0103`, −0.25)",
        ),
        (
            "ConfigCommit",
            3,
            Message::ConfigCommit(ConfigCommit { count: 3 }),
            CONFIG_COMMIT,
            "count 3",
        ),
        (
            "ConfigAck",
            1,
            Message::ConfigAck(ConfigAck {
                ref_type: 0x12,
                ref_seq: 3,
            }),
            CONFIG_ACK,
            "ref_type `0x12`, ref_seq 3",
        ),
        (
            "ModeCommand",
            4,
            Message::ModeCommand(Mode::Enable),
            MODE_COMMAND,
            "Enable",
        ),
        (
            "SensorFrameF32",
            1000,
            Message::SensorFrameF32(sensor()),
            SENSOR_F32,
            "k 1000, q[i] = 0.125 i, qd[i] = −0.5 i (i = 0 … 8), fe 12.5",
        ),
        (
            "SensorFrameF64",
            1000,
            Message::SensorFrameF64(sensor()),
            SENSOR_F64,
            "as SensorFrameF32, in f64",
        ),
        (
            "FlightFrameF32",
            1000,
            Message::FlightFrameF32(flight()),
            FLIGHT_F32,
            "k 1000, gyro 0.001, star 0.5, encoders[j] = 0.25 j (j = 0 … 5), camera [0.1, 0.2, −0.05], fe 12.5, fresh `0x03FB` (all but the camera)",
        ),
        (
            "FlightFrameF64",
            1000,
            Message::FlightFrameF64(flight()),
            FLIGHT_F64,
            "as FlightFrameF32, in f64 (of the same f32 values)",
        ),
        (
            "ActuatorCommandF32",
            1000,
            Message::ActuatorCommandF32(actuator()),
            ACTUATOR_F32,
            "k 1000, tau[i] = i − 3 (i = 0 … 6), stage 2, flags ENABLED \\| SATURATED, faults `0x80000001`, funnel_margin 0.75",
        ),
        (
            "ActuatorCommandF64",
            1000,
            Message::ActuatorCommandF64(actuator()),
            ACTUATOR_F64,
            "as ActuatorCommandF32, in f64",
        ),
        (
            "Telemetry",
            7,
            Message::Telemetry(Telemetry {
                k: 1000,
                e: [0.001, -0.002, 0.0, 0.5],
                mu: 0.1,
                s: [1.0, 2.0, 3.0, 4.0],
                w_norm: 0.25,
                x: [0.5, 0.25, -0.5, 1.0],
                xc: [0.5, 0.25, -0.5, 1.0],
                fe: 9.5,
                fd: 10.0,
                step_cost: 12_345,
            }),
            TELEMETRY,
            "k 1000, e [0.001, −0.002, 0, 0.5], mu 0.1, s [1, 2, 3, 4], w_norm 0.25, x = xc = [0.5, 0.25, −0.5, 1], fe 9.5, fd 10, step_cost 12345",
        ),
        (
            "Housekeeping",
            9,
            Message::Housekeeping(Housekeeping {
                steps: 25_001,
                refused: 2,
                t: 25.0,
                faults: 0x10,
                latched: 0x31,
                refused_in_row: 0,
                activations: 1,
                nav_flags: 0x4,
                events_pending: 3,
                events_raised: 9,
                events_dropped: 0,
                mode: 1,
                stage: 3,
                contact_flags: 0x1,
                wheel_momentum: -0.5,
                contact_theta: [1000.0, 20.0],
                contact_bias: 0.25,
                plan_stiffness: 1000.0,
                gyro_bias: 0.001,
                attitude_std: 0.0001,
            }),
            HOUSEKEEPING,
            "steps 25001, refused 2, t 25, faults `0x10`, latched `0x31`, refused_in_row 0, activations 1, nav_flags `0x4`, events pending 3, raised 9, dropped 0, mode 1 (Active), stage 3, contact_flags `0x1`, wheel −0.5, [Ke, Be] [1000, 20], bias 0.25, Kp 1000, gyro bias 0.001, attitude std 0.0001",
        ),
        (
            "Event",
            10,
            Message::Event(Event {
                step: 15_001,
                t: 15.0,
                id: 0x0002,
                severity: 0,
                arg: 3,
            }),
            EVENT,
            "step 15001, t 15, id `0x0002` (STAGE_CHANGED), severity 0 (info), arg 3 (Dock)",
        ),
        (
            "Navigation",
            11,
            Message::Navigation(Navigation {
                k: 1001,
                flags: 0x0001,
                attitude: [0.5, 0.001],
                gyro_bias: 0.0001,
                attitude_std: [0.00002, 0.000001],
                joints: [0.0, 0.25, 0.5, 0.75, 1.0, 1.25],
                joint_rates: [0.0; 6],
                velocity: [0.01, -0.02],
                offsets: [0.0001; 6],
                offset_std: [0.00005; 6],
            }),
            NAVIGATION,
            "k 1001, flags `0x1` (STAR_STALE), attitude [0.5, 0.001], gyro bias 0.0001, std [2e−5, 1e−6], joints[j] = 0.25 j, rates 0, velocity [0.01, −0.02], offsets 1e−4, offset std 5e−5",
        ),
        (
            "Heartbeat",
            8,
            Message::Heartbeat(Heartbeat {
                uptime_ms: 60_000,
                frames_ok: 59_990,
                frames_rejected: 3,
                seq_gaps: 2,
                seq_duplicates: 1,
            }),
            HEARTBEAT,
            "uptime 60000, ok 59990, rejected 3, gaps 2, duplicates 1",
        ),
        (
            "Nack",
            2,
            Message::Nack(Nack {
                ref_type: 0x10,
                ref_seq: 1,
                reason: NackReason::OutOfRange,
            }),
            NACK,
            "ref_type `0x10`, ref_seq 1, OutOfRange",
        ),
    ]
}

const HELLO: &str = "03040101020e0404010701010defbeadde785634125a35ceac00";
const HELLO_ACK: &str = "03040201020e0404020301010d040302017856341229c8735f00";
const CONFIG_SET: &str = "04041001020a0301010101010101010640314a672600";
const CONFIG_SET_BATCH: &str = "04041102021504020201010101010105f83f0301010101010107d0bf6c4f07c600";
const CONFIG_COMMIT: &str = "04041203020202030513d3545e00";
const CONFIG_ACK: &str = "040413010203031203056f3f021100";
const MODE_COMMAND: &str = "0404200402010105ff952ede00";
const SENSOR_F32: &str = "060430e8035003e8030101010101010101023e0103803e0103c03e0101023f0103203f0103403f0103603f0103803f01010280010102bf010380bf0103c0bf010102c0010320c0010340c0010360c0010380c0010748417d75697a00";
const SENSOR_F64: &str = "060431e8039c03e80301010101010101010101010101010103c03f010101010103d03f010101010103d83f010101010103e03f010101010103e43f010101010103e83f010101010103ec3f010101010103f03f0101010101010280010101010103e0bf010101010103f0bf010101010103f8bf01010101010102c001010101010304c001010101010308c00101010101030cc001010101010310c001010101010729405e221e1300";
const FLIGHT_F32: &str = "060432e8033603e80301056f12833a0101023f010101010103803e0101023f0103403f0103803f010fa03fcdcccc3dcdcc4c3ecdcc4cbd01094841fb0349c3f63300";
const FLIGHT_F64: &str = "060433e8036603e8030101010106e04d62503f010101010103e03f0101010101010101010101010103d03f010101010103e03f010101010103e83f010101010103f03f010101010103f43f010106a09999b93f010106a09999c93f010106a09999a9bf0101010101092940fb034650dbf800";
const ACTUATOR_F32: &str = "060440e8032b03e8030101010340c0010102c0010380bf010101010103803f0101024001054040020302010102800107403f5e7665c700";
const ACTUATOR_F64: &str = "060441e8034b03e803010101010101010308c001010101010102c0010101010103f0bf0101010101010101010101010103f03f0101010101010240010101010105084002030201010280010101010107e83f25b9ac1000";
const TELEMETRY: &str = "04045007025803e80301096f12833a6f1203bb010101010101063fcdcccc3d0103803f0101024001034040010380400103803e0101023f0103803e010102bf0103803f0101023f0103803e010102bf0103803f010318410105204139300105c1ca67da00";
const HOUSEKEEPING: &str = "04045109025503a96101010101010202010101010101010101010101043940100101023101010101010102010101020401010203020901010101010104010301010102bf01037a440103a0410103803e010f7a446f12833a17b7d1389218386900";
const EVENT: &str = "0404520a021703993a0101010101010101010101042e4002010203010105a54226f800";
const NAVIGATION: &str = "0404530b028203e903010201010101123f6f12833a17b7d138acc5a737bd378635010101010103803e0101023f0103403f0103803f0103a03f01010101010101010101010101010101010101010101013d0ad7233c0ad7a3bc17b7d13817b7d13817b7d13817b7d13817b7d13817b7d13817b7513817b7513817b7513817b7513817b7513817b751386a16f95b00";
const HEARTBEAT: &str = "0404600802140360ea010356ea010203010102020101020101010544f7a71400";
const NACK: &str = "04047f02020403100106030329858e00";

fn hex(bytes: &[u8]) -> String {
    bytes.iter().map(|b| format!("{b:02x}")).collect()
}

fn unhex(s: &str) -> Vec<u8> {
    (0..s.len())
        .step_by(2)
        .map(|i| u8::from_str_radix(&s[i..i + 2], 16).unwrap())
        .collect()
}

/// Splits a wire frame (delimiter excluded) into its COBS blocks and decodes it.
fn cobs_blocks(wire: &[u8]) -> (Vec<&[u8]>, Vec<u8>) {
    let (mut blocks, mut raw, mut i) = (Vec::new(), Vec::new(), 0);
    while i < wire.len() {
        let code = usize::from(wire[i]);
        let block = &wire[i..i + code];
        raw.extend_from_slice(&block[1..]);
        i += code;
        if code < 0xFF && i < wire.len() {
            raw.push(0);
        }
        blocks.push(block);
    }
    (blocks, raw)
}

fn spaced(bytes: &[u8]) -> String {
    bytes
        .iter()
        .map(|b| format!("{b:02x}"))
        .collect::<Vec<_>>()
        .join(" ")
}

/// Section 10's generated part, from the vectors and the encoder.
fn section() -> String {
    let mut s =
        String::from("| message | seq | wire bytes | content |\n| --- | --- | --- | --- |\n");
    for (name, seq, msg, _, content) in vectors() {
        s += &format!(
            "| {name} | {seq} | {} | {content} |\n",
            encode(&msg, seq).len()
        );
    }
    for (name, seq, msg, _, _) in vectors() {
        let wire = encode(&msg, seq);
        s += &format!(
            "\n**{name}** (seq {seq}, {} bytes):\n`{}`\n",
            wire.len(),
            hex(&wire)
        );
    }
    // Worked example: the smallest frame, byte by byte.
    let wire = encode(&Message::ModeCommand(Mode::Enable), 4);
    let (blocks, raw) = cobs_blocks(&wire[..wire.len() - 1]);
    let (body, crc) = raw.split_at(raw.len() - 4);
    let crc_value = u32::from_le_bytes(crc.try_into().unwrap());
    assert_eq!(crc_value, ref_crc32c(body));
    s += &format!(
        "\nWorked example (ModeCommand Enable, seq 4): raw = `{}` (version, type, seq LE, \
         payload_len LE, mode) + CRC-32C `{crc_value:08x}` of those 7 bytes, stored LE as `{}`; \
         COBS turns the zeros into code bytes: `{}`, then the delimiter `00`. On the line the \
         sender puts the flush `00` before it (section 2).\n",
        spaced(body),
        spaced(crc),
        blocks
            .iter()
            .map(|b| spaced(b))
            .collect::<Vec<_>>()
            .join(" | ")
    );
    s
}

const BEGIN: &str = "<!-- vectors:begin (generated by hil-protocol/tests/vectors.rs) -->\n";
const END: &str = "<!-- vectors:end -->";

#[test]
fn document_section_10_is_current() {
    let path = concat!(env!("CARGO_MANIFEST_DIR"), "/../docs/PROTOCOL.md");
    let doc = std::fs::read_to_string(path).unwrap();
    let (Some(b), Some(e)) = (doc.find(BEGIN), doc.find(END)) else {
        panic!("PROTOCOL.md: the markers of section 10 are missing");
    };
    let want = section();
    if doc[b + BEGIN.len()..e] == want {
        return;
    }
    if std::env::var_os("UPDATE_ICD").is_some() {
        let fresh = format!("{}{BEGIN}{want}{}", &doc[..b], &doc[e..]);
        std::fs::write(path, fresh).unwrap();
        return;
    }
    panic!(
        "PROTOCOL.md section 10 is stale; regenerate it with \
         `UPDATE_ICD=1 cargo test -p hil-protocol --test vectors`. Current section:\n{want}"
    );
}

#[test]
fn encoder_produces_the_vectors() {
    for (name, seq, msg, expected, _) in vectors() {
        assert_eq!(hex(&encode(&msg, seq)), expected, "{name}");
    }
}

#[test]
fn vectors_decode_to_their_messages() {
    let mut d = Decoder::new();
    for (name, seq, msg, wire, _) in vectors() {
        let out: Vec<_> = d.push(&unhex(wire)).collect();
        assert_eq!(out.len(), 1, "{name}");
        let f = out.into_iter().next().unwrap().unwrap();
        assert_eq!(f.message, msg, "{name}");
        assert_eq!(f.header.seq, seq, "{name}");
    }
}

#[test]
fn document_quotes_the_frozen_vectors() {
    let doc = include_str!("../../docs/PROTOCOL.md");
    for (name, _, _, wire, _) in vectors() {
        assert!(
            doc.contains(&format!("`{wire}`")),
            "{name} vector missing from PROTOCOL.md"
        );
    }
}
