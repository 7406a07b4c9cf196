//! The dynamics model the controller needs (paper Section 2).
//!
//! Constant parameters live in [`Params`]; everything else is a pure function of
//! `(Params, state)` returning fixed-size values, evaluated once per control step.
//!
//! | stage | paper | here |
//! |---|---|---|
//! | free-floating robot `M q'' + C q' = tau` | Eq. 1 | [`dynamics::free_floating`] |
//! | lock of both grippers on the target | Eqs. 6-10 | [`closure`] |
//! | reduced model on `qL`, Schur on `qc` | Eqs. 12-13 | [`reduced::reduced_model`] |
//! | task space of the plug tip | Eqs. 14-18 | [`task::task_model`] |
//! | the grasp's loads: net and internal (squeeze) | - | [`grasp::decompose`] |

pub mod closure;
pub mod dynamics;
pub mod grasp;
pub mod kinematics;
pub mod params;
pub mod reduced;
pub mod task;

pub use closure::{close_from_left, lock_residual, ChainVector, Elbow, ModelError};
pub use dynamics::{free_floating, FreeFloating};
pub use kinematics::{RobotVector, Side, TargetVector};
pub use params::{Link, ParamError, ParamErrorKind, Params};
pub use reduced::{reduced_model, reduced_model_in, ReducedModel, Torques};
pub use task::{task_model, task_model_in, task_vector, TaskModel, TaskVector};
