//! The trial counts one side of the comparison brings: trials, successes and outcomes.

use std::collections::BTreeMap;

use serde::{Deserialize, Serialize};

use crate::analysis::gate::error::{invalid, GateError};
use crate::run::summary::Summary;

/// Trial counts of one side of the comparison.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct Counts {
    /// Trials.
    pub trials: u64,
    /// Successful trials.
    pub successes: u64,
    /// Trials per outcome.
    pub outcomes: BTreeMap<String, u64>,
}

impl Counts {
    /// The counts of a finished run's `summary.json`; an incomplete run or one without
    /// trials is an error (judging half a run is almost always a mistake).
    pub fn from_summary(s: &Summary) -> Result<Counts, GateError> {
        if !s.complete {
            return Err(invalid(
                "run",
                format!(
                    "summary is incomplete ({} of {} trials); finish or --resume it first",
                    s.trials, s.trials_requested
                ),
            ));
        }
        if s.trials == 0 {
            return Err(invalid("run", "has no trials"));
        }
        Ok(Counts {
            trials: s.trials,
            successes: s.successes,
            outcomes: s.outcomes.clone(),
        })
    }
}
