//! What `grasp-harness robot` says about the TCP ([`GraspFrame`]): a report section with
//! the closing direction, the depth and the suggested TCP to paste, and one problem line
//! each for a TCP turned from the seed's grasp frame and a TCP too shallow for the largest
//! cylinder, each naming the `robot.tcp_rpy` or `robot.tcp_offset` that fixes it.

use nalgebra::Vector3;

use crate::robot::grasp_frame::{round_to, toml_array, GraspFrame, TcpNeeds, DEPTH_SLACK};
use crate::robot::inspect::{deg, mm};
use crate::robot::model::RobotModel;

/// The grasp-frame section of the report and its problems (without `problem: `).
pub fn tcp_report(model: &RobotModel, needs: TcpNeeds) -> (String, Vec<String>) {
    let Some(f) = GraspFrame::of(model, &needs) else {
        let text = "grasp frame: not measured (the pads' centres coincide, the palm lies on their line, or no ray between the pads meets both)\n";
        return (text.into(), Vec::new());
    };
    let mut problems = Vec::new();
    if f.turned() {
        problems.push(turned_problem(&f));
    } else if let Some(p) = depth_problem(model, &f, needs) {
        problems.push(p);
    }
    (section(model, &f, needs), problems)
}

/// The section: closing direction, out of the gripper, depth, suggestion.
fn section(model: &RobotModel, f: &GraspFrame, needs: TcpNeeds) -> String {
    let mut s = format!(
        "grasp frame (arm at home, gripper open; the seed closes the pads along TCP y with TCP z pointing out of the gripper):\n  the pads close along TCP {} ({} deg from TCP y); TCP z is {} deg from out of the gripper\n",
        f.closing_axis,
        deg(f.closing_off_y),
        deg(f.outward_off_z)
    );
    s.push_str(&match &f.depth {
        _ if f.turned() => "  depth: not measured (the TCP is turned)\n".into(),
        Some(d) => format!(
            "  depth: `{}` is {} from the cylinder's axis at the grasp (TCP x, cylinder.height.max long; needed > {}: cylinder.radius.max + acceptance.margin)\n",
            model.links[d.link].name,
            mm(d.distance),
            mm(needs.depth())
        ),
        None => "  depth: no gripper shape near the cylinder's axis at the grasp\n".into(),
    });
    let g = &f.suggestion;
    let how = if g.moved_out > 0.0 {
        format!(
            "the pad-face midpoint at the open width, moved out {} to clear the palm by {}",
            mm(g.moved_out),
            mm(needs.depth() + DEPTH_SLACK)
        )
    } else {
        "the pad-face midpoint at the open width".into()
    };
    s.push_str(&format!(
        "suggested TCP ({how}); paste into [robot]:\n  tcp_offset = {}\n  tcp_rpy = {}\n",
        toml_array(&g.offset),
        toml_array(&g.rpy)
    ));
    if !g.on_faces {
        s.push_str(&format!(
            "  (beyond the pad faces, which reach {} past their midpoint: no TCP on them clears cylinders of radius {})\n",
            mm(f.geometry.face_reach),
            needs.radius_max
        ));
    }
    s
}

/// The TCP is turned 90° or 180° (or anything beyond [`crate::robot::grasp_frame::MAX_TURN_DEG`]).
fn turned_problem(f: &GraspFrame) -> String {
    format!(
        "the TCP is turned from the seed's grasp frame: the pads close along TCP {} ({} deg from TCP y) and TCP z is {} deg from the direction out of the gripper between the pads (eq. 8 closes them along TCP y, z pointing out); set robot.tcp_rpy = {} (and robot.tcp_offset = {}, the suggested TCP)",
        f.closing_axis,
        deg(f.closing_off_y),
        deg(f.outward_off_z),
        toml_array(&f.suggestion.rpy),
        toml_array(&f.suggestion.offset)
    )
}

/// The palm is closer behind the TCP than the largest cylinder's radius plus the margin.
fn depth_problem(model: &RobotModel, f: &GraspFrame, needs: TcpNeeds) -> Option<String> {
    let d = f.depth.as_ref().filter(|d| d.distance <= needs.depth())?;
    let head = format!(
        "the TCP is too shallow: `{}` is {} from the cylinder's axis at the grasp (TCP x through the TCP), not more than cylinder.radius.max + acceptance.margin = {}, so cylinders of radius above {} will hit it",
        model.links[d.link].name,
        mm(d.distance),
        mm(needs.depth()),
        mm(d.distance - needs.margin)
    );
    let Some(m) = f.clearing else {
        let fits = d.distance + f.room.max(0.0) - needs.margin - DEPTH_SLACK;
        return Some(format!(
            "{head}; no TCP on the pad faces clears it (they reach {} beyond this TCP): reduce cylinder.radius.max to at most {:.4}, or see the suggested TCP",
            mm(f.room.max(0.0)),
            fits.max(0.0)
        ));
    };
    let o = &model.tcp_offset;
    let moved = o.translation.vector + o.rotation * Vector3::z() * m;
    let offset = [moved.x, moved.y, moved.z].map(|v| round_to(v, 1e-4));
    Some(format!(
        "{head}; robot.tcp_offset = {} ({} farther out along TCP z) clears it",
        toml_array(&offset),
        mm(m)
    ))
}
