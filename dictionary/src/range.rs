//! The dictionary's range notation: intervals (`(0, 1]`, `[0, inf)`) and single values,
//! joined by " or " (`0 or [0.001, 10]`).

/// One interval or value.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Interval {
    /// Lower bound.
    pub lo: f64,
    /// Whether `lo` itself is accepted.
    pub lo_closed: bool,
    /// Upper bound.
    pub hi: f64,
    /// Whether `hi` itself is accepted.
    pub hi_closed: bool,
}

/// A union of intervals.
#[derive(Clone, Debug, PartialEq)]
pub struct Range(pub Vec<Interval>);

/// Why a range string could not be read.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct RangeError {
    /// The text.
    pub text: String,
}

impl core::fmt::Display for RangeError {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        write!(f, "not a range: `{}`", self.text)
    }
}

impl std::error::Error for RangeError {}

fn number(s: &str) -> Option<f64> {
    match s.trim() {
        "inf" => Some(f64::INFINITY),
        "-inf" => Some(f64::NEG_INFINITY),
        t => t.parse().ok(),
    }
}

impl Interval {
    /// Whether `x` is inside.
    pub fn contains(&self, x: f64) -> bool {
        let above = if self.lo_closed {
            x >= self.lo
        } else {
            x > self.lo
        };
        let below = if self.hi_closed {
            x <= self.hi
        } else {
            x < self.hi
        };
        above && below
    }

    fn parse(s: &str) -> Option<Self> {
        let s = s.trim();
        let lo_closed = match s.chars().next()? {
            '[' => true,
            '(' => false,
            _ => {
                let v = number(s)?;
                return Some(Self {
                    lo: v,
                    lo_closed: true,
                    hi: v,
                    hi_closed: true,
                });
            }
        };
        let hi_closed = match s.chars().last()? {
            ']' => true,
            ')' => false,
            _ => return None,
        };
        let (lo, hi) = s.get(1..s.len() - 1)?.split_once(',')?;
        let (lo, hi) = (number(lo)?, number(hi)?);
        (lo <= hi).then_some(Self {
            lo,
            lo_closed,
            hi,
            hi_closed,
        })
    }
}

impl Range {
    /// Parses the notation.
    pub fn parse(text: &str) -> Result<Self, RangeError> {
        let err = || RangeError {
            text: text.to_owned(),
        };
        text.split(" or ")
            .map(|p| Interval::parse(p).ok_or_else(err))
            .collect::<Result<Vec<_>, _>>()
            .map(Range)
    }

    /// Whether `x` is accepted.
    pub fn contains(&self, x: f64) -> bool {
        self.0.iter().any(|i| i.contains(x))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn notation() {
        let r = Range::parse("0 or [0.001, 10]").unwrap_or(Range(vec![]));
        assert!(r.contains(0.0) && r.contains(0.001) && r.contains(10.0));
        assert!(!r.contains(0.0005) && !r.contains(10.5) && !r.contains(-1.0));
        let r = Range::parse("(0, inf]").unwrap_or(Range(vec![]));
        assert!(!r.contains(0.0) && r.contains(f64::INFINITY) && r.contains(1e-300));
        assert!(Range::parse("(1, 0)").is_err() && Range::parse("[0, 1").is_err());
    }
}
