//! One module per `sim-host` subcommand.
pub mod drift;
pub mod model;
pub mod run;
pub mod trace_thread;

/// Parses a comma-separated list of exactly `N` finite numbers.
pub fn parse_vector<const N: usize>(
    name: &str,
    text: &str,
) -> Result<[f64; N], crate::error::FlagError> {
    use crate::error::FlagError;
    let parts: Vec<&str> = text
        .split(',')
        .map(str::trim)
        .filter(|s| !s.is_empty())
        .collect();
    if parts.len() != N {
        return Err(FlagError::Count {
            flag: name.to_owned(),
            expected: N,
            got: parts.len(),
        });
    }
    let mut out = [0.0; N];
    for (i, (slot, part)) in out.iter_mut().zip(&parts).enumerate() {
        let v: f64 = part
            .parse()
            .ok()
            .filter(|v: &f64| v.is_finite())
            .ok_or_else(|| FlagError::Entry {
                flag: name.to_owned(),
                index: i + 1,
                text: (*part).to_owned(),
            })?;
        *slot = v;
    }
    Ok(out)
}
