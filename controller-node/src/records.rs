//! The controller's records on the link: the navigation's estimate after a flight step's
//! telemetry, its housekeeping every `housekeeping_every` steps and its events as they
//! come, after the step's answer and telemetry, within one step of the UART's line time
//! (docs/PROTOCOL.md, section 9): what does not fit waits for the next step (the estimate
//! and the housekeeping as due flags, sent as they are then; the events in the
//! controller's queue).

use hil_protocol::budget::{line_len, BYTES_PER_STEP};
use hil_protocol::message::{EVENT_LEN, HOUSEKEEPING_LEN, NAVIGATION_LEN};
use hil_protocol::{Event as WireEvent, Housekeeping as WireHousekeeping, Message, Navigation};

use controller::real::Real;

use crate::counters::inc;
use crate::stepping::{to_f32, to_f64};
use crate::Node;

/// Events sent after one step at most (bounds the step's work; the line budget may allow
/// fewer).
pub const EVENTS_PER_STEP: usize = 2;

impl<T: Real> Node<T> {
    /// After step `k`'s answer (and telemetry), `used` line bytes already sent: the due
    /// housekeeping, then events, while the step stays within [`BYTES_PER_STEP`] (200 B at
    /// 2 Mbaud and 1 kHz). With telemetry every step (`telemetry_every` 1: pipe and TCP
    /// only, a UART needs 2 or more) there is no line rate to keep, and no limit.
    pub(crate) fn send_records<F: FnMut(&[u8])>(&mut self, k: u32, mut used: usize, out: &mut F) {
        let every = self.cfg.housekeeping_every;
        if every > 0 && k.is_multiple_of(every) {
            self.housekeeping_due = true;
        }
        let unbounded = self.cfg.telemetry_every == 1;
        let fits =
            |used: usize, payload: usize| unbounded || used + line_len(payload) <= BYTES_PER_STEP;
        if self.navigation_due && fits(used, NAVIGATION_LEN) {
            self.navigation_due = false;
            self.send_navigation(k, out);
            used += line_len(NAVIGATION_LEN);
        }
        if self.housekeeping_due && fits(used, HOUSEKEEPING_LEN) {
            self.housekeeping_due = false;
            self.send_housekeeping(out);
            used += line_len(HOUSEKEEPING_LEN);
        }
        for _ in 0..EVENTS_PER_STEP {
            if !fits(used, EVENT_LEN) {
                return;
            }
            let Some(e) = self.controller.pop_event() else {
                return;
            };
            used += line_len(EVENT_LEN);
            let wire = WireEvent {
                step: e.step,
                t: to_f64(e.t),
                id: e.id.0,
                severity: e.severity as u8,
                arg: e.arg,
            };
            inc(&mut self.counters.events_sent);
            self.send(&Message::Event(wire), out);
        }
    }

    /// The navigation's estimate of step `k` (the last flight step).
    fn send_navigation<F: FnMut(&[u8])>(&mut self, k: u32, out: &mut F) {
        let n = self.controller.navigation();
        let wire = Navigation {
            k,
            // The 16 flags are the wire's 16 bits (`NavFlags::COUNT`, checked below).
            flags: (n.flags.0 & u32::from(hil_protocol::message::NAV_FLAGS_MASK)) as u16,
            attitude: n.attitude.map(to_f32),
            gyro_bias: to_f32(n.gyro_bias),
            attitude_std: n.attitude_std.map(to_f32),
            joints: n.joints.map(to_f32),
            joint_rates: n.joint_rates.map(to_f32),
            velocity: n.velocity.map(to_f32),
            offsets: n.offsets.map(to_f32),
            offset_std: n.offset_std.map(to_f32),
        };
        inc(&mut self.counters.navigation_sent);
        self.send(&Message::Navigation(wire), out);
    }

    fn send_housekeeping<F: FnMut(&[u8])>(&mut self, out: &mut F) {
        let h = self.controller.housekeeping();
        let wire = WireHousekeeping {
            steps: h.steps,
            refused: h.refused,
            t: to_f64(h.t),
            faults: h.faults.0,
            latched: h.latched.0,
            refused_in_row: h.refused_in_row,
            activations: h.activations,
            nav_flags: h.nav_flags.0,
            events_pending: u16::try_from(h.events_pending).unwrap_or(u16::MAX),
            events_raised: h.events_raised,
            events_dropped: h.events_dropped,
            mode: h.mode as u8,
            stage: h.stage as u8,
            contact_flags: h.contact_flags.0,
            wheel_momentum: to_f32(h.wheel_momentum),
            contact_theta: h.contact_theta.map(to_f32),
            contact_bias: to_f32(h.contact_bias),
            plan_stiffness: to_f32(h.plan_stiffness),
            gyro_bias: to_f32(h.gyro_bias),
            attitude_std: to_f32(h.attitude_std),
        };
        inc(&mut self.counters.housekeeping_sent);
        self.send(&Message::Housekeeping(wire), out);
    }
}

const _: () = assert!(
    controller::nav::NavFlags::COUNT == 16 && hil_protocol::message::NAV_FLAGS_MASK == 0xFFFF
);
