//! The seed document's grasp math (eqs. 1–10): basis, θ_min, pose, and the candidate sweep.
//!
//! Pure f64 functions with no physics types. Symbols follow the seed:
//! `C` the cylinder centroid, `A` its unit axis, `u`, `v` the basis of the plane
//! perpendicular to `A`, `r` the standoff radius, `theta_min` the angle of the point
//! on the circle closest to the robot base (the origin).

use nalgebra::{Matrix3, Point3, Rotation3, Unit, Vector3};
use serde::{Deserialize, Serialize};

use crate::validate::{at_most, finite, positive};

/// Why a grasp pose could not be computed. Never NaN output: degenerate input is this.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum GraspMathError {
    /// The axis is zero, too short to normalise, or not finite.
    #[error("axis must be a finite non-zero vector, got {0:?}")]
    BadAxis([f64; 3]),
    /// The centroid has a non-finite coordinate.
    #[error("center must be finite, got {0:?}")]
    BadCenter([f64; 3]),
    /// The standoff radius is not a finite positive number.
    #[error("standoff must be a finite number > 0, got {0}")]
    BadStandoff(f64),
}

/// Which branch of the seed's sweep produced a candidate.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum CandidateKind {
    /// Index 0: (θ_min, r0), eqs. 5–8.
    Primary,
    /// Indices 1–11: (θ_min + kΔθ, r0), eq. 9.
    Angle,
    /// Indices 12–16: (θ_min, r_i), eq. 10.
    Radius,
}

impl CandidateKind {
    /// The name used in `trials.csv`.
    pub fn as_str(self) -> &'static str {
        match self {
            CandidateKind::Primary => "primary",
            CandidateKind::Angle => "angle",
            CandidateKind::Radius => "radius",
        }
    }
}

/// One pre-grasp candidate of the sweep.
#[derive(Debug, Clone, PartialEq)]
pub struct GraspCandidate {
    /// Position in the sweep (0 = primary).
    pub index: usize,
    /// Which branch of the sweep it comes from.
    pub kind: CandidateKind,
    /// Angle on the circle, radians (eq. 1).
    pub theta: f64,
    /// Standoff radius r, metres.
    pub standoff: f64,
    /// Pre-grasp TCP position P (eq. 1 / 6 / 9 / 10).
    pub position: Point3<f64>,
    /// TCP orientation R with columns ee_x, ee_y, ee_z (eqs. 7–8).
    pub rotation: Rotation3<f64>,
}

/// The sweep parameters of the seed (SPEC §2.2 defaults in [`SweepParams::default`]).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SweepParams {
    /// Pre-grasp standoff r0 of eq. 9, metres: the primary and angle candidates' distance
    /// from the axis.
    pub standoff: f64,
    /// Angle step Δθ of eq. 9, degrees.
    pub angle_step_deg: f64,
    /// Number of angle alternatives k = 1..n of eq. 9, at most `MAX_ANGLE_COUNT`.
    pub angle_count: usize,
    /// Radii r_i of eq. 10, metres, tried in this order at θ_min (at most `MAX_RADII`).
    pub radii: Vec<f64>,
}

/// Most angle alternatives a scene may ask for (`sweep.angle_count`): every candidate costs
/// up to two IK solves per trial, and 1000 is already a candidate every 0.36°.
pub const MAX_ANGLE_COUNT: usize = 1000;
/// Most radii a scene may list (`sweep.radii`).
pub const MAX_RADII: usize = 100;

impl SweepParams {
    /// The number of candidates: the primary, `angle_count` angles and the radii (eqs. 9–10).
    pub fn candidate_count(&self) -> usize {
        1 + self.angle_count + self.radii.len()
    }

    /// Checks the standoff, the angle step and the radii, and the documented bounds
    /// [`MAX_ANGLE_COUNT`] and [`MAX_RADII`]; messages name `sweep.*`.
    pub fn validate(&self) -> Result<(), String> {
        positive("sweep.standoff", self.standoff)?;
        finite("sweep.angle_step_deg", self.angle_step_deg)?;
        at_most(
            "sweep.angle_count",
            self.angle_count as u64,
            MAX_ANGLE_COUNT as u64,
        )?;
        if self.radii.is_empty() {
            return Err("sweep.radii: must list at least one radius (eq. 10)".into());
        }
        at_most(
            "sweep.radii (count)",
            self.radii.len() as u64,
            MAX_RADII as u64,
        )?;
        for (i, v) in self.radii.iter().enumerate() {
            positive(&format!("sweep.radii[{i}]"), *v)?;
        }
        Ok(())
    }
}

impl Default for SweepParams {
    fn default() -> Self {
        Self {
            standoff: 0.25,
            angle_step_deg: 30.0,
            angle_count: 11,
            radii: vec![0.30, 0.20, 0.35, 0.15, 0.40],
        }
    }
}

/// The circle frame of eq. 2: orthonormal u, v perpendicular to the unit axis A.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Basis {
    /// Unit axis A.
    pub a: Unit<Vector3<f64>>,
    /// First in-plane vector u = A × ref / |A × ref|.
    pub u: Vector3<f64>,
    /// Second in-plane vector v = A × u / |A × u|.
    pub v: Vector3<f64>,
}

/// Normalises an axis, refusing zero, tiny or non-finite input.
pub fn unit_axis(axis: Vector3<f64>) -> Result<Unit<Vector3<f64>>, GraspMathError> {
    let n = axis.norm();
    if !n.is_finite() || n < 1e-9 {
        return Err(GraspMathError::BadAxis([axis.x, axis.y, axis.z]));
    }
    Ok(Unit::new_unchecked(axis / n))
}

/// Eq. 2: ref = z unless |A·z| > 0.9, then x; u = A×ref/|A×ref|, v = A×u/|A×u|.
pub fn basis(axis: Vector3<f64>) -> Result<Basis, GraspMathError> {
    let a = unit_axis(axis)?;
    let reference = if a.dot(&Vector3::z()).abs() <= 0.9 {
        Vector3::z()
    } else {
        Vector3::x()
    };
    let u = a.cross(&reference).normalize();
    let v = a.cross(&u).normalize();
    Ok(Basis { a, u, v })
}

/// Eq. 5: θ_min = atan2(B, A) with A = −C·u, B = −C·v.
///
/// When C lies on the axis line through the origin (A = B = 0) every θ is equally close and
/// `atan2(0, 0) = 0` is returned, which is still a valid (if arbitrary) choice.
pub fn theta_min(center: &Point3<f64>, b: &Basis) -> f64 {
    let big_a = -center.coords.dot(&b.u);
    let big_b = -center.coords.dot(&b.v);
    big_b.atan2(big_a)
}

/// Eq. 1: P(θ) = C + r (cos θ u + sin θ v).
pub fn circle_point(center: &Point3<f64>, b: &Basis, theta: f64, r: f64) -> Point3<f64> {
    center + r * (theta.cos() * b.u + theta.sin() * b.v)
}

/// Eqs. 7–8: ee_z = (C − P)/|C − P|, ee_y = A × ee_z / |A × ee_z|, ee_x = ee_y × ee_z,
/// R = [ee_x ee_y ee_z] (columns).
pub fn orientation(center: &Point3<f64>, p: &Point3<f64>, b: &Basis) -> Rotation3<f64> {
    let ee_z = (center - p).normalize();
    let ee_y = b.a.cross(&ee_z).normalize();
    let ee_x = ee_y.cross(&ee_z);
    Rotation3::from_matrix_unchecked(Matrix3::from_columns(&[ee_x, ee_y, ee_z]))
}

fn check_inputs(center: &Point3<f64>, standoff: f64) -> Result<(), GraspMathError> {
    if !center.coords.iter().all(|c| c.is_finite()) {
        return Err(GraspMathError::BadCenter([center.x, center.y, center.z]));
    }
    if !(standoff.is_finite() && standoff > 0.0) {
        return Err(GraspMathError::BadStandoff(standoff));
    }
    Ok(())
}

/// One candidate at (θ, r): position from eq. 1, orientation from eqs. 7–8.
pub fn candidate_at(
    center: &Point3<f64>,
    b: &Basis,
    index: usize,
    kind: CandidateKind,
    theta: f64,
    standoff: f64,
) -> GraspCandidate {
    let position = circle_point(center, b, theta, standoff);
    let rotation = orientation(center, &position, b);
    GraspCandidate {
        index,
        kind,
        theta,
        standoff,
        position,
        rotation,
    }
}

/// The primary candidate (θ_min, r), eqs. 2–8: what `grasp-harness pose` prints.
///
/// ```
/// use nalgebra::{Point3, Vector3};
///
/// // An upright cylinder 0.5 m in front of the base: the pre-grasp is 0.25 m towards it.
/// let c = grasp_harness::grasp::seed::primary_pose(Point3::new(0.5, 0.0, 0.05), Vector3::z(), 0.25)?;
/// assert!((c.position - Point3::new(0.25, 0.0, 0.05)).norm() < 1e-12);
/// let ee_z = c.rotation * Vector3::z(); // points at the centroid (eq. 7)
/// assert!((ee_z - Vector3::x()).norm() < 1e-12);
/// # Ok::<(), grasp_harness::grasp::seed::GraspMathError>(())
/// ```
pub fn primary_pose(
    center: Point3<f64>,
    axis: Vector3<f64>,
    standoff: f64,
) -> Result<GraspCandidate, GraspMathError> {
    check_inputs(&center, standoff)?;
    let b = basis(axis)?;
    let t = theta_min(&center, &b);
    Ok(candidate_at(
        &center,
        &b,
        0,
        CandidateKind::Primary,
        t,
        standoff,
    ))
}

/// The whole sweep in SPEC §2.2 order: primary, then eq. 9's angles, then eq. 10's radii.
pub fn candidates(
    center: Point3<f64>,
    axis: Vector3<f64>,
    sweep: &SweepParams,
) -> Result<Vec<GraspCandidate>, GraspMathError> {
    check_inputs(&center, sweep.standoff)?;
    for &r in &sweep.radii {
        check_inputs(&center, r)?;
    }
    let b = basis(axis)?;
    let t0 = theta_min(&center, &b);
    let step = sweep.angle_step_deg.to_radians();
    let mut out = Vec::with_capacity(sweep.candidate_count());
    out.push(candidate_at(
        &center,
        &b,
        0,
        CandidateKind::Primary,
        t0,
        sweep.standoff,
    ));
    for k in 1..=sweep.angle_count {
        let theta = t0 + k as f64 * step;
        out.push(candidate_at(
            &center,
            &b,
            out.len(),
            CandidateKind::Angle,
            theta,
            sweep.standoff,
        ));
    }
    for &r in &sweep.radii {
        out.push(candidate_at(
            &center,
            &b,
            out.len(),
            CandidateKind::Radius,
            t0,
            r,
        ));
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    fn vec3() -> impl Strategy<Value = Vector3<f64>> {
        (-1.0f64..1.0, -1.0f64..1.0, -1.0f64..1.0).prop_map(|(x, y, z)| Vector3::new(x, y, z))
    }

    fn axis() -> impl Strategy<Value = Vector3<f64>> {
        vec3().prop_filter("non-degenerate axis", |a| a.norm() > 0.05)
    }

    fn center() -> impl Strategy<Value = Point3<f64>> {
        (-1.0f64..1.0, -1.0f64..1.0, -0.5f64..1.0).prop_map(|(x, y, z)| Point3::new(x, y, z))
    }

    proptest! {
        /// θ_min of eq. 5 is no farther than a brute-force sweep at 0.01° steps finds.
        #[test]
        fn theta_min_matches_brute_force(c in center(), a in axis(), r in 0.05f64..0.5) {
            let b = basis(a).unwrap();
            // Skip centres (almost) on the axis line, where every θ is equally close.
            let planar = (c.coords - c.coords.dot(&b.a) * b.a.into_inner()).norm();
            prop_assume!(planar > 1e-3);
            let t = theta_min(&c, &b);
            let d_min = circle_point(&c, &b, t, r).coords.norm_squared();
            let step = 0.01f64.to_radians();
            let mut best = (f64::INFINITY, 0.0);
            for i in 0..36_000 {
                let th = i as f64 * step;
                let d = circle_point(&c, &b, th, r).coords.norm_squared();
                if d < best.0 { best = (d, th); }
            }
            prop_assert!(d_min <= best.0 + 1e-12, "eq. 5 gave {d_min}, sweep {}", best.0);
            let diff = (t - best.1).rem_euclid(std::f64::consts::TAU);
            let diff = diff.min(std::f64::consts::TAU - diff);
            prop_assert!(diff <= step, "θ_min {t} vs sweep {} differ by {diff}", best.1);
        }

        /// R is orthonormal with det +1, ee_z points at C, ee_x = −A (A ⊥ ee_z on the circle).
        #[test]
        fn orientation_is_a_rotation_aiming_at_center(c in center(), a in axis(), r in 0.05f64..0.5) {
            let sweep = SweepParams { standoff: r, ..SweepParams::default() };
            let cands = candidates(c, a, &sweep).unwrap();
            let unit_a = a.normalize();
            for cand in &cands {
                let m = cand.rotation.matrix();
                prop_assert!((m.transpose() * m - Matrix3::identity()).norm() < 1e-12);
                prop_assert!((m.determinant() - 1.0).abs() < 1e-12);
                let ee_z = m.column(2).into_owned();
                let to_c = (c - cand.position).normalize();
                prop_assert!((ee_z - to_c).norm() < 1e-12);
                let ee_x = m.column(0).into_owned();
                prop_assert!((ee_x + unit_a).norm() < 1e-12, "ee_x {ee_x:?} vs -A {:?}", -unit_a);
                prop_assert!(((cand.position - c).norm() - cand.standoff).abs() < 1e-12);
            }
        }

        /// The sweep's order and values are SPEC §2.2's.
        #[test]
        fn candidate_order_and_values(c in center(), a in axis()) {
            let sweep = SweepParams::default();
            let cands = candidates(c, a, &sweep).unwrap();
            prop_assert_eq!(cands.len(), 17);
            let b = basis(a).unwrap();
            let t0 = theta_min(&c, &b);
            for (i, cand) in cands.iter().enumerate() {
                prop_assert_eq!(cand.index, i);
                let (kind, theta, r) = match i {
                    0 => (CandidateKind::Primary, t0, 0.25),
                    1..=11 => (CandidateKind::Angle, t0 + i as f64 * 30f64.to_radians(), 0.25),
                    _ => (CandidateKind::Radius, t0, [0.30, 0.20, 0.35, 0.15, 0.40][i - 12]),
                };
                prop_assert_eq!(cand.kind, kind);
                prop_assert!((cand.theta - theta).abs() < 1e-12);
                prop_assert_eq!(cand.standoff, r);
                let p = c + r * (theta.cos() * b.u + theta.sin() * b.v);
                prop_assert!((cand.position - p).norm() < 1e-12);
            }
        }

        /// u, v, A form an orthonormal frame for any axis (eq. 2, both branches).
        #[test]
        fn basis_is_orthonormal(a in axis()) {
            let b = basis(a).unwrap();
            prop_assert!((b.u.norm() - 1.0).abs() < 1e-12);
            prop_assert!((b.v.norm() - 1.0).abs() < 1e-12);
            prop_assert!(b.u.dot(&b.v).abs() < 1e-12);
            prop_assert!(b.u.dot(&b.a).abs() < 1e-12);
            prop_assert!(b.v.dot(&b.a).abs() < 1e-12);
        }
    }

    #[test]
    fn eq2_switches_reference_at_0_9() {
        // |A·z| = 1 > 0.9: ref = x, so u = z × x = y.
        let b = basis(Vector3::z()).unwrap();
        assert!((b.u - Vector3::y()).norm() < 1e-12);
        assert!((b.v - Vector3::new(-1.0, 0.0, 0.0)).norm() < 1e-12);
        // Horizontal axis x: ref = z, u = x × z = −y.
        let b = basis(Vector3::x()).unwrap();
        assert!((b.u + Vector3::y()).norm() < 1e-12);
    }

    #[test]
    fn upright_primary_faces_the_base() {
        let c = primary_pose(Point3::new(0.5, 0.0, 0.07), Vector3::z(), 0.25).unwrap();
        assert!((c.position - Point3::new(0.25, 0.0, 0.07)).norm() < 1e-12);
        let m = c.rotation.matrix();
        assert!((m.column(2) - Vector3::x()).norm() < 1e-12);
        assert!((m.column(0) + Vector3::z()).norm() < 1e-12);
    }

    #[test]
    fn degenerate_inputs_are_errors() {
        let c = Point3::new(0.5, 0.0, 0.1);
        assert!(matches!(
            primary_pose(c, Vector3::zeros(), 0.25),
            Err(GraspMathError::BadAxis(_))
        ));
        assert!(matches!(
            primary_pose(c, Vector3::new(f64::NAN, 0.0, 1.0), 0.25),
            Err(GraspMathError::BadAxis(_))
        ));
        assert!(matches!(
            primary_pose(Point3::new(f64::INFINITY, 0.0, 0.0), Vector3::z(), 0.25),
            Err(GraspMathError::BadCenter(_))
        ));
        assert!(matches!(
            primary_pose(c, Vector3::z(), 0.0),
            Err(GraspMathError::BadStandoff(_))
        ));
        assert!(matches!(
            primary_pose(c, Vector3::z(), -1.0),
            Err(GraspMathError::BadStandoff(_))
        ));
    }
}
