//! The controller's records on the wire (protocol version 3): the housekeeping packet and
//! one event per message, with the dictionary's event IDs and severities.

use super::float::{get_array, put_all};
use crate::wire::{Overflow, Reader, Underflow, Writer};

/// Payload length of [`Housekeeping`].
pub const HOUSEKEEPING_LEN: usize = 85;
/// Payload length of [`Event`].
pub const EVENT_LEN: usize = 23;

/// The highest severity code (critical).
pub const SEVERITY_MAX: u8 = 3;
/// The highest controller mode code (Safe).
pub const MODE_MAX: u8 = 2;

/// The controller's housekeeping record (`controller::Housekeeping`), every
/// `node.housekeeping_every` steps.
#[derive(Clone, Copy, Debug, PartialEq, Default)]
pub struct Housekeeping {
    /// Steps the controller was called since it was built, refused ones included.
    pub steps: u64,
    /// Of those, refused.
    pub refused: u64,
    /// Time of the last taken step (s since capture; NaN before the first).
    pub t: f64,
    /// Fault bits of the last step.
    pub faults: u32,
    /// Fault bits raised since the last Reset.
    pub latched: u32,
    /// Refused steps in a row now.
    pub refused_in_row: u32,
    /// Standby -> Active transitions.
    pub activations: u32,
    /// The navigation's flags of the last flight step.
    pub nav_flags: u32,
    /// Events waiting in the controller's queue.
    pub events_pending: u16,
    /// Events raised since the controller was built.
    pub events_raised: u32,
    /// Events its full queue could not take.
    pub events_dropped: u32,
    /// Controller mode: 0 Standby, 1 Active, 2 Safe.
    pub mode: u8,
    /// Mission stage 1-3.
    pub stage: u8,
    /// The contact estimator's flags.
    pub contact_flags: u8,
    /// Momentum the carrier's wheel has taken (N m s).
    pub wheel_momentum: f32,
    /// Contact estimator `[Ke, Be]` (N/m, N s/m).
    pub contact_theta: [f32; 2],
    /// The force sensor's bias estimate (N).
    pub contact_bias: f32,
    /// The planner's stiffness `Kp` (N/m).
    pub plan_stiffness: f32,
    /// Navigation: gyro bias estimate (rad/s).
    pub gyro_bias: f32,
    /// Navigation: attitude standard deviation (rad).
    pub attitude_std: f32,
}

impl Housekeeping {
    pub(super) fn put(&self, w: &mut Writer<'_>) -> Result<(), Overflow> {
        w.u64(self.steps)?;
        w.u64(self.refused)?;
        w.f64(self.t)?;
        w.u32(self.faults)?;
        w.u32(self.latched)?;
        w.u32(self.refused_in_row)?;
        w.u32(self.activations)?;
        w.u32(self.nav_flags)?;
        w.u16(self.events_pending)?;
        w.u32(self.events_raised)?;
        w.u32(self.events_dropped)?;
        w.u8(self.mode)?;
        w.u8(self.stage)?;
        w.u8(self.contact_flags)?;
        w.f32(self.wheel_momentum)?;
        put_all(w, &self.contact_theta)?;
        w.f32(self.contact_bias)?;
        w.f32(self.plan_stiffness)?;
        w.f32(self.gyro_bias)?;
        w.f32(self.attitude_std)
    }

    /// `None` in the outer result: a mode or stage out of range.
    pub(super) fn get(r: &mut Reader<'_>) -> Result<Option<Self>, Underflow> {
        let h = Self {
            steps: r.u64()?,
            refused: r.u64()?,
            t: r.f64()?,
            faults: r.u32()?,
            latched: r.u32()?,
            refused_in_row: r.u32()?,
            activations: r.u32()?,
            nav_flags: r.u32()?,
            events_pending: r.u16()?,
            events_raised: r.u32()?,
            events_dropped: r.u32()?,
            mode: r.u8()?,
            stage: r.u8()?,
            contact_flags: r.u8()?,
            wheel_momentum: r.f32()?,
            contact_theta: get_array(r)?,
            contact_bias: r.f32()?,
            plan_stiffness: r.f32()?,
            gyro_bias: r.f32()?,
            attitude_std: r.f32()?,
        };
        Ok((h.mode <= MODE_MAX && (1..=3).contains(&h.stage)).then_some(h))
    }
}

/// One controller event (`controller::Event`), sent after the step that drained it.
#[derive(Clone, Copy, Debug, PartialEq, Default)]
pub struct Event {
    /// The controller's step count when it was raised.
    pub step: u64,
    /// Time of the last taken step then (s since capture; NaN before the first).
    pub t: f64,
    /// Stable ID (the dictionary's `[[events]]`).
    pub id: u16,
    /// 0 info, 1 warning, 2 error, 3 critical.
    pub severity: u8,
    /// The ID's argument.
    pub arg: u32,
}

impl Event {
    pub(super) fn put(&self, w: &mut Writer<'_>) -> Result<(), Overflow> {
        w.u64(self.step)?;
        w.f64(self.t)?;
        w.u16(self.id)?;
        w.u8(self.severity)?;
        w.u32(self.arg)
    }

    /// `None` in the outer result: a severity out of range.
    pub(super) fn get(r: &mut Reader<'_>) -> Result<Option<Self>, Underflow> {
        let e = Self {
            step: r.u64()?,
            t: r.f64()?,
            id: r.u16()?,
            severity: r.u8()?,
            arg: r.u32()?,
        };
        Ok((e.severity <= SEVERITY_MAX).then_some(e))
    }
}

#[cfg(test)]
#[allow(clippy::unwrap_used)]
mod tests {
    use crate::{DecodeError, Message, MessageType};

    fn payload(m: &Message) -> ([u8; 128], usize) {
        let mut buf = [0u8; 128];
        let n = m.encode_payload(&mut buf).unwrap_or(0);
        (buf, n)
    }

    #[test]
    fn out_of_range_codes_are_invalid_fields() {
        let hk = super::Housekeeping {
            mode: 2,
            stage: 3,
            ..Default::default()
        };
        let (mut b, n) = payload(&Message::Housekeeping(hk));
        assert_eq!(n, super::HOUSEKEEPING_LEN);
        let ok = Message::decode_payload(MessageType::Housekeeping, &b[..n]);
        assert_eq!(ok, Ok(Message::Housekeeping(hk)));
        let invalid = Err(DecodeError::InvalidField {
            msg_type: MessageType::Housekeeping,
        });
        b[54] = 3; // mode
        assert_eq!(
            Message::decode_payload(MessageType::Housekeeping, &b[..n]),
            invalid
        );
        b[54] = 1;
        b[55] = 0; // stage
        assert_eq!(
            Message::decode_payload(MessageType::Housekeeping, &b[..n]),
            invalid
        );

        let (mut b, n) = payload(&Message::Event(super::Event::default()));
        assert_eq!(n, super::EVENT_LEN);
        b[18] = 4; // severity
        assert_eq!(
            Message::decode_payload(MessageType::Event, &b[..n]),
            Err(DecodeError::InvalidField {
                msg_type: MessageType::Event
            })
        );
    }
}
