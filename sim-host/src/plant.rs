//! The true plant: robot (9 coordinates) and target (3) as separate bodies, held together
//! by the six lock constraints through Lagrange multipliers.
//!
//! `Mz z'' + hz = Q + A^T lambda`, `A z'' = -A' z'`, solved as one KKT system every
//! evaluation, so the gripper loads `lambda` come out as numbers. Integration is RK4 with
//! the torques held over the control step, followed by a mass-weighted projection of
//! positions and velocities back onto the lock manifold (which leaves momentum untouched).
//! This formulation shares no code with the controller's reduced model (velocity map,
//! Schur complement, task space): the tests compare the two.

use controller::model::closure::{
    close_from_left, lock_jacobian, lock_residual, ChainVector, Elbow, LockVector, ModelError,
};
use controller::model::dynamics::{free_floating, robot_bodies};
use controller::model::kinematics::{cross, perp, rotate, target_point, target_point_jacobian};
use controller::model::{Params, RobotVector, TargetVector};
use nalgebra::{SMatrix, SVector, Vector2, Vector3};
use serde::Serialize;

use crate::world::actuators::JointFriction;

/// 12x12 matrix over `z = [q, qt]`.
pub type ChainMatrix = SMatrix<f64, 12, 12>;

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
}

/// Block-diagonal `Mz = diag(M(q), mt, mt, It)` and `hz = [C q', 0]`.
fn chain_mass_and_bias(
    p: &Params<f64>,
    z: &ChainVector<f64>,
    zd: &ChainVector<f64>,
) -> (ChainMatrix, ChainVector<f64>) {
    let q: RobotVector<f64> = z.fixed_rows::<9>(0).into_owned();
    let qd: RobotVector<f64> = zd.fixed_rows::<9>(0).into_owned();
    let ff = free_floating(p, &q, &qd);
    let mut m = ChainMatrix::zeros();
    m.fixed_view_mut::<9, 9>(0, 0).copy_from(&ff.mass);
    m[(9, 9)] = p.target_mass;
    m[(10, 10)] = p.target_mass;
    m[(11, 11)] = p.target_inertia;
    let mut h = ChainVector::zeros();
    h.fixed_rows_mut::<9>(0).copy_from(&ff.bias);
    (m, h)
}

/// `M^-1 A^T (A M^-1 A^T)^-1 r`: the mass-weighted minimal correction that removes the
/// constraint-space quantity `r` (a position residual or a velocity `A z'`).
fn mass_weighted_correction(
    m: &ChainMatrix,
    a: &SMatrix<f64, 6, 12>,
    r: &LockVector<f64>,
) -> Result<(ChainVector<f64>, LockVector<f64>), PlantError> {
    let chol = m.cholesky().ok_or(PlantError::Singular)?;
    let minv_at = chol.solve(&a.transpose());
    let s = a * minv_at;
    let mu = s.cholesky().ok_or(PlantError::Singular)?.solve(r);
    Ok((minv_at * mu, mu))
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

        let mut plant = Self {
            config,
            z,
            zd,
            t: 0.0,
            last: None,
        };
        let before = plant.invariants();
        let (m, _) = chain_mass_and_bias(p, &z, &zd);
        let lock = lock_jacobian(p, &z, &zd);
        let (dv, impulse) = mass_weighted_correction(&m, &lock.jacobian, &(lock.jacobian * zd))?;
        plant.zd -= dv;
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
        let mut plant = Self {
            config,
            z,
            zd,
            t: 0.0,
            last: None,
        };
        plant.project()?;
        Ok(plant)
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
        let p = &self.config.params;
        let env = &self.config.environment;
        let th0 = z[2];
        let o0 = Vector2::new(z[0], z[1]);
        let qt: TargetVector<f64> = z.fixed_rows::<3>(9).into_owned();
        let qtd: TargetVector<f64> = zd.fixed_rows::<3>(9).into_owned();
        let tip_w = target_point(&qt, &p.plug_offset());
        let v_tip = target_point_jacobian(&qt, &p.plug_offset()) * qtd;
        // Velocity of the carrier's material point under the tip.
        let v_cp = Vector2::new(zd[0], zd[1]) + perp(&(tip_w - o0)) * zd[2];
        let tip = rotate(-th0, &(tip_w - o0));
        let rate = rotate(-th0, &(v_tip - v_cp));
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
    fn contact_force(&self, z: &ChainVector<f64>, contact: &Contact) -> ChainVector<f64> {
        let mut q = ChainVector::zeros();
        if contact.force == 0.0 {
            return q;
        }
        let p = &self.config.params;
        let qt: TargetVector<f64> = z.fixed_rows::<3>(9).into_owned();
        let f = rotate(z[2], &Vector2::new(0.0, contact.force));
        let tip_w = target_point(&qt, &p.plug_offset());
        let on_target = target_point_jacobian(&qt, &p.plug_offset()).transpose() * f;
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
        let p = &self.config.params;
        let (m, h) = chain_mass_and_bias(p, z, zd);
        let lock = lock_jacobian(p, z, zd);
        let contact = self.contact(z, zd);
        let mut force = self.contact_force(z, &contact);
        for (i, t) in tau.iter().enumerate() {
            force[2 + i] += t;
        }
        if self.config.friction.any() {
            for j in 0..6 {
                force[3 + j] += self.config.friction.torque(j, zd[3 + j]);
            }
        }
        let mut kkt = SMatrix::<f64, 18, 18>::zeros();
        kkt.fixed_view_mut::<12, 12>(0, 0).copy_from(&m);
        kkt.fixed_view_mut::<12, 6>(0, 12)
            .copy_from(&(-lock.jacobian.transpose()));
        kkt.fixed_view_mut::<6, 12>(12, 0).copy_from(&lock.jacobian);
        let mut rhs = SVector::<f64, 18>::zeros();
        rhs.fixed_rows_mut::<12>(0).copy_from(&(force - h));
        rhs.fixed_rows_mut::<6>(12).copy_from(&(-lock.bias));
        let sol = kkt.lu().solve(&rhs).ok_or(PlantError::Singular)?;
        if !sol.iter().all(|v| v.is_finite()) {
            return Err(PlantError::Singular);
        }
        Ok(Acceleration {
            zdd: sol.fixed_rows::<12>(0).into_owned(),
            lambda: sol.fixed_rows::<6>(12).into_owned(),
            contact,
        })
    }

    /// Projects the state back onto the lock manifold (positions by a few Gauss-Newton
    /// steps, then velocities exactly), mass-weighted.
    fn project(&mut self) -> Result<(), PlantError> {
        let p = self.config.params;
        for _ in 0..4 {
            let g = self.lock_residual();
            if g.amax() < 1e-14 {
                break;
            }
            let (m, _) = chain_mass_and_bias(&p, &self.z, &self.zd);
            let a = lock_jacobian(&p, &self.z, &self.zd).jacobian;
            self.z -= mass_weighted_correction(&m, &a, &g)?.0;
        }
        let (m, _) = chain_mass_and_bias(&p, &self.z, &self.zd);
        let a = lock_jacobian(&p, &self.z, &self.zd).jacobian;
        self.zd -= mass_weighted_correction(&m, &a, &(a * self.zd))?.0;
        Ok(())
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
            let k1 = self.acceleration(&z0, &v0, tau)?;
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
        let c = self.contact(&self.z, &self.zd);
        let potential = self.config.environment.potential(c.depth);
        Invariants {
            linear: [linear.x, linear.y],
            angular,
            kinetic,
            potential,
        }
    }
}

pub use controller::mission::paper_capture_configuration;

/// Our choice of pre-capture target velocity `[0.02 m/s, -0.05 m/s, 0.01 rad/s]`.
pub fn default_target_velocity() -> TargetVector<f64> {
    Vector3::new(0.02, -0.05, 0.01)
}
