//! Link budget: the periodic f32 frames fit a 2 Mbaud 8N1 UART at 1 kHz with
//! 30 % margin, measured on frames produced by the encoder.
#![allow(clippy::unwrap_used)]

mod common;

use common::*;
use hil_protocol::budget::*;
use hil_protocol::*;

/// Budget from first principles: baud / bits-per-byte / rate, minus margin.
fn budget() -> usize {
    let per_step = UART_BAUD / BITS_PER_BYTE / STEP_RATE_HZ;
    per_step * (100 - MARGIN_PERCENT) / 100
}

/// Longest encoding over a set of contents (COBS length must not depend on content).
fn max_wire(msgs: &[Message]) -> usize {
    let lens: Vec<usize> = msgs.iter().map(|m| encode(m, 0xFFFF).len()).collect();
    assert!(
        lens.windows(2).all(|w| w[0] == w[1]),
        "wire length depends on content: {lens:?}"
    );
    lens[0]
}

fn sensors_f32() -> Vec<Message> {
    let mut rng = XorShift::new(1);
    let mut v: Vec<Message> = (0..100).map(|_| sample_message(&mut rng, 7)).collect();
    v.push(Message::SensorFrameF32(SensorFrame {
        k: 0,
        q: [0.0; 9],
        qd: [0.0; 9],
        fe: 0.0,
    }));
    let nan = f32::from_bits(u32::MAX);
    v.push(Message::SensorFrameF32(SensorFrame {
        k: u32::MAX,
        q: [nan; 9],
        qd: [nan; 9],
        fe: nan,
    }));
    v
}

fn actuators_f32() -> Vec<Message> {
    let mut rng = XorShift::new(2);
    let mut v: Vec<Message> = (0..100).map(|_| sample_message(&mut rng, 9)).collect();
    v.push(Message::ActuatorCommandF32(ActuatorCommand::default()));
    v
}

#[test]
fn constants_are_the_stated_link() {
    assert_eq!(BYTES_PER_STEP, 200);
    assert_eq!(BUDGET_BYTES_PER_STEP, budget());
}

#[test]
fn f32_periodic_frames_fit_with_margin() {
    let sensor = max_wire(&sensors_f32());
    let actuator = max_wire(&actuators_f32());
    assert_eq!(sensor, SENSOR_F32_WIRE_LEN);
    assert_eq!(actuator, ACTUATOR_F32_WIRE_LEN);
    // On the line each frame is preceded by the flush 0x00.
    let (sensor, actuator) = (sensor + FLUSH_LEN, actuator + FLUSH_LEN);
    assert_eq!(
        (sensor, actuator),
        (
            line_len(message::SENSOR_F32_LEN),
            line_len(message::ACTUATOR_F32_LEN)
        )
    );
    assert_eq!((sensor, actuator), (93, 56));
    assert!(
        sensor <= budget(),
        "sensor frame {sensor} B > {} B",
        budget()
    );
    assert!(
        actuator <= budget(),
        "actuator frame {actuator} B > {} B",
        budget()
    );
}

#[test]
fn f64_frames_against_budget() {
    let mut rng = XorShift::new(3);
    let sensor = max_wire(
        &(0..50)
            .map(|_| sample_message(&mut rng, 8))
            .collect::<Vec<_>>(),
    );
    let actuator = max_wire(
        &(0..50)
            .map(|_| sample_message(&mut rng, 10))
            .collect::<Vec<_>>(),
    );
    assert_eq!(sensor, SENSOR_F64_WIRE_LEN);
    assert_eq!(actuator, ACTUATOR_F64_WIRE_LEN);
    // The f64 sensor frame fits the line but not the 30 % margin: f64 is for
    // pipe/TCP links (see PROTOCOL.md). The f64 actuator frame would fit.
    let (sensor, actuator) = (sensor + FLUSH_LEN, actuator + FLUSH_LEN);
    assert!(!fits_budget(sensor) && sensor <= BYTES_PER_STEP);
    assert!(fits_budget(actuator));
}

#[test]
fn telemetry_decimation_keeps_average_within_budget() {
    let d = MIN_TELEMETRY_DECIMATION;
    assert!(d >= 1);
    let line = |wire: usize| (wire + FLUSH_LEN) as f64;
    let avg = |d: usize| line(ACTUATOR_F32_WIRE_LEN) + line(TELEMETRY_WIRE_LEN) / d as f64;
    assert!(avg(d) <= budget() as f64);
    assert!(d == 1 || avg(d - 1) > budget() as f64);
}
