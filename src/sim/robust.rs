//! Robustness after the hold (the scene's `[robustness]` section): the gripper holds the
//! lifted cylinder while the arm tugs it along several directions with known peak
//! accelerations, the way GraspDataGen tugs in several directions. Each tug is a
//! minimum-jerk move out by a distance D and back, both of duration T; its peak TCP
//! acceleration is a = (10/√3) · D / T² (the maximum of the minimum-jerk profile's second
//! derivative, 10/√3 ≈ 5.774 at τ = (3 − √3)/6), so D = a · T² · √3 / 10.

use nalgebra::{Isometry3, Translation3, Vector3};
use serde::{Deserialize, Serialize};

use crate::robot::ik::IkParams;
use crate::robot::model::RobotModel;
use crate::sim::path::{solve_line, Line};
use crate::stop::{Stop, Stopped};
use crate::validate::{finite, positive};

/// Peak acceleration of a minimum-jerk move over distance 1 in time 1: 10/√3.
pub const MIN_JERK_PEAK_ACCEL: f64 = 5.773_502_691_896_258;

/// The scene's `[robustness]` section; off unless `enabled`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RobustConfig {
    /// Whether successful holds are tugged (false: the trial ends at the hold, as SPEC §2.5).
    pub enabled: bool,
    /// Tug directions in the world frame (normalised; need not be unit length).
    pub directions: Vec<[f64; 3]>,
    /// Peak TCP accelerations, m/s², tried in this order, each in every direction: the
    /// largest one whose tugs all hold is the trial's `robust_max_accel`. Each is in (0, 1000]
    /// and its tug D = a·T²·√3/10 at most 0.5 m.
    pub accelerations: Vec<f64>,
    /// Duration of each half of a tug (out, then back), s: 0.02 to 2, and at least 10
    /// physics steps.
    pub move_time: f64,
    /// The cylinder is lost when it has slipped this far in the gripper (m) or a pad has let
    /// go at the end of a tug.
    pub slip_limit: f64,
}

impl Default for RobustConfig {
    fn default() -> Self {
        RobustConfig {
            enabled: false,
            directions: vec![
                [0.0, 0.0, 1.0],
                [1.0, 0.0, 0.0],
                [-1.0, 0.0, 0.0],
                [0.0, 1.0, 0.0],
                [0.0, -1.0, 0.0],
            ],
            accelerations: vec![5.0, 10.0, 20.0],
            move_time: 0.25,
            slip_limit: 0.01,
        }
    }
}

/// Most tugs (directions × accelerations) one trial may make.
pub const MAX_TUGS: usize = 100;

/// The range of `move_time`, s: shorter is a jolt the physics step cannot resolve, longer
/// a tug that takes a trial's whole step budget.
pub const MOVE_TIME_RANGE: [f64; 2] = [0.02, 2.0];

/// The largest peak acceleration, m/s² (about 100 g).
pub const MAX_ACCEL: f64 = 1000.0;

/// The longest tug, m: D = a · T² / (10/√3) beyond this is a move no arm makes from the
/// lifted pose, so the tug would never run.
pub const MAX_TUG_DISTANCE: f64 = 0.5;

/// Fewest physics steps in each half of a tug: fewer do not resolve its minimum-jerk
/// profile, so the peak acceleration would not be the one named.
pub const MIN_TUG_STEPS: f64 = 10.0;

impl RobustConfig {
    /// Checks the section; messages name `robustness.*`.
    pub fn validate(&self) -> Result<(), String> {
        if !self.enabled {
            return Ok(());
        }
        let [lo, hi] = MOVE_TIME_RANGE;
        if !(lo..=hi).contains(&self.move_time) {
            return Err(format!(
                "robustness.move_time: must be {lo}..={hi} s, got {}",
                self.move_time
            ));
        }
        positive("robustness.slip_limit", self.slip_limit)?;
        let n = self.directions.len() * self.accelerations.len();
        if n == 0 || n > MAX_TUGS {
            return Err(format!(
                "robustness.directions, robustness.accelerations: {n} tugs; expected 1..={MAX_TUGS}"
            ));
        }
        for (i, d) in self.directions.iter().enumerate() {
            for v in d {
                finite(&format!("robustness.directions[{i}]"), *v)?;
            }
            if Vector3::from(*d).norm() < 1e-9 {
                return Err(format!("robustness.directions[{i}]: a zero vector"));
            }
        }
        for (i, a) in self.accelerations.iter().enumerate() {
            self.check_accel(i, *a)?;
        }
        Ok(())
    }

    /// Acceleration `i` is in (0, [`MAX_ACCEL`]] and its tug no longer than
    /// [`MAX_TUG_DISTANCE`].
    fn check_accel(&self, i: usize, a: f64) -> Result<(), String> {
        let field = format!("robustness.accelerations[{i}]");
        positive(&field, a)?;
        if a > MAX_ACCEL {
            return Err(format!(
                "{field}: must be at most {MAX_ACCEL} m/s², got {a}"
            ));
        }
        let d = self.distance(a);
        if d > MAX_TUG_DISTANCE {
            return Err(format!(
                "{field}: {a} m/s² with robustness.move_time = {} s is a tug of {d:.3} m, more than {MAX_TUG_DISTANCE} m (lower the acceleration or move_time)",
                self.move_time
            ));
        }
        Ok(())
    }

    /// Each half of a tug spans at least [`MIN_TUG_STEPS`] physics steps of `dt`.
    pub fn check_dt(&self, dt: f64) -> Result<(), String> {
        if self.enabled && self.move_time / dt < MIN_TUG_STEPS {
            return Err(format!(
                "robustness.move_time: {} s is {:.1} physics steps at physics.dt = {dt} s; expected at least {MIN_TUG_STEPS} so the tug's peak acceleration is the one named",
                self.move_time,
                self.move_time / dt
            ));
        }
        Ok(())
    }

    /// Tug distance for peak acceleration `a`: D = a · T² / (10/√3).
    pub fn distance(&self, a: f64) -> f64 {
        a * self.move_time * self.move_time / MIN_JERK_PEAK_ACCEL
    }

    /// Total duration of `n` tugs, s.
    pub fn duration(&self, n: usize) -> f64 {
        2.0 * self.move_time * n as f64
    }

    /// Physics steps of `dt` in each half of a tug (at least 1).
    pub fn steps(&self, dt: f64) -> u64 {
        ((self.move_time / dt).round() as u64).max(1)
    }
}

/// One planned tug: its peak acceleration, direction and the joint waypoints of its two
/// straight TCP moves, one physics step apart.
#[derive(Clone, Debug, PartialEq)]
pub struct Tug {
    /// Peak TCP acceleration, m/s².
    pub accel: f64,
    /// Unit direction in the world frame.
    pub direction: Vector3<f64>,
    /// Out along `direction` by D with minimum-jerk timing: first the lifted configuration.
    pub out: Vec<Vec<f64>>,
    /// Back to the lifted configuration: `out` reversed.
    pub back: Vec<Vec<f64>>,
    /// Whether a tug planned before it could not be done: its acceleration then cannot be
    /// the trial's `robust_max_accel`, whose tugs must all have held.
    pub after_not_done: bool,
}

/// The tugs of a trial, and how many of the planned ones the arm cannot do.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Tugs {
    /// The tugs to run, in order.
    pub run: Vec<Tug>,
    /// Planned tugs left out: the arm cannot follow their straight line (IK fails along it,
    /// e.g. at a joint limit).
    pub not_done: usize,
}

/// The tugs of a trial lifted to `lifted_tcp` at `lifted_q` (`ik_params`: the scene's IK;
/// the lines are solved to [`crate::sim::path::path_ik`]'s tolerances first), acceleration by acceleration: each moves the TCP along
/// a straight line out by D and back, IK solved at every physics step (`dt`) of the
/// minimum-jerk profile, warm-started along the path, so the TCP follows the line and its
/// peak acceleration is the nominal one; the way back retraces it. A tug whose line does not
/// solve is left out and counted. Empty when the section is off.
pub fn plan_tugs(
    robot: &RobotModel,
    cfg: &RobustConfig,
    ik_params: &IkParams,
    lifted_tcp: &Isometry3<f64>,
    lifted_q: &[f64],
    dt: f64,
    stop: Stop,
) -> Result<Tugs, Stopped> {
    let mut tugs = Tugs::default();
    if !cfg.enabled {
        return Ok(tugs);
    }
    let n = cfg.steps(dt) as usize + 1;
    for &accel in &cfg.accelerations {
        for d in &cfg.directions {
            let direction = Vector3::from(*d).normalize();
            let shift = Translation3::from(direction * cfg.distance(accel));
            let far = shift * lifted_tcp;
            let line = Line {
                from: lifted_tcp,
                to: &far,
                q_from: lifted_q,
                q_to: None,
            };
            let path = solve_line(robot, n, ik_params, line, stop)?;
            let Some(out) = path.into_iter().collect::<Option<Vec<_>>>() else {
                tugs.not_done += 1;
                continue;
            };
            // The way back is the way out reversed: the minimum-jerk profile is symmetric,
            // s(1 − τ) = 1 − s(τ), so the TCP retraces the line and ends at `lifted_q`.
            let back = out.iter().rev().cloned().collect();
            let after_not_done = tugs.not_done > 0;
            tugs.run.push(Tug {
                accel,
                direction,
                out,
                back,
                after_not_done,
            });
        }
    }
    Ok(tugs)
}

/// What the tugs did to the grasp.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct RobustResult {
    /// Largest slip of the cylinder in the gripper during the tugs, m.
    pub slip: f64,
    /// Whether the cylinder was still held after every tug.
    pub held: bool,
    /// Largest peak acceleration whose tugs (and all before them) held, m/s² (0: none).
    pub max_accel: f64,
}

#[cfg(test)]
mod tests {
    use super::*;

    /// s(τ) of the minimum-jerk profile (as `crate::sim::path::min_jerk`).
    fn s(t: f64) -> f64 {
        t * t * t * (10.0 - 15.0 * t + 6.0 * t * t)
    }

    #[test]
    fn the_peak_of_a_minimum_jerk_move_is_ten_over_root_three() {
        // Second derivative by central differences of s(τ) = 10τ³ − 15τ⁴ + 6τ⁵.
        let h = 1e-5;
        let peak = (1..100_000)
            .map(|k| k as f64 / 100_000.0)
            .map(|t| (s(t + h) - 2.0 * s(t) + s(t - h)) / (h * h))
            .fold(0.0, f64::max);
        assert!((peak - MIN_JERK_PEAK_ACCEL).abs() < 1e-4, "{peak}");
        assert!((MIN_JERK_PEAK_ACCEL - 10.0 / 3f64.sqrt()).abs() < 1e-15);
    }

    #[test]
    fn a_tug_distance_gives_its_peak_acceleration() {
        let c = RobustConfig::default();
        let d = c.distance(10.0);
        assert!((d * MIN_JERK_PEAK_ACCEL / (c.move_time * c.move_time) - 10.0).abs() < 1e-12);
    }

    #[test]
    fn an_enabled_section_is_checked() {
        let mut c = RobustConfig {
            enabled: true,
            ..RobustConfig::default()
        };
        assert!(c.validate().is_ok());
        c.directions.push([0.0; 3]);
        assert!(c.validate().unwrap_err().contains("zero vector"));
        c.directions.clear();
        assert!(c.validate().unwrap_err().contains("tugs"));
    }
}
