//! (cylinder and table config, run seed, trial index) → the cylinder of one trial, and the
//! trial's own RNG. The `[cylinder]` and `[table]` scene sections are defined here.
//!
//! Each trial's RNG is seeded from (run seed, trial index) alone, so a trial's result does
//! not depend on thread count, shard, or which trials ran before it (SPEC §2.1).

use nalgebra::{Point3, Unit, Vector3};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use serde::{Deserialize, Serialize};

use crate::validate::{finite, non_negative, positive};

/// A closed interval `[min, max]` sampled uniformly. In a scene, `{ min = a, max = b }`, or a
/// plain number for a fixed value (`mass = 0.5` is `{ min = 0.5, max = 0.5 }`), which is also
/// what `--set cylinder.mass=0.5` and `--vary cylinder.mass=...` write.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct UniformRange {
    /// Lower bound (inclusive).
    pub min: f64,
    /// Upper bound (inclusive).
    pub max: f64,
}

impl<'de> Deserialize<'de> for UniformRange {
    fn deserialize<D: serde::Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        #[derive(Deserialize)]
        #[serde(deny_unknown_fields)]
        struct Bounds {
            min: f64,
            max: f64,
        }
        struct RangeVisitor;
        impl<'de> serde::de::Visitor<'de> for RangeVisitor {
            type Value = UniformRange;
            fn expecting(&self, f: &mut std::fmt::Formatter) -> std::fmt::Result {
                f.write_str("a number or a table { min, max }")
            }
            fn visit_f64<E: serde::de::Error>(self, v: f64) -> Result<UniformRange, E> {
                Ok(UniformRange { min: v, max: v })
            }
            fn visit_i64<E: serde::de::Error>(self, v: i64) -> Result<UniformRange, E> {
                self.visit_f64(v as f64)
            }
            fn visit_u64<E: serde::de::Error>(self, v: u64) -> Result<UniformRange, E> {
                self.visit_f64(v as f64)
            }
            fn visit_map<A: serde::de::MapAccess<'de>>(
                self,
                map: A,
            ) -> Result<UniformRange, A::Error> {
                let b = Bounds::deserialize(serde::de::value::MapAccessDeserializer::new(map))?;
                Ok(UniformRange {
                    min: b.min,
                    max: b.max,
                })
            }
        }
        d.deserialize_any(RangeVisitor)
    }
}

impl UniformRange {
    /// Checks finiteness, order and an optional exclusive lower bound; the message names `field`.
    pub fn check(&self, field: &str, lower_bound: Option<f64>) -> std::result::Result<(), String> {
        if !self.min.is_finite() || !self.max.is_finite() {
            return Err(format!(
                "{field}: min and max must be finite numbers, got min = {}, max = {}",
                self.min, self.max
            ));
        }
        if self.min > self.max {
            return Err(format!(
                "{field}: min ({}) must not exceed max ({})",
                self.min, self.max
            ));
        }
        if let Some(lb) = lower_bound {
            if self.min <= lb {
                return Err(format!("{field}.min: must be > {lb}, got {}", self.min));
            }
        }
        Ok(())
    }
}

/// How the cylinder's axis and centroid are placed (SPEC §1).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Placement {
    /// Axis (0, 0, 1), centroid at z = h/2 (standing on the table).
    Upright,
    /// Axis (cos ψ, sin ψ, 0), centroid at z = radius (lying on the table).
    Lying,
    /// Axis uniform on the unit sphere, centroid z from `cylinder.z`.
    FreeAxis,
}

/// The sampled cylinder (SPEC §1).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CylinderConfig {
    /// Axis placement mode.
    pub placement: Placement,
    /// Radius, metres.
    pub radius: UniformRange,
    /// Height, metres.
    pub height: UniformRange,
    /// Mass, kilograms.
    pub mass: UniformRange,
    /// Horizontal distance ρ of the centroid from the base, metres.
    pub distance: UniformRange,
    /// Bearing φ of the centroid from +x, degrees.
    pub bearing_deg: UniformRange,
    /// Axis yaw ψ for `lying`, degrees.
    #[serde(default)]
    pub yaw_deg: Option<UniformRange>,
    /// Centroid height for `free-axis`, metres.
    #[serde(default)]
    pub z: Option<UniformRange>,
    /// Held kinematically in place (free-axis): success = reached + two-finger contact.
    #[serde(default)]
    pub held: bool,
    /// Coulomb friction coefficient of the cylinder.
    pub friction: f64,
}

/// The fixed table: a box whose top face is the plane z = 0 (SPEC: world z up, table top z = 0).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TableConfig {
    /// Top-face size along x and y, metres.
    pub size: [f64; 2],
    /// Centre of the top face in x, y, metres.
    pub center: [f64; 2],
    /// Thickness of the box, metres.
    pub thickness: f64,
    /// Coulomb friction coefficient.
    pub friction: f64,
}

impl CylinderConfig {
    /// Checks the ranges and the fields the placement needs; messages name `cylinder.*`.
    pub fn validate(&self) -> Result<(), String> {
        self.radius.check("cylinder.radius", Some(0.0))?;
        self.height.check("cylinder.height", Some(0.0))?;
        self.mass.check("cylinder.mass", Some(0.0))?;
        self.distance.check("cylinder.distance", None)?;
        self.bearing_deg.check("cylinder.bearing_deg", None)?;
        non_negative("cylinder.distance.min", self.distance.min)?;
        non_negative("cylinder.friction", self.friction)?;
        match self.placement {
            Placement::Lying => {
                let y = self
                    .yaw_deg
                    .as_ref()
                    .ok_or("cylinder.yaw_deg: required for placement = \"lying\"")?;
                y.check("cylinder.yaw_deg", None)?;
            }
            Placement::FreeAxis => {
                let z = self
                    .z
                    .as_ref()
                    .ok_or("cylinder.z: required for placement = \"free-axis\"")?;
                z.check("cylinder.z", None)?;
            }
            Placement::Upright => {}
        }
        if self.placement == Placement::FreeAxis && !self.held {
            return Err("cylinder.held: a free-axis cylinder floats above the table and would fall; set held = true".into());
        }
        Ok(())
    }

    /// The farthest a sampled cylinder reaches horizontally from its centroid (m): its
    /// radius when upright, half its diagonal otherwise.
    fn footprint_reach(&self) -> f64 {
        match self.placement {
            Placement::Upright => self.radius.max,
            Placement::Lying | Placement::FreeAxis => {
                (0.5 * self.height.max).hypot(self.radius.max)
            }
        }
    }
}

impl TableConfig {
    /// Checks sizes and coefficients; messages name `table.*`.
    pub fn validate(&self) -> Result<(), String> {
        positive("table.size[0]", self.size[0])?;
        positive("table.size[1]", self.size[1])?;
        finite("table.center[0]", self.center[0])?;
        finite("table.center[1]", self.center[1])?;
        positive("table.thickness", self.thickness)?;
        non_negative("table.friction", self.friction)?;
        Ok(())
    }
}

/// The extreme x and y of the placement region (distance × bearing, an annular sector
/// around the base): `[min x, max x, min y, max y]`. They are reached at the sector's
/// corners or where an arc crosses an axis direction.
fn region_extent(c: &CylinderConfig) -> [f64; 4] {
    let (b0, b1) = (c.bearing_deg.min, c.bearing_deg.max);
    let mut angles = vec![b0, b1];
    if b1 - b0 >= 360.0 {
        angles.extend([0.0, 90.0, 180.0, 270.0]);
    } else {
        let mut k = (b0 / 90.0).ceil();
        while k * 90.0 <= b1 {
            angles.push(k * 90.0);
            k += 1.0;
        }
    }
    let mut e = [
        f64::INFINITY,
        f64::NEG_INFINITY,
        f64::INFINITY,
        f64::NEG_INFINITY,
    ];
    for a in angles {
        let (s, co) = a.to_radians().sin_cos();
        for rho in [c.distance.min, c.distance.max] {
            let (x, y) = (rho * co, rho * s);
            e = [e[0].min(x), e[1].max(x), e[2].min(y), e[3].max(y)];
        }
    }
    e
}

/// Every cylinder the config can sample lies on the table (and a held free-axis one above
/// it): otherwise it would fall off, be reported `knocked`, or be "grasped" in mid-air.
pub fn check_on_table(c: &CylinderConfig, t: &TableConfig) -> Result<(), String> {
    let reach = c.footprint_reach();
    let [x0, x1, y0, y1] = region_extent(c);
    let (hx, hy) = (0.5 * t.size[0], 0.5 * t.size[1]);
    let table = [
        t.center[0] - hx,
        t.center[0] + hx,
        t.center[1] - hy,
        t.center[1] + hy,
    ];
    let inside = x0 - reach >= table[0]
        && x1 + reach <= table[1]
        && y0 - reach >= table[2]
        && y1 + reach <= table[3];
    if !inside {
        return Err(format!(
            "cylinder.distance, cylinder.bearing_deg: cylinders reach x {:.3}..{:.3} m, y {:.3}..{:.3} m, \
             beyond the table top (x {:.3}..{:.3} m, y {:.3}..{:.3} m from table.center and table.size)",
            x0 - reach, x1 + reach, y0 - reach, y1 + reach, table[0], table[1], table[2], table[3]
        ));
    }
    if let (Placement::FreeAxis, Some(z)) = (c.placement, c.z.as_ref()) {
        let lowest = z.min - (0.5 * c.height.max).hypot(c.radius.max);
        if lowest < 0.0 {
            return Err(format!(
                "cylinder.z.min: a free-axis cylinder at z = {} can reach down to z = {lowest:.3} m, into the table top (z = 0)",
                z.min
            ));
        }
    }
    Ok(())
}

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
