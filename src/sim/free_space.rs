//! Free-space steps: while no arm collider can come near the cylinder or the table top
//! within the next step, and the trial is undisturbed (the arm on its reference, the
//! cylinder at rest), one physics step may cover several `dt` (`physics.free_space_steps`).
//! Nothing is in contact then, so only the arm's motor tracking sees the longer step; the
//! cylinder keeps its state through it, and all contact is simulated at `dt`.
//!
//! The rules below were measured against `free_space_steps = 1` (every step `dt`) on the
//! four shipped scenes (docs/speed.md): each one is what took the outcomes to identical.

use parry3d::bounding_volume::{Aabb, BoundingVolume};
use parry3d::math::Pose;
use parry3d::shape::ShapeType;
use parry3d::shape::SharedShape;
use rapier3d::prelude::{ColliderHandle, PhysicsWorld, RigidBodyHandle};

/// Clearance (m) every arm collider keeps above the table top (z = 0) in a free-space step.
pub const TABLE_CLEARANCE: f64 = 0.01;

/// Lead time (s): an arm piece closer to the cylinder than the clearance plus this times
/// its speed allows only `dt` steps, so the arm tracks at `dt` for at least this long
/// before it can touch the cylinder.
pub const LEAD_TIME: f64 = 0.05;

/// Free-space steps need an undisturbed trial: every arm joint within this (rad or m) of
/// its reference (an arm pressed against a joint limit or flailing after a contact is not)…
pub const TRACKING_LIMIT: f64 = 0.05;

/// … and the cylinder at rest: slower than this (m/s) …
pub const REST_SPEED: f64 = 1e-3;

/// … and turning slower than this (rad/s).
pub const REST_SPIN: f64 = 1e-2;

/// The last part of the home → pre-grasp move (s) is stepped at `dt`: the reach check at
/// its end then sees the arm settled as with `dt` throughout.
pub const PREGRASP_SETTLE: f64 = 0.05;

/// The longest free-space step (s), whatever `free_space_steps` × `dt` asks: 8 × 1/240 s is
/// the longest that was measured to keep the outcomes.
pub const MAX_STEP: f64 = 8.0 / 240.0;

/// The most `dt` one free-space step may cover: `free_space_steps`, capped at [`MAX_STEP`].
pub fn max_steps(free_space_steps: usize, dt: f64) -> u64 {
    let cap = (MAX_STEP / dt + 1e-9).floor().max(1.0) as u64;
    (free_space_steps as u64).min(cap)
}

/// After a look found something close (only `dt` allowed), the next look waits this many
/// `dt` steps: looks are costly, and `dt` steps are always safe.
pub const RECHECK_AFTER: u64 = 4;

/// PGS iterations of a free-space step, as a multiple of `physics.internal_pgs_iterations`:
/// the motor constraints are stiffer at a longer step and the arm's dense mass matrix
/// couples them, so 1× left the base joint lagging by centimetres at the end of fast moves.
pub const PGS_FACTOR: usize = 4;

/// One convex piece of a moving arm collider: its collider, its pose in the collider, its
/// shape, and for a shape whose box costs a pass over its vertices (a mesh hull) its box in
/// its own frame, moved with it instead (looser, constant cost).
struct Part {
    collider: ColliderHandle,
    pose: Pose,
    shape: SharedShape,
    local_box: Option<Aabb>,
}

impl Part {
    /// The piece's world box at `pose`.
    fn aabb(&self, pose: &Pose) -> Aabb {
        match &self.local_box {
            Some(b) => b.transform_by(pose),
            None => self.shape.compute_aabb(pose),
        }
    }
}

/// The moving arm colliders of one trial world, split into their compounds' pieces.
pub struct FreeSpace {
    parts: Vec<Part>,
}

impl FreeSpace {
    /// The colliders of the arm's dynamic bodies (not the fixed root).
    pub fn new(world: &PhysicsWorld, bodies: &[RigidBodyHandle]) -> Self {
        let mut parts = Vec::new();
        let handles = bodies
            .iter()
            .filter_map(|&b| world.bodies.get(b))
            .filter(|rb| rb.is_dynamic())
            .flat_map(|rb| rb.colliders().iter().copied());
        for h in handles {
            let Some(c) = world.colliders.get(h) else {
                continue;
            };
            let part = |(pose, shape): &(Pose, SharedShape)| Part {
                collider: h,
                pose: *pose,
                shape: shape.clone(),
                local_box: match shape.shape_type() {
                    ShapeType::Ball
                    | ShapeType::Capsule
                    | ShapeType::Cuboid
                    | ShapeType::Cylinder => None,
                    _ => Some(shape.compute_local_aabb()),
                },
            };
            match c.shape().as_compound() {
                Some(comp) => parts.extend(comp.shapes().iter().map(part)),
                None => parts.push(part(&(Pose::IDENTITY, c.shared_shape().clone()))),
            }
        }
        FreeSpace { parts }
    }

    /// How many `dt` (1..=`max_steps`) the next step may cover: 1 while an arm piece is
    /// within `clearance` + [`LEAD_TIME`] × its speed of the cylinder, else the longest
    /// step that keeps every piece outside that distance
    /// of the cylinder and [`TABLE_CLEARANCE`] above the table while it moves 1.5 times as
    /// fast as now (its body's speed at its farthest point; towards the table only the
    /// vertical part counts). Boxes bound the table gap and sort out the far cylinder
    /// pairs; parry distances decide the near ones.
    pub fn steps(
        &self,
        world: &PhysicsWorld,
        cylinder: ColliderHandle,
        clearance: f64,
        dt: f64,
        max_steps: u64,
    ) -> u64 {
        let Some(cyl) = world.colliders.get(cylinder) else {
            return 1;
        };
        let cyl_box = cyl.compute_aabb();
        let horizon = 1.5 * (max_steps as f64 * dt) as f32;
        // Steps allowed for a gap `d` to stay above `keep` when closed at `speed`.
        let steps = |d: f32, keep: f32, speed: f32| -> u64 {
            let s = ((d - keep) / (1.5 * speed * dt as f32).max(1e-9)).floor();
            if s >= max_steps as f32 {
                max_steps
            } else {
                s.max(1.0) as u64
            }
        };
        let mut m = max_steps;
        for p in &self.parts {
            let Some(c) = world.colliders.get(p.collider) else {
                continue;
            };
            let Some(rb) = c.parent().and_then(|b| world.bodies.get(b)) else {
                continue;
            };
            let pose = *c.position() * p.pose;
            let bx = p.aabb(&pose);
            let reach = (bx.center() - rb.center_of_mass()).length() + bx.half_extents().length();
            let spin = rb.angvel().length() * reach;
            let speed = rb.linvel().length() + spin;
            let keep = (clearance + LEAD_TIME * speed as f64) as f32;
            if bx.loosened(keep + horizon * speed).intersects(&cyl_box) {
                let d = parry3d::query::distance(&pose, &*p.shape, cyl.position(), cyl.shape())
                    .map_or(0.0, |d| d.distance);
                if d < keep {
                    return 1;
                }
                m = m.min(steps(d, keep, speed));
            }
            let down = rb.linvel().z.abs() + spin;
            m = m.min(steps(bx.mins.z, TABLE_CLEARANCE as f32, down));
            if m == 1 {
                break;
            }
        }
        m
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_free_space_step_is_at_most_a_thirtieth_of_a_second() {
        assert_eq!(max_steps(8, 1.0 / 240.0), 8);
        assert_eq!(max_steps(16, 1.0 / 240.0), 8);
        assert_eq!(max_steps(8, 1.0 / 120.0), 4);
        assert_eq!(max_steps(8, 1.0 / 480.0), 8);
        assert_eq!(max_steps(1, 1.0 / 240.0), 1);
        assert_eq!(max_steps(8, 0.05), 1);
    }
}
