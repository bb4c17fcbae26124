//! Candidate acceptance with parry (SPEC §2.3): clearance of the arm against the table, the
//! cylinder and itself at a configuration, with a margin.

use nalgebra::{Isometry3, Translation3};
use parry3d::bounding_volume::{Aabb, BoundingVolume};
use parry3d::math::Pose;
use parry3d::query;
use parry3d::shape::SharedShape;
use serde::{Deserialize, Serialize};

use crate::geometry::to_pose;
use crate::grasp::sampling::{Cylinder, TableConfig};
use crate::robot::model::{Drive, RobotModel};
use crate::validate::non_negative;

/// Candidate acceptance (SPEC §2.3).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct AcceptanceConfig {
    /// Collision clearance margin, metres: closer than this counts as a collision.
    pub margin: f64,
    /// Check every pair of non-adjacent arm links.
    pub self_collision: bool,
}

impl AcceptanceConfig {
    /// Checks the margin; messages name `acceptance.*`.
    pub fn validate(&self) -> Result<(), String> {
        non_negative("acceptance.margin", self.margin)
    }
}

/// Why a candidate was rejected (the order is the order of the checks).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Rejection {
    /// IK did not converge.
    Ik,
    /// IK converges only outside the joint limits.
    Limits,
    /// The arm comes within the margin of the table.
    Table,
    /// The arm comes within the margin of the cylinder.
    Cylinder,
    /// Two non-adjacent links come within the margin of each other.
    #[serde(rename = "self")]
    SelfCollision,
}

impl Rejection {
    /// All reasons, in check order.
    pub const ALL: [Rejection; 5] = [
        Rejection::Ik,
        Rejection::Limits,
        Rejection::Table,
        Rejection::Cylinder,
        Rejection::SelfCollision,
    ];

    /// The name used in CSV columns (`reject_<name>`) and summaries.
    pub fn as_str(self) -> &'static str {
        match self {
            Rejection::Ik => "ik",
            Rejection::Limits => "limits",
            Rejection::Table => "table",
            Rejection::Cylinder => "cylinder",
            Rejection::SelfCollision => "self",
        }
    }
}

/// Where a candidate was rejected (model link and arm joint indices).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum Culprit {
    /// The link that came within the margin of the table or the cylinder.
    Link(usize),
    /// The two links within the margin of each other.
    Pair(usize, usize),
    /// The arm joint (index in `robot.arm_joints`) farthest outside its limits in the
    /// solution IK finds without them.
    Joint(usize),
}

/// The static obstacles of one trial as parry shapes.
pub struct Obstacles {
    table_pose: Pose,
    table: SharedShape,
    cylinder_pose: Pose,
    cylinder: SharedShape,
}

/// Pose of a Y-up Rapier/parry cylinder whose axis is `axis` and centroid `center`.
pub fn cylinder_pose(cyl: &Cylinder) -> Isometry3<f64> {
    Isometry3::from_parts(
        Translation3::from(cyl.center.coords),
        crate::geometry::y_onto(&cyl.axis),
    )
}

/// Pose of the table box's centre.
pub fn table_pose(t: &TableConfig) -> Isometry3<f64> {
    Isometry3::translation(t.center[0], t.center[1], -t.thickness / 2.0)
}

impl Obstacles {
    /// Builds the table and cylinder shapes.
    pub fn new(table: &TableConfig, cyl: &Cylinder) -> Self {
        Obstacles {
            table_pose: to_pose(&table_pose(table)),
            table: SharedShape::cuboid(
                (table.size[0] / 2.0) as f32,
                (table.size[1] / 2.0) as f32,
                (table.thickness / 2.0) as f32,
            ),
            cylinder_pose: to_pose(&cylinder_pose(cyl)),
            cylinder: SharedShape::cylinder((cyl.height / 2.0) as f32, cyl.radius as f32),
        }
    }
}

/// Whether two shapes are closer than `margin`. Uses `query::distance` (GJK): parry 0.31's
/// `query::contact` with a prediction can return a contact whose distance exceeds the
/// prediction (a capsule against a cylinder: 9.7 mm reported at an 8.2 mm gap, 5 mm asked).
/// An unsupported pair is treated as a collision: never accept what cannot be checked.
fn near(p1: &Pose, s1: &SharedShape, p2: &Pose, s2: &SharedShape, margin: f32) -> bool {
    query::distance(p1, s1.as_ref(), p2, s2.as_ref()).map_or(true, |d| d.distance < margin)
}

/// Which links move relative to the base (their path to the root has a driven joint).
/// The fixed base links stand on the table by construction and are not checked against it.
pub fn moving_links(robot: &RobotModel) -> Vec<bool> {
    let mut moving = vec![false; robot.links.len()];
    for (i, l) in robot.links.iter().enumerate() {
        moving[i] = l.drive != Drive::None || l.parent.is_some_and(|p| moving[p]);
    }
    moving
}

/// Clearance checks of one configuration, in the order table → cylinder → self.
pub struct Checker<'a> {
    robot: &'a RobotModel,
    moving: Vec<bool>,
    margin: f32,
    self_collision: bool,
}

impl<'a> Checker<'a> {
    /// A checker for `robot` with clearance `margin` (metres).
    pub fn new(robot: &'a RobotModel, margin: f64, self_collision: bool) -> Self {
        Checker {
            robot,
            moving: moving_links(robot),
            margin: margin as f32,
            self_collision,
        }
    }

    /// The first failed check at arm configuration `q` with fingers at `finger`, if any.
    pub fn check(&self, q: &[f64], finger: f64, obs: &Obstacles) -> Option<Rejection> {
        self.first_failure(q, finger, obs).map(|(r, _)| r)
    }

    /// [`Self::check`] with where it failed: the link that comes within the margin of the
    /// table or the cylinder (the first in link order), or the self-collision pair.
    ///
    /// Every shape's world AABB, loosened by half the margin, prefilters the exact GJK
    /// distance: two loosened boxes that do not overlap are more than the margin apart.
    pub fn first_failure(
        &self,
        q: &[f64],
        finger: f64,
        obs: &Obstacles,
    ) -> Option<(Rejection, Culprit)> {
        let half = self.margin / 2.0;
        let links = &self.robot.links;
        let mut shapes: Vec<Vec<(Pose, Aabb)>> = Vec::with_capacity(links.len());
        let mut link_boxes: Vec<Option<Aabb>> = Vec::with_capacity(links.len());
        for (p, l) in self.robot.link_poses(q, finger).iter().zip(links) {
            let lp = to_pose(p);
            let placed: Vec<(Pose, Aabb)> = l
                .shapes
                .iter()
                .map(|(local, s)| {
                    let pose = lp * *local;
                    (pose, s.compute_aabb(&pose).loosened(half))
                })
                .collect();
            link_boxes.push(placed.iter().map(|(_, b)| *b).reduce(|a, b| a.merged(&b)));
            shapes.push(placed);
        }
        let obstacle =
            |pose: &Pose, shape: &SharedShape| (*pose, shape.compute_aabb(pose).loosened(half));
        let (table_pose, table_box) = obstacle(&obs.table_pose, &obs.table);
        let (cyl_pose, cyl_box) = obstacle(&obs.cylinder_pose, &obs.cylinder);
        let hits = |i: usize, pose: &Pose, bx: &Aabb, shape: &SharedShape| {
            link_boxes[i].is_some_and(|lb| lb.intersects(bx))
                && links[i]
                    .shapes
                    .iter()
                    .zip(&shapes[i])
                    .any(|((_, s), (p, b))| {
                        b.intersects(bx) && near(p, s, pose, shape, self.margin)
                    })
        };
        if let Some(i) = (0..links.len())
            .find(|&i| self.moving[i] && hits(i, &table_pose, &table_box, &obs.table))
        {
            return Some((Rejection::Table, Culprit::Link(i)));
        }
        if let Some(i) = (0..links.len()).find(|&i| hits(i, &cyl_pose, &cyl_box, &obs.cylinder)) {
            return Some((Rejection::Cylinder, Culprit::Link(i)));
        }
        if self.self_collision {
            for &(a, b) in &self.robot.self_pairs {
                let (Some(ba), Some(bb)) = (link_boxes[a], link_boxes[b]) else {
                    continue;
                };
                if !ba.intersects(&bb) {
                    continue;
                }
                for ((_, sa), (pa, xa)) in links[a].shapes.iter().zip(&shapes[a]) {
                    if !xa.intersects(&bb) {
                        continue;
                    }
                    for ((_, sb), (pb, xb)) in links[b].shapes.iter().zip(&shapes[b]) {
                        if xa.intersects(xb) && near(pa, sa, pb, sb, self.margin) {
                            return Some((Rejection::SelfCollision, Culprit::Pair(a, b)));
                        }
                    }
                }
            }
        }
        None
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rapier3d::math::Vector;

    /// Guards the switch from `query::contact` to `query::distance`: a capsule pad 7 mm from
    /// a cylinder is clear at a 5 mm margin and near at a 10 mm margin.
    #[test]
    fn capsule_near_cylinder_is_judged_by_its_true_distance() {
        let cyl = SharedShape::cylinder(0.06, 0.03);
        let pad = SharedShape::capsule_x(0.007, 0.006);
        // parry cylinders are y-up: the pad (axis x) sits 7 mm off the side, along z.
        let pad_pose = Pose::from_translation(Vector::new(0.0, 0.0, 0.03 + 0.007 + 0.006));
        let cyl_pose = Pose::IDENTITY;
        let d = query::distance(&pad_pose, pad.as_ref(), &cyl_pose, cyl.as_ref())
            .unwrap()
            .distance;
        assert!((d - 0.007).abs() < 2e-4, "distance {d}");
        assert!(!near(&pad_pose, &pad, &cyl_pose, &cyl, 0.005));
        assert!(near(&pad_pose, &pad, &cyl_pose, &cyl, 0.010));
    }
}
