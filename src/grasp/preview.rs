//! `robot --preview N`: the first N kinematic trials of a run (the same trials `run --mode
//! kinematic --trials N` makes), with the candidates' rejections counted by where they
//! happened (the link too near the table or the cylinder, the pair too near each other,
//! the joint outside its limits), and the way in checked: the arm at home, and on its
//! joint-space path from home to the accepted pre-grasp pose, against each trial's cylinder.
//! A dynamic trial would knock such a cylinder over before the grasp; a kinematic run
//! cannot see it.

use std::collections::BTreeMap;

use crate::error::Result;
use crate::grasp::acceptance::{Checker, Culprit, Obstacles, Rejection};
use crate::outcome::Outcome;
use crate::robot::inspect::{mm, row, table};
use crate::robot::model::RobotModel;
use crate::run::record::Mode;
use crate::run::trial::TrialContext;
use crate::scene::LoadedScene;

/// Points checked on the path from home to the pre-grasp pose (the ends excluded: the
/// pre-grasp pose is checked by the sweep, home on its own).
pub const PATH_POINTS: usize = 19;

/// Where a candidate was rejected, as the preview counts it: the link, pair or joint to
/// blame, or nowhere (an IK residual, a stalled solve).
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord)]
pub enum Where {
    /// A link within the margin of the table or the cylinder.
    Link(usize),
    /// Two links within the margin of each other.
    Pair(usize, usize),
    /// The arm joint farthest outside its limits.
    Joint(usize),
    /// No link, pair or joint.
    Nowhere,
}

impl From<Culprit> for Where {
    fn from(c: Culprit) -> Self {
        match c {
            Culprit::Link(l) => Where::Link(l),
            Culprit::Pair(a, b) => Where::Pair(a, b),
            Culprit::Joint(Some(j)) => Where::Joint(j),
            Culprit::Joint(None) | Culprit::Residual { .. } => Where::Nowhere,
        }
    }
}

/// What the preview found.
#[derive(Debug, Clone, Default)]
pub struct Preview {
    /// Trials run (0..trials).
    pub trials: u64,
    /// The run seed.
    pub seed: u64,
    /// Trials with an accepted candidate.
    pub reachable: u64,
    /// Candidate rejections by (reason, where), over all trials.
    pub rejections: BTreeMap<(Rejection, Where), u32>,
    /// Trials whose cylinder the arm at home is within the margin of, by the link nearest
    /// in link order.
    pub home_hits: BTreeMap<usize, u32>,
    /// Reachable trials whose path from home to the pre-grasp pose comes within the margin
    /// of the cylinder, by the first link that does.
    pub path_hits: BTreeMap<usize, u32>,
    /// Those trials, in order (for `replay`).
    pub path_trials: Vec<u64>,
}

impl Preview {
    /// Runs the first `trials` kinematic trials of `loaded` with `seed`.
    pub fn run(loaded: &LoadedScene, trials: u64, seed: u64) -> Result<Self> {
        let ctx = TrialContext::new(loaded, Mode::Kinematic, seed)?;
        let robot = &ctx.robot;
        let acc = &loaded.acceptance;
        let checker = Checker::new(robot, acc.margin, acc.self_collision);
        let open = robot.gripper.open;
        let mut out = Preview {
            trials,
            seed,
            ..Preview::default()
        };
        for k in 0..trials {
            let d = ctx.run_detailed(k, None);
            for r in &d.sweep.log {
                *out.rejections
                    .entry((r.reason, r.culprit.into()))
                    .or_default() += 1;
            }
            let obs = Obstacles::new(&loaded.table, &d.cylinder);
            if let Some((Rejection::Cylinder, Culprit::Link(l))) =
                checker.check(&robot.home, open, &obs)
            {
                *out.home_hits.entry(l).or_default() += 1;
            }
            let Some(grasp) = &d.sweep.accepted else {
                continue;
            };
            if d.record.outcome == Outcome::Success {
                out.reachable += 1;
            }
            let hit = (1..=PATH_POINTS).find_map(|i| {
                let s = i as f64 / (PATH_POINTS + 1) as f64;
                let q: Vec<f64> = robot
                    .home
                    .iter()
                    .zip(&grasp.pre.q)
                    .map(|(h, p)| h + s * (p - h))
                    .collect();
                match checker.check(&q, open, &obs) {
                    Some((Rejection::Cylinder, Culprit::Link(l))) => Some(l),
                    _ => None,
                }
            });
            if let Some(l) = hit {
                *out.path_hits.entry(l).or_default() += 1;
                out.path_trials.push(k);
            }
        }
        Ok(out)
    }

    /// The report section.
    pub fn text(&self, robot: &RobotModel) -> String {
        let mut s = format!(
            "preview: {} kinematic trials of seed {} (the trials of `run --mode kinematic --trials {}`): {} reachable, {} no_candidate\n",
            self.trials,
            self.seed,
            self.trials,
            self.reachable,
            self.trials - self.reachable
        );
        let total: u32 = self.rejections.values().sum();
        s.push_str(&format!(
            "candidate rejections by reason and where ({total} in all):\n"
        ));
        let mut sorted: Vec<(&(Rejection, Where), &u32)> = self.rejections.iter().collect();
        sorted.sort_by(|a, b| b.1.cmp(a.1).then(a.0.cmp(b.0)));
        let mut rows = vec![row(&["reason", "where", "candidates"])];
        rows.extend(sorted.iter().map(|((r, c), n)| {
            vec![
                r.as_str().to_string(),
                culprit_text(robot, *r, c),
                n.to_string(),
            ]
        }));
        if total > 0 {
            s.push_str(&table(&rows));
        }
        s.push_str(&format!(
            "on the way in (the arm at home, and at {PATH_POINTS} points of its joint-space path from home to the pre-grasp pose, against each trial's cylinder): home within the margin of it in {} trials, the path in {} of {} reachable trials\n",
            self.home_hits.values().sum::<u32>(),
            self.path_hits.values().sum::<u32>(),
            self.reachable
        ));
        s
    }

    /// The warnings, one line each (without `warning: `): home or the path to the
    /// pre-grasp pose within the margin of trials' cylinders.
    pub fn warnings(&self, robot: &RobotModel, margin: f64, tallest: f64) -> Vec<String> {
        let mut out = Vec::new();
        let z = robot.tcp_pose(&robot.home).translation.z;
        let advice = format!(
            "choose a robot.home higher above the placement region (the home TCP is at z = {:.3} m, the tallest cylinder cylinder.height.max = {tallest} m), or one beside it",
            z
        );
        let links = |m: &BTreeMap<usize, u32>| {
            let mut v: Vec<(&usize, &u32)> = m.iter().collect();
            v.sort_by(|a, b| b.1.cmp(a.1).then(a.0.cmp(b.0)));
            v.iter()
                .map(|(l, n)| format!("`{}` {n}", robot.links[**l].name))
                .collect::<Vec<_>>()
                .join(", ")
        };
        let home: u32 = self.home_hits.values().sum();
        if home > 0 {
            out.push(format!(
                "the arm at home is within acceptance.margin ({}) of the cylinder in {home} of {} trials ({}): those cylinders are knocked before any grasp; {advice}",
                mm(margin),
                self.trials,
                links(&self.home_hits)
            ));
        }
        let path: u32 = self.path_hits.values().sum();
        if path > 0 {
            out.push(format!(
                "the path from home to the pre-grasp pose passes within acceptance.margin ({}) of the cylinder in {path} of {} reachable trials ({}; trials {}): a dynamic trial knocks those cylinders on the way in; {advice}",
                mm(margin),
                self.reachable,
                links(&self.path_hits),
                trial_list(&self.path_trials)
            ));
        }
        out
    }
}

/// "3, 9, 11" (the first 10, then "…").
fn trial_list(t: &[u64]) -> String {
    let mut v: Vec<String> = t.iter().take(10).map(u64::to_string).collect();
    if t.len() > 10 {
        v.push("…".into());
    }
    v.join(", ")
}

/// Where a rejection happened, in words.
fn culprit_text(robot: &RobotModel, r: Rejection, c: &Where) -> String {
    let name = |l: usize| robot.links[l].name.clone();
    match c {
        Where::Link(l) => name(*l),
        Where::Pair(a, b) => format!("{} - {}", name(*a), name(*b)),
        Where::Joint(j) => format!("joint {}", robot.arm_joint_names[*j]),
        Where::Nowhere if r == Rejection::Ik => "(no solution within pos_tol / rot_tol)".into(),
        Where::Nowhere => String::new(),
    }
}
