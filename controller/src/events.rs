//! Events: what changed, when, and how grave, with the dictionary's stable IDs
//! (`dictionary/dsr.toml`, `[[events]]`), in a bounded queue the application drains.
//!
//! An event is raised on a change, not on a level: a mode or stage change, a command
//! taken or ignored, a configuration loaded or refused, and the first time each fault is
//! latched since construction or the last Reset (at most [`Faults::COUNT`] of those per
//! Reset, however long a fault persists; the per-step record is the status and the
//! counters). A full queue keeps what it holds (the first events carry the cause) and
//! counts what it could not take ([`EventQueue::dropped`]).

use crate::faults::Faults;
use crate::real::Real;

/// A stable event ID (the dictionary's `[[events]]` `id`).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, PartialOrd, Ord)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
pub struct EventId(pub u16);

impl EventId {
    /// The mode changed; `arg = from | to << 8` (mode codes).
    pub const MODE_CHANGED: EventId = EventId(0x0001);
    /// The mission stage changed; `arg` = the new stage's code.
    pub const STAGE_CHANGED: EventId = EventId(0x0002);
    /// A mode command was applied; `arg` = its code (`DSR_COMMAND_*`).
    pub const COMMAND_ACCEPTED: EventId = EventId(0x0003);
    /// A mode command had no effect in this mode (Enable while Active or in Safe);
    /// `arg` = its code.
    pub const COMMAND_IGNORED: EventId = EventId(0x0004);
    /// A configuration was loaded; `arg` = 0.
    pub const CONFIG_LOADED: EventId = EventId(0x0005);
    /// A configuration was refused; `arg` = [`CONFIG_REFUSED_BUSY`] or
    /// [`CONFIG_REFUSED_INVALID`].
    pub const CONFIG_REFUSED: EventId = EventId(0x0006);
    /// First of the fault events: `FAULT_BASE + bit` is "fault `bit` latched for the
    /// first time since construction or Reset"; `arg` = the step's fault bits.
    pub const FAULT_BASE: u16 = 0x0100;

    /// The event of fault bit `bit` latched.
    pub const fn fault(bit: u32) -> EventId {
        EventId(Self::FAULT_BASE + bit as u16)
    }

    /// The dictionary's name of this ID; `None` for an ID not defined.
    pub fn name(self) -> Option<&'static str> {
        Some(match self {
            Self::MODE_CHANGED => "MODE_CHANGED",
            Self::STAGE_CHANGED => "STAGE_CHANGED",
            Self::COMMAND_ACCEPTED => "COMMAND_ACCEPTED",
            Self::COMMAND_IGNORED => "COMMAND_IGNORED",
            Self::CONFIG_LOADED => "CONFIG_LOADED",
            Self::CONFIG_REFUSED => "CONFIG_REFUSED",
            EventId(id) => {
                return FAULT_EVENT_NAMES
                    .get(usize::from(id.wrapping_sub(Self::FAULT_BASE)))
                    .copied()
            }
        })
    }
}

/// The fault events' names, index = bit (`FAULT_` and the dictionary's fault name).
pub const FAULT_EVENT_NAMES: [&str; Faults::COUNT] = [
    "FAULT_INPUT_NON_FINITE",
    "FAULT_INPUT_OUT_OF_RANGE",
    "FAULT_TIME_NOT_MONOTONIC",
    "FAULT_MODEL_SINGULAR",
    "FAULT_FUNNEL_EDGE",
    "FAULT_FUNNEL_WIDENED",
    "FAULT_DISTRIBUTION_SINGULAR",
    "FAULT_OUTPUT_NON_FINITE",
    "FAULT_SAFE_MODE",
    "FAULT_WATCHDOG",
    "FAULT_FORCE_UNREACHABLE",
    "FAULT_TIME_JUMP",
    "FAULT_ACTUATOR_MISMATCH",
    "FAULT_START_REFUSED",
    "FAULT_OFF_PERIOD",
];

/// `CONFIG_REFUSED`'s argument: not while Active.
pub const CONFIG_REFUSED_BUSY: u32 = 1;
/// `CONFIG_REFUSED`'s argument: the configuration is invalid.
pub const CONFIG_REFUSED_INVALID: u32 = 2;

/// How grave an event is (cFE EVS's and F Prime's classes, merged to four).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, PartialOrd, Ord)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
#[repr(u8)]
pub enum Severity {
    /// Nominal: a change an operator wants to see.
    #[default]
    Info = 0,
    /// Controlled, degraded.
    Warning = 1,
    /// A step (or the start) was refused: safe output.
    Error = 2,
    /// Safe mode: zero torques until Reset.
    Critical = 3,
}

impl Severity {
    /// The severity of code `c` (its discriminant, as the wire and the C ABI carry it).
    pub const fn from_code(c: u8) -> Option<Self> {
        match c {
            0 => Some(Self::Info),
            1 => Some(Self::Warning),
            2 => Some(Self::Error),
            3 => Some(Self::Critical),
            _ => None,
        }
    }

    /// The dictionary's name (`info`, `warning`, `error`, `critical`).
    pub const fn name(self) -> &'static str {
        match self {
            Self::Info => "info",
            Self::Warning => "warning",
            Self::Error => "error",
            Self::Critical => "critical",
        }
    }
}

/// Each fault's severity, index = bit (the dictionary's `[[faults]]` `severity`).
pub const FAULT_SEVERITY: [Severity; Faults::COUNT] = {
    use Severity::*;
    [
        Error,    // INPUT_NON_FINITE
        Error,    // INPUT_OUT_OF_RANGE
        Error,    // TIME_NOT_MONOTONIC
        Error,    // MODEL_SINGULAR
        Warning,  // FUNNEL_EDGE
        Warning,  // FUNNEL_WIDENED
        Error,    // DISTRIBUTION_SINGULAR
        Error,    // OUTPUT_NON_FINITE
        Critical, // SAFE_MODE
        Critical, // WATCHDOG
        Warning,  // FORCE_UNREACHABLE
        Error,    // TIME_JUMP
        Warning,  // ACTUATOR_MISMATCH
        Error,    // START_REFUSED
        Warning,  // OFF_PERIOD
    ]
};

/// One event.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
pub struct Event<T> {
    /// Stable ID.
    pub id: EventId,
    /// How grave.
    pub severity: Severity,
    /// The controller's step count when it was raised (steps called since construction,
    /// refused ones included: [`crate::controller::Housekeeping::steps`]).
    pub step: u64,
    /// Time of the last taken step when it was raised (s since capture; NaN before the
    /// first).
    pub t: T,
    /// The ID's argument (its doc, and the dictionary's `arg`).
    pub arg: u32,
}

/// How many events the queue holds.
pub const EVENT_CAPACITY: usize = 16;

/// A bounded FIFO of events (a ring: fixed size, no allocation, O(1) push and pop).
#[derive(Clone, Copy, Debug)]
pub struct EventQueue<T> {
    ring: [Event<T>; EVENT_CAPACITY],
    head: u8,
    len: u8,
    raised: u32,
    dropped: u32,
}

impl<T: Real> Default for EventQueue<T> {
    fn default() -> Self {
        Self::new()
    }
}

impl<T: Real> EventQueue<T> {
    /// An empty queue.
    pub fn new() -> Self {
        Self {
            ring: [Event {
                id: EventId(0),
                severity: Severity::Info,
                step: 0,
                t: T::zero(),
                arg: 0,
            }; EVENT_CAPACITY],
            head: 0,
            len: 0,
            raised: 0,
            dropped: 0,
        }
    }

    /// Queues `e`; when full, keeps what it holds and counts `e` as dropped.
    pub fn push(&mut self, e: Event<T>) {
        self.raised = self.raised.saturating_add(1);
        if usize::from(self.len) >= EVENT_CAPACITY {
            self.dropped = self.dropped.saturating_add(1);
            return;
        }
        let at = (usize::from(self.head) + usize::from(self.len)) % EVENT_CAPACITY;
        self.ring[at] = e;
        self.len += 1;
    }

    /// The oldest event, removed.
    pub fn pop(&mut self) -> Option<Event<T>> {
        if self.len == 0 {
            return None;
        }
        // `head` is always below the capacity; the modulo says so to the optimiser (no
        // bounds check, no panic path: the firmware's link-time proof).
        let e = self.ring[usize::from(self.head) % EVENT_CAPACITY];
        self.head = ((usize::from(self.head) + 1) % EVENT_CAPACITY) as u8;
        self.len -= 1;
        Some(e)
    }

    /// Events waiting.
    pub fn len(&self) -> usize {
        usize::from(self.len)
    }

    /// Whether none is waiting.
    pub fn is_empty(&self) -> bool {
        self.len == 0
    }

    /// Events raised since construction (taken or dropped), saturating.
    pub fn raised(&self) -> u32 {
        self.raised
    }

    /// Events not queued because the queue was full, saturating.
    pub fn dropped(&self) -> u32 {
        self.dropped
    }
}

/// The fault events of one step: `FAULT_BASE + bit` for every bit of `faults` not yet in
/// `latched`, oldest bit first (a fixed loop over the flags).
pub fn latch_events<T: Real>(
    faults: Faults,
    latched: Faults,
    step: u64,
    t: T,
    queue: &mut EventQueue<T>,
) {
    let new = faults.0 & !latched.0;
    if new == 0 {
        return;
    }
    for (bit, severity) in FAULT_SEVERITY.iter().enumerate() {
        if new & (1 << bit) != 0 {
            queue.push(Event {
                id: EventId::fault(bit as u32),
                severity: *severity,
                step,
                t,
                arg: faults.0,
            });
        }
    }
}

#[cfg(test)]
#[allow(clippy::unwrap_used)]
mod tests {
    use super::*;

    fn ev(arg: u32) -> Event<f64> {
        Event {
            id: EventId::CONFIG_LOADED,
            severity: Severity::Info,
            step: u64::from(arg),
            t: 0.0,
            arg,
        }
    }

    #[test]
    fn the_queue_is_first_in_first_out_across_its_wrap() {
        let mut q = EventQueue::<f64>::new();
        for round in 0..3u32 {
            for i in 0..10 {
                q.push(ev(round * 100 + i));
            }
            for i in 0..10 {
                assert_eq!(q.pop().map(|e| e.arg), Some(round * 100 + i));
            }
            assert!(q.is_empty());
        }
        assert_eq!((q.raised(), q.dropped()), (30, 0));
    }

    #[test]
    fn a_full_queue_keeps_the_oldest_and_counts_the_rest() {
        let mut q = EventQueue::<f64>::new();
        for i in 0..(EVENT_CAPACITY as u32 + 5) {
            q.push(ev(i));
        }
        assert_eq!(q.len(), EVENT_CAPACITY);
        assert_eq!((q.raised(), q.dropped()), (EVENT_CAPACITY as u32 + 5, 5));
        assert_eq!(q.pop().map(|e| e.arg), Some(0));
        q.push(ev(99));
        let rest: [u32; EVENT_CAPACITY] =
            core::array::from_fn(|_| q.pop().map_or(u32::MAX, |e| e.arg));
        assert_eq!(rest[EVENT_CAPACITY - 1], 99);
        assert_eq!(rest[0], 1);
        assert_eq!(q.pop(), None);
    }

    #[test]
    fn a_fault_raises_its_event_once_until_it_is_cleared() {
        let mut q = EventQueue::<f64>::new();
        let f = Faults::FUNNEL_EDGE | Faults::TIME_JUMP;
        latch_events(f, Faults::NONE, 7, 1.5, &mut q);
        let a = q.pop().unwrap();
        let b = q.pop().unwrap();
        assert_eq!(
            (a.id, a.severity, a.step, a.arg),
            (EventId(0x0104), Severity::Warning, 7, f.0)
        );
        assert_eq!((b.id, b.severity), (EventId(0x010B), Severity::Error));
        assert!(q.is_empty());
        // Already latched: nothing new.
        latch_events(f, f, 8, 1.6, &mut q);
        assert!(q.is_empty());
        latch_events(Faults::SAFE_MODE | f, f, 9, 1.7, &mut q);
        let c = q.pop().unwrap();
        assert_eq!((c.id, c.severity), (EventId(0x0108), Severity::Critical));
    }
}
