//! The controller's records on the link: its events as they come (at most
//! [`EVENTS_PER_STEP`] after each step, the rest after the next), its housekeeping every
//! `housekeeping_every` steps.

use hil_protocol::{Event as WireEvent, Housekeeping as WireHousekeeping, Message};

use controller::real::Real;

use crate::counters::inc;
use crate::stepping::{to_f32, to_f64};
use crate::Node;

/// Events sent after one step at most: bounds the step's link time (2 frames of 36 bytes
/// on the line, 0.36 ms at 2 Mbaud, beside the 52-byte answer: docs/PROTOCOL.md, section
/// 9). A burst waits in the controller's queue (16; beyond it counted as dropped).
pub const EVENTS_PER_STEP: usize = 2;

impl<T: Real> Node<T> {
    pub(crate) fn send_events<F: FnMut(&[u8])>(&mut self, out: &mut F) {
        for _ in 0..EVENTS_PER_STEP {
            let Some(e) = self.controller.pop_event() else {
                return;
            };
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

    pub(crate) fn send_housekeeping<F: FnMut(&[u8])>(&mut self, out: &mut F) {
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
