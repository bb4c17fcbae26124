//! `replay`: re-runs one trial of a finished run from its recorded settings, prints a
//! phase-by-phase account, checks the replay reproduces the recorded row byte for byte,
//! and optionally writes the per-step trajectory as CSV.

use std::fmt::Write as _;
use std::io::Write;
use std::path::Path;

use crate::error::{HarnessError, Result};
use crate::grasp::candidates::{AcceptedGrasp, SweepResult};
use crate::robot::model::RobotModel;
use crate::run::csv::{csv_rows, read_rows};
use crate::run::culprit::describe_rejections;
use crate::run::files::{RUN_JSON, TRIALS_CSV};
use crate::run::inputs::check_inputs;
use crate::run::record::TrialRecord;
use crate::run::settings::RunSettings;
use crate::run::trial::TrialContext;
use crate::run::trial::TrialDetail;
use crate::scene;
use crate::sim::simulate::StepSample;

/// The account of a replayed trial.
pub struct Replay {
    /// The readable account.
    pub text: String,
    /// Whether the replayed row equals the recorded one.
    pub reproduced: bool,
    /// The run's trial context.
    pub context: TrialContext,
    /// Everything the trial computed.
    pub detail: TrialDetail,
    /// Its physics steps (kept with a trajectory or when asked; else empty).
    pub samples: Vec<StepSample>,
}

/// Rebuilds the trial context of a recorded run from its recorded absolute scene path (so
/// from any working folder), refusing if a file it read (scene, URDF, mesh) changed since.
pub fn context_of(settings: &RunSettings) -> Result<TrialContext> {
    check_inputs(&settings.inputs)?;
    let recorded = if settings.scene_abs.is_empty() {
        &settings.scene_file
    } else {
        &settings.scene_abs
    };
    let scene_path = Path::new(recorded);
    let loaded = scene::load_str(scene_path, &settings.scene_text, &settings.overrides)?;
    let urdf_path = loaded.urdf_path();
    let now = crate::read::text(&urdf_path)
        .map_err(|e| HarnessError::io(&urdf_path, "reading URDF", e))?;
    if now != settings.urdf_text {
        return Err(HarnessError::corrupt(
            &urdf_path,
            "the URDF changed since the run was made; the recorded run cannot be replayed exactly",
        ));
    }
    TrialContext::new(&loaded, settings.mode, settings.seed)
}

fn fmt_opt(v: Option<f64>, scale: f64, unit: &str) -> String {
    v.map_or("-".to_string(), |x| format!("{:.3} {unit}", x * scale))
}

/// Replays trial `k` of the run in `dir`; writes the trajectory to `trajectory` if given,
/// and keeps the physics steps in [`Replay::samples`] with a trajectory or `keep_steps`.
///
/// Refuses a folder without a readable `run.json` or `trials.csv`, a trial not in it, and a
/// run whose URDF changed since. A replay that differs from its row is not an error: it is
/// reported in the text and by [`Replay::reproduced`].
pub fn replay(dir: &Path, k: u64, trajectory: Option<&Path>, keep_steps: bool) -> Result<Replay> {
    let (settings, recorded) = recorded_trial(dir, k)?;
    let ctx = context_of(&settings)?;
    let (detail, samples) = recompute(&ctx, k, keep_steps || trajectory.is_some());
    let reproduced =
        csv_rows(std::slice::from_ref(&detail.record)) == csv_rows(std::slice::from_ref(&recorded));

    let mut t = account(dir, k, &settings, &ctx.robot, &detail);
    let _ = writeln!(t, "{}", verdict(reproduced, &recorded));
    if let Some(path) = trajectory {
        write_trajectory(path, &samples)?;
        let _ = writeln!(
            t,
            "trajectory: {} steps written to {}",
            samples.len(),
            path.display()
        );
    }
    Ok(Replay {
        text: t,
        reproduced,
        context: ctx,
        detail,
        samples,
    })
}

/// The settings of the run in `dir` and its recorded row of trial `k`.
pub fn recorded_trial(dir: &Path, k: u64) -> Result<(RunSettings, TrialRecord)> {
    let run_json = dir.join(RUN_JSON);
    let text =
        crate::read::text(&run_json).map_err(|e| HarnessError::io(&run_json, "reading", e))?;
    let settings: RunSettings = serde_json::from_str(&text).map_err(|e| {
        HarnessError::corrupt(&run_json, format!("not a run.json of this harness: {e}"))
    })?;
    let csv_path = dir.join(TRIALS_CSV);
    let (rows, _) = read_rows(&csv_path)?;
    let recorded = rows.into_iter().find(|r| r.trial == k).ok_or_else(|| {
        HarnessError::arg(
            "--trial",
            format!("trial {k} is not in {}", csv_path.display()),
        )
    })?;
    Ok((settings, recorded))
}

/// Runs trial `k` again; the physics steps are kept only if `keep_steps`.
pub fn recompute(ctx: &TrialContext, k: u64, keep_steps: bool) -> (TrialDetail, Vec<StepSample>) {
    let mut samples: Vec<StepSample> = Vec::new();
    let mut keep = |s: &StepSample| samples.push(s.clone());
    let detail = if keep_steps {
        ctx.run_detailed(k, Some(&mut keep))
    } else {
        ctx.run_detailed(k, None)
    };
    (detail, samples)
}

/// The phase-by-phase account of a replayed trial: what was sampled, the candidate sweep,
/// the dynamic phases (dynamic mode) and the outcome, one line each.
fn account(
    dir: &Path,
    k: u64,
    settings: &RunSettings,
    robot: &RobotModel,
    detail: &TrialDetail,
) -> String {
    let mut t = String::new();
    let c = &detail.cylinder;
    let _ = writeln!(
        t,
        "trial {k} of {} (scene {}, mode {}, seed {})",
        dir.display(),
        settings.scene,
        settings.mode.as_str(),
        settings.seed
    );
    let _ = writeln!(
        t,
        "cylinder: centre ({:.4}, {:.4}, {:.4}) m, axis ({:.3}, {:.3}, {:.3}), radius {:.4} m, height {:.4} m, mass {:.3} kg{}",
        c.center.x, c.center.y, c.center.z, c.axis.x, c.axis.y, c.axis.z, c.radius, c.height, c.mass,
        if c.held { ", held in place" } else { "" }
    );
    describe_sweep(&mut t, robot, &detail.sweep);
    let r = &detail.record;
    if detail.dynamic.is_some() {
        describe_dynamics(&mut t, r);
    }
    let _ = writeln!(
        t,
        "outcome: {}{}",
        r.outcome.as_str(),
        r.unstable_reason
            .as_ref()
            .map(|w| format!(" ({w})"))
            .unwrap_or_default()
    );
    if let Some(c) = &r.culprit {
        let step = r
            .culprit_step
            .map_or(String::new(), |s| format!(" (step {s})"));
        let _ = writeln!(t, "culprit: {c}{step}");
    }
    t
}

/// The candidate sweep: each rejected candidate with its reason and culprit, then the
/// accepted one and its IK solutions.
fn describe_sweep(t: &mut String, robot: &RobotModel, sweep: &SweepResult) {
    let _ = writeln!(t, "candidate sweep ({} tried):", sweep.tried);
    t.push_str(&describe_rejections(robot, sweep));
    match &sweep.accepted {
        Some(AcceptedGrasp {
            candidate: cand,
            pre,
            grasp,
        }) => {
            let _ = writeln!(
                t,
                "  candidate {:>2}: accepted ({}, theta {:.1} deg, standoff {:.3} m)",
                cand.index,
                cand.kind.as_str(),
                cand.theta.to_degrees(),
                cand.standoff
            );
            let _ = writeln!(
                t,
                "IK: pre-grasp {} iterations, residual {:.2e} m / {:.2e} rad; grasp {} iterations, residual {:.2e} m / {:.2e} rad",
                pre.iterations, pre.pos_err, pre.rot_err, grasp.iterations, grasp.pos_err, grasp.rot_err
            );
        }
        None => {
            let _ = writeln!(t, "  no candidate accepted");
        }
    }
}

/// The dynamic phases as the record measured them: pre-grasp move, approach, close,
/// lift + hold, and the number of physics steps.
fn describe_dynamics(t: &mut String, r: &TrialRecord) {
    let _ = writeln!(
        t,
        "pre-grasp move: reach error {} / {}",
        fmt_opt(r.dynamic.reach_err, 1000.0, "mm"),
        fmt_opt(r.dynamic.reach_rot_err, 1.0, "deg")
    );
    let _ = writeln!(
        t,
        "approach: cylinder shift {} , tilt {}",
        fmt_opt(r.dynamic.cyl_shift_before_close, 1000.0, "mm"),
        fmt_opt(r.dynamic.cyl_tilt_before_close, 1.0, "deg")
    );
    let _ = writeln!(
        t,
        "close: fingers touching {}",
        r.dynamic
            .contacts_after_close
            .map_or("-".into(), |n| n.to_string())
    );
    let _ = writeln!(
        t,
        "lift + hold: fingers touching {}, lift {}, finger gap {}",
        r.dynamic
            .contacts_after_hold
            .map_or("-".into(), |n| n.to_string()),
        fmt_opt(r.dynamic.lift_dz, 1000.0, "mm"),
        fmt_opt(r.dynamic.finger_gap_after_hold, 1000.0, "mm")
    );
    let _ = writeln!(t, "physics steps: {}", r.dynamic.sim_steps.unwrap_or(0));
}

/// The line saying whether the replay reproduced the `recorded` row.
fn verdict(reproduced: bool, recorded: &TrialRecord) -> String {
    if reproduced {
        "replay reproduces the recorded row exactly".to_string()
    } else {
        format!(
            "REPLAY DIFFERS from the recorded row (recorded outcome {})",
            recorded.outcome.as_str()
        )
    }
}

/// Writes the per-step samples as CSV: step, time, phase, joint positions and their
/// references (the motor targets of the step), finger
/// positions, TCP and cylinder poses (position, quaternion w x y z), finger contacts, the
/// pads' normal forces (N) and whether each pad is stuck to the cylinder.
fn write_trajectory(path: &Path, samples: &[StepSample]) -> Result<()> {
    let mut out = String::new();
    let n = samples.first().map_or(0, |s| s.q.len());
    out.push_str("step,time,phase");
    for i in 0..n {
        let _ = write!(out, ",q{i}");
    }
    for i in 0..n {
        let _ = write!(out, ",q_ref{i}");
    }
    out.push_str(",finger0,finger1,tcp_x,tcp_y,tcp_z,tcp_qw,tcp_qx,tcp_qy,tcp_qz,cyl_x,cyl_y,cyl_z,cyl_qw,cyl_qx,cyl_qy,cyl_qz,finger_contacts,pad1_force,pad2_force,pad1_stuck,pad2_stuck\n");
    for s in samples {
        let _ = write!(out, "{},{},{}", s.step, s.time, s.phase);
        for q in s.q.iter().chain(&s.q_ref) {
            let _ = write!(out, ",{q}");
        }
        let tq = s.tcp.rotation.quaternion();
        let cq = s.cylinder.rotation.quaternion();
        let tp = s.tcp.translation.vector;
        let cp = s.cylinder.translation.vector;
        let _ = writeln!(
            out,
            ",{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{}",
            s.fingers[0],
            s.fingers[1],
            tp.x,
            tp.y,
            tp.z,
            tq.w,
            tq.i,
            tq.j,
            tq.k,
            cp.x,
            cp.y,
            cp.z,
            cq.w,
            cq.i,
            cq.j,
            cq.k,
            s.finger_contacts,
            s.pad_forces[0],
            s.pad_forces[1],
            s.pads_stuck[0],
            s.pads_stuck[1],
        );
    }
    let mut f = std::fs::File::create(path).map_err(|e| HarnessError::io(path, "creating", e))?;
    f.write_all(out.as_bytes())
        .map_err(|e| HarnessError::io(path, "writing", e))
}
