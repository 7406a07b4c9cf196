//! The grippers' structural rating (scenario section `[gripper]`): the largest force and
//! moment each gripper's lock may carry. The summary's claim "grasp loads within the
//! gripper rating" compares the plant's lock loads with it (docs/MODEL.md "Grasp loads").

use serde::{Deserialize, Serialize};

use crate::error::WorldError;

/// The rating of each gripper.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct GripperConfig {
    /// Largest force a gripper may carry, `|F_i|` (N).
    pub force_rating: f64,
    /// Largest moment a gripper may carry, `|M_i|` (N m).
    pub moment_rating: f64,
}

impl Default for GripperConfig {
    /// 1000 N and 500 N m: a placeholder class figure, not a datasheet (docs/MODEL.md
    /// "Grasp loads" says how it was chosen).
    fn default() -> Self {
        Self {
            force_rating: 1000.0,
            moment_rating: 500.0,
        }
    }
}

impl GripperConfig {
    /// Checks every key; the error names it.
    pub fn validate(&self) -> Result<(), WorldError> {
        super::limit("gripper.force_rating", self.force_rating)?;
        super::limit("gripper.moment_rating", self.moment_rating)
    }
}
