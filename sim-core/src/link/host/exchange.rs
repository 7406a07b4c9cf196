//! One control step across the link: the sensor frame out, the actuator command in
//! (lockstep with retransmission, or paced), link loss, and the telemetry held between
//! its frames.

use super::*;
use crate::error::LinkError;

/// The sensor frames' types, whose refusals end a step's attempts.
const SENSOR_TYPES: [u8; 4] = [
    MessageType::SensorFrameF32 as u8,
    MessageType::SensorFrameF64 as u8,
    MessageType::FlightFrameF32 as u8,
    MessageType::FlightFrameF64 as u8,
];

/// The navigation's telemetry as the wire carries it (NaN where it carries nothing: the
/// trackers' steady-state deviations; the gate counters are in the housekeeping's flags).
fn nav_telemetry_of(n: &hil_protocol::Navigation) -> NavTelemetry<f64> {
    let f = f64::from;
    NavTelemetry {
        attitude: n.attitude.map(f),
        gyro_bias: f(n.gyro_bias),
        attitude_std: n.attitude_std.map(f),
        joints: n.joints.map(f),
        joint_rates: n.joint_rates.map(f),
        joint_std: [f64::NAN; 2],
        velocity: n.velocity.map(f),
        offsets: n.offsets.map(f),
        offset_std: n.offset_std.map(f),
        flags: controller::nav::NavFlags(u32::from(n.flags)),
        refused: [0; 4],
    }
}

impl<T: Transport> HostLink<T> {
    /// Whether the node refused a sensor frame since the last [`Self::sensor_refusal`].
    fn sensor_refused(&self) -> bool {
        self.setup_msgs
            .iter()
            .any(|(_, m)| matches!(m, Message::Nack(n) if SENSOR_TYPES.contains(&n.ref_type)))
    }

    /// Takes the node's refusals of sensor frames (PROTOCOL.md §7.4) out of the answers
    /// kept for the setup, and says why the last one was refused.
    fn sensor_refusal(&mut self) -> Option<String> {
        let mut last = None;
        self.setup_msgs.retain(|(_, m)| match m {
            Message::Nack(n) if SENSOR_TYPES.contains(&n.ref_type) => {
                last = Some(n.reason);
                false
            }
            _ => true,
        });
        last.map(|reason| {
            let why = match reason {
                NackReason::NotInThisMode => {
                    "no session with a committed configuration (did the node restart?)"
                }
                NackReason::OutOfRange => {
                    "the step index is beyond the node's max_step_jump from the last step it served"
                }
                NackReason::Unsupported => "the node does not accept this frame precision",
                _ => "see PROTOCOL.md §7.4",
            };
            format!("the node refused sensor frames: {reason:?}: {why}")
        })
    }

    fn sensor_message(&self, k: u32, s: &Sensors<f64>) -> Message {
        match self.settings.wire {
            Wire::F64 => Message::SensorFrameF64(SensorFrame {
                k,
                q: s.q,
                qd: s.qd,
                fe: s.fe,
            }),
            Wire::F32 => Message::SensorFrameF32(SensorFrame {
                k,
                q: s.q.map(|v| v as f32),
                qd: s.qd.map(|v| v as f32),
                fe: s.fe as f32,
            }),
        }
    }

    fn flight_message(&self, k: u32, m: &Measurements<f64>) -> Message {
        match self.settings.wire {
            Wire::F64 => Message::FlightFrameF64(FlightFrame {
                k,
                gyro: m.gyro,
                star: m.star,
                encoders: m.encoders,
                camera: m.camera,
                fe: m.fe,
                fresh: m.fresh.0,
            }),
            Wire::F32 => Message::FlightFrameF32(FlightFrame {
                k,
                gyro: m.gyro as f32,
                star: m.star as f32,
                encoders: m.encoders.map(|v| v as f32),
                camera: m.camera.map(|v| v as f32),
                fe: m.fe as f32,
                fresh: m.fresh.0,
            }),
        }
    }

    fn have(&self, k: u32) -> bool {
        self.answer.is_some_and(|a| a.k == k)
    }

    fn telemetry_due(&self, k: u32) -> bool {
        let n = self.settings.telemetry_every;
        n > 0 && k.is_multiple_of(n)
    }

    fn lockstep(&mut self, k: u32, msg: &Message) -> Result<bool, LinkError> {
        let start = Instant::now();
        let mut attempts = 0u32;
        'attempt: while attempts < self.settings.attempts {
            attempts += 1;
            if attempts > 1 {
                inc(&mut self.stats.retransmissions);
            }
            self.loss_signal = false;
            self.send(msg)?;
            let retry_at = Instant::now() + self.settings.retry;
            loop {
                if self.have(k) || self.sensor_refused() {
                    // A refusal is final: sending the frame again changes nothing.
                    break 'attempt;
                }
                if std::mem::take(&mut self.loss_signal) {
                    continue 'attempt;
                }
                let now = Instant::now();
                // The wall-clock deadline is for a real link only: a synchronous (in-process)
                // transport has answered or lost the frame by the time `pump` returns, so it is
                // bounded by `attempts`; a stall of this process (a loaded machine) must not
                // turn its retransmissions into lost steps.
                if self.transport.asynchronous()
                    && now.duration_since(start) >= self.settings.step_timeout
                {
                    break 'attempt;
                }
                if !self.transport.asynchronous() {
                    self.pump(Duration::ZERO)?;
                    if !self.have(k) && !self.loss_signal && !self.sensor_refused() {
                        // Synchronous and nothing came back: lost.
                        continue 'attempt;
                    }
                    continue;
                }
                if now >= retry_at {
                    inc(&mut self.stats.timeouts);
                    continue 'attempt;
                }
                self.pump((retry_at - now).min(Duration::from_millis(1)))?;
            }
        }
        if !self.have(k) {
            return Ok(false);
        }
        // The telemetry of this step follows its command; after a flight frame, the
        // navigation's estimate follows it in the same step when the line has no rate to
        // keep (telemetry every step; on a UART it comes with a later step's answer).
        if self.telemetry_due(k) {
            if !self.await_record(|l| l.telemetry.is_some_and(|t| t.k == k))? {
                inc(&mut self.stats.telemetry_missing);
            }
            let flight = matches!(msg, Message::FlightFrameF32(_) | Message::FlightFrameF64(_));
            if flight
                && self.settings.telemetry_every == 1
                && !self.await_record(|l| l.navigation.is_some_and(|n| n.k == k))?
            {
                inc(&mut self.stats.navigation_missing);
            }
        }
        Ok(true)
    }

    /// Pumps until `arrived` or the telemetry wait is over (or a loss is signalled).
    fn await_record(&mut self, arrived: impl Fn(&Self) -> bool) -> Result<bool, LinkError> {
        let until = Instant::now() + self.settings.telemetry_wait;
        self.loss_signal = false;
        while !arrived(self) {
            let now = Instant::now();
            if now >= until || std::mem::take(&mut self.loss_signal) {
                break;
            }
            self.pump((until - now).min(Duration::from_millis(1)))?;
            if !self.transport.asynchronous() {
                break;
            }
        }
        Ok(arrived(self))
    }

    fn paced_step(&mut self, k: u64, msg: &Message) -> Result<bool, LinkError> {
        let period = Duration::from_secs_f64(self.config.dt);
        let origin = *self.pace_origin.get_or_insert_with(|| {
            let now = Instant::now();
            // A clock younger than the run so far: start the pace here.
            now.checked_sub(period.mul_f64(k as f64)).unwrap_or(now)
        });
        let deadline = origin + period.mul_f64((k + 1) as f64);
        self.send(msg)?;
        loop {
            let now = Instant::now();
            if now >= deadline {
                break;
            }
            self.pump((deadline - now).min(Duration::from_micros(200)))?;
            if !self.transport.asynchronous() {
                break;
            }
        }
        if !self.transport.asynchronous() {
            // The loopback node answers at once; keep the period anyway.
            let now = Instant::now();
            if now < deadline {
                std::thread::sleep(deadline - now);
            }
        }
        Ok(self.have(k as u32))
    }

    fn output(&mut self, t: f64, fresh: bool) -> Reply {
        let a = self.answer;
        let torques = match a {
            Some(a) if fresh || self.paced => a.tau,
            _ => [0.0; 7],
        };
        let flags = a.map_or(0, |a| a.flags);
        let faults = Faults(if fresh { a.map_or(0, |a| a.faults) } else { 0 });
        self.latched |= faults;
        let mode = if flags & status_flags::SAFE_MODE != 0 {
            Mode::Safe
        } else if flags & status_flags::ENABLED != 0 {
            Mode::Active
        } else {
            Mode::Standby
        };
        let reference = reference(&self.config.mission, t);
        let stage = match a.map_or(0, |a| a.stage) {
            2 => Stage::Close,
            3 => Stage::Dock,
            1 => Stage::Stabilize,
            _ => reference.stage,
        };
        let nan4 = [f64::NAN; 4];
        let f4 = |v: [f32; 4]| v.map(f64::from);
        let telemetry = match self.telemetry {
            Some(tl) => Telemetry {
                x: f4(tl.x),
                x_d: nan4,
                x_plan: reference.x,
                xc: f4(tl.xc),
                e: f4(tl.e),
                e_d: nan4,
                mu: f64::from(tl.mu),
                s: f4(tl.s),
                w_norm: f64::from(tl.w_norm),
                rho: nan4,
                fe: f64::from(tl.fe),
                fd: f64::from(tl.fd),
                tau_x: nan4,
                contact: controller::ContactTelemetry::unknown(),
            },
            None => Telemetry {
                x: nan4,
                x_d: nan4,
                x_plan: reference.x,
                xc: reference.x,
                e: [0.0; 4],
                e_d: nan4,
                mu: f64::NAN,
                s: [0.0; 4],
                w_norm: 0.0,
                rho: nan4,
                fe: f64::NAN,
                fd: reference.force,
                tau_x: nan4,
                contact: controller::ContactTelemetry::unknown(),
            },
        };
        Reply {
            output: Output {
                torques,
                status: Status {
                    stage,
                    mode,
                    funnel_margin: a.map_or(f64::NAN, |a| a.margin),
                    saturation: if flags & status_flags::SATURATED != 0 {
                        0.0
                    } else {
                        1.0
                    },
                    faults,
                    latched: self.latched,
                },
            },
            telemetry,
        }
    }

    /// After the last step: ask the node for a final heartbeat (its counters).
    fn finish(&mut self) -> Result<(), LinkError> {
        let before = self.stats.heartbeats_received;
        for _ in 0..5 {
            self.send(&Message::Heartbeat(Heartbeat::from_counters(
                self.opened.elapsed().as_millis() as u32,
                self.decoder.counters(),
            )))?;
            let until = Instant::now() + self.settings.retry;
            while Instant::now() < until && self.stats.heartbeats_received == before {
                self.pump(Duration::from_millis(1))?;
                if !self.transport.asynchronous() {
                    break;
                }
            }
            if self.stats.heartbeats_received > before {
                break;
            }
        }
        self.wall = self.opened.elapsed();
        Ok(())
    }
}

impl<T: Transport> Endpoint for HostLink<T> {
    fn take_events(&mut self, log: &mut crate::endpoint::EventLog) {
        for e in self.events.drain(..) {
            log.push(e);
        }
    }

    fn exchange(&mut self, k: u64, sensors: &Sensors<f64>) -> Result<Reply, LinkError> {
        let kw = u32::try_from(k).map_err(|_| LinkError::StepIndex(k))?;
        let msg = self.sensor_message(kw, sensors);
        self.step(k, sensors.t, &msg)
    }

    fn exchange_flight(&mut self, k: u64, m: &Measurements<f64>) -> Result<Reply, LinkError> {
        let kw = u32::try_from(k).map_err(|_| LinkError::StepIndex(k))?;
        let msg = self.flight_message(kw, m);
        self.step(k, m.t, &msg)
    }

    fn navigation(&self) -> Option<NavTelemetry<f64>> {
        self.navigation.map(|n| nav_telemetry_of(&n))
    }

    fn configure_navigation(&mut self, nav: &NavConfig<f64>) -> Result<(), LinkError> {
        self.configure_nav(nav)
    }
}

impl<T: Transport> HostLink<T> {
    /// One control step at time `t` with the sensor frame `msg` (full state or flight).
    fn step(&mut self, k: u64, t: f64, msg: &Message) -> Result<Reply, LinkError> {
        let kw = u32::try_from(k).map_err(|_| LinkError::StepIndex(k))?;
        self.last_k = k;
        self.injector.set_time(t);
        self.transport.advance((t * 1e6).round() as u64);
        inc(&mut self.stats.steps);
        let fresh = if self.paced {
            self.paced_step(k, msg)?
        } else {
            self.lockstep(kw, msg)?
        };
        if fresh {
            inc(&mut self.stats.answered);
            self.losing = 0;
            self.refusal_reported = false;
            self.dead_since = None;
            if self
                .answer
                .is_some_and(|a| a.flags & status_flags::WATCHDOG != 0)
            {
                inc(&mut self.stats.watchdog_answers);
                self.stats.first_watchdog_step.get_or_insert(k);
            }
        } else {
            if self.paced {
                inc(&mut self.stats.deadline_misses);
            }
            inc(&mut self.stats.lost_steps);
            // Reported once per run of lost steps.
            let refusal = self.sensor_refusal().filter(|_| !self.refusal_reported);
            self.refusal_reported |= refusal.is_some();
            if self.losing == 0 || refusal.is_some() {
                if self.losing == 0 {
                    inc(&mut self.stats.link_loss_events);
                }
                eprintln!(
                    "link {}: no answer for step {k} (t = {:.3} s): link loss, {}{}",
                    self.name,
                    t,
                    if self.paced {
                        "holding the last command"
                    } else {
                        "zero torques"
                    },
                    refusal.map(|r| format!("; {r}")).unwrap_or_default()
                );
            }
            self.losing += 1;
            self.stats.longest_loss = self.stats.longest_loss.max(self.losing);
            let (since, _) = *self.dead_since.get_or_insert((Instant::now(), k));
            let dead_ms = self.settings.dead_ms;
            if dead_ms > 0.0 {
                // On the simulated clock for the loopback node, the wall clock otherwise.
                let dead_for = if self.transport.asynchronous() {
                    since.elapsed().as_secs_f64() * 1e3
                } else {
                    self.losing as f64 * self.config.dt * 1e3
                };
                if dead_for > dead_ms {
                    return Err(LinkError::Dead {
                        link: self.name.clone(),
                        silent_ms: dead_for,
                        limit_ms: dead_ms,
                        since_step: k + 1 - self.losing,
                        report: self.report_text(),
                    });
                }
            }
        }
        let out = self.output(t, fresh);
        if k + 1 >= self.settings.steps {
            self.finish()?;
        }
        Ok(out)
    }
}
