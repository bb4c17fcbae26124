//! Checks every number the harness (and rapier3d-urdf) reads from a URDF: joint origins,
//! axes, limits, dynamics and mimics; link inertials; collision origins, geometry sizes,
//! mesh scales and mesh vertices. A bad value is an error naming the link or joint and the
//! element, never a NaN that reaches kinematics or a negative radius that panics in parry.
//! Visual elements are never used and not checked.

use std::path::Path;

use crate::validate::{finite, non_negative, positive};

type Check = std::result::Result<(), String>;

/// Checks every link and joint of `urdf` once (mesh paths already resolved); the message
/// names the link or joint and the element.
pub fn check_values(urdf: &urdf_rs::Robot) -> Check {
    for l in &urdf.links {
        check_link(l).map_err(|e| format!("link `{}`: {e}", l.name))?;
    }
    for j in &urdf.joints {
        check_joint(j).map_err(|e| format!("joint `{}`: {e}", j.name))?;
    }
    Ok(())
}

/// Each component of `v` is finite.
fn finite3(field: &str, v: &[f64; 3]) -> Check {
    v.iter().try_for_each(|x| finite(field, *x))
}

/// `p` is finite; `element` prefixes the field (empty, or ending in a space).
fn check_pose(element: &str, p: &urdf_rs::Pose) -> Check {
    finite3(&format!("{element}<origin xyz>"), &p.xyz)?;
    finite3(&format!("{element}<origin rpy>"), &p.rpy)
}

fn check_joint(j: &urdf_rs::Joint) -> Check {
    check_pose("", &j.origin)?;
    finite3("<axis xyz>", &j.axis.xyz)?;
    let l = &j.limit;
    finite("<limit lower>", l.lower)?;
    finite("<limit upper>", l.upper)?;
    if l.lower > l.upper {
        return Err(format!(
            "<limit>: lower {} is above upper {}",
            l.lower, l.upper
        ));
    }
    non_negative("<limit effort>", l.effort)?;
    non_negative("<limit velocity>", l.velocity)?;
    if let Some(d) = &j.dynamics {
        non_negative("<dynamics damping>", d.damping)?;
        non_negative("<dynamics friction>", d.friction)?;
    }
    if let Some(m) = &j.mimic {
        finite("<mimic multiplier>", m.multiplier.unwrap_or(1.0))?;
        finite("<mimic offset>", m.offset.unwrap_or(0.0))?;
    }
    Ok(())
}

fn check_link(l: &urdf_rs::Link) -> Check {
    let inr = &l.inertial;
    check_pose("<inertial> ", &inr.origin)?;
    non_negative("<inertial mass>", inr.mass.value)?;
    let i = &inr.inertia;
    let diagonal = [("ixx", i.ixx), ("iyy", i.iyy), ("izz", i.izz)];
    for (name, v) in diagonal
        .iter()
        .chain(&[("ixy", i.ixy), ("ixz", i.ixz), ("iyz", i.iyz)])
    {
        finite(&format!("<inertia {name}>"), *v)?;
    }
    if inr.mass.value > 0.0 {
        for (name, v) in diagonal {
            non_negative(&format!("<inertia {name}> (mass > 0)"), v)?;
        }
    }
    for (k, c) in l.collision.iter().enumerate() {
        let element = format!("<collision> #{k}");
        check_pose(&format!("{element} "), &c.origin)?;
        check_collision_geometry(&element, &c.geometry)?;
    }
    Ok(())
}

/// Sizes are finite and > 0; a mesh has a finite, non-zero scale and finite vertices.
fn check_collision_geometry(element: &str, g: &urdf_rs::Geometry) -> Check {
    use urdf_rs::Geometry as G;
    let f = |what: &str| format!("{element} <{what}>");
    match g {
        G::Box { size } => size.iter().try_for_each(|v| positive(&f("box size"), *v)),
        G::Cylinder { radius, length } => {
            positive(&f("cylinder radius"), *radius)?;
            positive(&f("cylinder length"), *length)
        }
        G::Capsule { radius, length } => {
            positive(&f("capsule radius"), *radius)?;
            positive(&f("capsule length"), *length)
        }
        G::Sphere { radius } => positive(&f("sphere radius"), *radius),
        G::Mesh { filename, scale } => {
            let field = f(&format!("mesh `{filename}` scale"));
            for v in scale.as_ref().map(|s| s.0).unwrap_or([1.0; 3]) {
                finite(&field, v)?;
                if v == 0.0 {
                    return Err(format!("{field}: must not be 0"));
                }
            }
            check_mesh_file(Path::new(filename))
                .map_err(|e| format!("{} `{filename}`: {e}", f("mesh")))
        }
    }
}

/// A Wavefront OBJ collision mesh is readable and has at least one vertex, all finite
/// (NaN vertices must never reach parry's convex hull). Other formats are left to the mesh
/// loader; a mesh it cannot turn into a shape is caught when the shapes are built.
fn check_mesh_file(file: &Path) -> Check {
    let is_obj = file
        .extension()
        .is_some_and(|e| e.eq_ignore_ascii_case("obj"));
    if !is_obj {
        return Ok(());
    }
    let bytes = crate::read::bytes(file, crate::read::MESH_LIMIT, "mesh files")
        .map_err(|e| format!("cannot be read: {e}"))?;
    let text = String::from_utf8_lossy(&bytes);
    let mut vertices = 0usize;
    for (n, line) in text.lines().enumerate() {
        let mut words = line.split_whitespace();
        if words.next() != Some("v") {
            continue;
        }
        let xyz: Vec<f64> = words.take(3).filter_map(|w| w.parse().ok()).collect();
        if xyz.len() != 3 || xyz.iter().any(|v| !v.is_finite()) {
            return Err(format!(
                "line {}: vertex `{}` is not three finite numbers",
                n + 1,
                line.trim()
            ));
        }
        vertices += 1;
    }
    if vertices == 0 {
        return Err("no vertices (empty or not a Wavefront OBJ mesh)".into());
    }
    Ok(())
}
