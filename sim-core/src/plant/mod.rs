//! The true plant: robot (9 coordinates) and target (3) as separate bodies, held together
//! by the six lock constraints through Lagrange multipliers.
//!
//! `Mz z'' + hz = Q + A^T lambda`, `A z'' = -A' z'`, solved as one KKT system every
//! evaluation (range-space method over the system's block structure, [`metric`]), so the
//! gripper loads `lambda` come out as numbers. Integration is RK4 with
//! the torques held over the control step, followed by a mass-weighted projection of
//! positions and velocities back onto the lock manifold (which leaves momentum untouched).
//! This formulation shares no code with the controller's reduced model (velocity map,
//! Schur complement, task space): the tests compare the two.

use controller::model::closure::{
    close_from_left, lock_jacobian, lock_jacobian_of, lock_residual, lock_residual_of, ChainVector,
    Elbow, LockVector, ModelError,
};
use controller::model::dynamics::{bias_of, mass_matrix_of, robot_bodies};
use controller::model::grasp::decompose;
pub use controller::model::grasp::GraspLoads;
use controller::model::kinematics::{cross, perp, rotate_by, unrotate_by, Kinematics, TargetFrame};
use controller::model::{Params, RobotVector, TargetVector};
use nalgebra::{SMatrix, Vector2, Vector3};
use serde::Serialize;
use std::ops::SubAssign;

use crate::world::actuators::JointFriction;
use metric::LockMetric;

mod metric;

pub use crate::world::contact::{Environment, JackForce};

/// Plant configuration: the true parameters (not the controller's nominal ones).
#[derive(Clone, Copy, Debug)]
pub struct PlantConfig {
    /// True physical parameters.
    pub params: Params<f64>,
    /// Jack contact model.
    pub environment: Environment,
    /// Control step (s): torques are held over it.
    pub dt: f64,
    /// RK4 substeps per control step.
    pub substeps: u32,
    /// Joint friction (`crate::world::actuators`).
    pub friction: JointFriction,
}

impl Default for PlantConfig {
    fn default() -> Self {
        Self {
            params: Params::paper(),
            environment: Environment::default(),
            dt: 1e-3,
            substeps: 1,
            friction: JointFriction::default(),
        }
    }
}

/// Why the plant could not advance.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum PlantError {
    /// The lock constraints are singular (an arm at its elbow singularity) or the chain
    /// cannot be closed.
    Closure(ModelError),
    /// The KKT system is singular.
    Singular,
    /// A torque or the state is not finite.
    NonFinite,
}

impl std::fmt::Display for PlantError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            PlantError::Closure(e) => write!(f, "closed chain cannot be formed: {e:?}"),
            PlantError::Singular => write!(f, "constrained dynamics singular"),
            PlantError::NonFinite => write!(f, "non-finite torque or state"),
        }
    }
}
impl std::error::Error for PlantError {}

/// Contact of the plug tip with the jack at one state.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Contact {
    /// Plug tip in the carrier frame (m).
    pub tip: Vector2<f64>,
    /// Insertion depth past the mouth (m, > 0 in contact).
    pub depth: f64,
    /// Penetration rate `d'` (m/s).
    pub rate: f64,
    /// Total force of the jack on the plug along carrier +y (N).
    pub force: f64,
    /// The force by part (jack, bottom, friction).
    pub parts: JackForce,
}

/// Result of one evaluation of the constrained dynamics.
#[derive(Clone, Copy, Debug)]
pub struct Acceleration {
    /// `z''`.
    pub zdd: ChainVector<f64>,
    /// Lock loads: force (world frame, N) and torque (N m) of the target on the left
    /// gripper, then on the right gripper.
    pub lambda: LockVector<f64>,
    /// Contact at this state.
    pub contact: Contact,
}

/// Linear and angular momentum and kinetic energy of robot + target.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct Invariants {
    /// Linear momentum (kg m/s).
    pub linear: [f64; 2],
    /// Angular momentum about the inertial origin (kg m^2/s).
    pub angular: f64,
    /// Kinetic energy (J).
    pub kinetic: f64,
    /// Elastic energy stored in the contact (J).
    pub potential: f64,
}

/// What the capture impact did.
#[derive(Clone, Copy, Debug, Serialize)]
pub struct CaptureReport {
    /// Change of `[th4, th5, th6]` made to close the chain exactly (rad).
    pub right_arm_correction: [f64; 3],
    /// Lock residual of the configuration as given, before the correction.
    pub residual_before: [f64; 6],
    /// Invariants just before the impact.
    pub before: Invariants,
    /// Invariants just after.
    pub after: Invariants,
    /// The lock impulse (N s, N m s).
    pub impulse: [f64; 6],
}

/// The closed-chain plant.
#[derive(Clone, Debug)]
pub struct Plant {
    config: PlantConfig,
    z: ChainVector<f64>,
    zd: ChainVector<f64>,
    t: f64,
    last: Option<Acceleration>,
    /// The frames and the lock metric at `z`, once evaluated (by the projection).
    at_z: Option<AtConfiguration>,
    /// The dynamics at `(z, z')` under these torques, evaluated by [`Plant::grasp_loads`]:
    /// the next step's first evaluation is the same one, and reuses it.
    pending: Option<([f64; 7], Acceleration)>,
}

/// Every body's rotation at one configuration, evaluated once and shared by the mass
/// matrix, the locks and the contact of that evaluation.
#[derive(Clone, Copy, Debug)]
struct Frames {
    robot: Kinematics<f64>,
    target: TargetFrame<f64>,
}

/// What depends on the configuration only, evaluated once at `z` by the projection and
/// reused by the next step's first evaluation there.
#[derive(Clone, Debug)]
struct AtConfiguration {
    frames: Frames,
    /// The lock Jacobian `A`.
    a: SMatrix<f64, 6, 12>,
    metric: LockMetric,
}

impl AtConfiguration {
    fn new(p: &Params<f64>, frames: Frames) -> Result<Self, PlantError> {
        let a = frames.lock_jacobian(p);
        let metric = frames.metric(p, &a)?;
        Ok(Self { frames, a, metric })
    }
}

impl Frames {
    fn new(p: &Params<f64>, z: &ChainVector<f64>) -> Self {
        Self {
            robot: Kinematics::new(p, &z.fixed_rows::<9>(0).into_owned()),
            target: TargetFrame::new(&z.fixed_rows::<3>(9).into_owned()),
        }
    }

    /// The carrier's axis `(cos th0, sin th0)`.
    fn carrier_axis(&self) -> Vector2<f64> {
        self.robot.left.axis[0]
    }

    /// The lock Jacobian `A` here (the velocities do not enter).
    fn lock_jacobian(&self, p: &Params<f64>) -> SMatrix<f64, 6, 12> {
        lock_jacobian_of(p, &self.robot, &self.target, &ChainVector::zeros()).jacobian
    }

    /// The lock metric here, from `A` here.
    fn metric(&self, p: &Params<f64>, a: &SMatrix<f64, 6, 12>) -> Result<LockMetric, PlantError> {
        LockMetric::new(p, &mass_matrix_of(p, &self.robot), a)
    }
}

impl Plant {
    /// Forms the closed chain at capture.
    ///
    /// The right arm is re-solved onto the target the left chain defines (the paper's
    /// rounded mount angles leave ~1.8 mm of mismatch); the capture is a plastic impact:
    /// the lock impulse removes every velocity component that violates the lock, and
    /// generalized momentum is conserved through it.
    pub fn capture(
        config: PlantConfig,
        q: &RobotVector<f64>,
        qd: &RobotVector<f64>,
        target_velocity: &TargetVector<f64>,
    ) -> Result<(Self, CaptureReport), PlantError> {
        let p = &config.params;
        if !(q
            .iter()
            .chain(qd.iter())
            .chain(target_velocity.iter())
            .all(|v| v.is_finite()))
        {
            return Err(PlantError::NonFinite);
        }
        let (closed, qt) = close_from_left(p, q, Elbow::of(q)).map_err(PlantError::Closure)?;
        let residual_before = lock_residual(p, q, &qt);
        let mut z = ChainVector::zeros();
        z.fixed_rows_mut::<9>(0).copy_from(&closed);
        z.fixed_rows_mut::<3>(9).copy_from(&qt);
        let mut zd = ChainVector::zeros();
        zd.fixed_rows_mut::<9>(0).copy_from(qd);
        zd.fixed_rows_mut::<3>(9).copy_from(target_velocity);

        let mut plant = Self::unprojected(config, z, zd);
        let before = plant.invariants();
        let at_z = AtConfiguration::new(p, Frames::new(p, &z))?;
        let (dv, impulse) = at_z.metric.correction(&(at_z.a * zd));
        plant.zd -= dv;
        plant.at_z = Some(at_z);
        let after = plant.invariants();
        let corr = closed.fixed_rows::<3>(6) - q.fixed_rows::<3>(6);
        Ok((
            plant,
            CaptureReport {
                right_arm_correction: [corr[0], corr[1], corr[2]],
                residual_before: residual_before.into(),
                before,
                after,
                // mu removes A z'; the impulse on the chain is -A^T mu.
                impulse: (-impulse).into(),
            },
        ))
    }

    /// Plant at an arbitrary closed state (the state is projected onto the lock manifold).
    pub fn from_state(
        config: PlantConfig,
        z: ChainVector<f64>,
        zd: ChainVector<f64>,
    ) -> Result<Self, PlantError> {
        let mut plant = Self::unprojected(config, z, zd);
        plant.project()?;
        Ok(plant)
    }

    /// The state as given, at `t = 0`, nothing evaluated yet.
    fn unprojected(config: PlantConfig, z: ChainVector<f64>, zd: ChainVector<f64>) -> Self {
        Self {
            config,
            z,
            zd,
            t: 0.0,
            last: None,
            at_z: None,
            pending: None,
        }
    }

    /// Configuration.
    pub fn config(&self) -> &PlantConfig {
        &self.config
    }
    /// Time since capture (s).
    pub fn time(&self) -> f64 {
        self.t
    }
    /// `z = [q, qt]`.
    pub fn z(&self) -> &ChainVector<f64> {
        &self.z
    }
    /// `z'`.
    pub fn zd(&self) -> &ChainVector<f64> {
        &self.zd
    }
    /// Robot coordinates `q` (what the joint encoders and the carrier navigation measure).
    pub fn q(&self) -> RobotVector<f64> {
        self.z.fixed_rows::<9>(0).into_owned()
    }
    /// Robot velocities `q'`.
    pub fn qd(&self) -> RobotVector<f64> {
        self.zd.fixed_rows::<9>(0).into_owned()
    }
    /// Target pose `qt`.
    pub fn qt(&self) -> TargetVector<f64> {
        self.z.fixed_rows::<3>(9).into_owned()
    }
    /// The last evaluated dynamics (lock loads, contact), if any step was taken.
    pub fn last(&self) -> Option<&Acceleration> {
        self.last.as_ref()
    }
    /// Lock residuals at the current state.
    pub fn lock_residual(&self) -> LockVector<f64> {
        lock_residual(&self.config.params, &self.q(), &self.qt())
    }
    /// Lock velocity residuals `A z'`.
    pub fn lock_velocity_residual(&self) -> LockVector<f64> {
        lock_jacobian(&self.config.params, &self.z, &self.zd).jacobian * self.zd
    }

    /// Contact of the plug with the jack at a state.
    pub fn contact(&self, z: &ChainVector<f64>, zd: &ChainVector<f64>) -> Contact {
        self.contact_at(&Frames::new(&self.config.params, z), z, zd)
    }

    /// Contact of the plug with the jack now ([`Plant::contact`] at `(z, z')`, from the
    /// frames the projection evaluated there).
    pub fn contact_now(&self) -> Contact {
        match &self.at_z {
            Some(known) => self.contact_at(&known.frames, &self.z, &self.zd),
            None => self.contact(&self.z, &self.zd),
        }
    }

    fn contact_at(&self, frames: &Frames, z: &ChainVector<f64>, zd: &ChainVector<f64>) -> Contact {
        let p = &self.config.params;
        let env = &self.config.environment;
        let o0 = Vector2::new(z[0], z[1]);
        let u0 = frames.carrier_axis();
        let qtd: TargetVector<f64> = zd.fixed_rows::<3>(9).into_owned();
        let tip_w = frames.target.point(&p.plug_offset());
        let v_tip = frames.target.point_jacobian(&p.plug_offset()) * qtd;
        // Velocity of the carrier's material point under the tip.
        let v_cp = Vector2::new(zd[0], zd[1]) + perp(&(tip_w - o0)) * zd[2];
        let tip = unrotate_by(&u0, &(tip_w - o0));
        let rate = unrotate_by(&u0, &(v_tip - v_cp));
        let depth = env.mouth - tip.y;
        let parts = env.force(depth, -rate.y);
        Contact {
            tip,
            depth,
            rate: -rate.y,
            force: parts.total(),
            parts,
        }
    }

    /// Generalized force of the contact pair: `f` on the plug tip, `-f` on the carrier at
    /// the same point (an internal force: momentum is conserved through contact).
    fn contact_force(
        &self,
        frames: &Frames,
        z: &ChainVector<f64>,
        contact: &Contact,
    ) -> ChainVector<f64> {
        let mut q = ChainVector::zeros();
        if contact.force == 0.0 {
            return q;
        }
        let p = &self.config.params;
        let f = rotate_by(&frames.carrier_axis(), &Vector2::new(0.0, contact.force));
        let tip_w = frames.target.point(&p.plug_offset());
        let on_target = frames.target.point_jacobian(&p.plug_offset()).transpose() * f;
        q.fixed_rows_mut::<3>(9).copy_from(&on_target);
        let lever = tip_w - Vector2::new(z[0], z[1]);
        q[0] = -f.x;
        q[1] = -f.y;
        q[2] = -cross(&lever, &f);
        q
    }

    /// Constrained dynamics at a state under the torques `[tau0, tau1..tau6]`.
    pub fn acceleration(
        &self,
        z: &ChainVector<f64>,
        zd: &ChainVector<f64>,
        tau: &[f64; 7],
    ) -> Result<Acceleration, PlantError> {
        self.evaluate(z, zd, tau, None)
    }

    /// [`Plant::acceleration`], with the frames and the lock metric at `z` if they are
    /// already evaluated.
    fn evaluate(
        &self,
        z: &ChainVector<f64>,
        zd: &ChainVector<f64>,
        tau: &[f64; 7],
        at_z: Option<&AtConfiguration>,
    ) -> Result<Acceleration, PlantError> {
        let p = &self.config.params;
        let fresh_frames;
        let frames = match at_z {
            Some(known) => &known.frames,
            None => {
                fresh_frames = Frames::new(p, z);
                &fresh_frames
            }
        };
        let bias = bias_of(p, &frames.robot, &zd.fixed_rows::<9>(0).into_owned());
        let lock = lock_jacobian_of(p, &frames.robot, &frames.target, zd);
        let factored;
        let metric = match at_z {
            Some(known) => &known.metric,
            None => {
                let mass = mass_matrix_of(p, &frames.robot);
                factored = LockMetric::new(p, &mass, &lock.jacobian)?;
                &factored
            }
        };
        let contact = self.contact_at(frames, z, zd);
        let mut rhs = self.contact_force(frames, z, &contact);
        for (i, t) in tau.iter().enumerate() {
            rhs[2 + i] += t;
        }
        if self.config.friction.any() {
            for j in 0..6 {
                rhs[3 + j] += self.config.friction.torque(j, zd[3 + j]);
            }
        }
        rhs.fixed_rows_mut::<9>(0).sub_assign(&bias);
        let free = metric.mass_solve(&rhs);
        let lambda = -metric.s_solve(&(lock.bias + lock.jacobian * free));
        let zdd = free + metric.minv_at(&lambda);
        if !(zdd.iter().chain(lambda.iter()).all(|v| v.is_finite())) {
            return Err(PlantError::Singular);
        }
        Ok(Acceleration {
            zdd,
            lambda,
            contact,
        })
    }

    /// Projects the state back onto the lock manifold (positions by a few Gauss-Newton
    /// steps, then velocities exactly), mass-weighted.
    fn project(&mut self) -> Result<(), PlantError> {
        self.pending = None;
        let p = self.config.params;
        let mut frames = Frames::new(&p, &self.z);
        for _ in 0..4 {
            let g = lock_residual_of(&p, &frames.robot, &frames.target);
            if g.amax() < 1e-14 {
                break;
            }
            let a = frames.lock_jacobian(&p);
            self.z -= frames.metric(&p, &a)?.correction(&g).0;
            frames = Frames::new(&p, &self.z);
        }
        let at_z = AtConfiguration::new(&p, frames)?;
        self.zd -= at_z.metric.correction(&(at_z.a * self.zd)).0;
        self.at_z = Some(at_z);
        Ok(())
    }

    /// The grippers' loads on the target now, under the torques `tau` that act from now
    /// ([`controller::model::grasp`]): the lock multipliers `lambda` (the target's load on
    /// each gripper) with their sign reversed. The evaluation is kept: the next step's
    /// first stage, at the same state and torques, reuses it.
    pub fn grasp_loads(&mut self, tau: &[f64; 7]) -> Result<GraspLoads<f64>, PlantError> {
        let acc = match self.pending {
            Some((t, acc)) if t == *tau => acc,
            _ => {
                let acc = self.evaluate(&self.z, &self.zd, tau, self.at_z.as_ref())?;
                self.pending = Some((*tau, acc));
                acc
            }
        };
        Ok(loads_of(&self.config.params, self.z[11], &acc.lambda))
    }

    /// Advances one control step with the torques held.
    pub fn step(&mut self, tau: &[f64; 7]) -> Result<(), PlantError> {
        self.advance(tau, self.config.dt)
    }

    /// Advances `duration` (a control step or part of one) with the torques held, in
    /// `substeps` RK4 steps.
    pub fn advance(&mut self, tau: &[f64; 7], duration: f64) -> Result<(), PlantError> {
        if !tau.iter().all(|t| t.is_finite()) {
            return Err(PlantError::NonFinite);
        }
        let n = self.config.substeps.max(1);
        let h = duration / f64::from(n);
        for _ in 0..n {
            let (z0, v0) = (self.z, self.zd);
            // The frames and the metric depend on the configuration only: the
            // projection's serve k1, and k1 itself may already be evaluated (by
            // `grasp_loads`, same state).
            let k1 = match self.pending.take() {
                Some((t, acc)) if t == *tau => acc,
                _ => self.evaluate(&z0, &v0, tau, self.at_z.as_ref())?,
            };
            let (z1, v1) = (z0 + v0 * (h / 2.0), v0 + k1.zdd * (h / 2.0));
            let k2 = self.acceleration(&z1, &v1, tau)?;
            let (z2, v2) = (z0 + v1 * (h / 2.0), v0 + k2.zdd * (h / 2.0));
            let k3 = self.acceleration(&z2, &v2, tau)?;
            let (z3, v3) = (z0 + v2 * h, v0 + k3.zdd * h);
            let k4 = self.acceleration(&z3, &v3, tau)?;
            self.z = z0 + (v0 + (v1 + v2) * 2.0 + v3) * (h / 6.0);
            self.zd = v0 + (k1.zdd + (k2.zdd + k3.zdd) * 2.0 + k4.zdd) * (h / 6.0);
            self.project()?;
            self.t += h;
            self.last = Some(k1);
        }
        if !(self.z.iter().chain(self.zd.iter()).all(|v| v.is_finite())) {
            return Err(PlantError::NonFinite);
        }
        Ok(())
    }

    /// Momentum and energy of robot + target, from the bodies' own velocities.
    pub fn invariants(&self) -> Invariants {
        let p = &self.config.params;
        let mut linear = Vector2::zeros();
        let mut angular = 0.0;
        let mut kinetic = 0.0;
        let mut add = |m: f64, i: f64, r: Vector2<f64>, v: Vector2<f64>, w: f64| {
            linear += v * m;
            angular += m * cross(&r, &v) + i * w;
            kinetic += 0.5 * (m * v.norm_squared() + i * w * w);
        };
        for b in robot_bodies(p, &self.q(), &self.qd()) {
            add(b.mass, b.inertia, b.position, b.velocity, b.rate);
        }
        let qt = self.qt();
        let qtd: Vector3<f64> = self.zd.fixed_rows::<3>(9).into_owned();
        add(
            p.target_mass,
            p.target_inertia,
            Vector2::new(qt.x, qt.y),
            Vector2::new(qtd.x, qtd.y),
            qtd.z,
        );
        let c = self.contact_now();
        let potential = self.config.environment.potential(c.depth);
        Invariants {
            linear: [linear.x, linear.y],
            angular,
            kinetic,
            potential,
        }
    }
}

/// The grasp's loads from the lock multipliers at target angle `tht`: `lambda` is the
/// target's load on each gripper (force, world frame, and moment), so each gripper's load
/// on the target is `-lambda`.
pub fn loads_of(p: &Params<f64>, tht: f64, lambda: &LockVector<f64>) -> GraspLoads<f64> {
    let on_target = |i: usize| [-lambda[i], -lambda[i + 1], -lambda[i + 2]];
    decompose(p, tht, &on_target(0), &on_target(3))
}

pub use controller::mission::paper_capture_configuration;

/// Our choice of pre-capture target velocity `[0.02 m/s, -0.05 m/s, 0.01 rad/s]`.
pub fn default_target_velocity() -> TargetVector<f64> {
    Vector3::new(0.02, -0.05, 0.01)
}
