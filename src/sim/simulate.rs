//! One dynamic grasp trial in Rapier: plain data in (arm, cylinder, settings, plan,
//! thresholds), measurements and an outcome out (SPEC §2.4–2.5, §3).

use nalgebra::{Isometry3, UnitQuaternion};
use rapier3d::prelude::RigidBodyHandle;
use serde::{Deserialize, Serialize};

use crate::grasp::sampling::Cylinder;
use crate::sim::arm::PreparedArm;
use crate::sim::contact;
use crate::sim::controller::{self, Controller, JointRef, Phase};
use crate::sim::motion::{MotionConfig, MotionPlan};
use crate::sim::settings::PhysicsSettings;
use crate::sim::world::{self, pose_to_iso, vec_to_na, TrialWorld};

/// Decision thresholds, SPEC §3 (the scene's `[outcome]` section).
#[derive(Clone, Debug, PartialEq, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct Thresholds {
    /// Max TCP position error at the pre-grasp (m). 0.01.
    pub reach_pos: f64,
    /// Max TCP rotation error at the pre-grasp (deg). 5.
    pub reach_rot_deg: f64,
    /// Max cylinder centroid shift before closing (m). 0.02.
    pub knock_shift: f64,
    /// Max cylinder axis tilt before closing (deg). 10.
    pub knock_tilt_deg: f64,
    /// Contact prediction distance for finger contacts (m). 0.001.
    pub contact_distance: f64,
    /// Min cylinder centroid rise after hold (m). 0.08.
    pub lift_min: f64,
}

impl Default for Thresholds {
    fn default() -> Self {
        Thresholds {
            reach_pos: 0.01,
            reach_rot_deg: 5.0,
            knock_shift: 0.02,
            knock_tilt_deg: 10.0,
            contact_distance: 0.001,
            lift_min: 0.08,
        }
    }
}

/// The outcome of the dynamic part of a trial.
#[derive(Clone, Debug, PartialEq)]
pub enum DynOutcome {
    /// Lifted and held with both fingers (kinematic cylinder: reached and both fingers touch).
    Success,
    /// TCP too far from the pre-grasp pose when the approach should start.
    Unreached,
    /// Cylinder moved or tilted too much before the fingers closed.
    Knocked,
    /// Fingers closed without both touching the cylinder.
    Missed,
    /// Contact lost or not raised enough by the end of the hold.
    Dropped,
    /// Non-finite or runaway state; the reason says what and when.
    Unstable(String),
}

impl DynOutcome {
    /// The SPEC §3 name.
    pub fn name(&self) -> &'static str {
        match self {
            DynOutcome::Success => "success",
            DynOutcome::Unreached => "unreached",
            DynOutcome::Knocked => "knocked",
            DynOutcome::Missed => "missed",
            DynOutcome::Dropped => "dropped",
            DynOutcome::Unstable(_) => "unstable",
        }
    }
}

/// Measurements of one dynamic trial; `None` where the trial stopped before measuring.
#[derive(Clone, Debug, PartialEq)]
pub struct DynamicResult {
    /// The outcome.
    pub outcome: DynOutcome,
    /// TCP position error at the end of the pre-grasp move (m).
    pub reach_err: Option<f64>,
    /// TCP rotation error at the end of the pre-grasp move (deg).
    pub reach_rot_err_deg: Option<f64>,
    /// Cylinder centroid shift from its start when closing begins (or when knocked) (m).
    pub cyl_shift_before_close: Option<f64>,
    /// Cylinder axis tilt from its start when closing begins (or when knocked) (deg).
    pub cyl_tilt_before_close_deg: Option<f64>,
    /// Fingers touching the cylinder after closing (0–2).
    pub contacts_after_close: Option<u8>,
    /// Fingers touching the cylinder after holding (0–2).
    pub contacts_after_hold: Option<u8>,
    /// Cylinder centroid rise after holding (m).
    pub lift_dz: Option<f64>,
    /// Distance between the fingers (sum of the finger joint positions) after holding (m).
    pub finger_gap_after_hold: Option<f64>,
    /// Physics steps simulated.
    pub sim_steps: u64,
}

/// One simulated step, for traces and replays.
#[derive(Clone, Debug)]
pub struct StepSample {
    /// Step index, from 1.
    pub step: u64,
    /// Simulated time after the step (s).
    pub time: f64,
    /// Phase name.
    pub phase: &'static str,
    /// Arm joint positions.
    pub q: Vec<f64>,
    /// Finger joint positions (m).
    pub fingers: [f64; 2],
    /// TCP pose.
    pub tcp: Isometry3<f64>,
    /// Cylinder pose (Rapier's: local y is the axis).
    pub cylinder: Isometry3<f64>,
    /// Fingers touching the cylinder within the contact threshold.
    pub finger_contacts: u8,
}

/// State read back after each step.
struct Readout {
    q: Vec<f64>,
    fingers: [f64; 2],
    tcp: Isometry3<f64>,
    cylinder: Isometry3<f64>,
}

fn read_state(tw: &TrialWorld, arm: &PreparedArm, out: &mut Readout) {
    out.q.clear();
    if let Some((mb, _)) = tw.world.multibody_joints.get(tw.arm.multibody) {
        for (k, &l) in tw.arm.arm_links.iter().enumerate() {
            out.q.push(
                mb.link(l)
                    .map_or(f64::NAN, |x| x.joint.coords()[tw.arm.arm_axes[k]] as f64),
            );
        }
        for (k, &l) in tw.arm.finger_links.iter().enumerate() {
            out.fingers[k] = mb.link(l).map_or(f64::NAN, |x| x.joint.coords()[0] as f64);
        }
    }
    out.tcp = pose_to_iso(tw.world.bodies[tw.arm.tcp_body].position()) * arm.tcp_local;
    out.cylinder = pose_to_iso(tw.world.bodies[tw.cylinder].position());
}

/// Checks a body for non-finite or runaway state.
fn body_runaway(
    tw: &TrialWorld,
    h: RigidBodyHandle,
    phys: &PhysicsSettings,
    what: &str,
) -> Option<String> {
    let rb = &tw.world.bodies[h];
    let p = vec_to_na(rb.translation());
    let v = vec_to_na(rb.linvel());
    let w = vec_to_na(rb.angvel());
    if !(p.iter().all(|x| x.is_finite())
        && v.iter().all(|x| x.is_finite())
        && w.iter().all(|x| x.is_finite()))
    {
        return Some(format!("{what}: non-finite position or velocity"));
    }
    if !rb.is_enabled() {
        return Some(format!("{what}: disabled by the engine (quarantined)"));
    }
    if v.norm() > phys.max_body_speed {
        return Some(format!(
            "{what}: speed {:.3} m/s > {}",
            v.norm(),
            phys.max_body_speed
        ));
    }
    if w.norm() > phys.max_body_angular_speed {
        return Some(format!(
            "{what}: angular speed {:.3} rad/s > {}",
            w.norm(),
            phys.max_body_angular_speed
        ));
    }
    if p.norm() > phys.world_radius {
        return Some(format!(
            "{what}: {:.3} m from the origin > {}",
            p.norm(),
            phys.world_radius
        ));
    }
    None
}

/// The cylinder's centroid shift (m) and axis tilt (deg) since the trial started.
fn cylinder_motion(
    tw: &world::TrialWorld,
    c0: &nalgebra::Point3<f64>,
    axis0: &nalgebra::Vector3<f64>,
) -> (f64, f64) {
    let c = world::body_point(&tw.world, tw.cylinder);
    let ax = tw.world.bodies[tw.cylinder].rotation() * rapier3d::math::Vector::Y;
    ((c - c0).norm(), vec_to_na(ax).angle(axis0).to_degrees())
}

fn rot_angle_deg(a: &UnitQuaternion<f64>, b: &UnitQuaternion<f64>) -> f64 {
    a.angle_to(b).to_degrees()
}

fn steps_of(duration: f64, dt: f64) -> u64 {
    (duration / dt).round().max(0.0) as u64
}

#[allow(clippy::nonminimal_bool)] // written as !(ok) so NaN counts as bad
fn check_inputs(
    arm: &PreparedArm,
    cyl: &Cylinder,
    dur: &MotionConfig,
    plan: &MotionPlan,
) -> Result<(), String> {
    let n = arm.n_arm;
    let ok_vec = |v: &[f64]| v.len() == n && v.iter().all(|x| x.is_finite());
    if !ok_vec(&plan.home) || !ok_vec(&plan.pregrasp) {
        return Err(format!("plan: home/pregrasp must hold {n} finite values"));
    }
    if plan.approach.is_empty()
        || plan.lift.is_empty()
        || !plan.approach.iter().chain(&plan.lift).all(|w| ok_vec(w))
    {
        return Err(format!(
            "plan: approach/lift need at least one waypoint of {n} finite values"
        ));
    }
    if !(plan.finger_open.is_finite() && plan.finger_open >= 0.0) {
        return Err("plan: finger_open must be finite and >= 0".into());
    }
    let d = [dur.pregrasp, dur.approach, dur.close, dur.lift, dur.hold];
    if !d.iter().all(|x| x.is_finite() && *x >= 0.0) || dur.pregrasp <= 0.0 {
        return Err("durations must be finite, >= 0, pregrasp > 0".into());
    }
    if !(cyl.radius > 0.0 && cyl.height > 0.0 && cyl.mass > 0.0)
        || !cyl.center.coords.iter().all(|x| x.is_finite())
        || !cyl.axis.iter().all(|x| x.is_finite())
    {
        return Err("cylinder: radius, height, mass must be > 0 and the pose finite".into());
    }
    Ok(())
}

fn empty_result(outcome: DynOutcome) -> DynamicResult {
    DynamicResult {
        outcome,
        reach_err: None,
        reach_rot_err_deg: None,
        cyl_shift_before_close: None,
        cyl_tilt_before_close_deg: None,
        contacts_after_close: None,
        contacts_after_hold: None,
        lift_dz: None,
        finger_gap_after_hold: None,
        sim_steps: 0,
    }
}

/// Simulates one grasp trial: home → pre-grasp → [reach check] → approach → [knock check]
/// → close → [contact check] → lift → hold → [contacts + lift]. The world is rebuilt on every
/// call, so equal inputs give bit-identical results. Inconsistent inputs (wrong vector
/// lengths, non-finite values) come back as `Unstable` with the reason; this never panics on them.
pub fn simulate(
    arm: &PreparedArm,
    cyl: &Cylinder,
    phys: &PhysicsSettings,
    dur: &MotionConfig,
    plan: &MotionPlan,
    thr: &Thresholds,
    mut trace: Option<&mut dyn FnMut(&StepSample)>,
) -> DynamicResult {
    if let Err(e) = phys
        .validate()
        .and_then(|_| check_inputs(arm, cyl, dur, plan))
    {
        return empty_result(DynOutcome::Unstable(format!("bad input: {e}")));
    }
    let mut tw = world::build(arm, cyl, phys, &plan.home, plan.finger_open);
    let ctl = Controller::new(plan, dur, phys);
    let mut res = empty_result(DynOutcome::Success);

    let c0 = world::body_point(&tw.world, tw.cylinder);
    let axis0 = *cyl.axis;
    let mut st = Readout {
        q: Vec::with_capacity(arm.n_arm),
        fingers: [0.0; 2],
        tcp: Isometry3::identity(),
        cylinder: Isometry3::identity(),
    };
    let mut r = JointRef::default();
    let mut step: u64 = 0;

    let phases: &[Phase] = if cyl.held {
        &[Phase::Pregrasp, Phase::Approach, Phase::Close]
    } else {
        &[
            Phase::Pregrasp,
            Phase::Approach,
            Phase::Close,
            Phase::Lift,
            Phase::Hold,
        ]
    };

    for &phase in phases {
        let n = steps_of(phase.duration(dur), phys.dt);
        for k in 0..n {
            // Targets at the start of the step with velocity feed-forward: zero lag in steady tracking.
            let t = k as f64 * phys.dt;
            ctl.arm(phase, t, &mut r);
            controller::apply(&mut tw.world, &tw.arm, &r, ctl.fingers(phase, t));
            tw.world.step();
            step += 1;

            // Runaway checks: cylinder and TCP body every step, quarantine reports.
            let bad = body_runaway(&tw, tw.cylinder, phys, "cylinder")
                .or_else(|| body_runaway(&tw, tw.arm.tcp_body, phys, "tcp link"))
                .or_else(|| {
                    (!tw.world.quarantine().is_empty())
                        .then(|| "engine quarantined a body or collider".to_string())
                });
            if let Some(why) = bad {
                res.sim_steps = step;
                res.outcome =
                    DynOutcome::Unstable(format!("step {step} ({}): {why}", phase.name()));
                return res;
            }

            // Knock check every step before the fingers close.
            if matches!(phase, Phase::Pregrasp | Phase::Approach) {
                let (shift, tilt) = cylinder_motion(&tw, &c0, &axis0);
                let knocked = shift > thr.knock_shift || tilt > thr.knock_tilt_deg;
                if knocked || (phase == Phase::Approach && k + 1 == n) {
                    res.cyl_shift_before_close = Some(shift);
                    res.cyl_tilt_before_close_deg = Some(tilt);
                }
                if knocked {
                    res.sim_steps = step;
                    res.outcome = DynOutcome::Knocked;
                    return res;
                }
            }

            if let Some(f) = trace.as_deref_mut() {
                read_state(&tw, arm, &mut st);
                let sample = StepSample {
                    step,
                    time: step as f64 * phys.dt,
                    phase: phase.name(),
                    q: st.q.clone(),
                    fingers: st.fingers,
                    tcp: st.tcp,
                    cylinder: st.cylinder,
                    finger_contacts: contact::fingers_in_contact(
                        &tw.world,
                        &tw.arm.finger_colliders,
                        tw.cylinder_collider,
                        thr.contact_distance,
                    ),
                };
                f(&sample);
            }
        }
        res.sim_steps = step;

        match phase {
            Phase::Pregrasp => {
                read_state(&tw, arm, &mut st);
                let e = (st.tcp.translation.vector - plan.pregrasp_tcp.translation.vector).norm();
                let a = rot_angle_deg(&st.tcp.rotation, &plan.pregrasp_tcp.rotation);
                res.reach_err = Some(e);
                res.reach_rot_err_deg = Some(a);
                if !(e <= thr.reach_pos && a <= thr.reach_rot_deg) {
                    res.outcome = DynOutcome::Unreached;
                    return res;
                }
            }
            Phase::Approach => {
                if res.cyl_shift_before_close.is_none() {
                    // Zero-length approach: measure now.
                    let (shift, tilt) = cylinder_motion(&tw, &c0, &axis0);
                    res.cyl_shift_before_close = Some(shift);
                    res.cyl_tilt_before_close_deg = Some(tilt);
                }
            }
            Phase::Close => {
                let n = contact::fingers_in_contact(
                    &tw.world,
                    &tw.arm.finger_colliders,
                    tw.cylinder_collider,
                    thr.contact_distance,
                );
                res.contacts_after_close = Some(n);
                if n < 2 {
                    res.outcome = DynOutcome::Missed;
                    return res;
                }
                if cyl.held {
                    res.outcome = DynOutcome::Success;
                    return res;
                }
            }
            Phase::Lift => {}
            Phase::Hold => {
                let n = contact::fingers_in_contact(
                    &tw.world,
                    &tw.arm.finger_colliders,
                    tw.cylinder_collider,
                    thr.contact_distance,
                );
                read_state(&tw, arm, &mut st);
                let dz = st.cylinder.translation.z - c0.z;
                res.contacts_after_hold = Some(n);
                res.lift_dz = Some(dz);
                res.finger_gap_after_hold = Some(st.fingers[0] + st.fingers[1]);
                res.outcome = if n == 2 && dz >= thr.lift_min {
                    DynOutcome::Success
                } else {
                    DynOutcome::Dropped
                };
            }
        }
    }
    res
}
