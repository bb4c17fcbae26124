//! Straight TCP lines in joint space: the minimum-jerk time scaling and the IK waypoints
//! along a line, which the motion plan (approach, lift) and the tugs follow.

use nalgebra::{Isometry3, Translation3};

use crate::robot::ik::{self, IkParams};
use crate::robot::model::RobotModel;
use crate::stop::{Stop, Stopped};

/// Minimum-jerk time scaling s(τ) = 10τ³ − 15τ⁴ + 6τ⁵ and ds/dτ, τ clamped to [0, 1]
/// (Flash & Hogan 1985): zero velocity and acceleration at both ends of a move. The one
/// time scaling of the joint-space pre-grasp move and of the waypoints along straight lines.
/// `s` is evaluated as t²·t·(10 − 15t + 6t²) (the controller's order); the waypoints used
/// t·t·t·(10 − 15t + 6·t·t), which is bit-identical at the shipped 21 waypoints per line.
pub fn min_jerk(tau: f64) -> (f64, f64) {
    let t = tau.clamp(0.0, 1.0);
    let t2 = t * t;
    let s = t2 * t * (10.0 - 15.0 * t + 6.0 * t2);
    let ds = 30.0 * t2 * (1.0 - 2.0 * t + t2);
    (s, ds)
}

/// IK residuals of every waypoint along a straight TCP line (m, rad): the scene's 1 mm
/// acceptance tolerance would let the reference jump by up to 1 mm from one waypoint to the
/// next, 57 m/s² at one waypoint per 1/240 s step; at 1 µm a tug's measured peak TCP
/// acceleration is within a few per cent of the nominal.
pub const PATH_POS_TOL: f64 = 1e-6;
/// See [`PATH_POS_TOL`].
pub const PATH_ROT_TOL: f64 = 1e-6;

/// The IK settings of path following: the scene's, with the path tolerances.
pub fn path_ik(ik: &IkParams) -> IkParams {
    IkParams {
        pos_tol: PATH_POS_TOL,
        rot_tol: PATH_ROT_TOL,
        ..ik.clone()
    }
}

/// A straight TCP line: its two ends, the joint solution at the start and, if known, at
/// the end.
#[derive(Clone, Copy, Debug)]
pub struct Line<'a> {
    /// TCP pose at the start.
    pub from: &'a Isometry3<f64>,
    /// TCP pose at the end.
    pub to: &'a Isometry3<f64>,
    /// Joint solution at `from`: the first waypoint.
    pub q_from: &'a [f64],
    /// Joint solution at `to`, the last waypoint when given (else solved by IK).
    pub q_to: Option<&'a [f64]>,
}

/// IK solutions along `line` (same orientation at both ends): `n` waypoints equally spaced
/// in time with min-jerk spacing along the line, each solve warm-started from the last solved
/// one, to the path tolerances ([`path_ik`]) or, failing that, to `ik`'s own. The first is
/// `line.q_from`, the last `line.q_to` when given; `None` where the solve failed. `Err(Stopped)` once `stop` is requested (checked per waypoint and inside each
/// solve).
pub fn solve_line(
    robot: &RobotModel,
    n: usize,
    ik: &IkParams,
    line: Line,
    stop: Stop,
) -> Result<Vec<Option<Vec<f64>>>, Stopped> {
    let Line {
        from,
        to,
        q_from,
        q_to,
    } = line;
    let mut out: Vec<Option<Vec<f64>>> = Vec::with_capacity(n);
    out.push(Some(q_from.to_vec()));
    let mut prev = q_from.to_vec();
    for i in 1..n {
        if i == n - 1 {
            if let Some(q) = q_to {
                out.push(Some(q.to_vec()));
                break;
            }
        }
        let (s, _) = min_jerk(i as f64 / (n - 1) as f64);
        let p = from.translation.vector.lerp(&to.translation.vector, s);
        let target =
            Isometry3::from_parts(Translation3::from(p), from.rotation.slerp(&to.rotation, s));
        // The path tolerance first; where the arm cannot get that close (next to a
        // singularity or a joint limit), the scene's acceptance tolerance.
        let solved = ik::solve_warm(robot, &target, &prev, &path_ik(ik), stop)
            .or_else(|_| ik::solve_warm(robot, &target, &prev, ik, stop));
        stop.check()?;
        match solved {
            Ok(sol) => {
                prev = sol.q.clone();
                out.push(Some(sol.q));
            }
            Err(_) => out.push(None),
        }
    }
    Ok(out)
}

/// `n` joint waypoints along `line` ([`solve_line`]); a waypoint that does not solve is
/// interpolated in joint space between its neighbours' solutions.
pub fn line_waypoints(
    robot: &RobotModel,
    n: usize,
    ik: &IkParams,
    line: Line,
    stop: Stop,
) -> Result<Vec<Vec<f64>>, Stopped> {
    Ok(fill_gaps(solve_line(robot, n, ik, line, stop)?))
}

/// The waypoints of [`solve_line`] with each unsolved one interpolated in joint space between
/// its solved neighbours (the last solved one where none follows).
pub(crate) fn fill_gaps(out: Vec<Option<Vec<f64>>>) -> Vec<Vec<f64>> {
    let solved: Vec<usize> = (0..out.len()).filter(|&i| out[i].is_some()).collect();
    let mut filled = Vec::with_capacity(out.len());
    for i in 0..out.len() {
        if let Some(q) = &out[i] {
            filled.push(q.clone());
            continue;
        }
        let lo = *solved
            .iter()
            .rev()
            .find(|&&k| k < i)
            .expect("first is solved");
        let hi = solved.iter().find(|&&k| k > i).copied();
        let a = out[lo].as_ref().expect("solved");
        let q = match hi {
            Some(hi) => {
                let b = out[hi].as_ref().expect("solved");
                let t = (i - lo) as f64 / (hi - lo) as f64;
                a.iter().zip(b).map(|(x, y)| x + t * (y - x)).collect()
            }
            None => a.clone(),
        };
        filled.push(q);
    }
    filled
}
