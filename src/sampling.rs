//! (scene, run seed, trial index) → the cylinder of one trial, and the trial's own RNG.
//!
//! Each trial's RNG is seeded from (run seed, trial index) alone, so a trial's result does
//! not depend on thread count, shard, or which trials ran before it (SPEC §2.1).

use nalgebra::{Point3, Unit, Vector3};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

use crate::scene::{CylinderConfig, Placement, UniformRange};

/// The RNG type of a trial (ChaCha8: portable, reproducible across platforms).
pub type TrialRng = ChaCha8Rng;

/// A sampled cylinder.
#[derive(Debug, Clone, PartialEq)]
pub struct Cylinder {
    /// Centroid C, metres.
    pub center: Point3<f64>,
    /// Unit axis A.
    pub axis: Unit<Vector3<f64>>,
    /// Radius, metres.
    pub radius: f64,
    /// Height, metres.
    pub height: f64,
    /// Mass, kilograms.
    pub mass: f64,
    /// Held kinematically in place (free-axis scenes).
    pub held: bool,
}

/// SplitMix64 finaliser: a bijective 64-bit mix (Steele, Lea & Flood 2014), used to derive
/// per-trial seeds and deterministic sampling keys.
pub fn splitmix64(mut x: u64) -> u64 {
    x = x.wrapping_add(0x9E37_79B9_7F4A_7C15);
    x = (x ^ (x >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    x = (x ^ (x >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    x ^ (x >> 31)
}

/// The RNG of trial `trial` of a run seeded with `seed`.
pub fn trial_rng(seed: u64, trial: u64) -> TrialRng {
    ChaCha8Rng::seed_from_u64(splitmix64(seed ^ splitmix64(trial)))
}

fn uniform<R: Rng>(rng: &mut R, r: &UniformRange) -> f64 {
    if r.min == r.max {
        // Consume a draw anyway so the stream does not depend on whether a range is degenerate.
        let _: f64 = rng.random();
        r.min
    } else {
        rng.random_range(r.min..=r.max)
    }
}

/// Samples the cylinder from the scene's distributions, in a fixed draw order:
/// radius, height, mass, distance ρ, bearing φ, then the placement's own draws.
pub fn sample_cylinder<R: Rng>(cfg: &CylinderConfig, rng: &mut R) -> Cylinder {
    let radius = uniform(rng, &cfg.radius);
    let height = uniform(rng, &cfg.height);
    let mass = uniform(rng, &cfg.mass);
    let rho = uniform(rng, &cfg.distance);
    let phi = uniform(rng, &cfg.bearing_deg).to_radians();
    let (x, y) = (rho * phi.cos(), rho * phi.sin());
    let (axis, z) = match cfg.placement {
        Placement::Upright => (Vector3::z(), height / 2.0),
        Placement::Lying => {
            let yaw = cfg
                .yaw_deg
                .as_ref()
                .map_or(0.0, |r| uniform(rng, r))
                .to_radians();
            (Vector3::new(yaw.cos(), yaw.sin(), 0.0), radius)
        }
        Placement::FreeAxis => {
            // Uniform on the unit sphere: z uniform in [-1, 1], azimuth uniform.
            let cz: f64 = rng.random_range(-1.0..=1.0);
            let az: f64 = rng.random_range(0.0..std::f64::consts::TAU);
            let s = (1.0 - cz * cz).max(0.0).sqrt();
            let z = cfg.z.as_ref().map_or(0.25, |r| uniform(rng, r));
            (Vector3::new(s * az.cos(), s * az.sin(), cz), z)
        }
    };
    Cylinder {
        center: Point3::new(x, y, z),
        axis: Unit::new_normalize(axis),
        radius,
        height,
        mass,
        held: cfg.held,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn trial_streams_depend_only_on_seed_and_index() {
        let a: u64 = trial_rng(7, 3).random();
        let b: u64 = trial_rng(7, 3).random();
        let c: u64 = trial_rng(7, 4).random();
        let d: u64 = trial_rng(8, 3).random();
        assert_eq!(a, b);
        assert_ne!(a, c);
        assert_ne!(a, d);
    }
}
