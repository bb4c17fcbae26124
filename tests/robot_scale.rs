//! `robot` on a huge URDF is linear in its links, as `run`'s load is: the Panda with a
//! chain of 8 000 extra links (fixed joints, one small box each) below its base reports in
//! a few seconds (the gripper-link search once walked every link's path to the root for
//! every link: 8 000 links took about 16 s, 32 000 took 47 s). `ROBOT_SCALE_LINKS=N` times
//! another size.

mod common;
use common::*;

use std::fmt::Write;
use std::time::Instant;

/// The default scene's Panda with a chain `x0 → x1 → …` of `n` boxes hanging below
/// `panda_link0`, written with its scene into `dir`; returns the scene path.
fn panda_with_chain(dir: &std::path::Path, n: usize) -> std::path::PathBuf {
    let urdf = std::fs::read_to_string(scene("panda.urdf")).unwrap();
    let mut extra = String::new();
    for i in 0..n {
        let parent = if i == 0 {
            "panda_link0".to_string()
        } else {
            format!("x{}", i - 1)
        };
        writeln!(extra, "<link name=\"x{i}\"><collision><geometry><box size=\"0.001 0.001 0.001\"/></geometry></collision></link>").unwrap();
        writeln!(extra, "<joint name=\"xj{i}\" type=\"fixed\"><parent link=\"{parent}\"/><child link=\"x{i}\"/><origin xyz=\"0 0 -0.0001\"/></joint>").unwrap();
    }
    write(
        dir,
        "panda.urdf",
        &urdf.replace("</robot>", &format!("{extra}</robot>")),
    );
    let text = std::fs::read_to_string(scene("default.toml")).unwrap();
    write(dir, "scene.toml", &text)
}

#[test]
fn robot_reports_an_8000_link_urdf_in_a_few_seconds() {
    let n = std::env::var("ROBOT_SCALE_LINKS")
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(8_000);
    let d = tempfile::tempdir().unwrap();
    let s = panda_with_chain(d.path(), n);
    let start = Instant::now();
    let o = harness(&["robot", "--scene", s.to_str().unwrap()]);
    let secs = start.elapsed().as_secs_f64();
    eprintln!("robot on {n} extra links: {secs:.2} s");
    let out = stdout(&o);
    assert!(
        out.contains(&format!("on {} of {} links", n + 11, n + 11)),
        "{out}{}",
        stderr(&o)
    );
    assert!(secs < 6.0, "robot on {n} extra links took {secs:.1} s");
}
