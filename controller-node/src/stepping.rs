//! Sensor frames (the full state, or the flight sensor suite's measurements): one
//! controller step per new `k`, answered by an ActuatorCommand of the frame's precision; a
//! repeated `k` answered from the cache.

use hil_protocol::budget::line_len;
use hil_protocol::message::{status_flags, ACTUATOR_F32_LEN, ACTUATOR_F64_LEN, TELEMETRY_LEN};
use hil_protocol::{
    ActuatorCommand, FlightFrame, Header, Message, NackReason, SensorFrame, WireFloat,
};

use controller::controller::{Mode, Output, Sensors};
use controller::faults::Faults;
use controller::nav::{Fresh, Measurements};
use controller::real::Real;

use crate::counters::inc;
use crate::{Clock, Node, Session};

/// The last answer, kept for a retransmitted sensor frame.
#[derive(Clone, Copy, Debug)]
pub(crate) enum Answer {
    F32(ActuatorCommand<f32>),
    F64(ActuatorCommand<f64>),
}

/// What a sensor frame measured.
pub(crate) enum Input {
    /// The full state (SensorFrame): `q`, `q'`.
    Full { q: [f64; 9], qd: [f64; 9] },
    /// The flight sensor suite (FlightFrame): the navigation estimates the state.
    Flight {
        gyro: f64,
        star: f64,
        encoders: [f64; 6],
        camera: [f64; 3],
        fresh: u16,
    },
}

/// Precision-independent view of a received sensor frame.
pub(crate) struct Received {
    pub(crate) k: u32,
    pub(crate) input: Input,
    pub(crate) fe: f64,
    pub(crate) f64_wire: bool,
}

impl Received {
    /// A full-state frame of either precision.
    pub(crate) fn full<W: WireFloat + Into<f64>>(s: &SensorFrame<W>, f64_wire: bool) -> Self {
        Self {
            k: s.k,
            input: Input::Full {
                q: s.q.map(Into::into),
                qd: s.qd.map(Into::into),
            },
            fe: s.fe.into(),
            f64_wire,
        }
    }

    /// A flight sensor frame of either precision.
    pub(crate) fn flight<W: WireFloat + Into<f64>>(f: &FlightFrame<W>, f64_wire: bool) -> Self {
        Self {
            k: f.k,
            input: Input::Flight {
                gyro: f.gyro.into(),
                star: f.star.into(),
                encoders: f.encoders.map(Into::into),
                camera: f.camera.map(Into::into),
                fresh: f.fresh,
            },
            fe: f.fe.into(),
            f64_wire,
        }
    }
}

pub(crate) fn to_f64<T: Real>(v: T) -> f64 {
    nalgebra::try_convert::<T, f64>(v).unwrap_or(f64::NAN)
}

pub(crate) fn to_f32<T: Real>(v: T) -> f32 {
    to_f64(v) as f32
}

impl<T: Real> Node<T> {
    pub(crate) fn on_sensors<F: FnMut(&[u8])>(
        &mut self,
        now: Clock,
        h: &Header,
        s: Received,
        out: &mut F,
    ) {
        if self.session != Session::Ready {
            inc(&mut self.counters.unconfigured);
            self.nack(h, NackReason::NotInThisMode, out);
            return;
        }
        if let Some(last) = self.last_k {
            if s.k == last {
                inc(&mut self.counters.repeats);
                if let Some(answer) = self.answer {
                    self.send_answer(answer, out);
                }
                return;
            }
            if s.k < last {
                inc(&mut self.counters.stale);
                return;
            }
        }
        // Steps ahead of the last one served (of -1 before the first).
        let jump = match self.last_k {
            Some(last) => u64::from(s.k).saturating_sub(u64::from(last)),
            None => u64::from(s.k) + 1,
        };
        if jump > u64::from(self.cfg.max_step_jump) {
            inc(&mut self.counters.implausible_k);
            self.nack(h, NackReason::OutOfRange, out);
            return;
        }
        let c = |v: f64| -> T { nalgebra::convert(v) };
        // The frame's `k` is the step count: the controller's time is `k dt` and its time
        // checks compare counts (`Controller::step_at`; `t` is not read).
        let k = u64::from(s.k);
        let flight = matches!(s.input, Input::Flight { .. });
        let output = match s.input {
            Input::Full { q, qd } => {
                let sensors = Sensors {
                    t: T::zero(),
                    q: q.map(c),
                    qd: qd.map(c),
                    fe: c(s.fe),
                };
                self.controller.step_at(k, &sensors)
            }
            Input::Flight {
                gyro,
                star,
                encoders,
                camera,
                fresh,
            } => {
                let m = Measurements {
                    t: T::zero(),
                    gyro: c(gyro),
                    star: c(star),
                    encoders: encoders.map(c),
                    camera: camera.map(c),
                    fe: c(s.fe),
                    fresh: Fresh(fresh),
                };
                self.controller.step_flight_at(k, &m)
            }
        };
        self.last_k = Some(s.k);
        self.last_frame_at = Some(now);
        inc(&mut self.counters.steps);
        let answer = self.answer_of(s.k, &output, s.f64_wire);
        self.answer = Some(answer);
        self.send_answer(answer, out);
        let mut used = line_len(if s.f64_wire {
            ACTUATOR_F64_LEN
        } else {
            ACTUATOR_F32_LEN
        });
        let every = self.cfg.telemetry_every;
        if every > 0 && s.k.is_multiple_of(every) {
            self.send_telemetry(s.k, out);
            used += line_len(TELEMETRY_LEN);
            // The navigation's estimate with the telemetry, when the line has room.
            self.navigation_due = flight;
        }
        self.send_records(s.k, used, out);
    }

    pub(crate) fn answer_of(&mut self, k: u32, o: &Output<T>, f64_wire: bool) -> Answer {
        let st = &o.status;
        let mut flags = 0u16;
        if st.mode == Mode::Active {
            flags |= status_flags::ENABLED;
        }
        if st.saturated() {
            flags |= status_flags::SATURATED;
        }
        if st.mode == Mode::Safe {
            flags |= status_flags::SAFE_MODE;
        }
        if self.watchdog {
            flags |= status_flags::WATCHDOG;
        }
        if self.staged > 0 {
            flags |= status_flags::CONFIG_PENDING;
        }
        let mut faults = st.faults;
        if core::mem::take(&mut self.watchdog_event) {
            faults |= Faults::WATCHDOG;
        }
        let stage = st.stage as u8;
        if f64_wire {
            Answer::F64(ActuatorCommand {
                k,
                tau: o.torques.map(to_f64),
                stage,
                flags,
                faults: faults.0,
                funnel_margin: to_f64(st.funnel_margin),
            })
        } else {
            Answer::F32(ActuatorCommand {
                k,
                tau: o.torques.map(to_f32),
                stage,
                flags,
                faults: faults.0,
                funnel_margin: to_f32(st.funnel_margin),
            })
        }
    }

    pub(crate) fn send_answer<F: FnMut(&[u8])>(&mut self, answer: Answer, out: &mut F) {
        inc(&mut self.counters.actuator_sent);
        let msg = match answer {
            Answer::F32(a) => Message::ActuatorCommandF32(a),
            Answer::F64(a) => Message::ActuatorCommandF64(a),
        };
        self.send(&msg, out);
    }
}

// Compile-time: the SensorFrame layout the node relies on.
const _: () = assert!(SensorFrame::<f64>::LEN == 156);
