//! One dynamic grasp trial in Rapier: plain data in (arm, cylinder, settings, plan,
//! thresholds), measurements and an outcome out (SPEC §2.4–2.5, §3).

use nalgebra::{Isometry3, Point3, UnitQuaternion, Vector3};
use rapier3d::prelude::RigidBodyHandle;
use serde::{Deserialize, Serialize};

use crate::grasp::sampling::Cylinder;
use crate::outcome::Outcome;
use crate::robot::gripper::Mimic;
use crate::sim::arm::{GapRule, PreparedArm};
use crate::sim::articulation;
use crate::sim::articulation::JointRef;
use crate::sim::contact;
use crate::sim::controller::{self, Controller, Phase};
use crate::sim::evidence::{Evidence, Touch, Watched};
use crate::sim::free_space::{self, FreeSpace};
use crate::sim::grip::{self, GripDrive};
use crate::sim::motion::{MotionConfig, MotionPlan};
use crate::sim::settings::PhysicsSettings;
use crate::sim::stiction::Stiction;
use crate::sim::world::{self, pose_to_iso, vec_to_na, TrialWorld, WorldSpec};
use crate::stop::{Stop, Stopped};
use crate::validate::{non_negative, positive};

/// Decision thresholds, SPEC §3 (the scene's `[outcome]` section). The defaults
/// ([`Default`]) are SPEC §3's and the default scene's (`docs/settings.md`).
#[derive(Clone, Debug, PartialEq, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct Thresholds {
    /// `unreached` if the TCP is farther than this from the pre-grasp pose when the approach
    /// should start (m; SPEC §3: 1 cm).
    pub reach_pos: f64,
    /// ... or turned more than this (deg; SPEC §3: 5°).
    pub reach_rot_deg: f64,
    /// `knocked` if the cylinder centroid moved more than this before the fingers closed (m;
    /// SPEC §3: 2 cm).
    pub knock_shift: f64,
    /// ... or its axis tilted more than this (deg; SPEC §3: 10°).
    pub knock_tilt_deg: f64,
    /// A finger within this distance of the cylinder touches it (m; SPEC §3: 1 mm).
    pub contact_distance: f64,
    /// `success` needs the centroid raised at least this much after the hold (m; SPEC §3:
    /// 0.08 m).
    pub lift_min: f64,
}

impl Thresholds {
    /// Checks every threshold is a finite positive number (`lift_min` may be 0); messages
    /// name `outcome.*`.
    pub fn validate(&self) -> Result<(), String> {
        positive("outcome.reach_pos", self.reach_pos)?;
        positive("outcome.reach_rot_deg", self.reach_rot_deg)?;
        positive("outcome.knock_shift", self.knock_shift)?;
        positive("outcome.knock_tilt_deg", self.knock_tilt_deg)?;
        positive("outcome.contact_distance", self.contact_distance)?;
        non_negative("outcome.lift_min", self.lift_min)
    }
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

/// The measured dynamic columns of one trial (SPEC §4), named as in `trials.csv`; `None`
/// where the trial stopped before measuring. [`crate::run::record::TrialRecord`] holds them.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct DynamicColumns {
    /// TCP position error at the end of the pre-grasp move (m).
    pub reach_err: Option<f64>,
    /// TCP rotation error at the end of the pre-grasp move (deg).
    pub reach_rot_err: Option<f64>,
    /// Cylinder centroid shift from its start when closing begins (or when knocked) (m).
    pub cyl_shift_before_close: Option<f64>,
    /// Cylinder axis tilt from its start when closing begins (or when knocked) (deg).
    pub cyl_tilt_before_close: Option<f64>,
    /// Fingers touching the cylinder (within the contact distance) after closing: 0, 1 or 2.
    pub contacts_after_close: Option<u8>,
    /// Fingers touching the cylinder after holding.
    pub contacts_after_hold: Option<u8>,
    /// Cylinder centroid rise at the end of the hold (m).
    pub lift_dz: Option<f64>,
    /// Distance between the fingers (sum of the finger joint positions) after holding (m).
    pub finger_gap_after_hold: Option<f64>,
    /// Physics steps simulated (`None` only for trials that were not simulated).
    pub sim_steps: Option<u64>,
    /// Mean normal force of the first pad (`gripper.pad_links[0]`) on the cylinder during
    /// the hold (N), from the contact solver's normal impulses over dt.
    pub pad1_force: Option<f64>,
    /// The same for the second pad (N).
    pub pad2_force: Option<f64>,
    /// Least normal force of the first pad in a step of the hold (N).
    pub pad1_force_min: Option<f64>,
    /// Least normal force of the second pad in a step of the hold (N).
    pub pad2_force_min: Option<f64>,
    /// Largest slip of the cylinder in the gripper during the robustness tugs (mm; `None`
    /// unless the hold succeeded with `[robustness]` enabled).
    pub robust_slip_mm: Option<f64>,
    /// Whether every planned tug ran and the cylinder was still held after each (false when
    /// a tug could not be done: `robust_not_done` > 0).
    pub robust_held: Option<bool>,
    /// Largest peak acceleration (m/s²) whose tugs, and all before them, ran and held (0: none).
    pub robust_max_accel: Option<f64>,
    /// Largest shift of the cylinder in the gripper over one tug (its end against its start), mm.
    pub robust_creep_mm: Option<f64>,
    /// Largest |measured peak TCP acceleration / nominal − 1| over the tugs run.
    pub robust_accel_dev: Option<f64>,
    /// Planned tugs not run because the IK of their straight path failed (the arm cannot
    /// follow that line, e.g. out of reach); the others still run.
    pub robust_not_done: Option<u32>,
}

/// The result of one dynamic trial: the outcome, why it was unstable, and the measures.
#[derive(Clone, Debug, PartialEq)]
pub struct DynamicResult {
    /// The outcome (never [`Outcome::NoCandidate`]).
    pub outcome: Outcome,
    /// What went wrong and when, for [`Outcome::Unstable`] only.
    pub unstable_reason: Option<String>,
    /// The measured columns.
    pub columns: DynamicColumns,
    /// What the culprit of the outcome is named from.
    pub evidence: Evidence,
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
    /// The arm's reference (motor targets) for this step.
    pub q_ref: Vec<f64>,
    /// Positions of the first two gripper joints (the drive and its first follower; for
    /// the Panda the two finger joints, m).
    pub fingers: [f64; 2],
    /// TCP pose.
    pub tcp: Isometry3<f64>,
    /// Cylinder pose (Rapier's: local y is the axis).
    pub cylinder: Isometry3<f64>,
    /// Fingers touching the cylinder within the contact threshold.
    pub finger_contacts: u8,
    /// Normal force of each pad on the cylinder in this step (N).
    pub pad_forces: [f64; 2],
    /// Whether each pad is stuck to the cylinder (its friction anchor holds).
    pub pads_stuck: [bool; 2],
}

/// State read back after each step.
struct Readout {
    q: Vec<f64>,
    /// The gripper joints' values and rates.
    grip: Vec<(f64, f64)>,
    fingers: [f64; 2],
    tcp: Isometry3<f64>,
    cylinder: Isometry3<f64>,
}

fn read_state(tw: &TrialWorld, arm: &PreparedArm, out: &mut Readout) {
    articulation::arm_q(&tw.world, &tw.arm, &mut out.q);
    articulation::gripper_state(&tw.world, &tw.arm, &mut out.grip);
    for (k, g) in out.grip.iter().take(2).enumerate() {
        out.fingers[k] = g.0;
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
fn cylinder_motion(tw: &TrialWorld, c0: &Point3<f64>, axis0: &Vector3<f64>) -> (f64, f64) {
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
fn check_inputs(arm: &PreparedArm, cyl: &Cylinder, plan: &MotionPlan) -> Result<(), String> {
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
    if !(plan.gripper_open.is_finite() && plan.gripper_closed.is_finite()) {
        return Err("plan: the gripper's open and closed values must be finite".into());
    }
    if !(cyl.radius > 0.0 && cyl.height > 0.0 && cyl.mass > 0.0)
        || !cyl.center.coords.iter().all(|x| x.is_finite())
        || !cyl.axis.iter().all(|x| x.is_finite())
    {
        return Err("cylinder: radius, height, mass must be > 0 and the pose finite".into());
    }
    Ok(())
}

/// How a trial ended early: its outcome and, when unstable, why.
type Ending = (Outcome, Option<String>);

/// Why a phase ended early: the trial's outcome is decided, or a stop was requested.
enum Halt {
    Ended(Ending),
    Stopped,
}

/// The phases a trial goes through: a held cylinder is not lifted.
fn phases_of(cyl: &Cylinder) -> &'static [Phase] {
    if cyl.held {
        &[Phase::Pregrasp, Phase::Approach, Phase::Close]
    } else {
        &[
            Phase::Pregrasp,
            Phase::Approach,
            Phase::Close,
            Phase::Lift,
            Phase::Hold,
        ]
    }
}

/// The scene sections a simulated trial reads, borrowed from the scene.
#[derive(Clone, Copy, Debug)]
pub struct SimConfig<'a> {
    /// The world besides the arm and the cylinder: `[physics]`, `[table]`, the cylinder's
    /// friction.
    pub world: WorldSpec<'a>,
    /// Phase durations (`[motion]`).
    pub motion: &'a MotionConfig,
    /// Outcome thresholds (`[outcome]`).
    pub thresholds: &'a Thresholds,
}

/// Simulates one grasp trial: home → pre-grasp → [reach check] → approach → [knock check]
/// → close → [contact check] → lift → hold → [contacts + lift]. The world is rebuilt on every
/// call, so equal inputs give bit-identical results. The settings are the scene's, checked
/// when it was loaded ([`crate::scene::validate`]); a plan or cylinder that does not fit the
/// arm (wrong vector lengths, non-finite values) comes back as `Unstable` with the reason;
/// this never panics on it. `Err(Stopped)` once `stop` is requested (checked every step).
pub fn simulate(
    arm: &PreparedArm,
    cyl: &Cylinder,
    cfg: &SimConfig,
    plan: &MotionPlan,
    mut trace: Option<&mut dyn FnMut(&StepSample)>,
    stop: Stop,
) -> Result<DynamicResult, Stopped> {
    if let Err(e) = check_inputs(arm, cyl, plan) {
        return Ok(DynamicResult {
            outcome: Outcome::Unstable,
            unstable_reason: Some(format!("bad input: {e}")),
            columns: DynamicColumns {
                sim_steps: Some(0),
                ..DynamicColumns::default()
            },
            evidence: Evidence::default(),
        });
    }
    let mut run = TrialRun::new(arm, cyl, &cfg.world, cfg.motion, plan, cfg.thresholds, stop);
    let (outcome, unstable_reason) = run.run(phases_of(cyl), &mut trace)?;
    run.cols.sim_steps = Some(run.step);
    Ok(DynamicResult {
        outcome,
        unstable_reason,
        columns: run.cols,
        evidence: run.ev,
    })
}

/// The pads' normal forces over the steps of a phase.
#[derive(Default)]
struct PadForces {
    sum: [f64; 2],
    min: [f64; 2],
    steps: u64,
}

impl PadForces {
    fn add(&mut self, f: [f64; 2]) {
        for (k, &fk) in f.iter().enumerate() {
            self.sum[k] += fk;
            self.min[k] = if self.steps == 0 {
                fk
            } else {
                self.min[k].min(fk)
            };
        }
        self.steps += 1;
    }

    /// The mean and least force of each pad (`None` without a step).
    fn columns(&self) -> ([Option<f64>; 2], [Option<f64>; 2]) {
        let n = self.steps as f64;
        let some = |v: f64| (self.steps > 0).then_some(v);
        (self.sum.map(|x| some(x / n)), self.min.map(some))
    }
}

/// What the robustness tugs have done so far.
#[derive(Default)]
struct TugTrack {
    /// The cylinder's position in the TCP frame when the tugs began.
    start: Vector3<f64>,
    /// ... and when the current tug began.
    tug_start: Vector3<f64>,
    /// Largest slip from `start` so far (m).
    slip: f64,
    /// Largest shift of the cylinder in the TCP frame over one tug, its end against its
    /// start (m): the creep a tug leaves.
    creep: f64,
    /// The cylinder was lost (slipped past the limit, or a pad let go after a tug).
    lost: bool,
    /// Largest peak acceleration of a held tug before any loss (m/s²).
    max_accel: f64,
    /// The TCP's last two positions (the older first), for its acceleration.
    tcp: [Option<Vector3<f64>>; 2],
    /// Largest measured TCP acceleration in the current tug (m/s²).
    peak: f64,
    /// Largest |measured peak / nominal − 1| over the tugs so far.
    accel_dev: f64,
}

impl TugTrack {
    /// Takes the TCP position after a step: the acceleration at the step before, by central
    /// differences, counts towards the current tug's peak.
    fn measure_accel(&mut self, tcp: Vector3<f64>, dt: f64) {
        if let [Some(a), Some(b)] = self.tcp {
            self.peak = self.peak.max(((tcp - 2.0 * b + a) / (dt * dt)).norm());
        }
        self.tcp = [self.tcp[1], Some(tcp)];
    }

    /// Closes a tug of nominal peak `accel` with the cylinder at `here` in the TCP frame.
    fn end_tug(&mut self, here: Vector3<f64>, accel: f64) {
        self.creep = self.creep.max((here - self.tug_start).norm());
        self.tug_start = here;
        self.accel_dev = self.accel_dev.max((self.peak / accel - 1.0).abs());
        self.peak = 0.0;
    }
}

/// The cylinder's position in the TCP frame.
fn cylinder_in_tcp(tw: &TrialWorld, arm: &PreparedArm) -> Vector3<f64> {
    let tcp = pose_to_iso(tw.world.bodies[tw.arm.tcp_body].position()) * arm.tcp_local;
    let cyl = vec_to_na(tw.world.bodies[tw.cylinder].translation());
    tcp.inverse_transform_point(&cyl.into()).coords
}

/// The state of one trial while it is simulated.
struct TrialRun<'a> {
    arm: &'a PreparedArm,
    cyl: &'a Cylinder,
    phys: &'a PhysicsSettings,
    dur: &'a MotionConfig,
    plan: &'a MotionPlan,
    thr: &'a Thresholds,
    tw: TrialWorld,
    ctl: Controller<'a>,
    /// The gripper's force-controlled drive.
    grip: GripDrive<'a>,
    /// How each gripper joint follows the drive.
    mimics: Vec<Mimic>,
    /// The pads' friction anchors (the contact hook of every step).
    stiction: Stiction,
    /// The pads' normal forces during the hold.
    hold_forces: PadForces,
    /// Cylinder centroid and axis at the start.
    c0: Point3<f64>,
    axis0: Vector3<f64>,
    /// Reused buffers: no allocation per step.
    st: Readout,
    r: JointRef,
    /// The arm reference at the end of a free-space step.
    r_end: JointRef,
    /// The arm colliders that move, for the free-space test.
    free: FreeSpace,
    /// No free-space step before this step count (after a look found something close).
    recheck_at: u64,
    /// Steps simulated so far.
    step: u64,
    cols: DynamicColumns,
    /// What the culprit is named from.
    ev: Evidence,
    /// The robustness tugs' bookkeeping.
    tugs: TugTrack,
    /// Checked every step.
    stop: Stop<'a>,
}

impl<'a> TrialRun<'a> {
    fn new(
        arm: &'a PreparedArm,
        cyl: &'a Cylinder,
        spec: &WorldSpec<'a>,
        dur: &'a MotionConfig,
        plan: &'a MotionPlan,
        thr: &'a Thresholds,
        stop: Stop<'a>,
    ) -> Self {
        let phys = spec.physics;
        let grip = GripDrive::new(arm, plan.gripper_open, plan.gripper_closed, phys);
        let tw = world::build(arm, cyl, spec, &plan.home, &grip);
        let stiction = Stiction::new(
            &tw.world,
            &tw.arm.pad_colliders,
            tw.cylinder_collider,
            phys.dt,
        );
        let c0 = world::body_point(&tw.world, tw.cylinder);
        let free = FreeSpace::new(&tw.world, &tw.arm.bodies);
        TrialRun {
            arm,
            cyl,
            phys,
            dur,
            plan,
            thr,
            tw,
            ctl: Controller::new(plan, dur),
            grip,
            mimics: arm.gripper_mimics(),
            stiction,
            hold_forces: PadForces::default(),
            c0,
            axis0: *cyl.axis,
            st: Readout {
                q: Vec::with_capacity(arm.n_arm),
                grip: Vec::new(),
                fingers: [0.0; 2],
                tcp: Isometry3::identity(),
                cylinder: Isometry3::identity(),
            },
            r: JointRef::default(),
            r_end: JointRef::default(),
            free,
            recheck_at: 0,
            step: 0,
            cols: DynamicColumns::default(),
            ev: Evidence::default(),
            tugs: TugTrack::default(),
            stop,
        }
    }

    /// Runs the phases in order, judging each at its end.
    fn run(
        &mut self,
        phases: &[Phase],
        trace: &mut Option<&mut dyn FnMut(&StepSample)>,
    ) -> Result<Ending, Stopped> {
        for &phase in phases {
            match self.run_phase(phase, trace) {
                Ok(()) => {}
                Err(Halt::Ended(end)) => {
                    self.ev.decided_step = self.step;
                    return Ok(end);
                }
                Err(Halt::Stopped) => return Err(Stopped),
            }
            self.ev.decided_step = self.step;
            if let Some(outcome) = self.judge(phase) {
                if outcome == Outcome::Success && phase == Phase::Hold {
                    self.robustness(trace)?;
                }
                return Ok((outcome, None));
            }
        }
        Ok((Outcome::Success, None))
    }

    /// The tugs after a successful hold, when the plan has any: the outcome stays the
    /// hold's; the robust_* columns say what the tugs did.
    fn robustness(
        &mut self,
        trace: &mut Option<&mut dyn FnMut(&StepSample)>,
    ) -> Result<(), Stopped> {
        let r = &self.plan.robust;
        if r.tugs.is_empty() && r.not_done == 0 {
            return Ok(());
        }
        self.tugs.start = cylinder_in_tcp(&self.tw, self.arm);
        self.tugs.tug_start = self.tugs.start;
        match self.run_phase(Phase::Robust, trace) {
            Ok(()) => {}
            Err(Halt::Stopped) => return Err(Stopped),
            // A runaway while tugging: the grasp did not survive, the hold's outcome stands.
            Err(Halt::Ended(_)) => self.tugs.lost = true,
        }
        let t = &self.tugs;
        self.cols.robust_slip_mm = Some(t.slip * 1000.0);
        // Held means every planned tug ran and held: a tug the arm could not do is never held.
        self.cols.robust_held = Some(!t.lost && self.plan.robust.not_done == 0);
        self.cols.robust_max_accel = Some(t.max_accel);
        self.cols.robust_creep_mm = Some(t.creep * 1000.0);
        self.cols.robust_accel_dev = Some(t.accel_dev);
        self.cols.robust_not_done = Some(self.plan.robust.not_done as u32);
        Ok(())
    }

    /// Slip and loss during tug step `k` of `n`; true once the cylinder is lost (the phase
    /// ends early: nothing later can change the columns).
    fn track_tug(&mut self, k: u64, n: u64) -> bool {
        let r = &self.plan.robust;
        let here = cylinder_in_tcp(&self.tw, self.arm);
        let slip = (here - self.tugs.start).norm();
        self.tugs.slip = self.tugs.slip.max(slip);
        let dt = self.phys.dt;
        let tug = self.ctl.tug_index(k as f64 * dt);
        let tcp = self.tcp_position();
        self.tugs.measure_accel(tcp, dt);
        let tug_ends = k + 1 == n || self.ctl.tug_index((k + 1) as f64 * dt) != tug;
        if tug_ends {
            self.tugs.end_tug(here, r.tugs[tug].accel);
        }
        if slip > r.slip_limit || (tug_ends && self.contacts() < 2) {
            self.tugs.lost = true;
        } else if tug_ends && !r.tugs[tug].after_not_done {
            // An acceleration counts once every tug at it (all directions) has held.
            let level_ends = r
                .tugs
                .get(tug + 1)
                .is_none_or(|t| t.accel != r.tugs[tug].accel);
            if level_ends {
                self.tugs.max_accel = self.tugs.max_accel.max(r.tugs[tug].accel);
            }
        }
        self.tugs.lost
    }

    /// The TCP's position now.
    fn tcp_position(&self) -> Vector3<f64> {
        let tcp =
            pose_to_iso(self.tw.world.bodies[self.tw.arm.tcp_body].position()) * self.arm.tcp_local;
        tcp.translation.vector
    }

    /// The steps of one phase, with the per-step runaway and knock checks.
    fn run_phase(
        &mut self,
        phase: Phase,
        trace: &mut Option<&mut dyn FnMut(&StepSample)>,
    ) -> Result<(), Halt> {
        let n = steps_of(phase.duration(self.dur, self.plan), self.phys.dt);
        if phase == Phase::Close && self.phys.pad_stiction {
            self.stiction.activate();
        }
        let mut k = 0;
        while k < n {
            if self.stop.requested() {
                return Err(Halt::Stopped);
            }
            let m = self.step_length(phase, k, n);
            self.advance(phase, k, m);
            self.observe(phase);
            // Traced before the checks: the step that decides a knock is the trace's last.
            if let Some(f) = trace.as_deref_mut() {
                self.emit(phase, f);
            }
            if let Some(why) = self.runaway() {
                let why = format!("step {} ({}): {why}", self.step, phase.name());
                return Err(Halt::Ended((Outcome::Unstable, Some(why))));
            }
            if matches!(phase, Phase::Pregrasp | Phase::Approach)
                && self.knocked(phase == Phase::Approach && k + m == n)
            {
                return Err(Halt::Ended((Outcome::Knocked, None)));
            }
            if phase == Phase::Hold {
                let tw = &self.tw;
                let f = grip::pad_forces(
                    &tw.world,
                    &tw.arm.pad_colliders,
                    tw.cylinder_collider,
                    self.phys.dt,
                );
                self.hold_forces.add(f);
            }
            if phase == Phase::Robust && self.track_tug(k, n) {
                break;
            }
            k += m;
        }
        Ok(())
    }

    /// How many `dt` the step from phase step `k` of `n` covers: up to
    /// `physics.free_space_steps` before the fingers close while nothing is disturbed
    /// ([`Self::settled`]) and the arm is clear of the cylinder and the table, else 1.
    fn step_length(&mut self, phase: Phase, k: u64, n: u64) -> u64 {
        let left = n - k;
        let left = match phase {
            Phase::Pregrasp => {
                left.saturating_sub(steps_of(free_space::PREGRASP_SETTLE, self.phys.dt))
            }
            _ => left,
        };
        let m = free_space::max_steps(self.phys.free_space_steps, self.phys.dt).min(left);
        if m <= 1 || !matches!(phase, Phase::Pregrasp | Phase::Approach) {
            return 1;
        }
        if self.step < self.recheck_at {
            return 1;
        }
        if !self.settled(phase, k) {
            self.recheck_at = self.step + free_space::RECHECK_AFTER;
            return 1;
        }
        let tw = &self.tw;
        match self.free.steps(
            &tw.world,
            tw.cylinder_collider,
            self.phys.free_space_clearance,
            self.phys.dt,
            m,
        ) {
            // Something is close: a few dt steps before the next (costly) look.
            1 => {
                self.recheck_at = self.step + free_space::RECHECK_AFTER;
                1
            }
            m => m,
        }
    }

    /// Whether the arm tracks its reference within 0.05 rad (or m) on every joint and the
    /// cylinder is at rest: nothing has been disturbed.
    fn settled(&mut self, phase: Phase, k: u64) -> bool {
        let rb = &self.tw.world.bodies[self.tw.cylinder];
        if rb.linvel().length() as f64 > free_space::REST_SPEED
            || rb.angvel().length() as f64 > free_space::REST_SPIN
        {
            return false;
        }
        read_state(&self.tw, self.arm, &mut self.st);
        self.ctl
            .arm(phase, k as f64 * self.phys.dt, &mut self.r_end);
        let lim = free_space::TRACKING_LIMIT;
        self.st
            .q
            .iter()
            .zip(&self.r_end.q)
            .all(|(q, r)| (q - r).abs() <= lim)
    }

    /// One physics step of `m` dt from phase step `k`. Targets at the start of the step with
    /// velocity feed-forward: zero lag in steady tracking. A longer step feeds forward the
    /// reference's mean velocity over the step, so it ends on the reference.
    fn advance(&mut self, phase: Phase, k: u64, m: u64) {
        let dt = self.phys.dt;
        let t = k as f64 * dt;
        let h = m as f64 * dt;
        self.ctl.arm(phase, t, &mut self.r);
        self.ctl.arm(phase, t + h, &mut self.r_end);
        if m > 1 {
            for (v, (a, b)) in self.r.qd.iter_mut().zip(self.r.q.iter().zip(&self.r_end.q)) {
                *v = (b - a) / h;
            }
        }
        controller::apply(
            &mut self.tw.world,
            &self.tw.arm,
            &self.r,
            &self.r_end.q,
            h,
            &self.grip,
            &self.mimics,
            &mut self.st.grip,
            self.ctl.grip(phase),
        );
        if m == 1 {
            self.tw.world.step_with_events(&self.stiction, &());
            self.stiction.update(&self.tw.world);
        } else {
            self.long_step(m);
        }
        self.step += m;
    }

    /// One free-space step of `m` dt with [`free_space::PGS_FACTOR`] times the PGS
    /// iterations; nothing can touch the cylinder in it, so it keeps its state (a resting
    /// cylinder stepped at m dt would settle, creep or roll differently). The settings of a
    /// `dt` step are restored after it.
    fn long_step(&mut self, m: u64) {
        let params = &mut self.tw.world.integration_parameters;
        params.dt = (m as f64 * self.phys.dt) as f32;
        params.num_internal_pgs_iterations =
            self.phys.internal_pgs_iterations * free_space::PGS_FACTOR;
        let rb = &self.tw.world.bodies[self.tw.cylinder];
        let (pose, v, w) = (*rb.position(), rb.linvel(), rb.angvel());
        // Nothing touches the cylinder in a free-space step: no pad is stuck to it.
        self.tw.world.step_with_events(&self.stiction, &());
        let rb = &mut self.tw.world.bodies[self.tw.cylinder];
        rb.set_position(pose, false);
        rb.set_linvel(v, false);
        rb.set_angvel(w, false);
        let params = &mut self.tw.world.integration_parameters;
        params.dt = self.phys.dt as f32;
        params.num_internal_pgs_iterations = self.phys.internal_pgs_iterations;
    }

    /// Runaway checks: cylinder and TCP body every step, quarantine reports.
    fn runaway(&self) -> Option<String> {
        let tw = &self.tw;
        body_runaway(tw, tw.cylinder, self.phys, "cylinder")
            .or_else(|| body_runaway(tw, tw.arm.tcp_body, self.phys, "tcp link"))
            .or_else(|| {
                (!tw.world.quarantine().is_empty())
                    .then(|| "engine quarantined a body or collider".to_string())
            })
    }

    /// Knock check, every step before the fingers close; records the motion when knocked or
    /// at the `last` approach step.
    fn knocked(&mut self, last: bool) -> bool {
        let (shift, tilt) = cylinder_motion(&self.tw, &self.c0, &self.axis0);
        let knocked = shift > self.thr.knock_shift || tilt > self.thr.knock_tilt_deg;
        if knocked || last {
            self.cols.cyl_shift_before_close = Some(shift);
            self.cols.cyl_tilt_before_close = Some(tilt);
        }
        knocked
    }

    /// Records the evidence of this step: the first arm touch of the cylinder before the
    /// lift, and each pad's last touch during lift and hold.
    fn observe(&mut self, phase: Phase) {
        let w = Watched {
            cylinder: self.tw.cylinder_collider,
            arm_bodies: &self.tw.arm.bodies,
            pads: &self.tw.arm.pad_colliders,
            distance: self.thr.contact_distance,
        };
        match phase {
            Phase::Pregrasp | Phase::Approach | Phase::Close => {
                if self.ev.first_touch.is_none() && w.arm_touches(&self.tw.world) {
                    read_state(&self.tw, self.arm, &mut self.st);
                    self.ev.first_touch = Some(Touch {
                        step: self.step,
                        phase: phase.name(),
                        q: self.st.q.clone(),
                        fingers: self.st.fingers,
                        cylinder: self.st.cylinder,
                    });
                }
            }
            Phase::Lift | Phase::Hold => {
                for k in 0..2 {
                    if w.pad_touches(&self.tw.world, k) {
                        self.ev.pad_last_touch[k] = Some(self.step);
                        self.ev.pad_last_phase[k] = phase.name();
                    }
                }
            }
            Phase::Robust => {}
        }
    }

    /// Fingers touching the cylinder within the contact distance.
    fn contacts(&self) -> u8 {
        contact::fingers_in_contact(
            &self.tw.world,
            &self.tw.arm.pad_colliders,
            self.tw.cylinder_collider,
            self.thr.contact_distance,
        )
    }

    /// Hands the state after this step to the trace.
    fn emit(&mut self, phase: Phase, f: &mut dyn FnMut(&StepSample)) {
        read_state(&self.tw, self.arm, &mut self.st);
        let sample = StepSample {
            step: self.step,
            time: self.step as f64 * self.phys.dt,
            phase: phase.name(),
            q: self.st.q.clone(),
            q_ref: self.r.q.clone(),
            fingers: self.st.fingers,
            tcp: self.st.tcp,
            cylinder: self.st.cylinder,
            finger_contacts: self.contacts(),
            pad_forces: grip::pad_forces(
                &self.tw.world,
                &self.tw.arm.pad_colliders,
                self.tw.cylinder_collider,
                self.phys.dt,
            ),
            pads_stuck: [self.stiction.stuck(0), self.stiction.stuck(1)],
        };
        f(&sample);
    }

    /// The check at the end of `phase`: `Some` outcome when the trial ends here.
    fn judge(&mut self, phase: Phase) -> Option<Outcome> {
        match phase {
            Phase::Pregrasp => self.judge_reach(),
            Phase::Approach => {
                if self.cols.cyl_shift_before_close.is_none() {
                    // Zero-length approach: measure now.
                    let (shift, tilt) = cylinder_motion(&self.tw, &self.c0, &self.axis0);
                    self.cols.cyl_shift_before_close = Some(shift);
                    self.cols.cyl_tilt_before_close = Some(tilt);
                }
                None
            }
            Phase::Close => {
                let n = self.contacts();
                self.cols.contacts_after_close = Some(n);
                let pads = &self.tw.arm.pad_colliders;
                let cyl = self.tw.cylinder_collider;
                self.ev.pad_distances = Some([0, 1].map(|k| {
                    contact::finger_distance(&self.tw.world, &pads[k], cyl, f64::INFINITY)
                        .unwrap_or(f64::INFINITY)
                }));
                if n < 2 {
                    Some(Outcome::Missed)
                } else if self.cyl.held {
                    Some(Outcome::Success)
                } else {
                    None
                }
            }
            Phase::Lift | Phase::Robust => None,
            Phase::Hold => Some(self.judge_hold()),
        }
    }

    /// Reach check at the end of the pre-grasp move.
    fn judge_reach(&mut self) -> Option<Outcome> {
        read_state(&self.tw, self.arm, &mut self.st);
        let goal = &self.plan.pregrasp_tcp;
        let e = (self.st.tcp.translation.vector - goal.translation.vector).norm();
        let a = rot_angle_deg(&self.st.tcp.rotation, &goal.rotation);
        let lags = self
            .st
            .q
            .iter()
            .zip(&self.plan.pregrasp)
            .map(|(q, r)| (q - r).abs());
        self.ev.lag = lags.enumerate().max_by(|a, b| a.1.total_cmp(&b.1));
        self.cols.reach_err = Some(e);
        self.cols.reach_rot_err = Some(a);
        (!(e <= self.thr.reach_pos && a <= self.thr.reach_rot_deg)).then_some(Outcome::Unreached)
    }

    /// Contacts and lift at the end of the hold.
    fn judge_hold(&mut self) -> Outcome {
        let n = self.contacts();
        read_state(&self.tw, self.arm, &mut self.st);
        let dz = self.st.cylinder.translation.z - self.c0.z;
        self.cols.contacts_after_hold = Some(n);
        self.cols.lift_dz = Some(dz);
        let ([m1, m2], [l1, l2]) = self.hold_forces.columns();
        (self.cols.pad1_force, self.cols.pad2_force) = (m1, m2);
        (self.cols.pad1_force_min, self.cols.pad2_force_min) = (l1, l2);
        self.cols.finger_gap_after_hold = Some(match self.arm.gap {
            GapRule::Linear { zero_width } => {
                zero_width + (self.st.fingers[0] + self.st.fingers[1])
            }
            GapRule::Measured => contact::pad_gap(&self.tw.world, &self.tw.arm.pad_colliders),
        });
        if n == 2 && dz >= self.thr.lift_min {
            Outcome::Success
        } else {
            Outcome::Dropped
        }
    }
}
