//! Collision shapes (parry) as a clip draws them: primitives by their dimensions, hulls and
//! meshes as triangles, each with its pose in the link frame. Lengths are rounded to 0.1 mm.

use nalgebra::Isometry3;
use parry3d::math::Pose;
use parry3d::shape::SharedShape;
use serde::Serialize;

use crate::geometry::from_pose;

/// A number rounded to `digits` decimals (what a clip needs, and a smaller file).
pub fn round(x: f64, digits: i32) -> f64 {
    let s = 10f64.powi(digits);
    (x * s).round() / s
}

/// A pose as `[x, y, z, qx, qy, qz, qw]`: metres to 0.1 mm, the quaternion to 1e-4.
pub fn pose7(p: &Isometry3<f64>) -> [f64; 7] {
    let t = p.translation.vector;
    let q = p.rotation.quaternion();
    [
        round(t.x, 4),
        round(t.y, 4),
        round(t.z, 4),
        round(q.i, 4),
        round(q.j, 4),
        round(q.k, 4),
        round(q.w, 4),
    ]
}

/// One shape of a link, tagged by kind (`"k"`); `p` is its pose in the link frame. Cylinders
/// and capsules follow parry: a cylinder's axis is its local y, a capsule runs from `a` to `b`.
#[derive(Debug, Clone, Serialize)]
#[serde(tag = "k", rename_all = "lowercase")]
pub enum ClipShape {
    /// A box of half extents `h`.
    Box {
        /// Half extents, m.
        h: [f64; 3],
        /// Pose in the link frame.
        p: [f64; 7],
    },
    /// A sphere of radius `r`.
    Ball {
        /// Radius, m.
        r: f64,
        /// Pose in the link frame.
        p: [f64; 7],
    },
    /// A cylinder of radius `r` and half height `hh` along local y.
    Cylinder {
        /// Radius, m.
        r: f64,
        /// Half height, m.
        hh: f64,
        /// Pose in the link frame.
        p: [f64; 7],
    },
    /// A capsule of radius `r` around the segment `a`–`b`.
    Capsule {
        /// Radius, m.
        r: f64,
        /// Segment start, m.
        a: [f64; 3],
        /// Segment end, m.
        b: [f64; 3],
        /// Pose in the link frame.
        p: [f64; 7],
    },
    /// Triangles: vertices `v` (x, y, z flattened) and indices `i` (three per triangle).
    Mesh {
        /// Vertices, m.
        v: Vec<f64>,
        /// Triangle indices.
        i: Vec<u32>,
        /// Pose in the link frame.
        p: [f64; 7],
    },
}

fn point3(x: f32, y: f32, z: f32) -> [f64; 3] {
    [round(x as f64, 4), round(y as f64, 4), round(z as f64, 4)]
}

/// A triangle mesh from parry's vertex and index lists.
fn mesh(points: impl Iterator<Item = [f32; 3]>, tris: &[[u32; 3]], p: [f64; 7]) -> ClipShape {
    ClipShape::Mesh {
        v: points.flat_map(|[x, y, z]| point3(x, y, z)).collect(),
        i: tris.iter().flatten().copied().collect(),
        p,
    }
}

/// Appends the clip shapes of `shape` at `pose` (compounds flattened) to `out`.
pub fn clip_shapes(pose: &Pose, shape: &SharedShape, out: &mut Vec<ClipShape>) {
    let p = pose7(&from_pose(pose));
    if let Some(c) = shape.as_compound() {
        for (local, s) in c.shapes() {
            clip_shapes(&(*pose * *local), s, out);
        }
    } else if let Some(b) = shape.as_cuboid() {
        let h = b.half_extents;
        out.push(ClipShape::Box {
            h: point3(h.x, h.y, h.z),
            p,
        });
    } else if let Some(b) = shape.as_ball() {
        out.push(ClipShape::Ball {
            r: round(b.radius as f64, 4),
            p,
        });
    } else if let Some(c) = shape.as_cylinder() {
        out.push(ClipShape::Cylinder {
            r: round(c.radius as f64, 4),
            hh: round(c.half_height as f64, 4),
            p,
        });
    } else if let Some(c) = shape.as_capsule() {
        let (a, b) = (c.segment.a, c.segment.b);
        out.push(ClipShape::Capsule {
            r: round(c.radius as f64, 4),
            a: point3(a.x, a.y, a.z),
            b: point3(b.x, b.y, b.z),
            p,
        });
    } else if let Some(h) = shape.as_convex_polyhedron() {
        let (v, i) = h.to_trimesh();
        out.push(mesh(v.iter().map(|v| [v.x, v.y, v.z]), &i, p));
    } else if let Some(t) = shape.as_trimesh() {
        let v = t.vertices().iter().map(|v| [v.x, v.y, v.z]);
        out.push(mesh(v, t.indices(), p));
    } else {
        // Anything else is drawn as its bounding box.
        let b = shape.compute_local_aabb();
        let (c, h) = (b.center(), b.half_extents());
        let centre = Pose::from_translation(c);
        out.push(ClipShape::Box {
            h: point3(h.x, h.y, h.z),
            p: pose7(&from_pose(&(*pose * centre))),
        });
    }
}
