//! Figure 7: the navigation's estimate against the truth (docs/CONTROLLER.md,
//! "Navigation"), drawn when the flight sensor suite flies.

use super::*;

/// Whether the run carries the navigation's telemetry (the flight sensor suite flew).
pub(super) fn flown(rows: &[TraceRow]) -> bool {
    rows.iter().any(|r| r.nav.is_some())
}

/// (a) carrier attitude error `th0^ - th0` with the filter's 3-sigma, (b) each joint's
/// angle error `th_i^ - th_i`, (c) the plug's position error in the estimated task vector
/// (`X^ - X`, mm), (d) the gyro bias, estimated and true. Microradians for angles.
pub(super) fn fig7(area: &Area, runs: &Runs) -> Result<(), PlotError> {
    let x = (0.0, runs.t_end);
    let cells = grid(area, &[1, 1], 2);
    let urad = 1e6;
    let mut attitude = Panel::new(
        "(a) carrier attitude error th0^ - th0, ±3σ (dashed)",
        "error (µrad)",
        x,
    )
    .scale(Scale::Clipped);
    let mut joints =
        Panel::new("(b) joint angle errors th_i^ - th_i", "error (µrad)", x).scale(Scale::Clipped);
    let mut plug = Panel::new(
        "(c) plug position error in the estimated X (carrier frame)",
        "error (mm)",
        x,
    )
    .scale(Scale::Clipped);
    let mut bias = Panel::new(
        "(d) gyro bias: estimated, true (dashed)",
        "bias (µrad/s)",
        x,
    );
    for (role, run) in runs.each() {
        let rows = run.rows;
        let nav = |f: fn(&TraceRow, &sim_core::trace::NavRow) -> f64| {
            column(rows, move |r| r.nav.as_ref().map_or(f64::NAN, |n| f(r, n)))
        };
        attitude = attitude.line(Line::run(
            role,
            format!("error {}", run.label),
            nav(|r, n| (n.estimate.attitude[0] - r.q[2]) * 1e6),
        ));
        for sign in [1.0, -1.0] {
            let band = if sign > 0.0 {
                nav(|_, n| 3.0 * n.estimate.attitude_std[0] * 1e6)
            } else {
                nav(|_, n| -3.0 * n.estimate.attitude_std[0] * 1e6)
            };
            let label = if sign > 0.0 { "3σ" } else { "-3σ" };
            attitude = attitude.line(Line::new(
                format!("{label} {}", run.label),
                REFERENCE,
                Dash::Dashed,
                band,
            ));
        }
        for j in 0..6 {
            // Left arm solid, right arm dashed (the secondary run's colours tell it apart).
            let dash = if j < 3 { role.dash() } else { Dash::Dashed };
            joints = joints.line(Line::new(
                format!("θ{} {}", j + 1, run.label),
                role.joint_color(j),
                dash,
                column(rows, move |r| {
                    r.nav
                        .as_ref()
                        .map_or(f64::NAN, |n| (n.estimate.joints[j] - r.q[3 + j]) * urad)
                }),
            ));
        }
        for (k, name) in [(1usize, "x"), (2, "y")] {
            plug = plug.line(Line::new(
                format!("{name} {}", run.label),
                role.joint_color(k - 1),
                role.dash(),
                column(rows, move |r| {
                    r.nav.as_ref().map_or(f64::NAN, |n| (n.x[k] - r.x[k]) * 1e3)
                }),
            ));
        }
        bias = bias
            .line(Line::run(
                role,
                format!("estimated {}", run.label),
                nav(|_, n| n.estimate.gyro_bias * 1e6),
            ))
            .line(Line::new(
                format!("true {}", run.label),
                REFERENCE,
                Dash::Dashed,
                nav(|_, n| n.gyro_bias * 1e6),
            ));
    }
    draw_panel(&cells[0][0], &attitude)?;
    draw_panel(&cells[0][1], &joints)?;
    draw_panel(&cells[1][0], &plug)?;
    draw_panel(&cells[1][1], &bias)
}
