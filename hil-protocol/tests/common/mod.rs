//! Shared test helpers: a seeded RNG, independent reference implementations of
//! COBS and CRC-32C (written from the ICD, not from the crate), and proptest
//! strategies for every message.
#![allow(dead_code, clippy::unwrap_used, clippy::expect_used)]

use hil_protocol::message::CONFIG_BATCH_MAX;
use hil_protocol::*;
use proptest::prelude::*;

/// xorshift64* (Vigna): fast, seeded, good enough for corruption patterns.
pub struct XorShift(u64);

impl XorShift {
    pub fn new(seed: u64) -> Self {
        Self(seed.max(1))
    }
    pub fn next_u64(&mut self) -> u64 {
        let mut x = self.0;
        x ^= x >> 12;
        x ^= x << 25;
        x ^= x >> 27;
        self.0 = x;
        x.wrapping_mul(0x2545_F491_4F6C_DD1D)
    }
    /// Uniform in 0..n (n > 0), bias negligible for small n.
    pub fn below(&mut self, n: usize) -> usize {
        (((self.next_u64() >> 32) * n as u64) >> 32) as usize
    }
    pub fn byte(&mut self) -> u8 {
        (self.next_u64() >> 56) as u8
    }
    pub fn f32(&mut self) -> f32 {
        (self.next_u64() >> 40) as f32 / (1u64 << 24) as f32 * 4.0 - 2.0
    }
}

/// Bitwise CRC-32C straight from the ICD parameters (reflected poly 0x82F63B78).
pub fn ref_crc32c(data: &[u8]) -> u32 {
    let mut crc = 0xFFFF_FFFFu32;
    for &b in data {
        crc ^= u32::from(b);
        for _ in 0..8 {
            crc = if crc & 1 != 0 {
                (crc >> 1) ^ 0x82F6_3B78
            } else {
                crc >> 1
            };
        }
    }
    !crc
}

/// Textbook COBS encoder, delimiter appended.
pub fn ref_cobs(data: &[u8]) -> Vec<u8> {
    let mut out = Vec::with_capacity(data.len() + 2);
    let mut block: Vec<u8> = Vec::new();
    for &b in data {
        if b == 0 {
            out.push(block.len() as u8 + 1);
            out.append(&mut block);
        } else {
            block.push(b);
            if block.len() == 254 {
                out.push(255);
                out.append(&mut block);
            }
        }
    }
    out.push(block.len() as u8 + 1);
    out.append(&mut block);
    out.push(0);
    out
}

/// A wire frame with arbitrary header fields and a correct CRC, built with the
/// reference implementations (so tests can make frames the encoder refuses to).
pub fn raw_wire(version: u8, ty: u8, seq: u16, len_field: u16, payload: &[u8]) -> Vec<u8> {
    let mut raw = vec![version, ty];
    raw.extend_from_slice(&seq.to_le_bytes());
    raw.extend_from_slice(&len_field.to_le_bytes());
    raw.extend_from_slice(payload);
    let crc = ref_crc32c(&raw);
    raw.extend_from_slice(&crc.to_le_bytes());
    ref_cobs(&raw)
}

pub fn encode(msg: &Message, seq: u16) -> Vec<u8> {
    let mut buf = [0u8; MAX_WIRE_FRAME_LEN];
    let n = encode_frame(msg, seq, &mut buf).unwrap();
    buf[..n].to_vec()
}

/// Decodes a complete stream, returning every outcome.
pub fn decode_all(bytes: &[u8]) -> (Vec<Result<Frame, DecodeError>>, Counters) {
    let mut d = Decoder::new();
    let out = d.push(bytes).collect();
    (out, *d.counters())
}

/// A random message of every type in turn (`i` selects the type), with
/// realistic float ranges.
pub fn sample_message(rng: &mut XorShift, i: usize) -> Message {
    let f = |r: &mut XorShift| r.f32();
    let arr = |r: &mut XorShift, out: &mut [f32]| out.iter_mut().for_each(|x| *x = r.f32());
    match i % MessageType::ALL.len() {
        0 => Message::Hello(Hello {
            protocol_version: PROTOCOL_VERSION,
            role: Role::Host,
            capabilities: rng.next_u64() as u32,
            build_id: rng.next_u64() as u32,
            dictionary: Some(rng.next_u64() as u32),
        }),
        1 => Message::HelloAck(Hello {
            protocol_version: PROTOCOL_VERSION,
            role: Role::Controller,
            capabilities: rng.next_u64() as u32,
            build_id: rng.next_u64() as u32,
            dictionary: Some(rng.next_u64() as u32),
        }),
        2 => Message::ConfigSet(ConfigEntry {
            key: rng.next_u64() as u16,
            value: f64::from(f(rng)),
        }),
        3 => {
            let mut entries = heapless::Vec::new();
            for _ in 0..1 + rng.below(CONFIG_BATCH_MAX) {
                let e = ConfigEntry {
                    key: rng.next_u64() as u16,
                    value: f64::from(f(rng)),
                };
                entries.push(e).unwrap();
            }
            Message::ConfigSetBatch(ConfigSetBatch { entries })
        }
        4 => Message::ConfigCommit(ConfigCommit {
            count: rng.next_u64() as u16,
        }),
        5 => Message::ConfigAck(ConfigAck {
            ref_type: rng.byte(),
            ref_seq: rng.next_u64() as u16,
        }),
        6 => Message::ModeCommand(
            [Mode::Enable, Mode::Disable, Mode::Reset, Mode::Safe][rng.below(4)],
        ),
        7 => {
            let mut s = SensorFrame::<f32> {
                k: rng.next_u64() as u32,
                fe: f(rng),
                ..Default::default()
            };
            arr(rng, &mut s.q);
            arr(rng, &mut s.qd);
            Message::SensorFrameF32(s)
        }
        8 => {
            let mut s = SensorFrame::<f64> {
                k: rng.next_u64() as u32,
                fe: f64::from(f(rng)),
                ..Default::default()
            };
            s.q.iter_mut().for_each(|x| *x = f64::from(rng.f32()) / 3.0);
            s.qd.iter_mut()
                .for_each(|x| *x = f64::from(rng.f32()) / 7.0);
            Message::SensorFrameF64(s)
        }
        9 => {
            let mut a = ActuatorCommand::<f32> {
                k: rng.next_u64() as u32,
                stage: rng.byte(),
                flags: rng.next_u64() as u16,
                faults: rng.next_u64() as u32,
                funnel_margin: f(rng),
                ..Default::default()
            };
            arr(rng, &mut a.tau);
            Message::ActuatorCommandF32(a)
        }
        10 => {
            let mut a = ActuatorCommand::<f64> {
                k: rng.next_u64() as u32,
                stage: rng.byte(),
                flags: rng.next_u64() as u16,
                faults: rng.next_u64() as u32,
                funnel_margin: f64::from(f(rng)),
                ..Default::default()
            };
            a.tau
                .iter_mut()
                .for_each(|x| *x = f64::from(rng.f32()) / 3.0);
            Message::ActuatorCommandF64(a)
        }
        11 => {
            let mut t = Telemetry {
                k: rng.next_u64() as u32,
                mu: f(rng),
                w_norm: f(rng),
                fe: f(rng),
                fd: f(rng),
                step_cost: rng.next_u64() as u32,
                ..Default::default()
            };
            arr(rng, &mut t.e);
            arr(rng, &mut t.s);
            arr(rng, &mut t.x);
            arr(rng, &mut t.xc);
            Message::Telemetry(t)
        }
        12 => Message::Housekeeping(Housekeeping {
            steps: rng.next_u64(),
            refused: rng.next_u64() >> 8,
            t: f64::from(f(rng)),
            faults: rng.next_u64() as u32,
            latched: rng.next_u64() as u32,
            refused_in_row: rng.next_u64() as u32,
            activations: rng.next_u64() as u32,
            nav_flags: rng.next_u64() as u32,
            events_pending: rng.next_u64() as u16,
            events_raised: rng.next_u64() as u32,
            events_dropped: rng.next_u64() as u32,
            mode: rng.below(3) as u8,
            stage: 1 + rng.below(3) as u8,
            contact_flags: rng.byte(),
            wheel_momentum: f(rng),
            contact_theta: [f(rng), f(rng)],
            contact_bias: f(rng),
            plan_stiffness: f(rng),
            gyro_bias: f(rng),
            attitude_std: f(rng),
        }),
        13 => Message::Event(Event {
            step: rng.next_u64(),
            t: f64::from(f(rng)),
            id: rng.next_u64() as u16,
            severity: rng.below(4) as u8,
            arg: rng.next_u64() as u32,
        }),
        14 => Message::Heartbeat(Heartbeat {
            uptime_ms: rng.next_u64() as u32,
            frames_ok: rng.next_u64() as u32,
            frames_rejected: rng.next_u64() as u32,
            seq_gaps: rng.next_u64() as u32,
            seq_duplicates: rng.next_u64() as u32,
        }),
        _ => Message::Nack(Nack {
            ref_type: rng.byte(),
            ref_seq: rng.next_u64() as u16,
            reason: NackReason::from_u8(1 + rng.below(8) as u8).unwrap(),
        }),
    }
}

// ---- proptest strategies: floats from raw bits, so NaN payloads, infinities
// and subnormals are all covered.

pub fn any_f32() -> impl Strategy<Value = f32> + Clone {
    any::<u32>().prop_map(f32::from_bits)
}

pub fn any_f64() -> impl Strategy<Value = f64> + Clone {
    any::<u64>().prop_map(f64::from_bits)
}

fn hello() -> impl Strategy<Value = Hello> {
    (
        any::<u8>(),
        prop_oneof![Just(Role::Host), Just(Role::Controller)],
        any::<u32>(),
        any::<u32>(),
        proptest::option::of(any::<u32>()),
    )
        .prop_map(
            |(protocol_version, role, capabilities, build_id, dictionary)| Hello {
                protocol_version,
                role,
                capabilities,
                build_id,
                dictionary,
            },
        )
}

fn entry() -> impl Strategy<Value = ConfigEntry> {
    (any::<u16>(), any_f64()).prop_map(|(key, value)| ConfigEntry { key, value })
}

fn sensor<T: WireFloat + std::fmt::Debug>(
    f: impl Strategy<Value = T> + Clone,
) -> impl Strategy<Value = SensorFrame<T>> {
    (
        any::<u32>(),
        proptest::array::uniform9(f.clone()),
        proptest::array::uniform9(f.clone()),
        f,
    )
        .prop_map(|(k, q, qd, fe)| SensorFrame { k, q, qd, fe })
}

fn actuator<T: WireFloat + std::fmt::Debug>(
    f: impl Strategy<Value = T> + Clone,
) -> impl Strategy<Value = ActuatorCommand<T>> {
    (
        any::<u32>(),
        proptest::array::uniform7(f.clone()),
        any::<u8>(),
        any::<u16>(),
        any::<u32>(),
        f,
    )
        .prop_map(
            |(k, tau, stage, flags, faults, funnel_margin)| ActuatorCommand {
                k,
                tau,
                stage,
                flags,
                faults,
                funnel_margin,
            },
        )
}

fn telemetry() -> impl Strategy<Value = Telemetry> {
    let a4 = || proptest::array::uniform4(any_f32());
    (
        (any::<u32>(), a4(), any_f32(), a4(), any_f32()),
        (a4(), a4(), any_f32(), any_f32(), any::<u32>()),
    )
        .prop_map(
            |((k, e, mu, s, w_norm), (x, xc, fe, fd, step_cost))| Telemetry {
                k,
                e,
                mu,
                s,
                w_norm,
                x,
                xc,
                fe,
                fd,
                step_cost,
            },
        )
}

fn reason() -> impl Strategy<Value = NackReason> {
    (1u8..=8).prop_map(|r| NackReason::from_u8(r).unwrap())
}

/// Any message of any type.
pub fn any_message() -> impl Strategy<Value = Message> {
    prop_oneof![
        hello().prop_map(Message::Hello),
        hello().prop_map(Message::HelloAck),
        entry().prop_map(Message::ConfigSet),
        proptest::collection::vec(entry(), 1..=CONFIG_BATCH_MAX).prop_map(|v| {
            Message::ConfigSetBatch(ConfigSetBatch {
                entries: heapless::Vec::from_slice(&v).unwrap(),
            })
        }),
        any::<u16>().prop_map(|count| Message::ConfigCommit(ConfigCommit { count })),
        (any::<u8>(), any::<u16>())
            .prop_map(|(ref_type, ref_seq)| Message::ConfigAck(ConfigAck { ref_type, ref_seq })),
        (0u8..=3).prop_map(|m| Message::ModeCommand(Mode::from_u8(m).unwrap())),
        sensor(any_f32()).prop_map(Message::SensorFrameF32),
        sensor(any_f64()).prop_map(Message::SensorFrameF64),
        actuator(any_f32()).prop_map(Message::ActuatorCommandF32),
        actuator(any_f64()).prop_map(Message::ActuatorCommandF64),
        telemetry().prop_map(Message::Telemetry),
        (
            (any::<u64>(), any::<u64>(), any_f64(), any::<[u32; 5]>()),
            (
                any::<u16>(),
                any::<u32>(),
                any::<u32>(),
                0u8..=2,
                1u8..=3,
                any::<u8>()
            ),
            any::<[u32; 7]>().prop_map(|b| b.map(f32::from_bits)),
        )
            .prop_map(
                |((steps, refused, t, w), (pending, raised, dropped, mode, stage, cf), f)| {
                    Message::Housekeeping(Housekeeping {
                        steps,
                        refused,
                        t,
                        faults: w[0],
                        latched: w[1],
                        refused_in_row: w[2],
                        activations: w[3],
                        nav_flags: w[4],
                        events_pending: pending,
                        events_raised: raised,
                        events_dropped: dropped,
                        mode,
                        stage,
                        contact_flags: cf,
                        wheel_momentum: f[0],
                        contact_theta: [f[1], f[2]],
                        contact_bias: f[3],
                        plan_stiffness: f[4],
                        gyro_bias: f[5],
                        attitude_std: f[6],
                    })
                }
            ),
        (any::<u64>(), any_f64(), any::<u16>(), 0u8..=3, any::<u32>()).prop_map(
            |(step, t, id, severity, arg)| Message::Event(Event {
                step,
                t,
                id,
                severity,
                arg
            })
        ),
        (
            any::<u32>(),
            any::<u32>(),
            any::<u32>(),
            any::<u32>(),
            any::<u32>()
        )
            .prop_map(|(a, b, c, d, e)| {
                Message::Heartbeat(Heartbeat {
                    uptime_ms: a,
                    frames_ok: b,
                    frames_rejected: c,
                    seq_gaps: d,
                    seq_duplicates: e,
                })
            }),
        (any::<u8>(), any::<u16>(), reason()).prop_map(
            |(ref_type, ref_seq, reason)| Message::Nack(Nack {
                ref_type,
                ref_seq,
                reason
            })
        ),
    ]
}
