//! The one border between nalgebra f64 (kinematics, IK, grasp math) and Rapier/parry's
//! glam-based f32 geometry types, and between URDF geometry and parry shapes (built by
//! rapier3d-urdf, so clearance checks and physics see the same shapes).

use nalgebra::{Isometry3, Quaternion, Translation3, Unit, UnitQuaternion, Vector3};
use parry3d::math::{Pose, Rotation, Vector};
use parry3d::shape::SharedShape;
use rapier3d::geometry::MeshConverter;
use rapier3d_urdf::{UrdfLoaderOptions, UrdfRobot};

/// nalgebra f64 isometry → Rapier/parry pose.
pub fn to_pose(iso: &Isometry3<f64>) -> Pose {
    let t = iso.translation.vector;
    let q = iso.rotation.quaternion();
    Pose::from_parts(
        Vector::new(t.x as f32, t.y as f32, t.z as f32),
        Rotation::from_xyzw(q.i as f32, q.j as f32, q.k as f32, q.w as f32).normalize(),
    )
}

/// Rapier/parry pose → nalgebra f64 isometry.
pub fn from_pose(pose: &Pose) -> Isometry3<f64> {
    let t = pose.translation;
    let r = pose.rotation;
    Isometry3::from_parts(
        Translation3::new(t.x as f64, t.y as f64, t.z as f64),
        UnitQuaternion::from_quaternion(Quaternion::new(
            r.w as f64, r.x as f64, r.y as f64, r.z as f64,
        )),
    )
}

/// nalgebra f64 vector → Rapier vector.
pub fn to_vector(v: &Vector3<f64>) -> Vector {
    Vector::new(v.x as f32, v.y as f32, v.z as f32)
}

/// Rapier vector → nalgebra f64 vector.
pub fn from_vector(v: Vector) -> Vector3<f64> {
    Vector3::new(v.x as f64, v.y as f64, v.z as f64)
}

/// The rotation taking Rapier's cylinder axis (local +y) onto `axis`.
pub fn y_onto(axis: &Unit<Vector3<f64>>) -> UnitQuaternion<f64> {
    UnitQuaternion::rotation_between(&Vector3::y(), axis).unwrap_or_else(|| {
        // Antiparallel: any half turn about an axis perpendicular to y.
        UnitQuaternion::from_axis_angle(&Vector3::x_axis(), std::f64::consts::PI)
    })
}

/// The cylinder body's rotation: local y onto the axis and, when the axis is not vertical,
/// local +x (a prism face normal) straight down, so a lying prism rests on a face.
pub fn cylinder_rotation(axis: &Unit<Vector3<f64>>) -> UnitQuaternion<f64> {
    let down = -Vector3::z();
    let d = down - axis.dot(&down) * axis.into_inner();
    if d.norm() < 1e-6 {
        return y_onto(axis);
    }
    let x = d.normalize();
    let y = axis.into_inner();
    let z = x.cross(&y);
    UnitQuaternion::from_rotation_matrix(&nalgebra::Rotation3::from_matrix_unchecked(
        nalgebra::Matrix3::from_columns(&[x, y, z]),
    ))
}

/// Collision shapes per URDF link (URDF order) and per collision element of the link (in
/// its order), built by rapier3d-urdf so that the clearance checks and the physics world use
/// identical geometry. Meshes become convex hulls (a mesh file may hold several). An element
/// that produced no shape gets an empty list: the caller decides whether that is an error.
pub fn urdf_link_shapes(urdf: &urdf_rs::Robot) -> Vec<Vec<Vec<(Pose, SharedShape)>>> {
    urdf.links
        .iter()
        .map(|l| l.collision.iter().map(collision_shapes).collect())
        .collect()
}

/// The shapes rapier3d-urdf makes of one collision element, with their poses in the link
/// frame (it is loaded as the only element of a one-link robot).
fn collision_shapes(c: &urdf_rs::Collision) -> Vec<(Pose, SharedShape)> {
    let options = UrdfLoaderOptions {
        make_roots_fixed: true,
        squeeze_empty_fixed_links: false,
        mesh_converter: Some(MeshConverter::ConvexHull),
        ..Default::default()
    };
    let one = urdf_rs::Robot {
        name: String::new(),
        links: vec![urdf_rs::Link {
            name: "element".into(),
            inertial: Default::default(),
            visual: Vec::new(),
            collision: vec![c.clone()],
        }],
        joints: Vec::new(),
        materials: Vec::new(),
    };
    let robot = UrdfRobot::from_robot(&one, options, std::path::Path::new("/"));
    robot.links[0]
        .colliders
        .iter()
        .map(|c| (*c.collider.position(), c.collider.shared_shape().clone()))
        .collect()
}

/// Whether `shape` at `pose` has a finite bounding box with some extent along every axis
/// (not NaN-filled, not flat or empty).
pub fn is_solid(pose: &Pose, shape: &SharedShape) -> bool {
    let aabb = shape.compute_aabb(pose);
    let extent = aabb.maxs - aabb.mins;
    aabb.mins.is_finite() && aabb.maxs.is_finite() && extent.min_element() > 0.0
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn round_trip_keeps_pose_to_f32_precision() {
        let iso = Isometry3::new(Vector3::new(0.3, -0.2, 0.5), Vector3::new(0.4, -1.1, 2.0));
        let back = from_pose(&to_pose(&iso));
        assert!((back.translation.vector - iso.translation.vector).norm() < 1e-6);
        assert!(back.rotation.angle_to(&iso.rotation) < 1e-6);
        let p = nalgebra::Point3::new(0.1, 0.2, 0.3);
        let a = iso * p;
        let b = to_pose(&iso) * Vector::new(0.1, 0.2, 0.3);
        assert!((from_vector(b) - a.coords).norm() < 1e-6);
    }
}
