//! `sim-host model`: the controller's model at one configuration, for checking against CAD
//! or another multibody tool.

use controller::model::closure::{lock_residual, target_from_left};
use controller::model::{free_floating, reduced_model, task_vector, Params, RobotVector};
use serde::Serialize;

/// The model's quantities at one configuration (SI units, radians).
#[derive(Debug, Serialize)]
pub struct ModelReport {
    /// `q` as given.
    pub q: [f64; 9],
    /// `q'` as given, if any.
    pub qd: Option<[f64; 9]>,
    /// `M(q)` (9x9, rows).
    pub mass_matrix: Vec<[f64; 9]>,
    /// `C(q, q') q'` (9), when `q'` is given.
    pub bias: Option<[f64; 9]>,
    /// Task vector `X = [th0, xBt, yBt, thBt]`.
    #[serde(rename = "X")]
    pub x: [f64; 4],
    /// Target pose `[xt, yt, tht]` implied by the left chain.
    pub target: [f64; 3],
    /// Lock errors `[left x, left y, left angle, right x, right y, right angle]` of `q`
    /// against that target (the left ones are zero by construction).
    pub closure_residual: [f64; 6],
    /// `Mc` (4x4) of the closed chain, or `null` where the chain is singular.
    #[serde(rename = "Mc")]
    pub mc: Option<Vec<[f64; 4]>>,
    /// Why `Mc` is missing, if it is.
    pub mc_error: Option<String>,
}

/// Evaluates the model with the paper's parameters.
pub fn evaluate(q: [f64; 9], qd: Option<[f64; 9]>) -> ModelReport {
    let p = Params::<f64>::paper();
    let qv = RobotVector::from(q);
    let qdv = RobotVector::from(qd.unwrap_or([0.0; 9]));
    let ff = free_floating(&p, &qv, &qdv);
    let qt = target_from_left(&p, &qv);
    let reduced = reduced_model(&p, &qv, &qdv);
    let rows9 = |m: &nalgebra::SMatrix<f64, 9, 9>| {
        (0..9).map(|i| std::array::from_fn(|j| m[(i, j)])).collect()
    };
    ModelReport {
        q,
        qd,
        mass_matrix: rows9(&ff.mass),
        bias: qd.map(|_| ff.bias.into()),
        x: task_vector(&p, &qv).into(),
        target: qt.into(),
        closure_residual: lock_residual(&p, &qv, &qt).into(),
        mc: reduced.as_ref().ok().map(|r| {
            (0..4)
                .map(|i| std::array::from_fn(|j| r.mc[(i, j)]))
                .collect()
        }),
        mc_error: reduced.err().map(|e| format!("{e:?}")),
    }
}

/// Human-readable rendering.
pub fn render_text(r: &ModelReport) -> String {
    let mut s = String::new();
    let row = |v: &[f64]| {
        v.iter()
            .map(|x| format!("{x:>11.5}"))
            .collect::<Vec<_>>()
            .join(" ")
    };
    s += "M(q):\n";
    for r in &r.mass_matrix {
        s += &format!("  {}\n", row(r));
    }
    if let Some(b) = &r.bias {
        s += &format!("C(q,q')q': {}\n", row(b));
    }
    s += &format!("X = [th0, xBt, yBt, thBt]: {}\n", row(&r.x));
    s += &format!("target [xt, yt, tht]: {}\n", row(&r.target));
    s += &format!("closure residual: {}\n", row(&r.closure_residual));
    match (&r.mc, &r.mc_error) {
        (Some(mc), _) => {
            s += "Mc:\n";
            for r in mc {
                s += &format!("  {}\n", row(r));
            }
        }
        (None, Some(e)) => s += &format!("Mc: unavailable ({e})\n"),
        _ => {}
    }
    s
}
