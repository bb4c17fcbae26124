//! Parry contact checks between the finger colliders and the cylinder collider at their
//! current poses: which fingers touch the cylinder within a prediction distance.

use rapier3d::math::Vector;
use rapier3d::prelude::{ColliderHandle, PhysicsWorld};

/// Distance (m, 0 when touching or penetrating) from the closest collider of `finger` to the
/// cylinder if it is within `prediction`, else `None`. Unsupported shape pairs count as no contact.
///
/// This uses `parry3d::query::distance` (GJK), not `query::contact`: for a capsule pad
/// against a cylinder, parry 0.31's `contact` with a prediction returns a contact whose `dist`
/// exceeds the prediction (measured: 9.7 mm reported at an 8.2 mm true gap with a 5 mm
/// prediction), so a near miss would count as a touch.
pub fn finger_distance(
    world: &PhysicsWorld,
    finger: &[ColliderHandle],
    cylinder: ColliderHandle,
    prediction: f64,
) -> Option<f64> {
    let cyl = world.colliders.get(cylinder)?;
    let mut best: Option<f64> = None;
    for &h in finger {
        let Some(c) = world.colliders.get(h) else {
            continue;
        };
        if let Ok(k) =
            parry3d::query::distance(c.position(), c.shape(), cyl.position(), cyl.shape())
        {
            let d = k.distance as f64;
            if d <= prediction {
                best = Some(best.map_or(d, |b: f64| b.min(d)));
            }
        }
    }
    best
}

/// How many of the two fingers touch the cylinder within `prediction` (0, 1 or 2).
pub fn fingers_in_contact(
    world: &PhysicsWorld,
    fingers: &[Vec<ColliderHandle>; 2],
    cylinder: ColliderHandle,
    prediction: f64,
) -> u8 {
    fingers
        .iter()
        .filter(|f| finger_distance(world, f, cylinder, prediction).is_some())
        .count() as u8
}

/// The least distance (m, 0 when touching or overlapping) between the colliders of the two
/// pads at their current poses: the gripper's pad-to-pad width.
pub fn pad_gap(world: &PhysicsWorld, pads: &[Vec<ColliderHandle>; 2]) -> f64 {
    let mut best = f64::INFINITY;
    for a in pads[0].iter().filter_map(|&h| world.colliders.get(h)) {
        for b in pads[1].iter().filter_map(|&h| world.colliders.get(h)) {
            let d = parry3d::query::distance(a.position(), a.shape(), b.position(), b.shape())
                .map_or(0.0, |k| k.distance as f64);
            best = best.min(d);
        }
    }
    best
}

/// Share of its Coulomb limit μ N at which a contact's friction counts as saturated
/// (sliding): the solver caps each point's at exactly the limit of its normal impulse then.
pub const SATURATED: f64 = 0.98;

/// What the contact solver applied between two colliders in the last step.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct PairImpulse {
    /// The normal impulse (N·s), summed over the points the solver used.
    pub normal: f64,
    /// The world-space normal of the manifold that carried most of it (`None`: none did).
    pub direction: Option<Vector>,
    /// The friction impulse (N·s), world frame, summed over the points the solver used.
    pub friction: Vector,
    /// The Coulomb limit of the friction, μ times each point's normal impulse, summed (N·s).
    pub friction_limit: f64,
}

impl PairImpulse {
    /// Adds another pair's impulses (the normal direction stays the stronger one's).
    pub fn add(&mut self, other: &PairImpulse) {
        if other.normal > self.normal {
            self.direction = other.direction.or(self.direction);
        }
        self.normal += other.normal;
        self.friction += other.friction;
        self.friction_limit += other.friction_limit;
    }

    /// Whether the friction reached its Coulomb limit ([`SATURATED`]): the contact slid.
    pub fn sliding(&self) -> bool {
        self.normal > 0.0 && self.friction.length() as f64 >= SATURATED * self.friction_limit
    }
}

/// The impulses the contact solver applied between colliders `a` and `b` in the last step.
/// Only the points that were solver contacts in that step count: a manifold keeps the impulse
/// of points the solver no longer used (with contact recycling off, a 2F-85 pad's manifold
/// held five points with impulses, four of them solved, which read 25 % above the force that
/// acted).
pub fn solver_impulse(world: &PhysicsWorld, a: ColliderHandle, b: ColliderHandle) -> PairImpulse {
    let mut out = PairImpulse::default();
    let Some(rigid) = world
        .narrow_phase
        .contact_pair(a, b)
        .and_then(|p| p.rigid())
    else {
        return out;
    };
    let mut best = 0.0;
    for m in rigid.solver_manifolds() {
        let mut impulse = 0.0;
        for sc in &m.data.solver_contacts {
            let Some(pt) = m.points.get(sc.contact_indices()[0] as usize) else {
                continue;
            };
            let n = pt.data.impulse as f64;
            impulse += n;
            // One substep: the world vector the solver ended on is the step's friction.
            out.friction += pt.data.warmstart_tangent_world;
            out.friction_limit += m.data.friction as f64 * n;
        }
        out.normal += impulse;
        if impulse > best {
            best = impulse;
            out.direction = Some(m.data.normal);
        }
    }
    out
}
