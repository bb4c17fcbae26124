//! The one border between nalgebra f64 (kinematics, IK, grasp math) and Rapier/parry's
//! glam-based f32 geometry types, and between URDF geometry and parry shapes (primitives
//! built by rapier3d-urdf, collision meshes read here; clearance checks and physics see
//! the same shapes).

use nalgebra::{Isometry3, Quaternion, Translation3, Unit, UnitQuaternion, Vector3};
use parry3d::math::{Pose, Rotation, Vector};
use parry3d::shape::SharedShape;
use rapier3d::geometry::MeshConverter;
use rapier3d_urdf::{UrdfLoaderOptions, UrdfRobot};
use serde::{Deserialize, Serialize};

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

/// How a collision mesh becomes physics shapes (the scene's `robot.mesh_collision`): the
/// same choice for the clearance checks and the physics arm.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum MeshCollision {
    /// One convex hull per mesh (per OBJ object or group): cheap, loads in milliseconds.
    #[default]
    ConvexHull,
    /// Rapier's V-HACD convex decomposition of each mesh into several convex pieces:
    /// follows concave meshes, costs seconds to load and more per step.
    ConvexDecomposition,
}

impl MeshCollision {
    /// Whether this is the default (`convex_hull`).
    pub fn is_default(&self) -> bool {
        *self == MeshCollision::default()
    }

    /// The rapier mesh converter of this choice.
    pub fn converter(self) -> MeshConverter {
        match self {
            MeshCollision::ConvexHull => MeshConverter::ConvexHull,
            MeshCollision::ConvexDecomposition => MeshConverter::ConvexDecomposition,
        }
    }
}

/// The collision mesh formats the harness reads, as lower-case file extensions.
pub const MESH_FORMATS: [&str; 2] = ["obj", "stl"];

/// Whether `path`'s extension (case-insensitive) is one of [`MESH_FORMATS`].
pub fn is_supported_mesh(path: &std::path::Path) -> bool {
    mesh_format(path).is_some()
}

fn mesh_format(path: &std::path::Path) -> Option<&'static str> {
    let ext = path.extension()?.to_str()?.to_ascii_lowercase();
    MESH_FORMATS.into_iter().find(|f| *f == ext)
}

/// Collision shapes per URDF link (URDF order) and per collision element of the link (in
/// its order), built as the physics arm builds them ([`load_urdf_robot`]) so that the
/// clearance checks and the physics world use identical geometry. Meshes become convex
/// hulls or convex decompositions (`mesh`); a mesh file may hold several meshes (OBJ
/// objects or groups), each converted on its own. An element that produced no shape gets
/// an empty list: the caller decides whether that is an error.
pub fn urdf_link_shapes(
    urdf: &urdf_rs::Robot,
    mesh: MeshCollision,
) -> Vec<Vec<Vec<(Pose, SharedShape)>>> {
    urdf.links
        .iter()
        .map(|l| {
            l.collision
                .iter()
                .map(|c| element_shapes(c, mesh).unwrap_or_default())
                .collect()
        })
        .collect()
}

/// Loads `robot` with rapier3d-urdf (`options`, meshes resolved to absolute paths), except
/// that collision meshes are read by the harness ([`mesh_shapes`]: STL and OBJ by
/// case-insensitive extension, one shape per OBJ object) and converted by `mesh`. Links
/// without meshes keep rapier3d-urdf's colliders unchanged; a link with meshes gets one
/// collider per shape of its elements, built from `options.collider_blueprint`, and none
/// if a mesh could not be read (the caller checks). Every mesh is read once.
pub fn load_urdf_robot(
    robot: &urdf_rs::Robot,
    options: UrdfLoaderOptions,
    mesh: MeshCollision,
) -> UrdfRobot {
    let has_mesh = |l: &urdf_rs::Link| l.collision.iter().any(|c| is_mesh(&c.geometry));
    if !robot.links.iter().any(has_mesh) {
        return UrdfRobot::from_robot(robot, options, std::path::Path::new("/"));
    }
    // Rapier sees a placeholder instead of each mesh, so links, joints and the squeezing
    // of empty links are exactly as with the mesh, and no mesh is read twice.
    let mut stand_in = robot.clone();
    for l in &mut stand_in.links {
        for c in &mut l.collision {
            if is_mesh(&c.geometry) {
                c.geometry = PLACEHOLDER;
            }
        }
    }
    let blueprint = options.collider_blueprint.clone();
    let mut out = UrdfRobot::from_robot(&stand_in, options, std::path::Path::new("/"));
    for link in &mut out.links {
        let ul = &robot.links[link.urdf_link_index];
        if !has_mesh(ul) {
            continue;
        }
        let mut colliders = Vec::new();
        for c in &ul.collision {
            let Ok(shapes) = element_shapes(c, mesh) else {
                colliders.clear();
                break;
            };
            colliders.extend(shapes.into_iter().map(|(pose, shape)| {
                let mut b = blueprint.clone();
                b.shape = shape;
                rapier3d_urdf::UrdfCollider {
                    collider: b.position(pose).build(),
                    visual: None,
                }
            }));
        }
        link.colliders = colliders;
    }
    out
}

/// Rapier's stand-in for a mesh element while it loads the links: a shape at the
/// element's origin with an identity shape pose.
const PLACEHOLDER: urdf_rs::Geometry = urdf_rs::Geometry::Sphere { radius: 1e-3 };

fn is_mesh(g: &urdf_rs::Geometry) -> bool {
    matches!(g, urdf_rs::Geometry::Mesh { .. })
}

/// The shapes of one collision element with their poses in the link frame: primitives
/// through rapier3d-urdf, meshes through [`mesh_shapes`] placed at the element's origin
/// as rapier3d-urdf places them. Errors say why a mesh gave no shape.
pub fn element_shapes(
    c: &urdf_rs::Collision,
    mesh: MeshCollision,
) -> std::result::Result<Vec<(Pose, SharedShape)>, String> {
    let urdf_rs::Geometry::Mesh { filename, scale } = &c.geometry else {
        return Ok(primitive_shapes(c));
    };
    let mut at_origin = c.clone();
    at_origin.geometry = PLACEHOLDER;
    let origin = primitive_shapes(&at_origin)
        .first()
        .map(|(p, _)| *p)
        .ok_or("no origin")?;
    let scale = scale.map_or(Vector::splat(1.0), |s| {
        Vector::new(s[0] as f32, s[1] as f32, s[2] as f32)
    });
    let shapes = mesh_shapes(std::path::Path::new(filename), scale, mesh)?;
    Ok(shapes.into_iter().map(|(p, s)| (origin * p, s)).collect())
}

/// Reads a collision mesh file (STL binary or ASCII, or OBJ, by case-insensitive
/// extension) and converts each of its meshes by `mesh`, vertices scaled by `scale`.
/// An OBJ with several `o` objects (V-HACD output: one convex piece per object) gives
/// each object its own shape; otherwise its groups (`g`) are the meshes. A decomposition
/// is returned as its convex pieces (no nested compounds), without flat pieces. Errors
/// say why, in one line.
pub fn mesh_shapes(
    path: &std::path::Path,
    scale: Vector,
    mesh: MeshCollision,
) -> std::result::Result<Vec<(Pose, SharedShape)>, String> {
    // The model's clearance shapes and the physics arm convert the same files: a
    // decomposition takes seconds, so each conversion is kept for the process (shapes are
    // shared, not copied). The key includes the file's size and modification time.
    type Key = (
        std::path::PathBuf,
        u64,
        Option<std::time::SystemTime>,
        [u32; 3],
        MeshCollision,
    );
    type Shapes = Vec<(Pose, SharedShape)>;
    static DONE: std::sync::Mutex<Option<std::collections::HashMap<Key, Shapes>>> =
        std::sync::Mutex::new(None);
    let meta = std::fs::metadata(path).ok();
    let key: Key = (
        path.to_path_buf(),
        meta.as_ref().map_or(0, |m| m.len()),
        meta.and_then(|m| m.modified().ok()),
        scale.to_array().map(f32::to_bits),
        mesh,
    );
    let lock = || DONE.lock().unwrap_or_else(|e| e.into_inner());
    if let Some(done) = lock().get_or_insert_with(Default::default).get(&key) {
        return Ok(done.clone());
    }
    let shapes = read_mesh_shapes(path, scale, mesh)?;
    lock()
        .get_or_insert_with(Default::default)
        .insert(key, shapes.clone());
    Ok(shapes)
}

fn read_mesh_shapes(
    path: &std::path::Path,
    scale: Vector,
    mesh: MeshCollision,
) -> std::result::Result<Vec<(Pose, SharedShape)>, String> {
    let format = mesh_format(path).ok_or_else(|| {
        format!(
            "unsupported mesh format (supported: {})",
            supported_formats()
        )
    })?;
    let meshes = load_meshes(path, format)?;
    check_triangles(&meshes, mesh)?;
    let converter = mesh.converter();
    let mut out = Vec::new();
    for m in meshes.iter().filter(|m| !m.faces.is_empty()) {
        let converted = if m.faces.len() > DENSE_MESH_TRIANGLES {
            let (vertices, faces) = unique_vertices(m, scale);
            converter.convert(vertices, faces)
        } else {
            rapier3d_meshloader::load_from_raw_mesh(m, &converter, scale)
        };
        let (shape, pose) = converted.map_err(|e| format!("converting mesh `{}`: {e}", m.name))?;
        match shape.as_compound() {
            // V-HACD can emit flat slivers (seen in the Panda's link6): no volume, dropped.
            Some(parts) => out.extend(
                parts
                    .shapes()
                    .iter()
                    .map(|(p, s)| (pose * *p, s.clone()))
                    .filter(|(p, s)| is_solid(p, s)),
            ),
            None => out.push((pose, shape)),
        }
    }
    if out.is_empty() {
        return Err("the mesh has no faces".into());
    }
    Ok(out)
}

/// Most triangles a collision mesh file may hold as a convex hull (250 000: the hull of a
/// finely tessellated sphere of that many loads in about 2 s; vendors' collision meshes
/// have a few thousand); with `convex_decomposition`, [`MAX_DECOMPOSITION_TRIANGLES`].
pub const MAX_HULL_TRIANGLES: usize = 250_000;
/// Most triangles a collision mesh file may hold with `convex_decomposition` (V-HACD
/// voxelises every triangle).
pub const MAX_DECOMPOSITION_TRIANGLES: usize = 100_000;

/// Above this many triangles a mesh's vertices are deduplicated before it is converted (the
/// hull of 100 000 triangles then takes a tenth of the time). Vendors' collision meshes
/// (a few thousand triangles) stay below it and are converted exactly as read, so their
/// shapes, and every trial with them, are unchanged to the bit.
pub const DENSE_MESH_TRIANGLES: usize = 20_000;

/// The file's triangles are within the limit of `mesh`, else an error that says how to
/// simplify the mesh.
fn check_triangles(
    meshes: &[rapier3d_meshloader::mesh_loader::Mesh],
    mesh: MeshCollision,
) -> std::result::Result<(), String> {
    let n: usize = meshes.iter().map(|m| m.faces.len()).sum();
    let (limit, how) = match mesh {
        MeshCollision::ConvexHull => (MAX_HULL_TRIANGLES, "convex_hull"),
        MeshCollision::ConvexDecomposition => (MAX_DECOMPOSITION_TRIANGLES, "convex_decomposition"),
    };
    if n > limit {
        return Err(format!(
            "{n} triangles, more than the {limit} a collision mesh may have with robot.mesh_collision = \"{how}\"; simplify it (e.g. MeshLab's Quadric Edge Collapse Decimation or Blender's Decimate modifier to a few thousand triangles: a collision shape needs no detail)"
        ));
    }
    Ok(())
}

/// The mesh's vertices scaled by `scale`, each distinct position once (in order of first
/// use; STL repeats every vertex in each of its triangles), and its faces re-indexed to them.
fn unique_vertices(
    m: &rapier3d_meshloader::mesh_loader::Mesh,
    scale: Vector,
) -> (Vec<Vector>, Vec<[u32; 3]>) {
    let mut index: std::collections::HashMap<[u32; 3], u32> =
        std::collections::HashMap::with_capacity(m.vertices.len());
    let mut vertices = Vec::with_capacity(m.vertices.len());
    let mut remap = Vec::with_capacity(m.vertices.len());
    for v in &m.vertices {
        let key = v.map(|x| if x == 0.0 { 0 } else { x.to_bits() });
        let i = *index.entry(key).or_insert_with(|| {
            vertices.push(Vector::new(v[0], v[1], v[2]) * scale);
            (vertices.len() - 1) as u32
        });
        remap.push(i);
    }
    let faces = m
        .faces
        .iter()
        .map(|f| f.map(|i| remap.get(i as usize).copied().unwrap_or(u32::MAX)))
        .collect();
    (vertices, faces)
}

/// The meshes of an STL or OBJ file (`format` its lower-case extension) as the loader reads
/// them; an OBJ's `o` objects are read one by one (see [`obj_objects`]).
fn load_meshes(
    path: &std::path::Path,
    format: &str,
) -> std::result::Result<Vec<rapier3d_meshloader::mesh_loader::Mesh>, String> {
    let bytes = crate::read::bytes(path, crate::read::MESH_LIMIT, "mesh files")
        .map_err(|e| format!("reading mesh: {e}"))?;
    let loader = rapier3d_meshloader::mesh_loader::Loader::default();
    Ok(match format {
        "stl" => {
            loader
                .load_stl_from_slice(&bytes, path)
                .map_err(|e| format!("reading STL: {e}"))?
                .meshes
        }
        _ => {
            let mut meshes = Vec::new();
            for part in obj_objects(&bytes) {
                let scene = loader
                    .load_obj_from_slice(part.as_ref(), path)
                    .map_err(|e| format!("reading OBJ: {e}"))?;
                meshes.extend(scene.meshes);
            }
            meshes
        }
    })
}

/// A triangle mesh: vertices and triangles (three vertex indices each).
pub type Triangles = (Vec<[f32; 3]>, Vec<[u32; 3]>);

/// The triangles of a mesh file (STL or OBJ), vertices scaled by `scale`: every mesh in it
/// joined into one vertex and one triangle list (for drawing a visual mesh).
pub fn mesh_triangles(
    path: &std::path::Path,
    scale: [f64; 3],
) -> std::result::Result<Triangles, String> {
    let format = mesh_format(path).ok_or("unsupported mesh format")?;
    let (mut vertices, mut triangles) = (Vec::new(), Vec::new());
    for m in load_meshes(path, format)? {
        let base = vertices.len() as u32;
        let s = scale.map(|x| x as f32);
        vertices.extend(
            m.vertices
                .iter()
                .map(|v| [v[0] * s[0], v[1] * s[1], v[2] * s[2]]),
        );
        triangles.extend(m.faces.iter().map(|f| f.map(|i| i + base)));
    }
    Ok((vertices, triangles))
}

/// The supported formats as written in messages: `.obj, .stl`.
pub fn supported_formats() -> String {
    MESH_FORMATS.map(|f| format!(".{f}")).join(", ")
}

/// An OBJ file's text split into one text per `o` object, each keeping every line but the
/// faces of the other objects (so vertex indices, global in OBJ, stay valid), without
/// `g`, `usemtl` and `mtllib` lines (one mesh per object, no material files read). A file
/// with fewer than two objects that have faces is returned whole, unchanged.
fn obj_objects(bytes: &[u8]) -> Vec<std::borrow::Cow<'_, [u8]>> {
    let lines: Vec<&[u8]> = bytes.split_inclusive(|b| *b == b'\n').collect();
    let keyword = |l: &[u8]| -> Vec<u8> {
        let t = l.trim_ascii_start();
        t.iter()
            .take_while(|b| !b.is_ascii_whitespace())
            .copied()
            .collect()
    };
    // The object of each line (0 before the first `o`), and which objects have faces.
    let mut object = 0usize;
    let mut of_line = Vec::with_capacity(lines.len());
    let mut with_faces = std::collections::BTreeSet::new();
    for l in &lines {
        match keyword(l).as_slice() {
            b"o" => object += 1,
            b"f" => {
                with_faces.insert(object);
            }
            _ => {}
        }
        of_line.push(object);
    }
    if with_faces.len() < 2 {
        return vec![bytes.into()];
    }
    with_faces
        .into_iter()
        .map(|k| {
            let mut text = Vec::with_capacity(bytes.len());
            for (l, &o) in lines.iter().zip(&of_line) {
                match keyword(l).as_slice() {
                    b"f" if o != k => {}
                    b"g" | b"o" | b"usemtl" | b"mtllib" => {}
                    _ => text.extend_from_slice(l),
                }
            }
            text.into()
        })
        .collect()
}

/// The shapes rapier3d-urdf makes of one collision element, with their poses in the link
/// frame (it is loaded as the only element of a one-link robot).
fn primitive_shapes(c: &urdf_rs::Collision) -> Vec<(Pose, SharedShape)> {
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
