//! A sensor's sample clock and delay line: samples taken at `rate` (Hz) on the control
//! grid reach the controller `latency` seconds later; a sample in an outage window is lost.

use std::collections::VecDeque;

use serde::{Deserialize, Serialize};

/// A closed time window `[from, to]` (s).
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Window {
    /// Start (s).
    pub from: f64,
    /// End (s).
    pub to: f64,
}

impl Window {
    /// Whether `t` is inside.
    pub fn contains(&self, t: f64) -> bool {
        t >= self.from && t <= self.to
    }
}

/// Whether `t` is inside any of `windows`.
pub fn within(windows: &[Window], t: f64) -> bool {
    windows.iter().any(|w| w.contains(t))
}

/// Sample clock and delay line of one sensor.
#[derive(Debug)]
pub struct Sampler<V> {
    period: f64,
    latency: f64,
    next_sample: f64,
    queue: VecDeque<(f64, V)>,
}

impl<V: Copy> Sampler<V> {
    /// A sensor sampling at `rate` (Hz; 0: every step) with `latency` (s).
    pub fn new(rate: f64, latency: f64) -> Self {
        Self {
            period: if rate > 0.0 { 1.0 / rate } else { 0.0 },
            latency,
            next_sample: 0.0,
            queue: VecDeque::new(),
        }
    }

    /// Whether a sample is due at `t` (then the next one is scheduled).
    pub fn due(&mut self, t: f64) -> bool {
        // Half a microsecond of tolerance for the accumulated grid.
        if t + 5e-7 >= self.next_sample {
            self.next_sample += self.period;
            if self.next_sample <= t {
                self.next_sample = t + self.period;
            }
            true
        } else {
            false
        }
    }

    /// Queues the sample `v` taken at `t`.
    pub fn push(&mut self, t: f64, v: V) {
        self.queue.push_back((t + self.latency, v));
        // Bounded: at most the samples of one latency in flight (plus one).
        while self.queue.len() > 1 + (self.latency / self.period.max(1e-9)).ceil() as usize + 1 {
            self.queue.pop_front();
        }
    }

    /// The newest sample delivered by `t`, if one arrived since the last call.
    pub fn deliver(&mut self, t: f64) -> Option<V> {
        let mut out = None;
        while let Some((at, v)) = self.queue.front().copied() {
            if at <= t + 5e-7 {
                out = Some(v);
                self.queue.pop_front();
            } else {
                break;
            }
        }
        out
    }
}
