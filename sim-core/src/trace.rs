//! `trace.csv`: one row per control step, SI units and radians.

use std::io::Write;

mod float;

use crate::endpoint::Reply;
use crate::plant::{Contact, Plant};
use controller::model::grasp::GraspLoads;

/// The grasp's loads not known (a row made without the plant's evaluation).
pub fn unknown_grasp() -> GraspLoads<f64> {
    let n = [f64::NAN; 3];
    GraspLoads {
        left: n,
        right: n,
        net: n,
        internal: n,
    }
}

/// The required columns, in order (issue: exact header names); more follow.
pub const REQUIRED_COLUMNS: [&str; 90] = [
    "t",
    "x0",
    "y0",
    "th0",
    "th1",
    "th2",
    "th3",
    "th4",
    "th5",
    "th6",
    "dx0",
    "dy0",
    "dth0",
    "dth1",
    "dth2",
    "dth3",
    "dth4",
    "dth5",
    "dth6",
    "xt",
    "yt",
    "tht",
    "X1",
    "X2",
    "X3",
    "X4",
    "Xd1",
    "Xd2",
    "Xd3",
    "Xd4",
    "Xc1",
    "Xc2",
    "Xc3",
    "Xc4",
    "mu",
    "Fe",
    "Fd",
    "tau0",
    "tau1",
    "tau2",
    "tau3",
    "tau4",
    "tau5",
    "tau6",
    "stage",
    "faults",
    // Extra columns.
    "e1",
    "e2",
    "e3",
    "e4",
    "S1",
    "S2",
    "S3",
    "S4",
    "w_norm",
    "funnel_margin",
    "saturation",
    "mode",
    "enabled",
    // The contact: true plant, sensor, and the controller's estimate (docs/CONTROLLER.md).
    "depth",
    "depth_rate",
    "F_jack",
    "F_bottom",
    "F_friction",
    "Fe_meas",
    "Fd_plan",
    "est_depth",
    "Ke_hat",
    "Be_hat",
    "bias_hat",
    "Ke_std",
    "Be_std",
    "KeBe_cov",
    "Ke_plan",
    "F_target",
    "est_flags",
    "Xd3_ctrl",
    "Fd_ctrl",
    // The grasp's loads (docs/MODEL.md "Grasp loads"): each gripper's wrench on the target
    // (world frame), their net wrench about its centre, the internal load (target frame).
    "grip_L_fx",
    "grip_L_fy",
    "grip_L_m",
    "grip_R_fx",
    "grip_R_fy",
    "grip_R_m",
    "net_fx",
    "net_fy",
    "net_m",
    "int_axial",
    "int_shear",
    "int_twist",
];

/// The navigation's columns, appended after [`REQUIRED_COLUMNS`] when the flight sensor
/// suite flies (`flight.enabled`); the full-state path writes none of them. Estimates
/// (`nav_*`) beside the truth they estimate (`true_*`; the other truths are the columns
/// above: `th0`, `dth0`, `th1..th6`, `dth1..dth6`, `X1..X4`).
pub const NAV_COLUMNS: [&str; 44] = [
    "nav_th0",
    "nav_dth0",
    "nav_gyro_bias",
    "true_gyro_bias",
    "nav_th0_std",
    "nav_bias_std",
    "nav_th1",
    "nav_th2",
    "nav_th3",
    "nav_th4",
    "nav_th5",
    "nav_th6",
    "nav_dth1",
    "nav_dth2",
    "nav_dth3",
    "nav_dth4",
    "nav_dth5",
    "nav_dth6",
    "nav_joint_std",
    "nav_joint_rate_std",
    "nav_dx0",
    "nav_dy0",
    "true_dx0_zm",
    "true_dy0_zm",
    "nav_off1",
    "nav_off2",
    "nav_off3",
    "nav_off4",
    "nav_off5",
    "nav_off6",
    "true_off1",
    "true_off2",
    "true_off3",
    "true_off4",
    "true_off5",
    "true_off6",
    "nav_off_std_max",
    "nav_X1",
    "nav_X2",
    "nav_X3",
    "nav_X4",
    "nav_flags",
    "nav_refused_star",
    "nav_refused_other",
];

/// The navigation in one step: its telemetry and the truths it is compared with.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct NavRow {
    /// The navigation's telemetry.
    pub estimate: controller::NavTelemetry<f64>,
    /// The controller's task vector (from the estimate).
    pub x: [f64; 4],
    /// The gyro's true bias (rad/s).
    pub gyro_bias: f64,
    /// The encoders' true offsets (rad).
    pub offsets: [f64; 6],
    /// The system's centre-of-mass velocity (m/s).
    pub cm_velocity: [f64; 2],
}

/// One step of the closed loop.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TraceRow {
    /// Time since capture (s).
    pub t: f64,
    /// True `q`.
    pub q: [f64; 9],
    /// True `q'`.
    pub qd: [f64; 9],
    /// True target pose.
    pub qt: [f64; 3],
    /// True task vector `X` (from the true state).
    pub x: [f64; 4],
    /// Planned `Xd`.
    pub xd: [f64; 4],
    /// Compliant reference `Xc`.
    pub xc: [f64; 4],
    /// Controller's tracking error `e = X - Xc` (from its measurements).
    pub e: [f64; 4],
    /// Sliding surface.
    pub s: [f64; 4],
    /// `mu(t)`.
    pub mu: f64,
    /// True contact force (N).
    pub fe: f64,
    /// Desired force (N).
    pub fd: f64,
    /// Torques applied over the following step.
    pub tau: [f64; 7],
    /// Stage (1-3).
    pub stage: u8,
    /// Fault flags of the step.
    pub faults: u32,
    /// `|W|`.
    pub w_norm: f64,
    /// Funnel margin.
    pub funnel_margin: f64,
    /// Saturation factor.
    pub saturation: f64,
    /// Mode (0 standby, 1 active, 2 safe).
    pub mode: u8,
    /// The contact.
    pub contact: ContactRow,
    /// The grasp's loads at this state under the torques acting from it (NaN: unknown).
    pub grasp: GraspLoads<f64>,
    /// What the plant's actuators clipped over the step (not a trace column): bit `i`
    /// actuator `i`, bit 7 the wheel's momentum (`world::actuators::WHEEL_FULL`).
    pub clipped: u8,
    /// The navigation (flight sensor suite only).
    pub nav: Option<NavRow>,
}

/// The contact in one step: what the plant did, what the sensor read, what the controller
/// estimated and asked for.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ContactRow {
    /// True penetration past the mouth (m).
    pub depth: f64,
    /// True penetration rate (m/s).
    pub rate: f64,
    /// The true force by part (N).
    pub parts: crate::plant::JackForce,
    /// The force sensor's reading (N).
    pub fe_meas: f64,
    /// The nominal plan's force (the host's `mission::reference`; in pressing, the ramp).
    pub fd_plan: f64,
    /// The controller's estimator and re-planning (NaN when the link does not carry them).
    pub est: controller::ContactTelemetry<f64>,
    /// The controller's `Xd3` and `Fd` (telemetry).
    pub ctrl: [f64; 2],
}

impl Default for ContactRow {
    fn default() -> Self {
        Self {
            depth: 0.0,
            rate: 0.0,
            parts: crate::plant::JackForce::default(),
            fe_meas: 0.0,
            fd_plan: 0.0,
            est: controller::ContactTelemetry::unknown(),
            ctrl: [f64::NAN; 2],
        }
    }
}

impl TraceRow {
    /// Assembles a row from the plant and the controller's output.
    pub fn new(
        t: f64,
        plant: &Plant,
        x: [f64; 4],
        contact: &Contact,
        fe_meas: f64,
        reply: &Reply,
    ) -> Self {
        let (out, tel) = (&reply.output, &reply.telemetry);
        let fe = contact.force;
        Self {
            t,
            q: plant.q().into(),
            qd: plant.qd().into(),
            qt: plant.qt().into(),
            x,
            xd: tel.x_plan,
            xc: tel.xc,
            e: tel.e,
            s: tel.s,
            mu: tel.mu,
            fe,
            fd: tel.fd,
            tau: out.torques,
            stage: out.status.stage as u8,
            faults: out.status.faults.0,
            w_norm: tel.w_norm,
            funnel_margin: out.status.funnel_margin,
            saturation: out.status.saturation,
            mode: out.status.mode as u8,
            contact: ContactRow {
                depth: contact.depth,
                rate: contact.rate,
                parts: contact.parts,
                fe_meas,
                fd_plan: tel.fd,
                est: tel.contact,
                ctrl: [tel.x_plan[2], tel.fd],
            },
            grasp: unknown_grasp(),
            clipped: 0,
            nav: None,
        }
    }

    /// Whether the controller was driving the motors.
    pub fn enabled(&self) -> bool {
        self.mode == 1
    }

    /// Appends the row's fields, in [`REQUIRED_COLUMNS`] order, to `line`.
    fn write(&self, line: &mut Line) {
        line.float(self.t);
        self.q
            .iter()
            .chain(&self.qd)
            .chain(&self.qt)
            .chain(&self.x)
            .chain(&self.xd)
            .chain(&self.xc)
            .for_each(|x| line.float(*x));
        line.float(self.mu);
        line.float(self.fe);
        line.float(self.fd);
        self.tau.iter().for_each(|x| line.float(*x));
        line.int(self.stage.into());
        line.int(self.faults.into());
        self.e.iter().chain(&self.s).for_each(|x| line.float(*x));
        line.float(self.w_norm);
        line.float(self.funnel_margin);
        line.float(self.saturation);
        line.int(self.mode.into());
        line.int(self.enabled().into());
        let c = &self.contact;
        let e = &c.est;
        for x in [
            c.depth,
            c.rate,
            c.parts.jack,
            c.parts.bottom,
            c.parts.friction,
            c.fe_meas,
            c.fd_plan,
            e.depth,
            e.theta[0],
            e.theta[1],
            e.bias,
            e.std[0],
            e.std[1],
            e.std[2],
            e.plan_stiffness,
            e.force_target,
        ] {
            line.float(x);
        }
        line.int(e.flags.into());
        line.float(c.ctrl[0]);
        line.float(c.ctrl[1]);
        let g = &self.grasp;
        g.left
            .iter()
            .chain(&g.right)
            .chain(&g.net)
            .chain(&g.internal)
            .for_each(|x| line.float(*x));
        if let Some(n) = &self.nav {
            let e = &n.estimate;
            let zm = [self.qd[0] - n.cm_velocity[0], self.qd[1] - n.cm_velocity[1]];
            let off_std = e.offset_std.iter().fold(0.0f64, |m, v| m.max(*v));
            [e.attitude[0], e.attitude[1], e.gyro_bias, n.gyro_bias]
                .iter()
                .chain(&e.attitude_std)
                .chain(&e.joints)
                .chain(&e.joint_rates)
                .chain(&e.joint_std)
                .chain(&e.velocity)
                .chain(&zm)
                .chain(&e.offsets)
                .chain(&n.offsets)
                .chain(&[off_std])
                .chain(&n.x)
                .for_each(|x| line.float(*x));
            line.int(e.flags.0.into());
            line.int(e.refused[0].into());
            line.int((e.refused[1] + e.refused[2] + e.refused[3]).into());
        }
    }
}

/// One line of `trace.csv` being written: fields separated by `,` (numbers only, so
/// nothing is quoted).
struct Line {
    bytes: Vec<u8>,
    digits: ryu::Buffer,
}

impl Line {
    fn separate(&mut self) {
        if !self.bytes.is_empty() {
            self.bytes.push(b',');
        }
    }
    /// A float as `format!("{x}")` writes it (shortest round-trip: lossless).
    fn float(&mut self, x: f64) {
        self.separate();
        float::push(&mut self.bytes, x, &mut self.digits);
    }
    fn int(&mut self, x: u64) {
        self.separate();
        // Writing into a `Vec` cannot fail.
        let _ = write!(self.bytes, "{x}");
    }
}

/// `trace.csv` written as the run goes, row by row (floats in shortest round-trip form,
/// as `format!("{x}")` writes them: lossless, and two identical runs give byte-identical
/// files).
#[derive(Debug)]
pub struct TraceWriter<W: Write> {
    out: W,
    line: Line,
}

impl std::fmt::Debug for Line {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Line")
            .field("len", &self.bytes.len())
            .finish()
    }
}

impl<W: Write> TraceWriter<W> {
    /// Writes the header (the full-state path's columns).
    pub fn new(out: W) -> std::io::Result<Self> {
        Self::with_columns(out, false)
    }

    /// Writes the header, with the navigation's columns when `navigation` (rows must
    /// then carry [`TraceRow::nav`]).
    pub fn with_columns(mut out: W, navigation: bool) -> std::io::Result<Self> {
        out.write_all(REQUIRED_COLUMNS.join(",").as_bytes())?;
        if navigation {
            out.write_all(b",")?;
            out.write_all(NAV_COLUMNS.join(",").as_bytes())?;
        }
        out.write_all(b"\n")?;
        Ok(Self {
            out,
            line: Line {
                bytes: Vec::with_capacity(2048),
                digits: ryu::Buffer::new(),
            },
        })
    }
    /// Appends one row.
    pub fn row(&mut self, r: &TraceRow) -> std::io::Result<()> {
        self.line.bytes.clear();
        r.write(&mut self.line);
        self.line.bytes.push(b'\n');
        self.out.write_all(&self.line.bytes)
    }
    /// Flushes everything written to the underlying writer and returns it.
    pub fn finish(mut self) -> std::io::Result<W> {
        self.out.flush()?;
        Ok(self.out)
    }
}

/// Writes the rows as CSV (see [`TraceWriter`]).
pub fn write_csv<W: Write>(rows: &[TraceRow], out: W) -> std::io::Result<()> {
    let navigation = rows.first().is_some_and(|r| r.nav.is_some());
    let mut w = TraceWriter::with_columns(out, navigation)?;
    for r in rows {
        w.row(r)?;
    }
    w.finish()?;
    Ok(())
}
