//! The seed's grasp frame on this gripper: whether the TCP is where and how the seed's
//! grasp expects it (`grasp-harness robot` reports it), and the TCP that would be.
//!
//! The seed puts the TCP on the cylinder's axis with TCP z pointing at it (the approach)
//! and TCP y along A × z (eq. 8), so the gripper must close its pads along TCP y, TCP z must
//! point out of the gripper between the pads, and the palm must lie farther behind the TCP
//! (along −z) than the largest cylinder's radius plus the clearance margin, or that cylinder
//! meets the palm before its axis reaches the TCP. All of it is measured with the arm at home
//! and the gripper at `gripper.open`, on the collision shapes the clearance checks use:
//! - the **closing direction** runs from the first pad's centre to the second's (a pad's
//!   centre: the centre of its shapes' bounding box);
//! - **out of the gripper** is the direction from the palm (the link where the two pads'
//!   chains meet: the centre of its shapes' bounding box, or its origin) to the midpoint of
//!   the pad centres, made perpendicular to the closing direction;
//! - the **pad faces**: rays from the line between the pads, one every 0.5 mm along "out",
//!   cast towards each pad; where the gap between the two hits is within 1 mm of its
//!   narrowest, the rays meet the faces that grip. Their middle is the **pad-face midpoint**;
//! - the **depth** of a TCP: a ray from it along −z to the first non-pad shape of the gripper
//!   (every shaped link with no arm joint between it and the TCP link).

use nalgebra::{
    Isometry3, Matrix3, Point3, Rotation3, Translation3, Unit, UnitQuaternion, Vector3,
};
use parry3d::bounding_volume::BoundingVolume;
use parry3d::math::Pose;
use parry3d::query::{self, Ray};
use parry3d::shape::Segment;

use crate::geometry::{from_vector, to_pose, to_vector};
use crate::robot::model::{LinkModel, RobotModel};

/// Largest angle, degrees, between the pads' closing direction and TCP ±y, or between "out
/// of the gripper" and TCP z, that is still the seed's frame (meshes are rarely symmetric).
pub const MAX_TURN_DEG: f64 = 20.0;

/// How much farther than `cylinder.radius.max + acceptance.margin` a suggested TCP lies from
/// the palm, metres (so that rounding the printed offset never makes it too shallow).
pub const DEPTH_SLACK: f64 = 0.001;

/// Step between the rays that find the pad faces, metres.
const FACE_STEP: f64 = 0.0005;

/// Rays within this much of the narrowest gap between the pads meet the pad faces, metres.
const FACE_BAND: f64 = 0.001;

/// The gripper's geometry in the world, arm at home and gripper open.
#[derive(Debug, Clone)]
pub struct GripperGeometry {
    /// Unit closing direction, first pad centre → second.
    pub closing: Unit<Vector3<f64>>,
    /// Unit direction out of the gripper between the pads (perpendicular to `closing`).
    pub outward: Unit<Vector3<f64>>,
    /// The pad-face midpoint.
    pub face_mid: Point3<f64>,
    /// How far the pad faces reach beyond `face_mid` along `outward`, metres.
    pub face_reach: f64,
}

/// Depth of a TCP: the first non-pad gripper shape along its −z.
#[derive(Debug, Clone, PartialEq)]
pub struct Depth {
    /// Distance from the TCP, metres.
    pub distance: f64,
    /// The link hit (model link index).
    pub link: usize,
}

/// The TCP a scene should use: `robot.tcp_offset` and `robot.tcp_rpy` in `robot.tcp_link`'s
/// frame, rounded for pasting.
#[derive(Debug, Clone, PartialEq)]
pub struct SuggestedTcp {
    /// `robot.tcp_offset`, metres.
    pub offset: [f64; 3],
    /// `robot.tcp_rpy`, radians.
    pub rpy: [f64; 3],
    /// How far it was moved out from the pad-face midpoint to clear the palm, metres.
    pub moved_out: f64,
    /// Whether it clears the palm on the pad faces (false: no TCP there does; it is then
    /// the end of the faces).
    pub on_faces: bool,
}

/// The cylinders and clearance a TCP must serve (scene numbers, metres).
#[derive(Debug, Clone, Copy)]
pub struct TcpNeeds {
    /// `cylinder.radius.max`.
    pub radius_max: f64,
    /// Half of `cylinder.height.max`: how far the cylinder reaches along its axis (TCP x)
    /// either side of the TCP.
    pub half_height: f64,
    /// `acceptance.margin`.
    pub margin: f64,
}

impl TcpNeeds {
    /// The depth a TCP must exceed: the radius plus the margin.
    pub fn depth(&self) -> f64 {
        self.radius_max + self.margin
    }
}

/// What `robot` reports about the TCP.
#[derive(Debug, Clone)]
pub struct GraspFrame {
    /// The geometry measured.
    pub geometry: GripperGeometry,
    /// Angle between the closing direction and TCP ±y, radians.
    pub closing_off_y: f64,
    /// The TCP axis (`x`, `y` or `z`) nearest the closing direction.
    pub closing_axis: char,
    /// Angle between "out of the gripper" and TCP +z, radians.
    pub outward_off_z: f64,
    /// The depth of the scene's TCP.
    pub depth: Option<Depth>,
    /// How far the scene's TCP must move out along its z to clear the palm by
    /// [`TcpNeeds::depth`] + [`DEPTH_SLACK`] and stay on the pad faces (None: no such move).
    pub clearing: Option<f64>,
    /// How far the pad faces reach beyond the scene's TCP along "out", metres.
    pub room: f64,
    /// The suggested TCP.
    pub suggestion: SuggestedTcp,
}

impl GraspFrame {
    /// Measures `model` for the cylinders of `needs`. None when the pads' geometry gives no
    /// frame (coincident pad centres, the palm on the pads' line, or no ray meeting both).
    pub fn of(model: &RobotModel, needs: &TcpNeeds) -> Option<Self> {
        let poses = model.link_poses(&model.home, model.gripper.open);
        let geometry = GripperGeometry::of(model, &poses)?;
        let tcp = model.tcp_pose(&model.home);
        let [y, z] = [Vector3::y(), Vector3::z()].map(|a| tcp.rotation * a);
        let at = Point3::from(tcp.translation.vector);
        let local = tcp.rotation.inverse() * geometry.closing.into_inner();
        let axis = (0..3).max_by(|&a, &b| local[a].abs().total_cmp(&local[b].abs()));
        let room = geometry.face_reach - (at - geometry.face_mid).dot(&geometry.outward);
        let need = (needs.half_height, needs.depth() + DEPTH_SLACK, room);
        Some(GraspFrame {
            closing_off_y: geometry.closing.dot(&y).abs().min(1.0).acos(),
            closing_axis: ['x', 'y', 'z'][axis.unwrap_or(1)],
            outward_off_z: geometry.outward.dot(&z).clamp(-1.0, 1.0).acos(),
            depth: depth(model, &poses, &tcp, needs.half_height),
            clearing: clearing_move(model, &poses, &tcp, need),
            room,
            suggestion: suggest(model, &poses, &geometry, needs),
            geometry,
        })
    }

    /// Whether the TCP is turned away from the seed's frame (by more than [`MAX_TURN_DEG`]).
    pub fn turned(&self) -> bool {
        let max = MAX_TURN_DEG.to_radians();
        self.closing_off_y > max || self.outward_off_z > max
    }
}

impl GripperGeometry {
    /// Measures it at link poses `poses`.
    fn of(model: &RobotModel, poses: &[Isometry3<f64>]) -> Option<Self> {
        let [pa, pb] = model.gripper.pads;
        let (a, b) = (
            pad_centre(&model.links[pa], &poses[pa]),
            pad_centre(&model.links[pb], &poses[pb]),
        );
        let closing = Unit::try_new(b - a, 1e-9)?;
        let mid = a + (b - a) / 2.0;
        let palm = palm_point(model, poses);
        let out = mid - palm;
        let outward = Unit::try_new(out - closing.into_inner() * out.dot(&closing), 1e-6)?;
        let (face_mid, face_reach) = pad_faces(model, poses, &mid, &closing, &outward)?;
        Some(GripperGeometry {
            closing,
            outward,
            face_mid,
            face_reach,
        })
    }
}

/// The centre of a link's collision shapes' bounding box (in its frame), placed at `pose`.
pub fn pad_centre(link: &LinkModel, pose: &Isometry3<f64>) -> Point3<f64> {
    let local = shapes_box(link).map_or_else(Vector3::zeros, |b| from_vector(b.center()));
    pose * Point3::from(local)
}

/// The bounding box of a link's shapes in its own frame.
fn shapes_box(link: &LinkModel) -> Option<parry3d::bounding_volume::Aabb> {
    link.shapes
        .iter()
        .map(|(p, s)| s.compute_aabb(p))
        .reduce(|a, b| a.merged(&b))
}

/// The palm: the link where the two pads' chains meet, at its shapes' centre (or origin).
fn palm_point(model: &RobotModel, poses: &[Isometry3<f64>]) -> Point3<f64> {
    let [pa, pb] = model.gripper.pads;
    let common = std::iter::successors(Some(pa), |&l| model.links[l].parent)
        .find(|&l| model.is_below(pb, l))
        .unwrap_or(pa);
    pad_centre(&model.links[common], &poses[common])
}

/// The pad-face midpoint and how far the faces reach beyond it along `outward`: rays from
/// `mid + h·outward` towards each pad, every [`FACE_STEP`] over the pads' extent.
fn pad_faces(
    model: &RobotModel,
    poses: &[Isometry3<f64>],
    mid: &Point3<f64>,
    closing: &Unit<Vector3<f64>>,
    outward: &Unit<Vector3<f64>>,
) -> Option<(Point3<f64>, f64)> {
    let [pa, pb] = model.gripper.pads;
    let (lo, hi) = [pa, pb]
        .iter()
        .flat_map(|&l| extent(&model.links[l], &poses[l], mid, outward))
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), (a, b)| {
            (lo.min(a), hi.max(b))
        });
    let reach = 2.0 * (hi - lo).max(0.0) + 1.0;
    let steps = ((hi - lo) / FACE_STEP).ceil().min(100_000.0) as usize;
    let hits: Vec<(f64, f64, f64)> = (0..=steps)
        .filter_map(|k| {
            let h = lo + k as f64 * FACE_STEP;
            let o = mid + outward.into_inner() * h;
            let to_b = cast(&model.links[pb], &poses[pb], &o, closing, reach)?;
            let to_a = cast(&model.links[pa], &poses[pa], &o, &-*closing, reach)?;
            Some((h, to_a, to_b))
        })
        .collect();
    let narrowest = hits.iter().map(|&(_, a, b)| a + b).reduce(f64::min)?;
    let face: Vec<&(f64, f64, f64)> = hits
        .iter()
        .filter(|&&(_, a, b)| a + b <= narrowest + FACE_BAND)
        .collect();
    let (first, last) = (face.first()?, face.last()?);
    let h = (first.0 + last.0) / 2.0;
    let centre = face
        .iter()
        .min_by(|x, y| (x.0 - h).abs().total_cmp(&(y.0 - h).abs()))?;
    let across = (centre.2 - centre.1) / 2.0;
    let point = mid + outward.into_inner() * h + closing.into_inner() * across;
    Some((point, last.0 - h))
}

/// The extent of a link's shapes along `dir` from `origin`: (least, greatest) coordinate
/// of its world bounding box's corners.
fn extent(
    link: &LinkModel,
    pose: &Isometry3<f64>,
    origin: &Point3<f64>,
    dir: &Unit<Vector3<f64>>,
) -> Option<(f64, f64)> {
    let p = to_pose(pose);
    link.shapes
        .iter()
        .map(|(l, s)| s.compute_aabb(&(p * *l)))
        .reduce(|a, b| a.merged(&b))
        .map(|b| {
            b.vertices()
                .iter()
                .map(|v| (from_vector(*v) - origin.coords).dot(dir))
                .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), c| {
                    (lo.min(c), hi.max(c))
                })
        })
}

/// Distance along `dir` from `origin` to the first of `link`'s shapes, up to `max`.
fn cast(
    link: &LinkModel,
    pose: &Isometry3<f64>,
    origin: &Point3<f64>,
    dir: &Unit<Vector3<f64>>,
    max: f64,
) -> Option<f64> {
    let ray = Ray::new(to_vector(&origin.coords), to_vector(dir));
    let p = to_pose(pose);
    link.shapes
        .iter()
        .filter_map(|(l, s)| s.cast_ray(&(p * *l), &ray, max as f32, true))
        .map(f64::from)
        .reduce(f64::min)
}

/// The depth of a TCP at pose `tcp`: the least distance from the cylinder's axis at the
/// grasp (the segment `±half` along TCP x through the TCP) to a non-pad gripper shape,
/// computed in the TCP's frame (so it does not depend on where the arm holds the TCP).
fn depth(
    model: &RobotModel,
    poses: &[Isometry3<f64>],
    tcp: &Isometry3<f64>,
    half: f64,
) -> Option<Depth> {
    let axis = Segment::new(
        to_vector(&(-Vector3::x() * half)),
        to_vector(&(Vector3::x() * half)),
    );
    let at = Pose::IDENTITY;
    let inv = tcp.inverse();
    gripper_links(model)
        .filter_map(|l| {
            let p = to_pose(&(inv * poses[l]));
            model.links[l]
                .shapes
                .iter()
                .filter_map(|(local, s)| {
                    query::distance(&at, &axis, &(p * *local), s.as_ref()).ok()
                })
                .map(|d| f64::from(d.distance))
                .reduce(f64::min)
                .map(|d| (d, l))
        })
        .min_by(|a, b| a.0.total_cmp(&b.0))
        .map(|(distance, link)| Depth { distance, link })
}

/// How far a TCP at pose `tcp` must move out along its z for its depth to reach `need`:
/// the least multiple of [`FACE_STEP`] that does, up to `limit` (None beyond).
fn clearing_move(
    model: &RobotModel,
    poses: &[Isometry3<f64>],
    tcp: &Isometry3<f64>,
    (half, need, limit): (f64, f64, f64),
) -> Option<f64> {
    let steps = (limit.max(0.0) / FACE_STEP).ceil() as usize;
    (0..=steps.min(10_000))
        .map(|k| k as f64 * FACE_STEP)
        .find(|&m| {
            let moved = tcp * Translation3::new(0.0, 0.0, m);
            depth(model, poses, &moved, half).is_none_or(|d| d.distance >= need)
        })
}

/// The gripper's non-pad shaped links: no arm joint between them and the TCP link.
fn gripper_links(model: &RobotModel) -> impl Iterator<Item = usize> + '_ {
    let groups = model.arm_groups();
    (0..model.links.len()).filter(move |&l| {
        !model.links[l].shapes.is_empty()
            && !model.gripper.pads.contains(&l)
            && groups[l] == groups[model.tcp_link]
    })
}

/// The suggested TCP: the pad-face midpoint in the seed's frame, moved out along it until
/// its depth exceeds `needs` by [`DEPTH_SLACK`], as `tcp_offset` and `tcp_rpy` in the TCP
/// link's frame. Of the two frames (y either way along the closing direction) it is the one
/// nearer the scene's TCP rotation, or, when both are as near, nearer the link's own axes.
fn suggest(
    model: &RobotModel,
    poses: &[Isometry3<f64>],
    g: &GripperGeometry,
    needs: &TcpNeeds,
) -> SuggestedTcp {
    let link = &poses[model.tcp_link];
    let to_link = link.rotation.to_rotation_matrix().inverse();
    let current = model.tcp_offset.rotation.to_rotation_matrix();
    let z = g.outward.into_inner();
    let frame = |sign: f64| {
        let y = g.closing.into_inner() * sign;
        let world = Rotation3::from_matrix_unchecked(Matrix3::from_columns(&[y.cross(&z), y, z]));
        snapped(&(to_link * world))
    };
    let (a, b) = (frame(1.0), frame(-1.0));
    let key = |r: &Rotation3<f64>| (r.angle_to(&current), r.angle());
    let (ka, kb) = (key(&a), key(&b));
    let rotation = if kb.0 < ka.0 - 1e-6 || ((kb.0 - ka.0).abs() <= 1e-6 && kb.1 < ka.1 - 1e-6) {
        b
    } else {
        a
    };
    let at = Isometry3::from_parts(
        Translation3::from(g.face_mid.coords),
        link.rotation * UnitQuaternion::from_rotation_matrix(&rotation),
    );
    let need = (needs.half_height, needs.depth() + DEPTH_SLACK, g.face_reach);
    let clearing = clearing_move(model, poses, &at, need);
    let moved_out = clearing.unwrap_or(g.face_reach.max(0.0));
    let local = link.inverse() * (g.face_mid + z * moved_out);
    SuggestedTcp {
        offset: [local.x, local.y, local.z].map(|v| round_to(v, 1e-4)),
        rpy: rpy_of(&rotation),
        moved_out,
        on_faces: clearing.is_some(),
    }
}

/// `r` snapped to the nearest of the 24 axis-aligned rotations when within 5°, else `r`.
fn snapped(r: &Rotation3<f64>) -> Rotation3<f64> {
    let mut best = *r;
    let mut best_angle = 5f64.to_radians();
    for perm in [
        [0, 1, 2],
        [0, 2, 1],
        [1, 0, 2],
        [1, 2, 0],
        [2, 0, 1],
        [2, 1, 0],
    ] {
        for signs in 0..8 {
            let mut m = Matrix3::zeros();
            for (col, &row) in perm.iter().enumerate() {
                m[(row, col)] = if signs >> col & 1 == 1 { -1.0 } else { 1.0 };
            }
            if m.determinant() < 0.0 {
                continue;
            }
            let s = Rotation3::from_matrix_unchecked(m);
            let angle = s.angle_to(r);
            if angle < best_angle {
                best_angle = angle;
                best = s;
            }
        }
    }
    best
}

/// URDF roll-pitch-yaw of `r`, each angle within 1e-9 of a multiple of π/2 made exact.
pub fn rpy_of(r: &Rotation3<f64>) -> [f64; 3] {
    let (roll, pitch, yaw) = UnitQuaternion::from_rotation_matrix(r).euler_angles();
    [roll, pitch, yaw].map(|a| {
        let k = (a / std::f64::consts::FRAC_PI_2).round();
        let exact = k * std::f64::consts::FRAC_PI_2;
        let a = if (a - exact).abs() < 1e-9 { exact } else { a };
        if a == 0.0 {
            0.0
        } else {
            a
        }
    })
}

/// `v` rounded to a multiple of `step`, never `-0`.
pub fn round_to(v: f64, step: f64) -> f64 {
    let r = (v / step).round() * step;
    let r = (r * 1e9).round() / 1e9;
    if r == 0.0 {
        0.0
    } else {
        r
    }
}

/// A TOML array of three numbers that parses back to the same values: `[0.0, 0.0, 0.107]`.
pub fn toml_array(v: &[f64; 3]) -> String {
    let cells: Vec<String> = v.iter().map(|x| format!("{x:?}")).collect();
    format!("[{}]", cells.join(", "))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn rotations_snap_to_the_axes_and_print_exactly() {
        let r = Rotation3::from_euler_angles(0.01, -0.02, std::f64::consts::FRAC_PI_2 + 0.03);
        assert_eq!(
            rpy_of(&snapped(&r)),
            [0.0, 0.0, std::f64::consts::FRAC_PI_2]
        );
        let far = Rotation3::from_euler_angles(0.0, 0.0, 0.5);
        assert!((rpy_of(&snapped(&far))[2] - 0.5).abs() < 1e-12);
        assert_eq!(toml_array(&[0.0, 1.0, 0.107]), "[0.0, 1.0, 0.107]");
        assert_eq!(round_to(0.10704999, 1e-4), 0.107);
        assert_eq!(round_to(-0.00001, 1e-4), 0.0);
    }
}
