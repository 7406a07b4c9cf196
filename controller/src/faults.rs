//! Fault flags and their counters.

/// A set of fault flags (bits of a `u32`, stable on the wire).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct Faults(pub u32);

impl Faults {
    /// No fault.
    pub const NONE: Faults = Faults(0);
    /// A sensor value was NaN or infinite: the step was refused.
    pub const INPUT_NON_FINITE: Faults = Faults(1 << 0);
    /// A sensor value was outside its plausibility limit: the step was refused.
    pub const INPUT_OUT_OF_RANGE: Faults = Faults(1 << 1);
    /// Time did not advance: the step was refused.
    pub const TIME_NOT_MONOTONIC: Faults = Faults(1 << 2);
    /// The model could not be evaluated (an arm at or near a singularity): the step was
    /// refused.
    pub const MODEL_SINGULAR: Faults = Faults(1 << 3);
    /// A tracking error reached the funnel edge: the transformation was clamped.
    pub const FUNNEL_EDGE: Faults = Faults(1 << 4);
    /// The initial error was outside the funnel at enable: `mu0` was widened.
    pub const FUNNEL_WIDENED: Faults = Faults(1 << 5);
    /// The torque distribution was singular: the step was refused.
    pub const DISTRIBUTION_SINGULAR: Faults = Faults(1 << 6);
    /// The computed torques were not finite: the step was refused.
    pub const OUTPUT_NON_FINITE: Faults = Faults(1 << 7);
    /// Safe mode was entered (commanded, or after `fault_limit` refused steps in a row).
    pub const SAFE_MODE: Faults = Faults(1 << 8);
    /// No valid sensor frame within the watchdog time (set by the node around the
    /// controller).
    pub const WATCHDOG: Faults = Faults(1 << 9);
    /// Pressing mode: the estimated jack cannot give the planned force before its bottom;
    /// the reference stops short of the bottom (not refusing).
    pub const FORCE_UNREACHABLE: Faults = Faults(1 << 10);
    /// Time advanced by more than `input_limits.time_jump` control periods since the last
    /// accepted step while the motors were driven: the step was refused (the reference is
    /// never evaluated at a time that jumped).
    pub const TIME_JUMP: Faults = Faults(1 << 11);
    /// An actuator did not follow its command (saturation the controller was not told of):
    /// the acceleration residual exceeded its bound; the start is shaped again from where
    /// the robot is, slower (not refusing).
    pub const ACTUATOR_MISMATCH: Faults = Faults(1 << 12);
    /// The start was refused: the momentum to absorb exceeds the wheel's capacity, or the
    /// transition the torque limits allow does not end before stage 3 (motors stay off).
    pub const START_REFUSED: Faults = Faults(1 << 13);
    /// The interval since the last taken step was not one control period within
    /// `input_limits.period_tolerance`: a missed cycle, or a frame early. The step is taken
    /// with the true interval (capped at `input_limits.time_jump` periods) for the
    /// discrete states (not refusing; docs/CONTROLLER.md "Time").
    pub const OFF_PERIOD: Faults = Faults(1 << 14);
    /// Number of defined flags.
    pub const COUNT: usize = 15;
    /// Flags that refuse the step (safe output instead of a control output).
    pub const REFUSING: Faults = Faults(
        Self::INPUT_NON_FINITE.0
            | Self::INPUT_OUT_OF_RANGE.0
            | Self::TIME_NOT_MONOTONIC.0
            | Self::TIME_JUMP.0
            | Self::MODEL_SINGULAR.0
            | Self::DISTRIBUTION_SINGULAR.0
            | Self::OUTPUT_NON_FINITE.0,
    );

    /// Whether any flag of `other` is set.
    pub const fn contains(self, other: Faults) -> bool {
        self.0 & other.0 != 0
    }
    /// Whether no flag is set.
    pub const fn is_empty(self) -> bool {
        self.0 == 0
    }
}

impl core::ops::BitOr for Faults {
    type Output = Faults;
    fn bitor(self, rhs: Faults) -> Faults {
        Faults(self.0 | rhs.0)
    }
}
impl core::ops::BitOrAssign for Faults {
    fn bitor_assign(&mut self, rhs: Faults) {
        self.0 |= rhs.0;
    }
}

/// How many steps raised each flag (index = bit number), saturating.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct FaultCounters(pub [u32; Faults::COUNT]);

impl FaultCounters {
    /// Counts every flag set in `f`.
    pub fn record(&mut self, f: Faults) {
        // Adds the bit itself (0 or 1): no branch per counter.
        for (bit, n) in self.0.iter_mut().enumerate() {
            *n = n.saturating_add((f.0 >> bit) & 1);
        }
    }
    /// The count of one flag.
    pub fn get(&self, f: Faults) -> u32 {
        self.0
            .iter()
            .enumerate()
            .filter(|(bit, _)| f.0 & (1 << bit) != 0)
            .fold(0u32, |acc, (_, n)| acc.saturating_add(*n))
    }
}

#[cfg(feature = "defmt")]
impl defmt::Format for Faults {
    fn format(&self, f: defmt::Formatter) {
        defmt::write!(f, "Faults({=u32:#x})", self.0)
    }
}
#[cfg(feature = "defmt")]
impl defmt::Format for FaultCounters {
    fn format(&self, f: defmt::Formatter) {
        defmt::write!(f, "FaultCounters({=[?]})", &self.0[..])
    }
}
