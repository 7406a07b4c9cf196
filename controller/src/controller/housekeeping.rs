//! The housekeeping record: a self-contained, timestamped snapshot of what the controller
//! is doing (counts, mode, stage, faults, estimator states, the event queue's fill), for
//! a housekeeping packet sent at a low rate (cFS HK, F Prime telemetry channels). The
//! per-step figures are the [`super::Telemetry`].

use super::{Controller, Mode};
use crate::contact::EstimatorFlags;
use crate::faults::Faults;
use crate::mission::Stage;
use crate::nav::NavFlags;
use crate::real::{c, Real};

/// One housekeeping record (the dictionary's Housekeeping message, `dsr_housekeeping_*`).
#[derive(Clone, Copy, Debug, PartialEq)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
pub struct Housekeeping<T> {
    /// Steps called since construction, refused ones included.
    pub steps: u64,
    /// Of those, refused (safe output).
    pub refused: u64,
    /// Time of the last taken step (s since capture; NaN before the first).
    pub t: T,
    /// Mode now.
    pub mode: Mode,
    /// Mission stage of the last taken step.
    pub stage: Stage,
    /// Faults of the last step.
    pub faults: Faults,
    /// Every fault raised since the last Reset.
    pub latched: Faults,
    /// Refused steps in a row now (Safe latches at `fault_limit`).
    pub refused_in_row: u32,
    /// Standby -> Active transitions since construction.
    pub activations: u32,
    /// Momentum the carrier's wheel has taken from the commanded `tau0` (N m s).
    pub wheel_momentum: T,
    /// Contact estimator: stiffness and damping estimates `[Ke, Be]` (N/m, N s/m).
    pub contact_theta: [T; 2],
    /// Contact estimator: the force sensor's bias estimate (N).
    pub contact_bias: T,
    /// The planner's stiffness `Kp` (N/m).
    pub plan_stiffness: T,
    /// The contact estimator's flags of the last update.
    pub contact_flags: EstimatorFlags,
    /// Navigation (flight input): the gyro bias estimate (rad/s).
    pub gyro_bias: T,
    /// Navigation: the attitude's standard deviation (rad).
    pub attitude_std: T,
    /// Navigation: the last flight step's flags.
    pub nav_flags: NavFlags,
    /// Events waiting in the queue.
    pub events_pending: u32,
    /// Events raised since construction.
    pub events_raised: u32,
    /// Events the full queue could not take.
    pub events_dropped: u32,
}

impl<T: Real> Controller<T> {
    /// The housekeeping record now (a copy of what the controller holds: a few hundred
    /// operations, bounded; call it at the housekeeping rate, not every step).
    pub fn housekeeping(&self) -> Housekeeping<T> {
        let st = &self.st;
        let nav = self.nav.telemetry();
        Housekeeping {
            steps: st.steps,
            refused: st.refused,
            t: st.last_t.unwrap_or(c(f64::NAN)),
            mode: st.mode,
            stage: st.stage,
            faults: st.last_faults,
            latched: st.latched,
            refused_in_row: st.refused_in_row,
            activations: st.activations,
            wheel_momentum: st.wheel,
            contact_theta: st.estimator.theta,
            contact_bias: st.estimator.bias,
            plan_stiffness: st.plan_stiffness.k,
            contact_flags: st.estimator.flags,
            gyro_bias: nav.gyro_bias,
            attitude_std: nav.attitude_std[0],
            nav_flags: nav.flags,
            events_pending: st.events.len() as u32,
            events_raised: st.events.raised(),
            events_dropped: st.events.dropped(),
        }
    }
}

#[cfg(test)]
#[allow(clippy::unwrap_used)]
mod tests {
    use crate::events::{EventId, Severity};
    use crate::{Command, Config, Controller, Faults, Mode, Sensors, Stage};

    fn frame(t: f64) -> Sensors<f64> {
        let q = crate::mission::paper_capture_configuration();
        let p = Config::<f64>::paper().model;
        let (q, _) = crate::model::close_from_left(&p, &q, crate::model::Elbow::Positive).unwrap();
        Sensors {
            t,
            q: q.into(),
            qd: [0.0; 9],
            fe: 0.0,
        }
    }

    #[test]
    fn the_record_counts_steps_refusals_and_events() {
        let mut ctl = Controller::new(Config::<f64>::paper()).unwrap();
        let hk = ctl.housekeeping();
        assert_eq!((hk.steps, hk.refused, hk.mode), (0, 0, Mode::Standby));
        assert!(hk.t.is_nan());
        for k in 0..10 {
            ctl.step(&frame(k as f64 * 1e-3));
        }
        let mut bad = frame(0.0105);
        bad.q[4] = f64::NAN;
        ctl.step(&bad);
        let hk = ctl.housekeeping();
        assert_eq!((hk.steps, hk.refused), (11, 1));
        assert_eq!(hk.t, 9.0 * 1e-3);
        assert_eq!(hk.stage, Stage::Stabilize);
        assert_eq!(hk.faults, Faults::INPUT_NON_FINITE);
        assert!(hk.latched.contains(Faults::INPUT_NON_FINITE));
        assert_eq!(
            (hk.events_pending, hk.events_raised, hk.events_dropped),
            (1, 1, 0)
        );
        let e = ctl.pop_event().unwrap();
        assert_eq!(
            (e.id, e.severity, e.step, e.t),
            (EventId(0x0100), Severity::Error, 11, 9.0 * 1e-3)
        );
        assert_eq!(ctl.pop_event(), None);
        // The same fault again raises no new event; a Reset clears the latch, the record stays.
        ctl.step(&bad);
        assert!(ctl.pop_event().is_none());
        ctl.command(Command::Reset);
        let e = ctl.pop_event().unwrap();
        assert_eq!((e.id, e.arg), (EventId::COMMAND_ACCEPTED, 2));
        ctl.step(&bad);
        assert_eq!(ctl.pop_event().map(|e| e.id), Some(EventId(0x0100)));
        let hk = ctl.housekeeping();
        assert_eq!((hk.steps, hk.refused, hk.events_raised), (13, 3, 3));
    }

    #[test]
    fn mode_and_stage_changes_and_commands_are_events_in_order() {
        let mut cfg = Config::<f64>::paper();
        cfg.motor_start = 0.002;
        let mut ctl = Controller::new(cfg).unwrap();
        for k in 0..4 {
            ctl.step(&frame(k as f64 * 1e-3));
        }
        let e = ctl.pop_event().unwrap();
        assert_eq!((e.id, e.arg, e.step), (EventId::MODE_CHANGED, 1 << 8, 3));
        ctl.command(Command::Enable);
        ctl.command(Command::Safe);
        ctl.command(Command::Enable);
        let ids: [(EventId, Severity, u32); 3] =
            core::array::from_fn(|_| ctl.pop_event().map(|e| (e.id, e.severity, e.arg)).unwrap());
        assert_eq!(
            ids,
            [
                (EventId::COMMAND_IGNORED, Severity::Warning, 0),
                (EventId::COMMAND_ACCEPTED, Severity::Info, 3),
                (EventId::MODE_CHANGED, Severity::Critical, 1 | 2 << 8),
            ]
        );
        assert_eq!(ctl.pop_event().map(|e| e.id), Some(EventId(0x0108)));
        assert_eq!(
            ctl.pop_event().map(|e| e.id),
            Some(EventId::COMMAND_IGNORED)
        );
        ctl.step(&frame(4e-3));
        assert_eq!(ctl.pop_event(), None);
        assert_eq!(ctl.reconfigure(Config::paper()), Ok(()));
        assert_eq!(ctl.pop_event().map(|e| e.id), Some(EventId::CONFIG_LOADED));
        let mut bad = Config::paper();
        bad.dt = -1.0;
        assert!(ctl.reconfigure(bad).is_err());
        let e = ctl.pop_event().unwrap();
        assert_eq!((e.id, e.arg), (EventId::CONFIG_REFUSED, 2));
    }

    #[test]
    fn the_stages_are_announced_when_they_begin() {
        let cfg = Config::<f64>::paper();
        let (t2, t3) = (crate::mission::STAGE_2_START, crate::mission::STAGE_3_START);
        let mut ctl = Controller::new(cfg).unwrap();
        ctl.command(Command::Disable); // motors off: only the reference's stage moves
        while ctl.pop_event().is_some() {}
        for t in [t2 - 1e-3, t2, t3 - 1e-3, t3] {
            ctl.step(&frame(t));
            while let Some(e) = ctl.pop_event() {
                if e.id == EventId::STAGE_CHANGED {
                    assert_eq!(e.t, t);
                    assert!(
                        e.arg == Stage::Close as u32 && t == t2
                            || e.arg == Stage::Dock as u32 && t == t3
                    );
                }
            }
        }
        assert_eq!(ctl.housekeeping().stage, Stage::Dock);
    }
}
