//! `robot --preview N`: the first N kinematic trials of a run, their candidates' rejections
//! counted by link and joint, and a warning when home or the path from home to the
//! pre-grasp pose comes within the margin of the trials' cylinders (a low home over the
//! placement region knocks cylinders on the way in).

mod common;
use common::*;

/// The default scene's TCP at the suggestion of `robot` (SPEC §1's is a problem of its own).
const DEEP_TCP: &str = "robot.tcp_offset=[0.0,0.0,0.1074]";

fn robot(scene_file: &std::path::Path, set: &[&str]) -> std::process::Output {
    let mut args = vec![
        "robot",
        "--scene",
        scene_file.to_str().unwrap(),
        "--preview",
        "50",
    ];
    for s in set {
        args.extend(["--set", s]);
    }
    harness(&args)
}

/// The count after `label` on the `preview:` line, e.g. "reachable".
fn preview_count(out: &str, label: &str) -> u64 {
    let line = out
        .lines()
        .find(|l| l.starts_with("preview:"))
        .expect("preview line");
    let before = &line[..line.find(&format!(" {label}")).expect(label)];
    before.rsplit(' ').next().unwrap().parse().unwrap()
}

#[test]
fn the_preview_counts_rejections_by_link_and_matches_a_kinematic_run() {
    let d = tempfile::tempdir().unwrap();
    let o = robot(&scene("default.toml"), &[DEEP_TCP]);
    let out = stdout(&o);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    assert!(stderr(&o).is_empty(), "no warning: {}", stderr(&o));
    // The same trials as a kinematic run of 50.
    let run = d.path().join("run");
    let r = harness(&[
        "run",
        "--quiet",
        "--mode",
        "kinematic",
        "--trials",
        "50",
        "--set",
        DEEP_TCP,
        "--out",
        run.to_str().unwrap(),
    ]);
    assert_eq!(r.status.code(), Some(0), "{}", stderr(&r));
    let summary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(run.join("summary.json")).unwrap()).unwrap();
    assert_eq!(
        preview_count(&out, "reachable"),
        summary["successes"].as_u64().unwrap(),
        "{out}"
    );
    // Rejections name where: the table by link, self-collision by pair.
    assert!(out.contains("  table   panda_link6 "), "{out}");
    assert!(
        out.contains("  self    panda_link0 - panda_link5 "),
        "{out}"
    );
    let total: u64 = out
        .lines()
        .find_map(|l| l.strip_prefix("candidate rejections by reason and where ("))
        .and_then(|r| r.split(' ').next()?.parse().ok())
        .expect("total");
    let csv = std::fs::read_to_string(run.join("trials.csv")).unwrap();
    let mut rows = csv.lines();
    let head: Vec<&str> = rows.next().unwrap().split(',').collect();
    let cols: Vec<usize> = head
        .iter()
        .enumerate()
        .filter(|(_, h)| h.starts_with("reject_"))
        .map(|(i, _)| i)
        .collect();
    let from_csv: u64 = rows
        .map(|r| {
            let c: Vec<&str> = r.split(',').collect();
            cols.iter()
                .map(|&i| c[i].parse::<u64>().unwrap())
                .sum::<u64>()
        })
        .sum();
    assert_eq!(total, from_csv, "{out}");
    assert!(
        out.contains("home within the margin of it in 0 trials, the path in 0 of"),
        "{out}"
    );
}

#[test]
fn a_low_home_over_the_placement_region_is_a_warning() {
    // The hand 0.14 m above the table at x = 0.56 m, inside the placement region.
    let low = "robot.home=[0.0,0.3,0.0,-2.2,0.0,2.5,0.785]";
    let o = robot(&scene("default.toml"), &[DEEP_TCP, low]);
    let err = stderr(&o);
    assert_eq!(o.status.code(), Some(0), "warnings keep exit 0: {err}");
    let warnings: Vec<&str> = err.lines().filter(|l| l.starts_with("warning: ")).collect();
    assert_eq!(warnings.len(), 2, "{err}");
    assert!(
        warnings[0]
            .contains("the arm at home is within acceptance.margin (5.0 mm) of the cylinder in"),
        "{err}"
    );
    assert!(
        warnings[1]
            .contains("the path from home to the pre-grasp pose passes within acceptance.margin"),
        "{err}"
    );
    assert!(warnings[1].contains("`panda_hand`") && warnings[1].contains("choose a robot.home higher above the placement region (the home TCP is at z = 0.138 m"), "{err}");
}

#[test]
fn the_ur5e_2f85_preview_names_the_trials_that_dynamics_knocks() {
    if shared().is_none() {
        return;
    }
    let o = harness(&[
        "robot",
        "--scene",
        "scenes/ur5e-2f85.toml",
        "--preview",
        "20",
    ]);
    let err = stderr(&o);
    assert_eq!(o.status.code(), Some(0), "{err}");
    let w = err
        .lines()
        .find(|l| l.starts_with("warning: the path from home to the pre-grasp pose"))
        .unwrap_or_else(|| panic!("{err}"));
    let listed: Vec<u64> = w
        .split("; trials ")
        .nth(1)
        .and_then(|r| r.split(')').next())
        .expect("trials listed")
        .split(", ")
        .map(|t| t.parse().unwrap())
        .collect();
    // Every trial of the first 20 dynamic ones that a run knocks over (the golden file):
    // the preview found them all from kinematics alone (and one it brushes, trial 14).
    let golden =
        std::fs::read_to_string(repo().join("tests/golden/ur5e-2f85-dynamic-1-20-free.txt"))
            .unwrap();
    let knocked: Vec<u64> = golden
        .lines()
        .filter(|l| l.contains(",knocked,"))
        .map(|l| l.split(',').next().unwrap().parse().unwrap())
        .collect();
    assert_eq!(knocked, [9, 11, 18, 19], "{golden}");
    assert!(
        knocked.iter().all(|k| listed.contains(k)),
        "{listed:?} vs knocked {knocked:?}"
    );
    assert!(listed.len() <= knocked.len() + 2, "{listed:?}");
}
