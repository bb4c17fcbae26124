//! Dynamic trials are physical: a golden run pins outcome counts; friction, mass, reach and
//! an obstacle in the arm's path move the outcomes the way physics says they must.

mod common;
use common::*;

use grasp_harness::grasp::candidates::search;
use grasp_harness::grasp::sampling::Cylinder;
use grasp_harness::grasp::sampling::{sample_cylinder, trial_rng};
use grasp_harness::outcome::Outcome;
use grasp_harness::run::csv::read_rows;
use grasp_harness::run::record::{Mode, TrialRecord};
use grasp_harness::run::trial::TrialContext;
use grasp_harness::scene;
use grasp_harness::sim::simulate::simulate;
use grasp_harness::stop::Stop;

fn run_dynamic(trials: &str, seed: &str, extra: &[&str]) -> Vec<TrialRecord> {
    let d = tempfile::tempdir().unwrap();
    let out = d.path().join("run");
    let mut args = vec![
        "--trials",
        trials,
        "--seed",
        seed,
        "--quiet",
        "--out",
        out.to_str().unwrap(),
    ];
    args.extend_from_slice(extra);
    let o = harness(&args);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    read_rows(&out.join("trials.csv")).unwrap().0
}

fn count(rows: &[TrialRecord], outcome: &str) -> usize {
    rows.iter()
        .filter(|r| r.outcome.as_str() == outcome)
        .count()
}

/// Golden: seed 1, 20 trials of the default scene. These counts change legitimately only
/// when the scene, the URDF, the IK, the sweep, the physics settings or Rapier change;
/// then re-measure, explain the change in the commit, and update them.
#[test]
fn golden_outcome_counts_of_seed_1() {
    let rows = run_dynamic("20", "1", &[]);
    let got: Vec<(&str, usize)> = [
        "success",
        "no_candidate",
        "unreached",
        "knocked",
        "missed",
        "dropped",
        "unstable",
    ]
    .iter()
    .map(|o| (*o, count(&rows, o)))
    .collect();
    let want = GOLDEN;
    assert_eq!(got, want.to_vec(), "golden outcome counts changed");
}

const GOLDEN: [(&str, usize); 7] = [
    ("success", 15),
    ("no_candidate", 5),
    ("unreached", 0),
    ("knocked", 0),
    ("missed", 0),
    ("dropped", 0),
    ("unstable", 0),
];

#[test]
fn a_success_is_a_cylinder_lifted_between_both_fingers() {
    let rows = run_dynamic("30", "2", &[]);
    let successes: Vec<&TrialRecord> = rows
        .iter()
        .filter(|r| r.outcome.as_str() == "success")
        .collect();
    assert!(
        successes.len() >= 10,
        "too few successes to judge: {}",
        successes.len()
    );
    for r in successes {
        let gap = r.dynamic.finger_gap_after_hold.unwrap();
        // The pads hold the cylinder: their gap is its diameter (32-gon prism, contact sink).
        assert!(
            (gap - 2.0 * r.radius).abs() < 0.003,
            "trial {}: gap {gap} vs diameter {}",
            r.trial,
            2.0 * r.radius
        );
        assert!(
            r.dynamic.lift_dz.unwrap() >= 0.08 && r.dynamic.lift_dz.unwrap() <= 0.105,
            "trial {}: lift {:?}",
            r.trial,
            r.dynamic.lift_dz
        );
        assert_eq!(r.dynamic.contacts_after_hold, Some(2));
        assert_eq!(r.dynamic.contacts_after_close, Some(2));
        assert!(r.dynamic.reach_err.unwrap() < 0.01);
    }
}

#[test]
fn without_friction_almost_nothing_is_held() {
    let rows = run_dynamic(
        "30",
        "2",
        &[
            "--set",
            "physics.finger_friction=0.01",
            "--set",
            "cylinder.friction=0.01",
        ],
    );
    let reached: Vec<&TrialRecord> = rows
        .iter()
        .filter(|r| r.dynamic.contacts_after_close.is_some())
        .collect();
    assert!(
        reached.len() >= 10,
        "fingers closed in {} trials",
        reached.len()
    );
    assert!(
        count(&rows, "success") <= 1,
        "{} successes at friction 0.01",
        count(&rows, "success")
    );
    let slip = count(&rows, "dropped") + count(&rows, "missed");
    assert!(
        slip as f64 >= 0.9 * reached.len() as f64,
        "failures are missed/dropped: {slip} of {}",
        reached.len()
    );
}

#[test]
fn a_cylinder_out_of_reach_has_no_candidate() {
    let rows = run_dynamic(
        "10",
        "2",
        &[
            "--set",
            "cylinder.distance.min=1.4",
            "--set",
            "cylinder.distance.max=1.5",
            // A table the far cylinders stand on (cylinders off the table are an error).
            "--set",
            "table.size=[4.0, 4.0]",
        ],
    );
    assert_eq!(count(&rows, "no_candidate"), 10);
    assert!(
        rows.iter().all(|r| r.reject_ik + r.reject_limits == 17),
        "rejected by IK"
    );
}

#[test]
fn a_cylinder_heavier_than_the_grip_can_hold_slips() {
    // 20 N per finger, mu = 0.9: friction holds at most 2 * 0.9 * 20 = 36 N; 6 kg weighs 59 N.
    let rows = run_dynamic(
        "30",
        "2",
        &[
            "--set",
            "cylinder.mass.min=6.0",
            "--set",
            "cylinder.mass.max=6.0",
        ],
    );
    let closed = rows
        .iter()
        .filter(|r| r.dynamic.contacts_after_close == Some(2))
        .count();
    assert!(closed >= 10, "closed on {closed}");
    assert_eq!(count(&rows, "success"), 0);
    assert!(
        count(&rows, "dropped") as f64 >= 0.9 * closed as f64,
        "dropped {} of {closed}",
        count(&rows, "dropped")
    );
}

#[test]
fn a_cylinder_in_the_arms_path_is_knocked() {
    let s = scene::load(&scene("default.toml"), &[]).unwrap();
    let ctx = TrialContext::new(&s, Mode::Dynamic, 4).unwrap();
    let arm = ctx.arm().expect("dynamic mode has physics");
    let mut knocked = 0;
    let mut tried = 0;
    for k in 0..40 {
        let mut rng = trial_rng(4, k);
        let cyl = sample_cylinder(&ctx.scene.cylinder, &mut rng);
        let sw = search(
            &ctx.robot,
            &ctx.scene.sweep_config(),
            &cyl,
            &mut rng,
            Stop::NEVER,
        )
        .unwrap();
        let Some(accepted) = &sw.accepted else {
            continue;
        };
        if cyl.height < 0.12 {
            continue;
        }
        // Plan for the sampled cylinder, then put it 6 cm along the approach, towards the
        // pre-grasp pose: right where the closed-in fingers and hand pass.
        let plan = grasp_harness::sim::motion::plan(
            &ctx.robot,
            &ctx.scene.plan_config(),
            accepted,
            &cyl,
            Stop::NEVER,
        )
        .unwrap();
        let ee_z = accepted.candidate.rotation.matrix().column(2).into_owned();
        let spec = Cylinder {
            center: cyl.center - 0.06 * ee_z,
            axis: cyl.axis,
            radius: cyl.radius,
            height: cyl.height,
            mass: cyl.mass,
            held: false,
        };
        let res = simulate(
            arm,
            &spec,
            &ctx.scene.sim_config(),
            &plan,
            None,
            Stop::NEVER,
        )
        .unwrap();
        tried += 1;
        if res.outcome == Outcome::Knocked {
            knocked += 1;
        }
        if tried == 5 {
            break;
        }
    }
    assert!(tried >= 3, "only {tried} trials to test");
    assert_eq!(
        knocked, tried,
        "an obstacle in the path was knocked in {knocked}/{tried}"
    );
}

/// A scene that is absurd on purpose: gravity of 1e8 m/s² drives the cylinder through the
/// table faster than any physical speed in the first step. Such trials are `unstable` with
/// a reason, and the run carries on and completes. (Rapier 0.36 stayed finite under absurd
/// gains, grip forces and time steps, so gravity is the knob that really explodes.)
#[test]
fn exploding_trials_are_unstable_outcomes_not_a_crash() {
    let rows = run_dynamic("12", "2", &["--set", "physics.gravity=1e8"]);
    assert_eq!(rows.len(), 12, "the run completed");
    let simulated: Vec<&TrialRecord> = rows
        .iter()
        .filter(|r| r.dynamic.sim_steps.is_some())
        .collect();
    assert!(!simulated.is_empty());
    for r in simulated {
        assert_eq!(r.outcome.as_str(), "unstable", "trial {}", r.trial);
        let why = r.unstable_reason.as_deref().unwrap_or("");
        assert!(why.contains("cylinder") && why.contains("speed"), "{why}");
    }
}

/// A runaway bound below the arm's own speed turns every simulated trial into `unstable`:
/// the bound is checked every step, and the run goes on.
#[test]
fn runaway_bound_is_enforced_every_step() {
    let rows = run_dynamic("6", "2", &["--set", "physics.max_body_speed=0.01"]);
    let simulated: Vec<&TrialRecord> = rows
        .iter()
        .filter(|r| r.dynamic.sim_steps.is_some())
        .collect();
    assert!(!simulated.is_empty());
    for r in simulated {
        assert_eq!(r.outcome.as_str(), "unstable");
        assert!(r.unstable_reason.as_deref().unwrap_or("").contains("speed"));
        assert!(
            r.dynamic.sim_steps.unwrap() < 360,
            "stopped in the pre-grasp move"
        );
    }
}

/// Free-space steps: before the fingers close a step may cover several `dt` while the arm
/// is clear of everything, every step that can touch the cylinder is one `dt`, a trial still
/// simulates its full time (`sim_steps` counts `dt`), and `physics.free_space_steps = 1`
/// steps at `dt` throughout with the same outcome.
#[test]
fn contact_is_simulated_at_dt_and_free_space_in_longer_steps() {
    let run = |extra: &[String]| {
        let s = scene::load(&scene("default.toml"), extra).unwrap();
        let ctx = TrialContext::new(&s, Mode::Dynamic, 1).unwrap();
        let mut steps: Vec<(&'static str, u64)> = Vec::new();
        let mut last = 0;
        let mut trace = |st: &grasp_harness::sim::simulate::StepSample| {
            steps.push((st.phase, st.step - last));
            last = st.step;
        };
        let d = ctx.run_detailed(0, Some(&mut trace));
        (d.record, steps)
    };
    let (rec, steps) = run(&[]);
    assert_eq!(rec.outcome, Outcome::Success);
    assert_eq!(rec.dynamic.sim_steps, Some(1080), "4.5 s at 1/240 s");
    let long = steps.iter().filter(|(_, m)| *m > 1).count();
    assert!(long >= 10, "only {long} free-space steps");
    assert!(steps.iter().all(|(_, m)| (1..=8).contains(m)));
    for (phase, m) in &steps {
        if !matches!(*phase, "pregrasp" | "approach") {
            assert_eq!(*m, 1, "a {phase} step of {m} dt");
        }
    }
    // The last 0.05 s of the pre-grasp move (12 steps) and the end of the approach are dt.
    let pre: Vec<u64> = steps
        .iter()
        .filter(|(p, _)| *p == "pregrasp")
        .map(|(_, m)| *m)
        .collect();
    assert!(pre[pre.len() - 12..].iter().all(|&m| m == 1));
    let (rec1, steps1) = run(&["physics.free_space_steps=1".to_string()]);
    assert!(steps1.iter().all(|(_, m)| *m == 1));
    assert_eq!(steps1.len(), 1080);
    assert_eq!(rec1.outcome, rec.outcome);
}
