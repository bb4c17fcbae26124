//! What a user checks first about a scene's robot (`grasp-harness robot`): the chain from
//! base to TCP with joint types, axes and limits, the home configuration and its TCP pose,
//! the gripper's drive and followers with the widths derived from the pads, the colliders
//! of every link, the self-collision pairs, and the problems found.
//!
//! Computed from a loaded [`RobotModel`] and the scene numbers it needs, given as plain
//! arguments (this module reads no scene). The checks are the ones a run would trip over
//! later, stated where they are computed: [`home_contacts`], [`TcpBetweenPads::holds`], and
//! the home TCP above the table top (z ≥ 0).

use nalgebra::{Isometry3, Point3, Vector3};
use parry3d::shape::ShapeType;

use crate::robot::facts::{ChainLink, Follower, GripperFacts, LinkColliders, Pose, RobotFacts};
use crate::robot::grasp_frame::pad_centre;
use crate::robot::model::{shapes_closer, Drive, JointKind, JointLimits, LinkModel, RobotModel};

/// The report of `grasp-harness robot`: readable text and the same as data, with the
/// problems found.
#[derive(Debug, Clone, Default)]
pub struct RobotReport {
    /// Aligned text for stdout (sections: chain, home, gripper, colliders, self-collision).
    pub text: String,
    /// What the text states, as data; its `problems` (one line each, without the
    /// `problem: ` prefix) and `warnings` (of `--preview`, without the `warning: ` prefix;
    /// they do not change the exit code) are the command's stderr lines.
    pub facts: RobotFacts,
}

/// Where the TCP lies relative to the pads with the gripper at `gripper.open` (arm at home).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TcpBetweenPads {
    /// The TCP's projection onto the line from the first pad's centre to the second's, as a
    /// fraction of their distance (0 at the first, 1 at the second; NaN if they coincide).
    /// A pad's centre is the centre of its collision shapes' bounding box in its link frame.
    pub along: f64,
    /// The TCP's distance from that line, metres.
    pub off_line: f64,
    /// The bound on `off_line`: half the opening, metres.
    pub half_opening: f64,
}

impl TcpBetweenPads {
    /// Measures it on `model`.
    pub fn of(model: &RobotModel) -> Self {
        let poses = model.link_poses(&model.home, model.gripper.open);
        let [a, b] = model
            .gripper
            .pads
            .map(|l| pad_centre(&model.links[l], &poses[l]));
        let tcp = Point3::from(model.tcp_pose(&model.home).translation.vector);
        let d = b - a;
        let along = (tcp - a).dot(&d) / d.norm_squared();
        TcpBetweenPads {
            along,
            off_line: (tcp - (a + d * along)).norm(),
            half_opening: model.gripper.opening / 2.0,
        }
    }

    /// The rule: the TCP is between the pads iff its projection lies between the pad
    /// centres (0 ≤ `along` ≤ 1) and it is closer to their line than half the opening.
    pub fn holds(&self) -> bool {
        (0.0..=1.0).contains(&self.along) && self.off_line < self.half_opening
    }
}

/// The checked self-collision pairs closer than `margin` at home with the gripper open.
pub fn home_contacts(model: &RobotModel, margin: f64) -> Vec<(usize, usize)> {
    let poses = model.link_poses(&model.home, model.gripper.open);
    let l = &model.links;
    model
        .self_pairs
        .iter()
        .copied()
        .filter(|&(a, b)| shapes_closer(&l[a], &poses[a], &l[b], &poses[b], margin))
        .collect()
}

/// The report of `model` whose self-collision pairs were filtered with
/// [`RobotModel::skip_touching_gripper_pairs`]; `margin` is the scene's
/// `acceptance.margin` (metres).
pub fn inspect(model: &RobotModel, margin: f64) -> RobotReport {
    let contacts = home_contacts(model, margin);
    let between = TcpBetweenPads::of(model);
    let text = [
        chain_section(model),
        home_section(model),
        gripper_section(model, &between),
        collider_section(model),
        pair_section(model, &contacts, margin),
    ]
    .join("\n");
    RobotReport {
        text,
        facts: RobotFacts {
            problems: problems(model, &contacts, &between, margin),
            ..facts(model, &contacts, &between)
        },
    }
}

/// The report's facts (problems and warnings left empty).
fn facts(model: &RobotModel, contacts: &[(usize, usize)], between: &TcpBetweenPads) -> RobotFacts {
    let names = |pairs: &[(usize, usize)]| -> Vec<[String; 2]> {
        pairs
            .iter()
            .map(|&(a, b)| [model.links[a].name.clone(), model.links[b].name.clone()])
            .collect()
    };
    let home_tcp = model.tcp_pose(&model.home);
    RobotFacts {
        dof: model.dof(),
        chain: model
            .chain
            .iter()
            .map(|&l| chain_link(model, &model.links[l]))
            .collect(),
        tcp_link: model.links[model.tcp_link].name.clone(),
        tcp_offset: model.tcp_offset.translation.vector.into(),
        home_tcp: pose_facts(&home_tcp),
        gripper: gripper_facts(model, between),
        colliders: model
            .links
            .iter()
            .filter(|l| !l.shapes.is_empty())
            .map(|l| {
                let kinds: Vec<ShapeType> = l.shapes.iter().map(|(_, s)| s.shape_type()).collect();
                LinkColliders {
                    link: l.name.clone(),
                    shapes: kinds.len(),
                    kinds: kind_counts(&kinds),
                }
            })
            .collect(),
        self_pairs_checked: model.self_pairs.len(),
        skipped_pairs: names(&model.gripper.skipped_pairs),
        srdf_pairs: names(&model.srdf_pairs),
        home_contacts: names(contacts),
        problems: Vec::new(),
        warnings: Vec::new(),
    }
}

/// One chain link as data (the row [`chain_row`] prints).
fn chain_link(model: &RobotModel, link: &LinkModel) -> ChainLink {
    let arm = match link.drive {
        Drive::Arm(i) => Some(i),
        _ => None,
    };
    ChainLink {
        link: link.name.clone(),
        joint: link.joint_name.clone(),
        kind: kind_name(link.kind).into(),
        arm_joint: arm,
        axis: (link.kind != JointKind::Fixed).then(|| link.axis.into_inner().into()),
        limits: arm.map(|i| [model.arm_limits[i].lower, model.arm_limits[i].upper]),
        home: arm.map(|i| model.home[i]),
    }
}

/// The gripper section as data.
fn gripper_facts(model: &RobotModel, between: &TcpBetweenPads) -> GripperFacts {
    let g = &model.gripper;
    let d = g.drive();
    GripperFacts {
        drive: d.name.clone(),
        kind: kind_name(d.kind).into(),
        open: g.open,
        closed: g.closed,
        limits: [d.limits.lower, d.limits.upper],
        followers: g.joints[1..]
            .iter()
            .map(|j| Follower {
                name: j.name.clone(),
                kind: kind_name(j.kind).into(),
                multiplier: j.mimic.multiplier,
                offset: j.mimic.offset,
            })
            .collect(),
        pads: g.pads.map(|l| model.links[l].name.clone()),
        open_width: g.opening,
        closed_width: g.closed_width,
        tcp_along: between.along,
        tcp_off_line: between.off_line,
    }
}

/// A pose as data: position, z-axis, roll-pitch-yaw in radians.
fn pose_facts(p: &Isometry3<f64>) -> Pose {
    let (r, pi, y) = p.rotation.euler_angles();
    Pose {
        position: p.translation.vector.into(),
        z_axis: (p.rotation * Vector3::z()).into(),
        rpy: [r, pi, y],
    }
}

/// The problems: home in self-collision, home TCP below the table top, TCP not between
/// the pads.
fn problems(
    model: &RobotModel,
    contacts: &[(usize, usize)],
    between: &TcpBetweenPads,
    margin: f64,
) -> Vec<String> {
    let mut out = Vec::new();
    if !contacts.is_empty() {
        out.push(format!(
            "home is in self-collision: {} closer than acceptance.margin ({}) with the gripper open (robot.home)",
            pair_names(model, contacts),
            mm(margin)
        ));
    }
    let z = model.tcp_pose(&model.home).translation.z;
    if z < 0.0 {
        out.push(format!(
            "the home TCP is below the table top: z = {} m < 0 (robot.home, robot.tcp_offset, robot.base_xyz)",
            num(z)
        ));
    }
    if !between.holds() {
        let [a, b] = model.gripper.pads.map(|l| model.links[l].name.as_str());
        out.push(format!(
            "the TCP is not between the pads with the gripper open: its projection onto the line from `{a}` to `{b}` (pad centres) is at {:.2} (needed 0..1) and it is {} off that line (needed < {}, half the opening); check robot.tcp_link and robot.tcp_offset",
            between.along,
            mm(between.off_line),
            mm(between.half_opening)
        ));
    }
    out
}

/// The chain from base to TCP, one row per link, then DOF, base and TCP frame.
fn chain_section(model: &RobotModel) -> String {
    let mut rows = vec![row(&[
        "", "link", "joint", "type", "axis", "limits", "home",
    ])];
    rows.extend(
        model
            .chain
            .iter()
            .map(|&l| chain_row(model, &model.links[l])),
    );
    let mut s = format!(
        "chain (base -> TCP), arm joints marked in order:\n{}",
        table(&rows)
    );
    s.push_str(&format!("DOF: {}\n", model.dof()));
    if let Some(base) = &model.base {
        s.push_str(&format!("base: {}\n", pose_text(base)));
    }
    let offset = &model.tcp_offset;
    s.push_str(&format!(
        "TCP: `{}` + offset {} m, rpy {} deg\n",
        model.links[model.tcp_link].name,
        vec3(&offset.translation.vector),
        rpy_deg(offset)
    ));
    s
}

/// One chain row: arm marker, link, joint, type, axis, limits, home value.
fn chain_row(model: &RobotModel, link: &LinkModel) -> Vec<String> {
    let arm = match link.drive {
        Drive::Arm(i) => Some(i),
        _ => None,
    };
    let moving = link.kind != JointKind::Fixed;
    vec![
        arm.map_or_else(String::new, |i| format!("arm {}", i + 1)),
        link.name.clone(),
        link.joint_name.clone().unwrap_or_else(|| "(root)".into()),
        kind_text(model, link),
        if moving {
            vec3(&link.axis)
        } else {
            String::new()
        },
        arm.map_or_else(String::new, |i| {
            limits_text(link.kind, &model.arm_limits[i])
        }),
        arm.map_or_else(String::new, |i| value_text(link.kind, model.home[i])),
    ]
}

/// The joint's type in the model, with the URDF's where an undriven joint is held at 0.
fn kind_text(model: &RobotModel, link: &LinkModel) -> String {
    let Some(j) = link.urdf_joint else {
        return String::new();
    };
    let urdf = format!("{:?}", model.urdf.joints[j].joint_type).to_lowercase();
    match link.kind {
        JointKind::Fixed if urdf != "fixed" => format!("fixed (URDF {urdf}, held at 0)"),
        k => kind_name(k).into(),
    }
}

/// The home TCP pose.
fn home_section(model: &RobotModel) -> String {
    format!("home TCP: {}\n", pose_text(&model.tcp_pose(&model.home)))
}

/// The drive, its followers, the widths and where the TCP is between the pads.
fn gripper_section(model: &RobotModel, between: &TcpBetweenPads) -> String {
    let g = &model.gripper;
    let d = g.drive();
    let mut s = format!(
        "gripper drive: `{}` {}, open {}, closed {}, limits {}\n",
        d.name,
        kind_name(d.kind),
        value_text(d.kind, g.open),
        value_text(d.kind, g.closed),
        limits_text(d.kind, &d.limits)
    );
    let mut rows = vec![row(&["follower", "type", "multiplier", "offset"])];
    rows.extend(g.joints[1..].iter().map(|j| {
        vec![
            j.name.clone(),
            kind_name(j.kind).into(),
            num(j.mimic.multiplier),
            num(j.mimic.offset),
        ]
    }));
    match rows.len() {
        1 => s.push_str("followers: none\n"),
        _ => s.push_str(&format!(
            "followers (value = multiplier * drive + offset):\n{}",
            table(&rows)
        )),
    }
    let [a, b] = g.pads.map(|l| model.links[l].name.as_str());
    s.push_str(&format!(
        "pads: `{a}`, `{b}`; open width {}, closed width {} (pad to pad, arm at home)\n",
        mm(g.opening),
        mm(g.closed_width)
    ));
    s.push_str(&format!(
        "TCP between the pads (open): at {:.2} along the pad-centre line (0..1), {} off it (< {})\n",
        between.along,
        mm(between.off_line),
        mm(between.half_opening)
    ));
    s
}

/// Collision shapes of every link that has any, counted by kind, and the total.
fn collider_section(model: &RobotModel) -> String {
    let mut rows = vec![row(&["link", "shapes", "kinds"])];
    let mut all = Vec::new();
    for link in model.links.iter().filter(|l| !l.shapes.is_empty()) {
        let kinds: Vec<ShapeType> = link.shapes.iter().map(|(_, s)| s.shape_type()).collect();
        rows.push(vec![
            link.name.clone(),
            kinds.len().to_string(),
            kind_counts(&kinds),
        ]);
        all.extend(kinds);
    }
    format!(
        "colliders:\n{}total: {} shapes on {} of {} links ({})\n",
        table(&rows),
        all.len(),
        rows.len() - 1,
        model.links.len(),
        kind_counts(&all)
    )
}

/// The pairs checked, the gripper pairs skipped, and the pairs touching at home.
fn pair_section(model: &RobotModel, contacts: &[(usize, usize)], margin: f64) -> String {
    let skipped = &model.gripper.skipped_pairs;
    let mut s = format!(
        "self-collision: {} pairs checked; {} skipped (touch within {} somewhere in the gripper's range, no arm joint between):\n",
        model.self_pairs.len(),
        skipped.len(),
        mm(margin)
    );
    let rows: Vec<Vec<String>> = skipped
        .iter()
        .map(|&(a, b)| vec![model.links[a].name.clone(), model.links[b].name.clone()])
        .collect();
    s.push_str(&table(&rows));
    if !model.srdf_pairs.is_empty() {
        s.push_str(&format!(
            "{} pairs disabled by robot.srdf (disable_collisions), never checked:\n",
            model.srdf_pairs.len()
        ));
        let rows: Vec<Vec<String>> = model
            .srdf_pairs
            .iter()
            .map(|&(a, b)| vec![model.links[a].name.clone(), model.links[b].name.clone()])
            .collect();
        s.push_str(&table(&rows));
    }
    s.push_str(&match contacts {
        [] => format!(
            "at home (gripper open): no checked pair closer than {}\n",
            mm(margin)
        ),
        c => format!("at home (gripper open): {}\n", pair_names(model, c)),
    });
    s
}

/// "`a`-`b`, `c`-`d`".
fn pair_names(model: &RobotModel, pairs: &[(usize, usize)]) -> String {
    let names: Vec<String> = pairs
        .iter()
        .map(|&(a, b)| format!("`{}`-`{}`", model.links[a].name, model.links[b].name))
        .collect();
    names.join(", ")
}

/// "2 cuboid, 1 capsule": counts by kind in order of first appearance.
fn kind_counts(kinds: &[ShapeType]) -> String {
    let mut counts: Vec<(ShapeType, usize)> = Vec::new();
    for &k in kinds {
        match counts.iter_mut().find(|(c, _)| *c == k) {
            Some((_, n)) => *n += 1,
            None => counts.push((k, 1)),
        }
    }
    let parts: Vec<String> = counts
        .iter()
        .map(|(k, n)| format!("{n} {}", shape_name(*k)))
        .collect();
    parts.join(", ")
}

/// A parry shape kind in words: `ConvexPolyhedron` → "convex polyhedron".
fn shape_name(k: ShapeType) -> String {
    match k {
        ShapeType::TriMesh => "triangle mesh".into(),
        ShapeType::HalfSpace => "half-space".into(),
        k => {
            let mut out = String::new();
            for c in format!("{k:?}").chars() {
                if c.is_uppercase() && !out.is_empty() {
                    out.push(' ');
                }
                out.extend(c.to_lowercase());
            }
            out
        }
    }
}

fn kind_name(k: JointKind) -> &'static str {
    match k {
        JointKind::Fixed => "fixed",
        JointKind::Revolute => "revolute",
        JointKind::Prismatic => "prismatic",
    }
}

/// Limits in the joint's unit (and degrees for a revolute joint).
fn limits_text(kind: JointKind, l: &JointLimits) -> String {
    match kind {
        JointKind::Revolute => format!(
            "[{}, {}] rad = [{}, {}] deg",
            num(l.lower),
            num(l.upper),
            deg(l.lower),
            deg(l.upper)
        ),
        _ => format!("[{}, {}] m", num(l.lower), num(l.upper)),
    }
}

/// A joint value in its unit (and degrees for a revolute joint).
fn value_text(kind: JointKind, v: f64) -> String {
    match kind {
        JointKind::Revolute => format!("{} rad ({} deg)", num(v), deg(v)),
        _ => format!("{} m", num(v)),
    }
}

/// Position, z-axis direction and roll-pitch-yaw of a pose.
pub(crate) fn pose_text(p: &Isometry3<f64>) -> String {
    format!(
        "position {} m, z-axis {}, rpy {} deg",
        vec3(&p.translation.vector),
        vec3(&(p.rotation * Vector3::z())),
        rpy_deg(p)
    )
}

/// URDF roll-pitch-yaw of a pose's rotation, degrees.
fn rpy_deg(p: &Isometry3<f64>) -> String {
    let (r, pi, y) = p.rotation.euler_angles();
    format!("({}, {}, {})", deg(r), deg(pi), deg(y))
}

pub(crate) fn vec3(v: &Vector3<f64>) -> String {
    format!("({}, {}, {})", num(v.x), num(v.y), num(v.z))
}

/// Up to 4 decimals, trailing zeros dropped, never "-0".
pub(crate) fn num(x: f64) -> String {
    trimmed(x, 4)
}

/// Radians as degrees, up to 1 decimal.
pub(crate) fn deg(x: f64) -> String {
    trimmed(x.to_degrees(), 1)
}

/// Metres as "80.0 mm".
pub(crate) fn mm(x: f64) -> String {
    format!("{:.1} mm", x * 1000.0)
}

fn trimmed(x: f64, decimals: usize) -> String {
    let s = format!("{x:.decimals$}");
    let s = if s.contains('.') {
        s.trim_end_matches('0').trim_end_matches('.').to_string()
    } else {
        s
    };
    if s == "-0" {
        "0".into()
    } else {
        s
    }
}

pub(crate) fn row(cells: &[&str]) -> Vec<String> {
    cells.iter().map(|c| c.to_string()).collect()
}

/// Rows as lines indented by two spaces, columns padded to their widest cell.
pub(crate) fn table(rows: &[Vec<String>]) -> String {
    let cols = rows.iter().map(Vec::len).max().unwrap_or(0);
    let width = |c: usize| {
        rows.iter()
            .filter_map(|r| r.get(c))
            .map(|s| s.chars().count())
            .max()
            .unwrap_or(0)
    };
    let widths: Vec<usize> = (0..cols).map(width).collect();
    let mut out = String::new();
    for r in rows {
        let cells: Vec<String> = r
            .iter()
            .zip(&widths)
            .map(|(cell, w)| format!("{cell:<w$}"))
            .collect();
        out.push_str(&format!("  {}\n", cells.join("  ").trim_end()));
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn numbers_read_well() {
        assert_eq!(num(-0.00001), "0");
        assert_eq!(num(0.105), "0.105");
        assert_eq!(num(2.0), "2");
        assert_eq!(deg(std::f64::consts::FRAC_PI_2), "90");
        assert_eq!(shape_name(ShapeType::ConvexPolyhedron), "convex polyhedron");
    }

    #[test]
    fn tables_align() {
        let t = table(&[row(&["a", "bb", "c"]), row(&["ccc", "d", ""])]);
        assert_eq!(t, "  a    bb  c\n  ccc  d\n");
    }
}
