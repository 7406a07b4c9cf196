//! Figure 6: the grasp's loads (docs/MODEL.md "Grasp loads").

use super::*;

/// (a) the internal force, axial (squeeze) and shear, (b) the internal twist, both fitted
/// to the flight after the start transient; (c) each gripper's force `|F_i|` and (d) moment
/// `|M_i|` against the rating (dashed black).
pub(super) fn fig6(area: &Area, runs: &Runs, rating: (f64, f64)) -> Result<(), PlotError> {
    let x = (0.0, runs.t_end);
    let settled = enable_time(runs.primary.rows).map_or(0.0, |t| t + SETTLE);
    let cells = grid(area, &[1, 1], 2);
    let mut force = Panel::new(
        "(a) internal force: axial (squeeze +) and shear, target frame",
        "f_int (N)",
        x,
    )
    .fit_from(settled);
    let mut twist = Panel::new("(b) internal moment (twist)", "m_int (N m)", x).fit_from(settled);
    let mut grip_f = Panel::new("(c) gripper force |F| (rating dashed)", "|F| (N)", x);
    let mut grip_m = Panel::new("(d) gripper moment |M| (rating dashed)", "|M| (N m)", x);
    for (role, run) in runs.each() {
        let rows = run.rows;
        for (j, (name, i)) in [("axial", 0), ("shear", 1)].into_iter().enumerate() {
            force = force.line(Line::new(
                format!("{name} {}", run.label),
                role.joint_color(j),
                role.dash(),
                column(rows, |r| r.grasp.internal[i]),
            ));
        }
        twist = twist.line(Line::run(
            role,
            format!("twist {}", run.label),
            column(rows, |r| r.grasp.internal[2]),
        ));
        for (j, (side, w)) in [("left", 0), ("right", 1)].into_iter().enumerate() {
            let wrench = move |r: &TraceRow| if w == 0 { r.grasp.left } else { r.grasp.right };
            grip_f = grip_f.line(Line::new(
                format!("{side} {}", run.label),
                role.joint_color(j),
                role.dash(),
                column(rows, |r| wrench(r)[0].hypot(wrench(r)[1])),
            ));
            grip_m = grip_m.line(Line::new(
                format!("{side} {}", run.label),
                role.joint_color(j),
                role.dash(),
                column(rows, |r| wrench(r)[2].abs()),
            ));
        }
    }
    let limit = |v: f64| vec![(x.0, v), (x.1, v)];
    if rating.0.is_finite() {
        grip_f = grip_f.line(Line::new(
            "rating",
            REFERENCE,
            Dash::Dashed,
            limit(rating.0),
        ));
    }
    if rating.1.is_finite() {
        grip_m = grip_m.line(Line::new(
            "rating",
            REFERENCE,
            Dash::Dashed,
            limit(rating.1),
        ));
    }
    draw_panel(&cells[0][0], &force)?;
    draw_panel(&cells[0][1], &twist)?;
    draw_panel(&cells[1][0], &grip_f)?;
    draw_panel(&cells[1][1], &grip_m)
}
