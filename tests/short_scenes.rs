//! Short scenes (`extends = "parent.toml"`): the shipped UR5e scene, now an `extends` scene
//! of the default, loads to exactly the scene its 127-line form did; parents chain, are found
//! relative to the file, merge field by field and may not loop; `run.json` records the
//! resolved scene, so a parent edited after a run changes neither its replay nor its resume
//! silently; every mistake is one `error:` line naming the file.

mod common;
use common::*;

use std::path::Path;

use grasp_harness::scene;

/// The default scene (its URDF path absolute) as `parent.toml` in `dir`.
fn parent(dir: &Path) -> std::path::PathBuf {
    write(dir, "parent.toml", &default_scene_text())
}

#[test]
fn the_ur5e_scene_extends_the_default_and_loads_to_its_old_fields() {
    if shared().is_none() {
        return;
    }
    let short = scene::load(&scene("ur5e-2f85.toml"), &[]).unwrap();
    assert!(
        short.text.contains("extends chain resolved"),
        "{}",
        short.text
    );
    assert!(!short.text.contains("\nextends"), "{}", short.text);
    // The scene as it was written in full before it became an `extends` scene.
    let full = std::fs::read_to_string(repo().join("tests/golden/ur5e-2f85-full.toml")).unwrap();
    let full = scene::load_str(&scene("ur5e-2f85.toml"), &full, &[]).unwrap();
    assert_eq!(short.scene, full.scene);
    let lines = std::fs::read_to_string(scene("ur5e-2f85.toml")).unwrap();
    let fields = lines
        .lines()
        .filter(|l| l.contains('=') && !l.trim_start().starts_with('#'))
        .count();
    assert!(fields <= 20, "{fields} field lines");
}

#[test]
fn a_chain_merges_field_by_field_with_paths_relative_to_each_file() {
    let d = tempfile::tempdir().unwrap();
    let sub = d.path().join("sub");
    std::fs::create_dir(&sub).unwrap();
    // The parent's URDF path is relative to the parent's folder.
    std::fs::copy(scene("panda.urdf"), d.path().join("panda.urdf")).unwrap();
    let text = std::fs::read_to_string(scene("default.toml")).unwrap();
    write(d.path(), "base.toml", &text);
    write(
        d.path(),
        "middle.toml",
        "extends = \"base.toml\"\nname = \"middle\"\n[cylinder]\nfriction = 0.5\nradius = { max = 0.03 }\n",
    );
    let child = write(
        &sub,
        "child.toml",
        "extends = \"../middle.toml\"\nname = \"child\"\n[cylinder]\nfriction = 0.4\n[physics]\ndt = 0.002\n",
    );
    let s = scene::load(&child, &["cylinder.radius.min=0.021".into()]).unwrap();
    assert_eq!(s.name, "child");
    assert_eq!(s.description, "", "a description is the file's own");
    assert_eq!(s.cylinder.friction, 0.4);
    assert_eq!(s.cylinder.radius.max, 0.03);
    assert_eq!(
        s.cylinder.radius.min, 0.021,
        "--set reaches an inherited field"
    );
    assert_eq!(s.physics.dt, 0.002);
    assert_eq!(s.physics.gravity, 9.81);
    assert_eq!(s.robot.urdf, Path::new("../panda.urdf"));
    assert!(s.urdf_path().is_file(), "{}", s.urdf_path().display());
    let o = run_two_kinematic(&child, &d.path().join("out"), &[]);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
}

#[test]
fn a_robot_that_names_its_urdf_inherits_none_of_the_parents_robot() {
    let d = tempfile::tempdir().unwrap();
    parent(d.path());
    let child = write(
        d.path(),
        "child.toml",
        &format!(
            "extends = \"parent.toml\"\nname = \"c\"\n[robot]\nurdf = \"{}\"\ntcp_link = \"panda_hand\"\n",
            scene("panda.urdf").display()
        ),
    );
    let o = harness(&["robot", "--scene", child.to_str().unwrap()]);
    assert_bad_input(&o, &["child.toml", "robot", "missing field `arm_joints`"]);
}

#[test]
fn a_loop_is_an_error_naming_the_chain() {
    let d = tempfile::tempdir().unwrap();
    write(d.path(), "a.toml", "extends = \"b.toml\"\nname = \"a\"\n");
    let b = write(d.path(), "b.toml", "extends = \"a.toml\"\nname = \"b\"\n");
    let o = run_two_kinematic(&b, &d.path().join("out"), &[]);
    assert_bad_input(
        &o,
        &[
            "extends: the chain of parents loops",
            "b.toml -> ",
            "a.toml",
        ],
    );
}

#[test]
fn a_missing_parent_names_the_file_and_where_it_looked() {
    let d = tempfile::tempdir().unwrap();
    let c = write(
        d.path(),
        "c.toml",
        "extends = \"nope.toml\"\nname = \"c\"\n",
    );
    let o = run_two_kinematic(&c, &d.path().join("out"), &[]);
    assert_bad_input(
        &o,
        &["c.toml: extends: cannot read the parent scene", "nope.toml"],
    );
    let c = write(d.path(), "c.toml", "extends = 3\nname = \"c\"\n");
    let o = run_two_kinematic(&c, &d.path().join("out"), &[]);
    assert_bad_input(&o, &["c.toml: extends: expected the parent", "integer"]);
    parent(d.path());
    let c = write(d.path(), "c.toml", "extends = \"parent.toml\"\n");
    let o = run_two_kinematic(&c, &d.path().join("out"), &[]);
    assert_bad_input(
        &o,
        &["c.toml: extends: a scene that extends another needs its own `name`"],
    );
}

#[test]
fn errors_in_a_parent_name_the_parent_and_the_line() {
    let d = tempfile::tempdir().unwrap();
    write(d.path(), "p.toml", "name = \"p\"\n[cylinder\n");
    let c = write(d.path(), "c.toml", "extends = \"p.toml\"\nname = \"c\"\n");
    let o = run_two_kinematic(&c, &d.path().join("out"), &[]);
    assert_bad_input(&o, &["p.toml: line 2"]);
    let c = write(
        d.path(),
        "c.toml",
        "extends = \"parent.toml\"\nname = \"c\"\n[cylinder]\nfriction = \"high\"\n",
    );
    parent(d.path());
    let o = run_two_kinematic(&c, &d.path().join("out"), &[]);
    assert_bad_input(&o, &["c.toml: field `cylinder.friction`"]);
}

#[test]
fn a_run_records_the_resolved_scene_so_a_parent_edit_changes_nothing_silently() {
    let d = tempfile::tempdir().unwrap();
    let p = parent(d.path());
    let child = write(
        d.path(),
        "child.toml",
        "extends = \"parent.toml\"\nname = \"child\"\n[cylinder]\nfriction = 0.5\n",
    );
    let out = d.path().join("out");
    let o = run_two_kinematic(&child, &out, &[]);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    let run: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("run.json")).unwrap()).unwrap();
    let text = run["scene_text"].as_str().unwrap();
    assert!(
        text.contains("friction = 0.5") && text.contains("[physics]"),
        "{text}"
    );
    assert!(!text.contains("extends ="), "{text}");
    // Edit the parent: the replay still uses the recorded scene; a resume says what differs.
    let edited = default_scene_text().replace(
        "radius = { min = 0.020, max = 0.035 }",
        "radius = { min = 0.020, max = 0.030 }",
    );
    std::fs::write(&p, edited).unwrap();
    let o = harness(&["replay", "--run", out.to_str().unwrap(), "--trial", "1"]);
    assert_eq!(o.status.code(), Some(0), "{}{}", stdout(&o), stderr(&o));
    assert!(stdout(&o).contains("reproduces the recorded row exactly"));
    let o = run_two_kinematic(&child, &out, &["--resume"]);
    assert_bad_input(&o, &["different settings", "scene file contents"]);
}
