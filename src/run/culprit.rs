//! Names the culprit of a trial's outcome in words a user can group by: the link, pair or
//! joint a rejected candidate ran into, the arm link that first touched a knocked cylinder
//! and when, the pad that missed and by how much, when a dropped cylinder was lost.
//!
//! Every culprit text starts with two words, `reason: subject`, that name it (the summary
//! counts by them: [`key`]); details (a time, a distance) may follow:
//!
//! | outcome | culprit |
//! | --- | --- |
//! | `no_candidate` | the most frequent rejection: `table: panda_hand`, `cylinder: LINK`, `self: LINK–LINK`, `limits: JOINT`, `ik: residual 3.2 mm` |
//! | `knocked` | `touch: LINK at 1.734 s (approach)`, the first arm link that touched the cylinder (`touch: none` if none did) |
//! | `unreached` | `touch: LINK at ...` if the arm touched the cylinder on the way, else `reach: JOINT 3.1 deg off`, the joint farthest from its pre-grasp value |
//! | `missed` | `miss: PAD 3.4 mm` (the pad that did not touch and its distance), `miss: both 2.1 mm, 5.0 mm` |
//! | `dropped` | `lost: PAD after 3.250 s (lift)` (its last touch) or `slip: lift 62 mm < 80 mm` (both pads held, too little lift) |

use std::fmt::Write as _;

use crate::grasp::acceptance::{nearest_link, Culprit, CylinderAt};
use crate::grasp::candidates::{RejectedCandidate, SweepResult};
use crate::grasp::sampling::Cylinder;
use crate::outcome::Outcome;
use crate::robot::model::{JointKind, RobotModel};
use crate::run::record::TrialRecord;
use crate::scene::Scene;
use crate::sim::evidence::{Evidence, Touch};

/// The two words that name a culprit text (`reason: subject`): what the summary counts.
pub fn key(text: &str) -> String {
    text.split_whitespace()
        .take(2)
        .collect::<Vec<_>>()
        .join(" ")
}

/// A rejected candidate's culprit: `table: LINK`, `self: LINK–LINK`, `limits: JOINT`, ...
pub fn candidate_text(robot: &RobotModel, r: &RejectedCandidate) -> String {
    let link = |i: usize| robot.links[i].name.as_str();
    let reason = r.reason.as_str();
    match r.culprit {
        Culprit::Residual { pos, rot } => format!(
            "{reason}: residual {:.1} mm, {:.2} deg",
            pos * 1000.0,
            rot.to_degrees()
        ),
        Culprit::Joint(Some(j)) => format!("{reason}: {}", robot.arm_joint_names[j]),
        Culprit::Joint(None) => format!("{reason}: stalled"),
        Culprit::Link(i) => format!("{reason}: {}", link(i)),
        Culprit::Pair(a, b) => format!("{reason}: {}\u{2013}{}", link(a), link(b)),
    }
}

/// The sweep's rejections counted by culprit key, in order of first appearance:
/// `12 table: panda_hand; 1 ik: residual` (`None` without rejections).
pub fn rejected_by(robot: &RobotModel, sweep: &SweepResult) -> Option<String> {
    let mut counts: Vec<(String, u32)> = Vec::new();
    for r in &sweep.log {
        let k = key(&candidate_text(robot, r));
        match counts.iter_mut().find(|(x, _)| *x == k) {
            Some((_, n)) => *n += 1,
            None => counts.push((k, 1)),
        }
    }
    let parts: Vec<String> = counts.iter().map(|(k, n)| format!("{n} {k}")).collect();
    (!parts.is_empty()).then(|| parts.join("; "))
}

/// Parses a `rejected_by` cell back into (key, count) pairs (entries that do not parse are
/// skipped).
pub fn parse_rejected_by(cell: &str) -> impl Iterator<Item = (&str, u64)> {
    cell.split("; ").filter_map(|e| {
        let (n, k) = e.split_once(' ')?;
        Some((k, n.parse().ok()?))
    })
}

/// The culprit of a `no_candidate` trial: the most frequent rejection key (the earliest on
/// ties), as the text of its first candidate.
fn sweep_culprit(robot: &RobotModel, sweep: &SweepResult) -> Option<String> {
    let texts: Vec<String> = sweep.log.iter().map(|r| candidate_text(robot, r)).collect();
    let keys: Vec<String> = texts.iter().map(|t| key(t)).collect();
    let count = |k: &String| keys.iter().filter(|x| *x == k).count();
    let mut best: Option<usize> = None;
    for i in 0..keys.len() {
        if best.is_none_or(|b| count(&keys[i]) > count(&keys[b])) {
            best = Some(i);
        }
    }
    best.map(|i| texts[i].clone())
}

/// The pads (0, 1) farther from the cylinder than `contact` (m) when the fingers closed.
pub fn far_pads(ev: &Evidence, contact: f64) -> Vec<usize> {
    ev.pad_distances
        .map_or(Vec::new(), |d| (0..2).filter(|&k| d[k] > contact).collect())
}

/// The pad (0, 1) that was not touching at the decision and whose last touch came first.
pub fn lost_pad(ev: &Evidence) -> Option<usize> {
    (0..2)
        .filter(|&k| ev.pad_last_touch[k].is_none_or(|s| s < ev.decided_step))
        .min_by_key(|&k| ev.pad_last_touch[k].unwrap_or(0))
}

/// The arm link (model index) that touched the cylinder: the one nearest it at the touch.
pub fn touching_link(robot: &RobotModel, cylinder: &Cylinder, t: &Touch) -> Option<usize> {
    let at = CylinderAt::new(&t.cylinder, cylinder.radius, cylinder.height);
    let poses = robot.link_poses_measured(&t.q, t.fingers[0], t.fingers[1]);
    nearest_link(robot, &poses, &at).map(|(i, _)| i)
}

/// What a dynamic trial's culprit is named from besides the robot: the scene (time step and
/// thresholds), the cylinder, the record's measures and the evidence.
pub struct DynamicCase<'a> {
    /// The robot.
    pub robot: &'a RobotModel,
    /// The scene.
    pub scene: &'a Scene,
    /// The trial's cylinder.
    pub cylinder: &'a Cylinder,
    /// The record with its outcome and measured columns.
    pub record: &'a TrialRecord,
    /// The evidence of the simulation.
    pub evidence: &'a Evidence,
}

impl DynamicCase<'_> {
    fn seconds(&self, step: u64) -> f64 {
        step as f64 * self.scene.physics.dt
    }

    /// The arm link nearest the cylinder at the first touch.
    fn touch_text(&self, t: &Touch) -> String {
        match touching_link(self.robot, self.cylinder, t) {
            Some(i) => format!(
                "touch: {} at {:.3} s ({})",
                self.robot.links[i].name,
                self.seconds(t.step),
                t.phase
            ),
            None => "touch: none".to_string(),
        }
    }

    fn pad(&self, k: usize) -> &str {
        &self.robot.links[self.robot.gripper.pads[k]].name
    }

    /// `reach: JOINT 3.1 deg off` (mm for a prismatic joint).
    fn reach_text(&self) -> Option<String> {
        let (j, lag) = self.evidence.lag?;
        let prismatic =
            self.robot.links[self.robot.arm_joint_links[j]].kind == JointKind::Prismatic;
        let (v, unit) = if prismatic {
            (lag * 1000.0, "mm")
        } else {
            (lag.to_degrees(), "deg")
        };
        Some(format!(
            "reach: {} {v:.1} {unit} off",
            self.robot.arm_joint_names[j]
        ))
    }

    /// `miss: PAD 3.4 mm` or `miss: both 2.1 mm, 5.0 mm`.
    fn miss_text(&self) -> Option<String> {
        let d = self.evidence.pad_distances?;
        let far = far_pads(self.evidence, self.scene.outcome.contact_distance);
        let mm = |k: usize| format!("{:.1} mm", d[k] * 1000.0);
        Some(match far.as_slice() {
            [k] => format!("miss: {} {}", self.pad(*k), mm(*k)),
            [_, _] => format!("miss: both {}, {}", mm(0), mm(1)),
            _ => "miss: none".to_string(),
        })
    }

    /// `lost: PAD after T s (PHASE)` for the pad whose last touch came first, when one was
    /// not touching at the end; else `slip: lift X mm < Y mm`.
    fn drop_text(&self) -> (String, u64) {
        let ev = self.evidence;
        let end = ev.decided_step;
        if let Some(k) = lost_pad(ev) {
            return match ev.pad_last_touch[k] {
                Some(s) => (
                    format!(
                        "lost: {} after {:.3} s ({})",
                        self.pad(k),
                        self.seconds(s),
                        ev.pad_last_phase[k]
                    ),
                    s,
                ),
                None => (format!("lost: {} before the lift", self.pad(k)), end),
            };
        }
        let dz = self.record.dynamic.lift_dz.unwrap_or(0.0);
        let text = format!(
            "slip: lift {:.0} mm < {:.0} mm",
            dz * 1000.0,
            self.scene.outcome.lift_min * 1000.0
        );
        (text, end)
    }

    /// The culprit text and its step (both `None` for successes and unstable trials).
    pub fn culprit(&self) -> (Option<String>, Option<u64>) {
        let ev = self.evidence;
        let end = Some(ev.decided_step);
        let touch = ev.first_touch.as_ref();
        match self.record.outcome {
            Outcome::Knocked => match touch {
                Some(t) => (Some(self.touch_text(t)), Some(t.step)),
                None => (Some("touch: none".into()), end),
            },
            Outcome::Unreached => match touch {
                Some(t) => (Some(self.touch_text(t)), Some(t.step)),
                None => (self.reach_text(), end),
            },
            Outcome::Missed => (self.miss_text(), end),
            Outcome::Dropped => {
                let (text, step) = self.drop_text();
                (Some(text), Some(step))
            }
            Outcome::Success | Outcome::Unstable | Outcome::NoCandidate => (None, None),
        }
    }
}

/// Fills the culprit columns of `rec` from the sweep and, for a simulated trial, its case.
pub fn fill(
    rec: &mut TrialRecord,
    robot: &RobotModel,
    sweep: &SweepResult,
    case: Option<(&Scene, &Cylinder, &Evidence)>,
) {
    rec.rejected_by = rejected_by(robot, sweep);
    let (text, step) = match (rec.outcome, case) {
        (Outcome::NoCandidate, _) => (sweep_culprit(robot, sweep), None),
        (_, Some((scene, cylinder, evidence))) => DynamicCase {
            robot,
            scene,
            cylinder,
            record: rec,
            evidence,
        }
        .culprit(),
        (_, None) => (None, None),
    };
    rec.culprit = text.map(|t| t.replace(['\n', '\r'], " "));
    rec.culprit_step = step;
}

/// The candidate sweep, one line per candidate with its culprit (for `replay`).
pub fn describe_rejections(robot: &RobotModel, sweep: &SweepResult) -> String {
    let mut t = String::new();
    for r in &sweep.log {
        let _ = writeln!(
            t,
            "  candidate {:>2}: rejected at the {} pose: {}",
            r.index,
            if r.at_grasp { "grasp" } else { "pre-grasp" },
            candidate_text(robot, r)
        );
    }
    t
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn keys_are_the_first_two_words() {
        assert_eq!(key("table: panda_hand"), "table: panda_hand");
        assert_eq!(key("ik: residual 3.2 mm, 0.10 deg"), "ik: residual");
        assert_eq!(
            key("touch: panda_hand at 1.734 s (approach)"),
            "touch: panda_hand"
        );
        assert_eq!(key("slip: lift 62 mm < 80 mm"), "slip: lift");
    }

    /// Every kind of rejection names its subject in the Panda's own names.
    #[test]
    fn candidate_texts_name_the_link_pair_joint_or_residual() {
        use crate::grasp::acceptance::Rejection;
        let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("scenes/default.toml");
        let loaded = crate::scene::load(&path, &[]).unwrap();
        let robot = &crate::robot::model::RobotModel::load(
            &loaded.robot_files(),
            &loaded.scene.robot,
            &loaded.scene.gripper,
        )
        .unwrap();
        let link = |name: &str| robot.links.iter().position(|l| l.name == name).unwrap();
        let text = |reason, culprit| {
            candidate_text(
                robot,
                &RejectedCandidate {
                    index: 0,
                    reason,
                    culprit,
                    at_grasp: false,
                    q: Vec::new(),
                },
            )
        };
        let cases = [
            (
                text(Rejection::Table, Culprit::Link(link("panda_link6"))),
                "table: panda_link6",
            ),
            (
                text(Rejection::Cylinder, Culprit::Link(link("panda_hand"))),
                "cylinder: panda_hand",
            ),
            (
                text(
                    Rejection::SelfCollision,
                    Culprit::Pair(link("panda_link2"), link("panda_hand")),
                ),
                "self: panda_link2\u{2013}panda_hand",
            ),
            (
                text(Rejection::Limits, Culprit::Joint(Some(3))),
                "limits: panda_joint4",
            ),
            (
                text(
                    Rejection::Ik,
                    Culprit::Residual {
                        pos: 0.0032,
                        rot: 0.007,
                    },
                ),
                "ik: residual 3.2 mm, 0.40 deg",
            ),
        ];
        for (got, want) in cases {
            assert_eq!(got, want);
        }
    }

    #[test]
    fn rejected_by_cells_parse_back() {
        let cell = "12 table: panda_hand; 1 self: panda_link0\u{2013}panda_hand; 4 ik: residual";
        let got: Vec<(&str, u64)> = parse_rejected_by(cell).collect();
        assert_eq!(
            got,
            vec![
                ("table: panda_hand", 12),
                ("self: panda_link0\u{2013}panda_hand", 1),
                ("ik: residual", 4)
            ]
        );
    }
}
