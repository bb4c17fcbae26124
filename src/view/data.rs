//! What a clip shows, as the JSON its page reads: the robot's collision shapes per link, the
//! table and cylinder, the simulated frames (link poses by forward kinematics of the
//! recorded joints, the cylinder's pose, each pad's distance, the shift, tilt and lift
//! against the scene's thresholds), the phases, the frame the outcome was decided at, and
//! every candidate of the sweep with its verdict, culprit and the arm where it failed.

use nalgebra::{Isometry3, Point3, Vector3};
use serde::Serialize;

use crate::grasp::acceptance::{Culprit, CylinderAt};
use crate::grasp::candidates::{candidates_from_base, SweepResult};
use crate::grasp::sampling::Cylinder;
use crate::grasp::seed;
use crate::robot::model::RobotModel;
use crate::run::culprit::{candidate_text, far_pads, lost_pad, touching_link};
use crate::run::trial::{TrialContext, TrialDetail};
use crate::sim::simulate::StepSample;
use crate::view::shapes::{clip_shapes, pose7, round, ClipShape};
use crate::view::visual::visuals;

/// One link drawn in the clip.
#[derive(Debug, Serialize)]
pub struct ClipLink {
    /// URDF link name.
    pub name: String,
    /// One of the gripper's two pads.
    pub pad: bool,
    /// Its collision shapes.
    pub shapes: Vec<ClipShape>,
    /// Its visual meshes, thinned (empty when the robot's do not load or are too many).
    pub visual: Vec<ClipShape>,
}

/// The simulated frames: one per physics step recorded by the trace.
#[derive(Debug, Default, Serialize)]
pub struct Frames {
    /// Steps of `dt` simulated at each frame.
    pub step: Vec<u64>,
    /// Every clip link's world pose, `[x, y, z, qx, qy, qz, qw]` per link, flattened.
    pub links: Vec<Vec<f64>>,
    /// The cylinder's world pose (its axis along local y).
    pub cylinder: Vec<[f64; 7]>,
    /// Each pad's distance from the cylinder, mm.
    pub pads: Vec<[f64; 2]>,
    /// The centroid's shift from its start, mm.
    pub shift: Vec<f64>,
    /// The axis tilt from its start, degrees.
    pub tilt: Vec<f64>,
    /// The centroid's rise, mm.
    pub lift: Vec<f64>,
}

/// A phase as a span of frames.
#[derive(Debug, Serialize)]
pub struct PhaseSpan {
    /// Phase name (`pregrasp`, `approach`, `close`, `lift`, `hold`, `robust`).
    pub name: &'static str,
    /// First frame.
    pub first: usize,
    /// Last frame.
    pub last: usize,
}

/// One candidate of the sweep.
#[derive(Debug, Serialize)]
pub struct ClipCandidate {
    /// Index 0–16.
    pub index: usize,
    /// `primary`, `angle` or `radius`.
    pub kind: &'static str,
    /// θ, degrees.
    pub theta_deg: f64,
    /// Standoff, m.
    pub standoff: f64,
    /// The pre-grasp TCP position, m.
    pub tcp: [f64; 3],
    /// The TCP's approach direction ee_z.
    pub ee_z: [f64; 3],
    /// `rejected`, `accepted` or `untried` (after the accepted one).
    pub status: &'static str,
    /// The rejection's culprit text (empty otherwise).
    pub text: String,
    /// Where it failed: `pre-grasp` or `grasp` (empty unless rejected).
    pub pose: &'static str,
    /// The arm's link poses there (clip links, flattened as in [`Frames::links`]); empty when
    /// untried.
    pub links: Vec<f64>,
    /// The clip links to blame.
    pub culprit_links: Vec<usize>,
}

/// Everything the clip page shows.
#[derive(Debug, Serialize)]
pub struct ClipData {
    /// Title line.
    pub title: String,
    /// Scene name.
    pub scene: String,
    /// `dynamic` or `kinematic`.
    pub mode: &'static str,
    /// Run seed.
    pub seed: u64,
    /// Trial index.
    pub trial: u64,
    /// The outcome.
    pub outcome: &'static str,
    /// The culprit column.
    pub culprit: Option<String>,
    /// The replay command of the trial.
    pub replay: String,
    /// Physics step, s.
    pub dt: f64,
    /// `[outcome]` thresholds drawn against the overlays.
    pub knock_shift_mm: f64,
    /// Tilt threshold, degrees.
    pub knock_tilt_deg: f64,
    /// Lift threshold, mm.
    pub lift_min_mm: f64,
    /// Contact distance, mm.
    pub contact_mm: f64,
    /// Table top size (x, y), centre (x, y) and thickness, m.
    pub table: [f64; 5],
    /// Cylinder radius and height, m.
    pub cylinder: [f64; 2],
    /// The cylinder's start pose.
    pub cylinder_start: [f64; 7],
    /// The seed's circle at the primary standoff (points, m).
    pub circle: Vec<[f64; 3]>,
    /// The links drawn (those with shapes).
    pub links: Vec<ClipLink>,
    /// What became of the visual meshes.
    pub visual_note: String,
    /// The arm at home (link poses as in [`Frames::links`]).
    pub home: Vec<f64>,
    /// The simulated frames (empty when the trial was not simulated).
    pub frames: Frames,
    /// The phases.
    pub phases: Vec<PhaseSpan>,
    /// The frame the outcome was decided at, where the clip opens.
    pub decided_frame: usize,
    /// The clip links to blame for the outcome.
    pub culprit_links: Vec<usize>,
    /// Every candidate, in sweep order.
    pub candidates: Vec<ClipCandidate>,
}

/// The model links a clip draws (those with shapes), and the clip index of each model link.
struct LinkMap {
    drawn: Vec<usize>,
    clip_of: Vec<Option<usize>>,
}

impl LinkMap {
    fn new(robot: &RobotModel) -> Self {
        let drawn: Vec<usize> = (0..robot.links.len())
            .filter(|&i| !robot.links[i].shapes.is_empty())
            .collect();
        let mut clip_of = vec![None; robot.links.len()];
        for (c, &m) in drawn.iter().enumerate() {
            clip_of[m] = Some(c);
        }
        LinkMap { drawn, clip_of }
    }

    /// The drawn links' poses at `q` with the gripper drive at `g`, flattened.
    fn poses(&self, robot: &RobotModel, q: &[f64], g: f64) -> Vec<f64> {
        let all = robot.link_poses(q, g);
        self.drawn.iter().flat_map(|&m| pose7(&all[m])).collect()
    }

    fn clip(&self, model_links: impl IntoIterator<Item = usize>) -> Vec<usize> {
        model_links
            .into_iter()
            .filter_map(|m| self.clip_of[m])
            .collect()
    }
}

fn links_of(robot: &RobotModel, map: &LinkMap) -> (Vec<ClipLink>, String) {
    let (mut visuals, note) = visuals(robot, &map.drawn);
    visuals.resize_with(map.drawn.len(), Vec::new);
    let links = map
        .drawn
        .iter()
        .zip(visuals)
        .map(|(&m, visual)| {
            let l = &robot.links[m];
            let mut shapes = Vec::new();
            for (pose, s) in &l.shapes {
                clip_shapes(pose, s, &mut shapes);
            }
            ClipLink {
                name: l.name.clone(),
                pad: robot.gripper.pads.contains(&m),
                shapes,
                visual,
            }
        })
        .collect();
    (links, note)
}

/// The frames of a simulated trial from its trace.
fn frames_of(robot: &RobotModel, map: &LinkMap, cyl: &Cylinder, samples: &[StepSample]) -> Frames {
    let mut f = Frames::default();
    let c0 = cyl.center;
    for s in samples {
        f.step.push(s.step);
        let poses = robot.link_poses_measured(&s.q, s.fingers[0], s.fingers[1]);
        f.links
            .push(map.drawn.iter().flat_map(|&m| pose7(&poses[m])).collect());
        f.cylinder.push(pose7(&s.cylinder));
        let at = CylinderAt::new(&s.cylinder, cyl.radius, cyl.height);
        let pad = |k: usize| {
            let l = robot.gripper.pads[k];
            round(
                at.distance(robot, l, &poses[l]).unwrap_or(f64::NAN) * 1000.0,
                1,
            )
        };
        f.pads.push([pad(0), pad(1)]);
        let c = Point3::from(s.cylinder.translation.vector);
        let axis = s.cylinder.rotation * Vector3::y();
        f.shift.push(round((c - c0).norm() * 1000.0, 2));
        f.tilt.push(round(axis.angle(&cyl.axis).to_degrees(), 2));
        f.lift.push(round((c.z - c0.z) * 1000.0, 2));
    }
    f
}

fn phases_of(samples: &[StepSample]) -> Vec<PhaseSpan> {
    let mut out: Vec<PhaseSpan> = Vec::new();
    for (i, s) in samples.iter().enumerate() {
        match out.last_mut() {
            Some(p) if p.name == s.phase => p.last = i,
            _ => out.push(PhaseSpan {
                name: s.phase,
                first: i,
                last: i,
            }),
        }
    }
    out
}

/// The model links a rejection blames.
fn blamed(robot: &RobotModel, c: &Culprit) -> Vec<usize> {
    match *c {
        Culprit::Link(i) => vec![i],
        Culprit::Pair(a, b) => vec![a, b],
        Culprit::Joint(Some(j)) => vec![robot.arm_joint_links[j]],
        Culprit::Joint(None) | Culprit::Residual { .. } => Vec::new(),
    }
}

fn candidates_of(
    ctx: &TrialContext,
    map: &LinkMap,
    cyl: &Cylinder,
    sw: &SweepResult,
) -> Vec<ClipCandidate> {
    let robot = &ctx.robot;
    let Ok(cands) = candidates_from_base(robot, cyl, &ctx.scene.sweep) else {
        return Vec::new();
    };
    let open = robot.gripper.open;
    cands
        .iter()
        .map(|c| {
            let z = c.rotation.matrix().column(2).into_owned();
            let mut out = ClipCandidate {
                index: c.index,
                kind: c.kind.as_str(),
                theta_deg: round(c.theta.to_degrees(), 2),
                standoff: c.standoff,
                tcp: [
                    round(c.position.x, 4),
                    round(c.position.y, 4),
                    round(c.position.z, 4),
                ],
                ee_z: [round(z.x, 4), round(z.y, 4), round(z.z, 4)],
                status: "untried",
                text: String::new(),
                pose: "",
                links: Vec::new(),
                culprit_links: Vec::new(),
            };
            if let Some(r) = sw.log.iter().find(|r| r.index == c.index) {
                out.status = "rejected";
                out.text = candidate_text(robot, r);
                out.pose = if r.at_grasp { "grasp" } else { "pre-grasp" };
                out.links = map.poses(robot, &r.q, open);
                out.culprit_links = map.clip(blamed(robot, &r.culprit));
            } else if let Some(a) = sw
                .accepted
                .as_ref()
                .filter(|a| a.candidate.index == c.index)
            {
                out.status = "accepted";
                out.pose = "pre-grasp";
                out.links = map.poses(robot, &a.pre.q, open);
            }
            out
        })
        .collect()
}

/// The model links to blame for a simulated outcome: the link that touched a knocked or
/// unreached cylinder, the pads that missed, the pad a dropped cylinder left first.
fn outcome_links(ctx: &TrialContext, detail: &TrialDetail) -> Vec<usize> {
    use crate::outcome::Outcome;
    let Some(d) = &detail.dynamic else {
        return Vec::new();
    };
    let (ev, robot) = (&d.evidence, &ctx.robot);
    let pads = robot.gripper.pads;
    let contact = ctx.scene.outcome.contact_distance;
    match detail.record.outcome {
        Outcome::Knocked | Outcome::Unreached => ev
            .first_touch
            .as_ref()
            .and_then(|t| touching_link(robot, &detail.cylinder, t))
            .into_iter()
            .collect(),
        Outcome::Missed => far_pads(ev, contact).iter().map(|&k| pads[k]).collect(),
        Outcome::Dropped => lost_pad(ev).map(|k| pads[k]).into_iter().collect(),
        _ => Vec::new(),
    }
}

/// The seed's circle at the primary standoff, 72 points.
fn circle_of(cyl: &Cylinder, standoff: f64) -> Vec<[f64; 3]> {
    let Ok(b) = seed::basis(cyl.axis.into_inner()) else {
        return Vec::new();
    };
    (0..72)
        .map(|i| {
            let t = i as f64 * std::f64::consts::TAU / 72.0;
            let p = seed::circle_point(&cyl.center, &b, t, standoff);
            [round(p.x, 4), round(p.y, 4), round(p.z, 4)]
        })
        .collect()
}

/// What the clip of trial `detail` shows. `samples` is its trace (empty for a trial that was
/// not simulated); `replay` the command that re-runs it.
pub fn clip_data(
    ctx: &TrialContext,
    detail: &TrialDetail,
    samples: &[StepSample],
    replay: String,
) -> ClipData {
    let robot = &ctx.robot;
    let scene = &ctx.scene;
    let map = LinkMap::new(robot);
    let cyl = &detail.cylinder;
    let r = &detail.record;
    let decided = detail
        .dynamic
        .as_ref()
        .map_or(0, |d| d.evidence.decided_step);
    let decided_frame = samples
        .iter()
        .position(|s| s.step >= decided)
        .unwrap_or(samples.len().saturating_sub(1));
    let start = Isometry3::from_parts(
        cyl.center.coords.into(),
        crate::geometry::cylinder_rotation(&cyl.axis),
    );
    let t = &scene.table;
    let thr = &scene.outcome;
    let (links, visual_note) = links_of(robot, &map);
    ClipData {
        title: format!("{} trial {}: {}", scene.name, r.trial, r.outcome.as_str()),
        scene: scene.name.clone(),
        mode: ctx.mode().as_str(),
        seed: ctx.seed,
        trial: r.trial,
        outcome: r.outcome.as_str(),
        culprit: r.culprit.clone(),
        replay,
        dt: scene.physics.dt,
        knock_shift_mm: thr.knock_shift * 1000.0,
        knock_tilt_deg: thr.knock_tilt_deg,
        lift_min_mm: thr.lift_min * 1000.0,
        contact_mm: thr.contact_distance * 1000.0,
        table: [t.size[0], t.size[1], t.center[0], t.center[1], t.thickness],
        cylinder: [cyl.radius, cyl.height],
        cylinder_start: pose7(&start),
        circle: circle_of(cyl, scene.sweep.standoff),
        links,
        visual_note,
        home: map.poses(robot, &robot.home, robot.gripper.open),
        frames: frames_of(robot, &map, cyl, samples),
        phases: phases_of(samples),
        decided_frame,
        culprit_links: map.clip(outcome_links(ctx, detail)),
        candidates: candidates_of(ctx, &map, cyl, &detail.sweep),
    }
}
