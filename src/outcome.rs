//! What a trial can end as (SPEC §3): exactly one [`Outcome`] per trial, kinematic or
//! dynamic. A leaf module: the physics decides outcomes, the records and summaries count them.

use std::str::FromStr;

use serde::{Deserialize, Serialize};

/// The result of one trial (SPEC §3): exactly one per trial.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Outcome {
    /// Lifted and held between both fingers (kinematic mode: a candidate was accepted).
    Success,
    /// All candidates failed IK, limits or clearance.
    NoCandidate,
    /// TCP too far from the pre-grasp pose when the approach should start.
    Unreached,
    /// Cylinder moved or tilted too much before the fingers closed.
    Knocked,
    /// Fingers closed without both touching the cylinder.
    Missed,
    /// Contact lost, or not raised enough, by the end of the hold.
    Dropped,
    /// Non-finite or exploding state.
    Unstable,
}

impl Outcome {
    /// Every outcome, in SPEC order.
    pub const ALL: [Outcome; 7] = [
        Outcome::Success,
        Outcome::NoCandidate,
        Outcome::Unreached,
        Outcome::Knocked,
        Outcome::Missed,
        Outcome::Dropped,
        Outcome::Unstable,
    ];

    /// The name used in `trials.csv` and `summary.json`.
    pub fn as_str(self) -> &'static str {
        match self {
            Outcome::Success => "success",
            Outcome::NoCandidate => "no_candidate",
            Outcome::Unreached => "unreached",
            Outcome::Knocked => "knocked",
            Outcome::Missed => "missed",
            Outcome::Dropped => "dropped",
            Outcome::Unstable => "unstable",
        }
    }
}

impl FromStr for Outcome {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, String> {
        Outcome::ALL
            .iter()
            .copied()
            .find(|o| o.as_str() == s)
            .ok_or_else(|| format!("unknown outcome `{s}`"))
    }
}
