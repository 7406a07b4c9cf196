//! Encode + decode of the periodic f32 frames (the UART hot path).
#![allow(clippy::unwrap_used, missing_docs)]

use criterion::{criterion_group, criterion_main, Criterion};
use hil_protocol::{
    encode_frame, ActuatorCommand, Decoder, Message, SensorFrame, MAX_WIRE_FRAME_LEN,
};
use std::hint::black_box;

fn sensor() -> Message {
    let mut s = SensorFrame::<f32> {
        k: 123_456,
        fe: 12.5,
        ..Default::default()
    };
    for i in 0..9 {
        s.q[i] = 0.1 * i as f32 - 0.4;
        s.qd[i] = -0.01 * i as f32;
    }
    Message::SensorFrameF32(s)
}

fn actuator() -> Message {
    let mut a = ActuatorCommand::<f32> {
        k: 123_456,
        stage: 2,
        flags: 0b101,
        faults: 0,
        funnel_margin: 0.25,
        ..Default::default()
    };
    for i in 0..7 {
        a.tau[i] = 1.5 * i as f32 - 4.0;
    }
    Message::ActuatorCommandF32(a)
}

fn bench_message(c: &mut Criterion, name: &str, msg: &Message) {
    let mut buf = [0u8; MAX_WIRE_FRAME_LEN];
    c.bench_function(&format!("{name}/encode"), |b| {
        b.iter(|| encode_frame(black_box(msg), black_box(7), &mut buf).unwrap())
    });
    let n = encode_frame(msg, 7, &mut buf).unwrap();
    let wire = &buf[..n];
    let mut dec = Decoder::new();
    c.bench_function(&format!("{name}/decode"), |b| {
        b.iter(|| dec.push(black_box(wire)).next().unwrap().unwrap())
    });
    let mut out = [0u8; MAX_WIRE_FRAME_LEN];
    let mut dec = Decoder::new();
    c.bench_function(&format!("{name}/encode+decode"), |b| {
        b.iter(|| {
            let n = encode_frame(black_box(msg), 7, &mut out).unwrap();
            dec.push(&out[..n]).next().unwrap().unwrap()
        })
    });
}

fn codec(c: &mut Criterion) {
    bench_message(c, "sensor_f32", &sensor());
    bench_message(c, "actuator_f32", &actuator());
}

criterion_group!(benches, codec);
criterion_main!(benches);
