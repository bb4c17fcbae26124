//! Target TCP pose → joint solution, by damped least squares with joint limits and
//! deterministic restarts; a failure carries its residuals.
//!
//! Iteration (Wampler's damped least squares): e = [p* − p; log(R* Rᵀ)],
//! Δq = Jᵀ (J Jᵀ + λ² I)⁻¹ e, scaled so that max |Δq| ≤ `step_cap`. Joints that sit at a
//! limit and are pushed outwards are frozen (their Jacobian column is zeroed) and the step
//! is recomputed; every step is clamped into the limits ("freeze and clamp").

use nalgebra::{Dyn, Isometry3, Matrix6, OMatrix, Vector6, U6};
use rand::Rng;
use serde::{Deserialize, Serialize};

use crate::robot::model::RobotModel;
use crate::stop::Stop;
use crate::validate::{at_most, positive};

/// Solver settings (the scene's `[ik]` section).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct IkParams {
    /// Iterations per attempt, 1..=[`MAX_ITERATIONS`].
    pub max_iterations: usize,
    /// Damping λ (metres / radians of error scale).
    pub damping: f64,
    /// Largest joint step per iteration, radians.
    pub step_cap: f64,
    /// Extra attempts from random starts (drawn from the trial's RNG) after the seed start,
    /// at most [`MAX_RESTARTS`].
    pub restarts: usize,
    /// Acceptance: position residual, metres (SPEC: 1 mm).
    pub pos_tol: f64,
    /// Acceptance: rotation residual, radians (SPEC: 0.01 rad).
    pub rot_tol: f64,
}

impl Default for IkParams {
    fn default() -> Self {
        Self {
            max_iterations: 100,
            damping: 0.05,
            step_cap: 0.5,
            restarts: 8,
            pos_tol: 0.001,
            rot_tol: 0.01,
        }
    }
}

/// Most iterations per attempt (`ik.max_iterations`): each is a Jacobian and a 6×6 solve.
pub const MAX_ITERATIONS: usize = 10_000;

/// Most random restarts per solve (`ik.restarts`): each is a whole attempt, and every
/// candidate of every trial solves twice.
pub const MAX_RESTARTS: usize = 1000;

impl IkParams {
    /// Checks the values (counts 1..=[`MAX_ITERATIONS`] and 0..=[`MAX_RESTARTS`], the rest
    /// finite and > 0); the message names the field.
    pub fn validate(&self) -> Result<(), String> {
        if self.max_iterations == 0 {
            return Err("ik.max_iterations: must be >= 1".into());
        }
        at_most(
            "ik.max_iterations",
            self.max_iterations as u64,
            MAX_ITERATIONS as u64,
        )?;
        at_most("ik.restarts", self.restarts as u64, MAX_RESTARTS as u64)?;
        positive("ik.damping", self.damping)?;
        positive("ik.step_cap", self.step_cap)?;
        positive("ik.pos_tol", self.pos_tol)?;
        positive("ik.rot_tol", self.rot_tol)
    }
}

/// A solve that met the tolerances.
#[derive(Debug, Clone, PartialEq)]
pub struct IkSolution {
    /// Joint configuration, inside the limits.
    pub q: Vec<f64>,
    /// Iterations used, summed over attempts.
    pub iterations: usize,
    /// Final position residual, metres.
    pub pos_err: f64,
    /// Final rotation residual, radians.
    pub rot_err: f64,
}

/// Why a solve failed.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum IkFailureKind {
    /// No attempt converged, even ignoring the joint limits.
    NotConverged,
    /// It converges only outside the joint limits.
    Limits,
}

/// A solve that did not meet the tolerances, with the best residuals seen.
#[derive(Debug, Clone, PartialEq)]
pub struct IkFailure {
    /// Why.
    pub kind: IkFailureKind,
    /// Iterations used, summed over attempts.
    pub iterations: usize,
    /// Best position residual, metres.
    pub pos_err: f64,
    /// Best rotation residual, radians.
    pub rot_err: f64,
    /// With [`IkFailureKind::Limits`], the arm joint farthest outside its limits in the
    /// solution found without them.
    pub outside: Option<usize>,
}

/// Position and rotation residuals of `q` against `target`.
pub fn residuals(robot: &RobotModel, q: &[f64], target: &Isometry3<f64>) -> (f64, f64) {
    let tcp = robot.tcp_pose(q);
    let dp = (target.translation.vector - tcp.translation.vector).norm();
    let dr = tcp.rotation.angle_to(&target.rotation);
    (dp, dr)
}

struct Attempt {
    q: Vec<f64>,
    iterations: usize,
    pos_err: f64,
    rot_err: f64,
}

fn attempt(
    robot: &RobotModel,
    target: &Isometry3<f64>,
    start: &[f64],
    p: &IkParams,
    clamp: bool,
    stop: Stop,
) -> Attempt {
    let n = robot.dof();
    let mut q = start.to_vec();
    if clamp {
        clamp_q(robot, &mut q);
    }
    let lambda2 = p.damping * p.damping;
    let mut iterations = 0;
    // Converge well inside the acceptance tolerances so that f32 physics and the
    // straight-line waypoints start from an accurate solution.
    let (pos_goal, rot_goal) = (p.pos_tol * 0.01, p.rot_tol * 0.01);
    let mut dq = vec![0.0; n];
    // Stagnation: an attempt whose error has not dropped by 1% over `WINDOW` iterations is
    // stuck in a local minimum (or at the limits) and is abandoned for the next restart.
    const WINDOW: usize = 10;
    let mut history = [f64::INFINITY; WINDOW];
    loop {
        let (tcp, mut j) = robot.tcp_jacobian(&q);
        let ep = target.translation.vector - tcp.translation.vector;
        let er = (target.rotation * tcp.rotation.inverse()).scaled_axis();
        let (pos_err, rot_err) = (ep.norm(), er.norm());
        let score = pos_err / p.pos_tol + rot_err / p.rot_tol;
        let stuck = score > 1.0 && score > 0.99 * history[iterations % WINDOW];
        history[iterations % WINDOW] = score;
        let done = (pos_err <= pos_goal && rot_err <= rot_goal) || iterations >= p.max_iterations;
        if done || stuck || stop.requested() {
            return Attempt {
                q,
                iterations,
                pos_err,
                rot_err,
            };
        }
        iterations += 1;
        let e = Vector6::new(ep.x, ep.y, ep.z, er.x, er.y, er.z);
        damped_step(robot, &q, &mut j, &e, lambda2, clamp, &mut dq);
        let max = dq.iter().fold(0.0f64, |m, v| m.max(v.abs()));
        let scale = if max > p.step_cap {
            p.step_cap / max
        } else {
            1.0
        };
        for i in 0..n {
            q[i] += dq[i] * scale;
        }
        if clamp {
            clamp_q(robot, &mut q);
        }
    }
}

/// One damped least-squares step `dq` = Jᵀ (J Jᵀ + λ² I)⁻¹ e. With `clamp`, joints at a
/// limit that the step pushes outwards are frozen (their column of `j` zeroed) and the step
/// is solved once more.
fn damped_step(
    robot: &RobotModel,
    q: &[f64],
    j: &mut OMatrix<f64, U6, Dyn>,
    e: &Vector6<f64>,
    lambda2: f64,
    clamp: bool,
    dq: &mut [f64],
) {
    for pass in 0..2 {
        let jjt: Matrix6<f64> = &*j * j.transpose() + Matrix6::identity() * lambda2;
        let y = match jjt.cholesky() {
            Some(ch) => ch.solve(e),
            None => Vector6::zeros(),
        };
        let step = j.transpose() * y;
        dq.copy_from_slice(step.as_slice());
        if !clamp || pass == 1 {
            break;
        }
        // Freeze joints at a limit that the step pushes outwards, then solve again.
        let mut frozen = false;
        for i in 0..robot.dof() {
            let l = &robot.arm_limits[i];
            if (q[i] <= l.lower + 1e-12 && dq[i] < 0.0) || (q[i] >= l.upper - 1e-12 && dq[i] > 0.0)
            {
                j.column_mut(i).fill(0.0);
                frozen = true;
            }
        }
        if !frozen {
            break;
        }
    }
}

fn clamp_q(robot: &RobotModel, q: &mut [f64]) {
    for (v, l) in q.iter_mut().zip(&robot.arm_limits) {
        *v = v.clamp(l.lower, l.upper);
    }
}

/// The k-th restart start: home blended towards a uniform random configuration, farther
/// with each restart, so early restarts stay in home's posture family.
fn restart_start<R: Rng>(robot: &RobotModel, k: usize, restarts: usize, rng: &mut R) -> Vec<f64> {
    let t = (k as f64 / restarts.max(1) as f64).min(1.0);
    robot
        .home
        .iter()
        .zip(&robot.arm_limits)
        .map(|(h, l)| {
            let r: f64 = rng.random_range(l.lower..=l.upper);
            h + t * (r - h)
        })
        .collect()
}

/// Solves for `target` starting from `seed`, then from `params.restarts` random starts.
/// Returns the first attempt within tolerance and inside the limits. Once `stop` is
/// requested the solve ends within one iteration, as a failure the caller discards (it
/// checks `stop` itself).
pub fn solve<R: Rng>(
    robot: &RobotModel,
    target: &Isometry3<f64>,
    seed: &[f64],
    params: &IkParams,
    rng: &mut R,
    stop: Stop,
) -> Result<IkSolution, IkFailure> {
    let mut iterations = 0;
    let mut best = (f64::INFINITY, f64::INFINITY);
    for k in 0..=params.restarts {
        let start = if k == 0 {
            seed.to_vec()
        } else {
            restart_start(robot, k, params.restarts, rng)
        };
        let a = attempt(robot, target, &start, params, true, stop);
        iterations += a.iterations;
        if a.pos_err <= params.pos_tol && a.rot_err <= params.rot_tol {
            return Ok(IkSolution {
                q: a.q,
                iterations,
                pos_err: a.pos_err,
                rot_err: a.rot_err,
            });
        }
        if a.pos_err + a.rot_err < best.0 + best.1 {
            best = (a.pos_err, a.rot_err);
        }
        if stop.requested() {
            break;
        }
    }
    // Diagnose: would it converge without the limits? (One attempt from the seed.)
    let free = attempt(robot, target, seed, params, false, stop);
    iterations += free.iterations;
    let (kind, outside) = if free.pos_err <= params.pos_tol && free.rot_err <= params.rot_tol {
        (IkFailureKind::Limits, farthest_outside(robot, &free.q))
    } else {
        (IkFailureKind::NotConverged, None)
    };
    Err(IkFailure {
        kind,
        iterations,
        pos_err: best.0,
        rot_err: best.1,
        outside,
    })
}

/// The arm joint of `q` farthest outside its limits, if any is.
fn farthest_outside(robot: &RobotModel, q: &[f64]) -> Option<usize> {
    q.iter()
        .zip(&robot.arm_limits)
        .map(|(v, l)| (l.lower - v).max(v - l.upper))
        .enumerate()
        .filter(|(_, over)| *over > 0.0)
        .max_by(|a, b| a.1.total_cmp(&b.1))
        .map(|(i, _)| i)
}

/// A single warm-started attempt without restarts (for waypoints along a line, where the
/// previous waypoint's solution is an excellent start). Stops like [`solve`].
pub fn solve_warm(
    robot: &RobotModel,
    target: &Isometry3<f64>,
    seed: &[f64],
    params: &IkParams,
    stop: Stop,
) -> Result<IkSolution, IkFailure> {
    let a = attempt(robot, target, seed, params, true, stop);
    if a.pos_err <= params.pos_tol && a.rot_err <= params.rot_tol {
        Ok(IkSolution {
            q: a.q,
            iterations: a.iterations,
            pos_err: a.pos_err,
            rot_err: a.rot_err,
        })
    } else {
        Err(IkFailure {
            kind: IkFailureKind::NotConverged,
            iterations: a.iterations,
            pos_err: a.pos_err,
            rot_err: a.rot_err,
            outside: None,
        })
    }
}
