//! The step's workspace (Pinocchio's `Data` beside `Config`, the `Model`): what one step
//! builds and its later stages read. It lives in the controller, not on the stack: the
//! reduced model alone is 1.1 KB in f32, and a stage that hands its results on through
//! here leaves no temporaries behind for the next (docs/PERFORMANCE.md, "Stack"). None of
//! it is memory: every field is written by the step before it is read, and a refused
//! step reads nothing of what it did not write.

use crate::config::Config;
use crate::contact::{Estimator, PlanStiffness};
use crate::faults::Faults;
use crate::impedance::Admittance;
use crate::mission::{reference, Reference};
use crate::model::{
    reduced_model_in, task_model_in, ModelError, Params, ReducedModel, RobotVector, TaskModel,
};
use crate::rbf::NEURONS;
use crate::real::Real;

/// What the preparation (sensors, models, references, outer loop) hands on to the laws.
#[derive(Clone, Copy, Debug)]
pub(super) struct Prepared<T: Real> {
    /// The re-planned mission reference (the plan the start shape joins).
    pub plan: Reference<T>,
    /// The plan plus the start shape's offset: what the loops track.
    pub reference: Reference<T>,
    /// The contact estimator after this step's sample (committed with a taken step).
    pub estimator: Estimator<T>,
    /// The planner's filtered stiffness after this step (committed likewise).
    pub plan_k: PlanStiffness<T>,
    /// The force the mission asks for now (N).
    pub force_target: T,
    /// Pressing: the estimated jack cannot give the plan's final force.
    pub unreachable: bool,
    /// The contact force the laws use (N): the reading, less the bias outside the paper's mode.
    pub fe_used: T,
    /// Penetration below the jack's mouth (m).
    pub depth: T,
    /// `X`, `X'` (task space).
    pub x: [T; 4],
    /// `X'`.
    pub x_d: [T; 4],
    /// The impedance outer loop after this step (committed by the laws when driving).
    pub admittance: Admittance<T>,
    /// `Xc`, the compliant reference; `Xc''`.
    pub xc: [T; 4],
    /// `Xc''`.
    pub xc_dd: [T; 4],
    /// `e = X - Xc`, `e'`.
    pub e: [T; 4],
    /// `e'`.
    pub e_d: [T; 4],
    /// Faults raised so far this step (start refused, funnel widened).
    pub faults: Faults,
}

/// What the laws and the distribution hand on to the record of the step.
#[derive(Clone, Copy, Debug)]
pub(super) struct Commanded<T: Real> {
    /// The seven torques (N m).
    pub torques: [T; 7],
    /// The task-space command `tau_X`.
    pub tau_x: [T; 4],
    /// The distribution's scale (1: met in full).
    pub saturation: T,
    /// Smallest funnel margin over the four components.
    pub margin: T,
    /// `mu(t)`.
    pub mu: T,
    /// Sliding variables `S`.
    pub s: [T; 4],
    /// The network's output `rho`.
    pub rho: [T; 4],
    /// Faults raised so far this step.
    pub faults: Faults,
}

/// The step's workspace.
#[derive(Clone, Debug)]
pub(super) struct Workspace<T: Real> {
    /// The closed chain's reduced model at the step's state.
    pub reduced: ReducedModel<T>,
    /// Its task-space map.
    pub task: TaskModel<T>,
    /// The preparation's results.
    pub prepared: Prepared<T>,
    /// The laws' results.
    pub commanded: Commanded<T>,
    /// The network's activations `phi` of this step (valid where it is used).
    pub phi: [T; NEURONS],
}

impl<T: Real> Workspace<T> {
    /// A workspace for `cfg` (its values before the first step are never read).
    pub fn new(cfg: &Config<T>) -> Self {
        let z = T::zero();
        let plan = reference(&cfg.mission, z);
        Self {
            reduced: ReducedModel::default(),
            task: TaskModel::default(),
            prepared: Prepared {
                plan,
                reference: plan,
                estimator: Estimator::new(&cfg.contact, cfg.mission.stiffness),
                plan_k: PlanStiffness::at(cfg.mission.stiffness),
                force_target: z,
                unreachable: false,
                fe_used: z,
                depth: z,
                x: [z; 4],
                x_d: [z; 4],
                admittance: Admittance::rest(),
                xc: [z; 4],
                xc_dd: [z; 4],
                e: [z; 4],
                e_d: [z; 4],
                faults: Faults::NONE,
            },
            commanded: Commanded {
                torques: [z; 7],
                tau_x: [z; 4],
                saturation: T::one(),
                margin: T::one(),
                mu: z,
                s: [z; 4],
                rho: [z; 4],
                faults: Faults::NONE,
            },
            phi: [z; NEURONS],
        }
    }

    /// Builds both models in place. Out of line: the builders' temporaries take stack on
    /// their own frame, gone before the laws run.
    #[inline(never)]
    pub fn build(
        &mut self,
        p: &Params<T>,
        q: &RobotVector<T>,
        qd: &RobotVector<T>,
    ) -> Result<(), ModelError> {
        reduced_model_in(p, q, qd, &mut self.reduced)?;
        task_model_in(p, q, qd, &self.reduced, &mut self.task)
    }
}
