//! Collision meshes as vendors ship them: STL (binary and ASCII), OBJ files with several
//! objects (V-HACD output), `package://` URIs found beside the URDF, in its ancestors or
//! in the scene's `robot.package_paths`, formats the harness cannot read, visual meshes
//! that are never needed, and the scene's choice of hull or convex decomposition.

mod common;
use common::{chain_config, chain_gripper, write};

use std::path::Path;

use grasp_harness::geometry::{load_urdf_robot, mesh_shapes, MeshCollision};
use grasp_harness::robot::model::{RobotConfig, RobotModel};
use grasp_harness::robot::urdf::{parse_urdf, parse_urdf_with, resolve_mesh_with};
use grasp_harness::sim::arm::PreparedArm;
use parry3d::math::{Pose, Vector};
use parry3d::shape::SharedShape;

/// The small chain of the URDF tests with link `l1`'s collision replaced by `l1_collision`
/// (and `l1_visual` as its visual elements).
fn chain(l1_collision: &str, l1_visual: &str) -> String {
    format!(
        r#"<robot name="r">
  <link name="base"><collision><geometry><box size="0.1 0.1 0.1"/></geometry></collision></link>
  <link name="l1">{l1_visual}{l1_collision}</link>
  <link name="l2"><collision><geometry><sphere radius="0.02"/></geometry></collision></link>
  <link name="l3"><collision><geometry><box size="0.01 0.01 0.02"/></geometry></collision></link>
  <link name="l4"><collision><geometry><cylinder radius="0.01" length="0.02"/></geometry></collision></link>
  <joint name="j1" type="revolute"><parent link="base"/><child link="l1"/><origin xyz="0 0 0.1" rpy="0 0 0"/><axis xyz="0 0 1"/><limit lower="-1" upper="1" effort="10" velocity="1"/></joint>
  <joint name="j2" type="revolute"><parent link="l1"/><child link="l2"/><origin xyz="0 0 0.2" rpy="1.57 0 0"/><axis xyz="0 0 1"/><limit lower="-1" upper="1" effort="10" velocity="1"/></joint>
  <joint name="f1" type="prismatic"><parent link="l2"/><child link="l3"/><origin xyz="0 0 0.05"/><axis xyz="0 1 0"/><limit lower="0" upper="0.04" effort="10" velocity="1"/></joint>
  <joint name="f2" type="prismatic"><parent link="l2"/><child link="l4"/><origin xyz="0 0 0.05"/><axis xyz="0 -1 0"/><limit lower="0" upper="0.04" effort="10" velocity="1"/><mimic joint="f1"/></joint>
</robot>"#
    )
}

/// A `<collision>` element with a mesh `uri`, `scale` (or none) and origin `xyz`.
fn mesh_collision(uri: &str, scale: Option<&str>, xyz: &str) -> String {
    let scale = scale.map_or(String::new(), |s| format!(" scale=\"{s}\""));
    format!(
        "<collision><origin xyz=\"{xyz}\"/><geometry><mesh filename=\"{uri}\"{scale}/></geometry></collision>"
    )
}

fn cfg(mesh: MeshCollision) -> RobotConfig {
    RobotConfig {
        mesh_collision: mesh,
        ..chain_config()
    }
}

/// Loads the chain written as `dir/urdf/r.urdf` (or `at`) with hull meshes.
fn load_at(at: &Path, text: &str, mesh: MeshCollision) -> Result<RobotModel, String> {
    std::fs::create_dir_all(at.parent().unwrap()).unwrap();
    std::fs::write(at, text).unwrap();
    let urdf = parse_urdf(text, at).map_err(|e| e.to_string())?;
    RobotModel::from_urdf(urdf, at, &cfg(mesh), &chain_gripper()).map_err(|e| e.to_string())
}

/// The collision shapes of model link `name`.
fn shapes<'a>(m: &'a RobotModel, name: &str) -> &'a [(Pose, SharedShape)] {
    &m.links.iter().find(|l| l.name == name).unwrap().shapes
}

fn assert_near(a: Vector, b: [f32; 3], what: &str) {
    let b = Vector::new(b[0], b[1], b[2]);
    assert!((a - b).abs().max_element() < 1e-5, "{what}: {a:?} vs {b:?}");
}

/// The AABB of one shape in the link frame.
fn aabb(s: &(Pose, SharedShape)) -> (Vector, Vector) {
    let b = s.1.compute_aabb(&s.0);
    (b.mins, b.maxs)
}

/// The triangles of the unit tetrahedron (0,0,0), (1,0,0), (0,2,0), (0,0,3).
fn tetrahedron() -> Vec<[[f32; 3]; 3]> {
    let v = [
        [0.0, 0.0, 0.0],
        [1.0, 0.0, 0.0],
        [0.0, 2.0, 0.0],
        [0.0, 0.0, 3.0],
    ];
    [[0, 2, 1], [0, 1, 3], [0, 3, 2], [1, 2, 3]]
        .iter()
        .map(|f| [v[f[0]], v[f[1]], v[f[2]]])
        .collect()
}

/// The triangles of the axis-aligned box from `lo` to `hi`.
fn cube(lo: [f32; 3], hi: [f32; 3]) -> Vec<[[f32; 3]; 3]> {
    let p = |i: usize| {
        [
            if i & 1 == 0 { lo[0] } else { hi[0] },
            if i & 2 == 0 { lo[1] } else { hi[1] },
            if i & 4 == 0 { lo[2] } else { hi[2] },
        ]
    };
    let quads = [
        [0, 2, 3, 1],
        [4, 5, 7, 6],
        [0, 1, 5, 4],
        [2, 6, 7, 3],
        [0, 4, 6, 2],
        [1, 3, 7, 5],
    ];
    quads
        .iter()
        .flat_map(|q| [[p(q[0]), p(q[1]), p(q[2])], [p(q[0]), p(q[2]), p(q[3])]])
        .collect()
}

fn binary_stl(tris: &[[[f32; 3]; 3]]) -> Vec<u8> {
    let mut b = vec![0u8; 80];
    b.extend_from_slice(&(tris.len() as u32).to_le_bytes());
    for t in tris {
        b.extend_from_slice(&[0u8; 12]); // normal
        for v in t {
            for c in v {
                b.extend_from_slice(&c.to_le_bytes());
            }
        }
        b.extend_from_slice(&[0u8; 2]);
    }
    b
}

fn ascii_stl(tris: &[[[f32; 3]; 3]]) -> String {
    let mut s = String::from("solid part\n");
    for t in tris {
        s.push_str("  facet normal 0 0 0\n    outer loop\n");
        for v in t {
            s.push_str(&format!("      vertex {} {} {}\n", v[0], v[1], v[2]));
        }
        s.push_str("    endloop\n  endfacet\n");
    }
    s.push_str("endsolid part\n");
    s
}

/// OBJ text of `objects`, each (name, triangles) an `o` object, vertex indices global.
fn obj(objects: &[(&str, Vec<[[f32; 3]; 3]>)], with_o: bool) -> String {
    let mut s = String::from("# written by the test\n");
    let mut n = 0;
    for (name, tris) in objects {
        if with_o {
            s.push_str(&format!("o {name}\n"));
        }
        for t in tris {
            for v in t {
                s.push_str(&format!("v {} {} {}\n", v[0], v[1], v[2]));
            }
            s.push_str(&format!("f {} {} {}\n", n + 1, n + 2, n + 3));
            n += 3;
        }
    }
    s
}

#[test]
fn a_binary_stl_is_one_convex_shape_with_scale_and_origin() {
    let d = tempfile::tempdir().unwrap();
    std::fs::create_dir_all(d.path().join("urdf")).unwrap();
    std::fs::write(d.path().join("urdf/tet.stl"), binary_stl(&tetrahedron())).unwrap();
    let c = mesh_collision("tet.stl", Some("0.1 0.2 0.3"), "0.5 0 0");
    let m = load_at(
        &d.path().join("urdf/r.urdf"),
        &chain(&c, ""),
        MeshCollision::ConvexHull,
    )
    .unwrap();
    let s = shapes(&m, "l1");
    assert_eq!(s.len(), 1);
    assert!(s[0].1.as_convex_polyhedron().is_some(), "a convex hull");
    let (lo, hi) = aabb(&s[0]);
    assert_near(lo, [0.5, 0.0, 0.0], "mins");
    assert_near(hi, [0.6, 0.4, 0.9], "maxs");
}

#[test]
fn an_ascii_stl_with_an_upper_case_extension_is_read() {
    let d = tempfile::tempdir().unwrap();
    write(
        d.path(),
        "cube.STL",
        &ascii_stl(&cube([-1.0, -1.0, -1.0], [1.0, 1.0, 1.0])),
    );
    let c = mesh_collision("cube.STL", Some("0.05 0.05 0.1"), "0 0 0");
    let m = load_at(
        &d.path().join("r.urdf"),
        &chain(&c, ""),
        MeshCollision::ConvexHull,
    )
    .unwrap();
    let s = shapes(&m, "l1");
    assert_eq!(s.len(), 1);
    assert!(s[0].1.as_convex_polyhedron().is_some());
    let (lo, hi) = aabb(&s[0]);
    assert_near(lo, [-0.05, -0.05, -0.1], "mins");
    assert_near(hi, [0.05, 0.05, 0.1], "maxs");
}

#[test]
fn each_object_of_an_obj_is_its_own_convex_hull() {
    let d = tempfile::tempdir().unwrap();
    let objects = [
        ("piece_0", cube([0.0, 0.0, 0.0], [1.0, 1.0, 1.0])),
        ("piece_1", cube([3.0, 0.0, 0.0], [4.0, 1.0, 1.0])),
    ];
    let between = Vector::new(2.0, 0.5, 0.5);
    // V-HACD output: one `o` per convex piece.
    let p = write(d.path(), "two.obj", &obj(&objects, true));
    let s = mesh_shapes(&p, Vector::splat(1.0), MeshCollision::ConvexHull).unwrap();
    assert_eq!(s.len(), 2, "one hull per object");
    for (i, piece) in s.iter().enumerate() {
        assert!(!piece.1.contains_point(&piece.0, between), "piece {i}");
        let (lo, hi) = aabb(piece);
        assert_near(hi - lo, [1.0, 1.0, 1.0], "a unit cube");
    }
    // Through the URDF, for the model and for the physics arm alike.
    let c = mesh_collision("two.obj", None, "0 0 0");
    let m = load_at(
        &d.path().join("r.urdf"),
        &chain(&c, ""),
        MeshCollision::ConvexHull,
    )
    .unwrap();
    assert_eq!(shapes(&m, "l1").len(), 2);
    let options = rapier3d_urdf::UrdfLoaderOptions::default();
    let robot = load_urdf_robot(&m.urdf, options, MeshCollision::ConvexHull);
    let l1 = robot
        .links
        .iter()
        .find(|l| m.urdf.links[l.urdf_link_index].name == "l1")
        .unwrap();
    assert_eq!(l1.colliders.len(), 2);
    PreparedArm::new(&m).expect("the physics arm loads");
    // The same file without `o` lines is one mesh, so one hull spanning the gap.
    let p = write(d.path(), "one.obj", &obj(&objects, false));
    let s = mesh_shapes(&p, Vector::splat(1.0), MeshCollision::ConvexHull).unwrap();
    assert_eq!(s.len(), 1);
    assert!(s[0].1.contains_point(&s[0].0, between));
}

/// An L-shaped prism: the L (0,0)-(2,0)-(2,1)-(1,1)-(1,2)-(0,2) extruded over z in [0, 1].
fn l_shape_obj() -> String {
    let l = [[0., 0.], [2., 0.], [2., 1.], [1., 1.], [1., 2.], [0., 2.]];
    let mut s = String::new();
    for z in [0.0, 1.0] {
        for p in l {
            s.push_str(&format!("v {} {} {z}\n", p[0], p[1]));
        }
    }
    // Caps fanned from the reflex corner (vertex 4, 1-based), sides as quads.
    for t in [[4, 5, 6], [4, 6, 1], [4, 1, 2], [4, 2, 3]] {
        s.push_str(&format!("f {} {} {}\n", t[0], t[2], t[1]));
        s.push_str(&format!("f {} {} {}\n", t[0] + 6, t[1] + 6, t[2] + 6));
    }
    for i in 0..6 {
        let j = (i + 1) % 6;
        s.push_str(&format!("f {} {} {} {}\n", i + 1, j + 1, j + 7, i + 7));
    }
    s
}

#[test]
fn decomposition_follows_a_concave_mesh_and_the_hull_does_not() {
    let d = tempfile::tempdir().unwrap();
    let p = write(d.path(), "l.obj", &l_shape_obj());
    let hull = mesh_shapes(&p, Vector::splat(0.05), MeshCollision::ConvexHull).unwrap();
    assert_eq!(hull.len(), 1);
    let pieces = mesh_shapes(&p, Vector::splat(0.05), MeshCollision::ConvexDecomposition).unwrap();
    assert!(pieces.len() > 1, "{} pieces", pieces.len());
    assert!(pieces.iter().all(|s| s.1.as_convex_polyhedron().is_some()));
    // The notch of the L (at (1.5, 1.5) before scaling) is inside the hull only.
    let notch = Vector::new(0.075, 0.075, 0.025);
    assert!(hull[0].1.contains_point(&hull[0].0, notch));
    assert!(pieces.iter().all(|s| !s.1.contains_point(&s.0, notch)));
    // One setting for the model and the physics arm.
    let c = mesh_collision("l.obj", Some("0.05 0.05 0.05"), "0 0 0");
    let text = chain(&c, "");
    let m = load_at(
        &d.path().join("r.urdf"),
        &text,
        MeshCollision::ConvexDecomposition,
    )
    .unwrap();
    assert_eq!(m.mesh_collision, MeshCollision::ConvexDecomposition);
    assert_eq!(shapes(&m, "l1").len(), pieces.len());
    PreparedArm::new(&m).expect("the physics arm loads");
    let m = load_at(&d.path().join("r.urdf"), &text, MeshCollision::ConvexHull).unwrap();
    assert_eq!(shapes(&m, "l1").len(), 1);
}

#[test]
fn the_scene_chooses_the_mesh_collision() {
    let base = "urdf = \"x.urdf\"\narm_joints = [\"j1\"]\ntcp_link = \"l2\"\nhome = [0.0]\n";
    let parse = |extra: &str| toml::from_str::<RobotConfig>(&format!("{base}{extra}"));
    assert_eq!(parse("").unwrap().mesh_collision, MeshCollision::ConvexHull);
    let c = parse("mesh_collision = \"convex_decomposition\"\n").unwrap();
    assert_eq!(c.mesh_collision, MeshCollision::ConvexDecomposition);
    let err = parse("mesh_collision = \"trimesh\"\n")
        .unwrap_err()
        .to_string();
    assert!(err.contains("convex_hull"), "{err}");
}

#[test]
fn package_uris_resolve_beside_in_ancestors_and_in_package_paths() {
    let d = tempfile::tempdir().unwrap();
    let root = d.path().canonicalize().unwrap();
    let stl = binary_stl(&tetrahedron());
    let put = |rel: &str| {
        let p = root.join(rel);
        std::fs::create_dir_all(p.parent().unwrap()).unwrap();
        std::fs::write(&p, &stl).unwrap();
        p
    };
    // A ROS workspace: ws/src/my_robot/{urdf,meshes}, a sibling package, a shared folder.
    let urdf_dir = root.join("ws/src/my_robot/urdf");
    std::fs::create_dir_all(&urdf_dir).unwrap();
    let own = put("ws/src/my_robot/meshes/a.stl");
    let beside = put("ws/src/my_robot/urdf/pkg_beside/b.stl");
    let sibling = put("ws/src/other_pkg/c.stl");
    let listed = put("elsewhere/share/far_pkg/d.stl");
    let named = put("elsewhere/exact_pkg/e.stl");
    let pkgs = [
        root.join("elsewhere/share"),
        root.join("elsewhere/exact_pkg"),
    ];
    let r = |uri: &str| resolve_mesh_with(uri, &urdf_dir, &pkgs);
    // An ancestor named like the package.
    assert_eq!(r("package://my_robot/meshes/a.stl").unwrap(), own);
    // A folder of that name beside the URDF, or in an ancestor.
    assert_eq!(r("package://pkg_beside/b.stl").unwrap(), beside);
    assert_eq!(r("package://other_pkg/c.stl").unwrap(), sibling);
    // The package paths: P/NAME, or P itself named NAME.
    assert_eq!(r("package://far_pkg/d.stl").unwrap(), listed);
    assert_eq!(r("package://exact_pkg/e.stl").unwrap(), named);
    assert!(resolve_mesh_with("package://far_pkg/d.stl", &urdf_dir, &[]).is_err());
    // file:// absolute paths and relative paths still work.
    assert_eq!(r(&format!("file://{}", own.display())).unwrap(), own);
    assert_eq!(r("../meshes/a.stl").unwrap(), own);
    // Not found: every place tried, ancestors nearest first, then the package paths.
    let tried = r("package://nowhere/x.stl").unwrap_err();
    assert_eq!(tried[0], urdf_dir.join("nowhere/x.stl"));
    assert_eq!(tried[1], root.join("ws/src/my_robot/nowhere/x.stl"));
    assert_eq!(
        tried[tried.len() - 1],
        root.join("elsewhere/exact_pkg/nowhere/x.stl")
    );
    // Through the URDF reader, with the places tried in the one-line error.
    let c = mesh_collision("package://far_pkg/d.stl", None, "0 0 0");
    let path = urdf_dir.join("r.urdf");
    let urdf = parse_urdf_with(&chain(&c, ""), &path, &pkgs).unwrap();
    let m = RobotModel::from_urdf(
        urdf,
        &path,
        &cfg(MeshCollision::ConvexHull),
        &chain_gripper(),
    )
    .unwrap();
    assert_eq!(shapes(&m, "l1").len(), 1);
    let err = parse_urdf(&chain(&c, ""), &path).unwrap_err().to_string();
    assert!(!err.contains('\n'), "{err}");
    for needle in ["link `l1`", "package://far_pkg/d.stl", "not found", "tried"] {
        assert!(err.contains(needle), "lacks {needle}: {err}");
    }
    assert!(
        err.contains(&root.join("far_pkg/d.stl").display().to_string()),
        "{err}"
    );
}

#[test]
fn the_scene_package_paths_are_relative_to_the_scene_folder() {
    let d = tempfile::tempdir().unwrap();
    let root = d.path().canonicalize().unwrap();
    std::fs::create_dir_all(root.join("scenes/vendor/hand_pkg")).unwrap();
    std::fs::write(
        root.join("scenes/vendor/hand_pkg/hand.stl"),
        binary_stl(&cube([-0.03, -0.1, 0.0], [0.03, 0.1, 0.08])),
    )
    .unwrap();
    // The project's Panda with the hand's first collision element a package:// STL.
    let urdf = std::fs::read_to_string(common::scene("panda.urdf")).unwrap();
    let hand = urdf.find("<link name=\"panda_hand\"").unwrap();
    let geo = hand + urdf[hand..].find("<geometry>").unwrap() + "<geometry>".len();
    let geo_end = geo + urdf[geo..].find("</geometry>").unwrap();
    let urdf = format!(
        "{}<mesh filename=\"package://hand_pkg/hand.stl\"/>{}",
        &urdf[..geo],
        &urdf[geo_end..]
    );
    std::fs::create_dir_all(root.join("robot")).unwrap();
    std::fs::write(root.join("robot/panda.urdf"), urdf).unwrap();
    let scene = std::fs::read_to_string(common::scene("default.toml"))
        .unwrap()
        .replace(
            "urdf = \"panda.urdf\"",
            "urdf = \"../robot/panda.urdf\"\npackage_paths = [\"vendor\"]",
        );
    let path = write(&root.join("scenes"), "s.toml", &scene);
    let loaded = grasp_harness::scene::load(&path, &[]).unwrap();
    assert_eq!(loaded.package_paths(), [root.join("scenes/vendor")]);
    let default = grasp_harness::scene::load(&common::scene("default.toml"), &[]).unwrap();
    assert!(
        default.scene.robot.package_paths.is_empty(),
        "optional, none by default"
    );
    let model = |l: &grasp_harness::scene::LoadedScene| {
        RobotModel::load(&l.robot_files(), &l.scene.robot, &l.scene.gripper)
    };
    let m = model(&loaded).expect("the mesh is found through package_paths");
    assert!(!shapes(&m, "panda_hand").is_empty());
    // Without the package path the mesh is not found, and the error says where it looked.
    let text = scene.replace("package_paths = [\"vendor\"]\n", "");
    let path = write(&root.join("scenes"), "t.toml", &text);
    let err = model(&grasp_harness::scene::load(&path, &[]).unwrap())
        .unwrap_err()
        .to_string();
    assert!(
        err.contains("package://hand_pkg/hand.stl") && err.contains("not found"),
        "{err}"
    );
}

#[test]
fn an_unsupported_collision_mesh_is_a_one_line_error() {
    let d = tempfile::tempdir().unwrap();
    // Whether or not the file exists: the format is judged by the extension.
    write(d.path(), "part.dae", "<COLLADA/>");
    for uri in ["part.dae", "missing.DAE", "part"] {
        let c = mesh_collision(uri, None, "0 0 0");
        let err = load_at(
            &d.path().join("r.urdf"),
            &chain(&c, ""),
            MeshCollision::ConvexHull,
        )
        .unwrap_err();
        assert!(!err.contains('\n'), "{err}");
        for needle in ["link `l1`", &format!("`{uri}`"), ".obj, .stl", "r.urdf"] {
            assert!(err.contains(needle), "lacks {needle}: {err}");
        }
    }
}

#[test]
fn visual_meshes_are_never_needed() {
    let d = tempfile::tempdir().unwrap();
    write(d.path(), "look.dae", "<COLLADA/>");
    write(d.path(), "garbage.obj", "this is not an OBJ file\n");
    let visuals = [
        "package://no_such_pkg/look.dae",
        "missing.stl",
        "look.dae",
        "garbage.obj",
    ]
    .map(|u| format!("<visual><geometry><mesh filename=\"{u}\"/></geometry></visual>"))
    .concat();
    let c = "<collision><geometry><capsule radius=\"0.02\" length=\"0.2\"/></geometry></collision>";
    let m = load_at(
        &d.path().join("r.urdf"),
        &chain(c, &visuals),
        MeshCollision::ConvexHull,
    )
    .expect("visual meshes are not read");
    assert_eq!(shapes(&m, "l1").len(), 1);
    PreparedArm::new(&m).expect("nor by the physics arm");
}

#[test]
fn the_shared_robots_meshes_load_as_hulls() {
    let Some(shared) = common::shared() else {
        return;
    };
    let path = shared.join("robots/franka_panda/panda.urdf");
    let urdf = grasp_harness::robot::urdf::read_urdf(&path).unwrap();
    let per_element = grasp_harness::geometry::urdf_link_shapes(&urdf, MeshCollision::ConvexHull);
    let meshes = urdf
        .links
        .iter()
        .flat_map(|l| &l.collision)
        .filter(|c| matches!(c.geometry, urdf_rs::Geometry::Mesh { .. }))
        .count();
    assert!(meshes > 0);
    for (l, elements) in urdf.links.iter().zip(&per_element) {
        for shapes in elements {
            assert!(!shapes.is_empty(), "link {}", l.name);
        }
    }
    // The 2F-85 ships STL next to its OBJ: the binary STL reads as one hull too.
    let stl = shared.join("robots/robotiq_2f_85/meshes/collision/robotiq_arg2f_base_link.stl");
    let s = mesh_shapes(&stl, Vector::splat(1.0), MeshCollision::ConvexHull).unwrap();
    assert_eq!(s.len(), 1);
}
