//! The scene's optional `[fault]` section: a deliberate, documented fault for testing the
//! regression gate on chosen trials, without a code edit. Absent (the default, and in every
//! shipped scene) it changes nothing: no computation and no byte of output differs.
//!
//! ```toml
//! [fault]
//! frictionless_trials = [0, 10]   # trials 0..9: fingers and cylinder without friction
//! ```

use std::ops::Range;

use serde::{Deserialize, Serialize};

/// The `[fault]` section (optional; every field off by default).
#[derive(Debug, Clone, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct FaultConfig {
    /// Trials `[start, end)` simulated with friction 0 on the fingers and the cylinder, so
    /// their grasps slip out of the gripper (`dropped`): a regression on exactly these
    /// trials. Dynamic mode only (a kinematic run has no friction). Default: none.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub frictionless_trials: Option<[u64; 2]>,
}

impl FaultConfig {
    /// The faulted trials, if any.
    pub fn trials(&self) -> Option<Range<u64>> {
        self.frictionless_trials.map(|[a, b]| a..b)
    }

    /// Whether no fault is set (the section can be left out).
    pub fn is_off(&self) -> bool {
        *self == FaultConfig::default()
    }

    /// Checks `start ≤ end`; the error names the field.
    pub fn validate(&self) -> Result<(), String> {
        match self.frictionless_trials {
            Some([a, b]) if a > b => Err(format!(
                "fault.frictionless_trials: [{a}, {b}] is not a range [start, end) with start <= end"
            )),
            _ => Ok(()),
        }
    }
}
