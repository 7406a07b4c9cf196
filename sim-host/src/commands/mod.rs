//! One module per `sim-host` subcommand.
pub mod drift;
pub mod model;
pub mod run;

/// Parses a comma-separated list of exactly `N` finite numbers.
pub fn parse_vector<const N: usize>(name: &str, text: &str) -> Result<[f64; N], String> {
    let parts: Vec<&str> = text
        .split(',')
        .map(str::trim)
        .filter(|s| !s.is_empty())
        .collect();
    if parts.len() != N {
        return Err(format!(
            "--{name}: expected {N} comma-separated numbers, got {}",
            parts.len()
        ));
    }
    let mut out = [0.0; N];
    for (i, (slot, part)) in out.iter_mut().zip(&parts).enumerate() {
        let v: f64 = part
            .parse()
            .map_err(|_| format!("--{name}: entry {} (`{part}`) is not a number", i + 1))?;
        if !v.is_finite() {
            return Err(format!("--{name}: entry {} is not finite", i + 1));
        }
        *slot = v;
    }
    Ok(out)
}
