//! Static friction at position level between the pads and the cylinder (the scene's
//! `physics.pad_stiction`): Coulomb's static law, as a friction anchor.
//!
//! Rapier's friction is a velocity constraint: each step it drives the contact's relative
//! tangential velocity towards zero, bounded by μ times the normal impulse. Nothing pulls a
//! contact back to where it stuck, so the small velocity each step leaves adds up: a held
//! cylinder creeps in the pads under every change of load.
//!
//! From the close phase on, a pad that touches the cylinder sticks to it: the cylinder's pose
//! in the pad's frame is the anchor. Before every step, each contact point of that pad gets a
//! target tangential velocity that moves the cylinder's material point there back to where
//! the anchor puts it, at [`ANCHOR_RATE`] of the drift per step — the conveyor-belt field
//! `SolverContact::tangent_velocity` of Rapier's contact hook. The friction that realises the
//! target is still Rapier's, bounded by μ N per point, so the law holds both ways: within the
//! cone the drift is corrected instead of accumulated, beyond it the friction saturates and
//! the cylinder slides. The cylinder has slid when the friction of every pad holding it is at
//! its Coulomb limit (or has drifted past [`SLIP_RESET`]); then, and whenever a pad touches
//! anew, every touching pad sticks again where the cylinder now is — two anchors that
//! disagreed would pull against each other. Losing contact drops a pad's anchor.
//!
//! The anchors need Rapier to solve friction in its biased PGS pass
//! (`physics.friction_in_bias_pass`, where position corrections act): with friction in the one
//! relax iteration only, a 0.1 kg cylinder held with 20 N per pad at μ 0.9 crept 0.8 mm per
//! 10 m/s² tug with or without anchors; with it, 0.004 mm with anchors (0.79 mm without).

use rapier3d::math::{Pose, Vector};
use rapier3d::prelude::{
    ColliderHandle, ContactModificationContext, PhysicsHooks, PhysicsWorld, RigidBodyHandle,
};

use crate::sim::contact::{self, PairImpulse};

/// Share of a contact's drift from its anchor that the friction target corrects per step.
pub const ANCHOR_RATE: f64 = 0.2;

/// Drift (m) from the anchor beyond which a pad has slid and re-anchors where it is, even
/// though its friction never reached the Coulomb limit in a step.
pub const SLIP_RESET: f64 = 1.0e-3;

/// One pad's anchor.
#[derive(Clone, Debug)]
struct Pad {
    /// The pad link's colliders.
    colliders: Vec<ColliderHandle>,
    /// The pad link's body.
    body: RigidBodyHandle,
    /// The cylinder's pose in the pad body's frame when the pad stuck; `None` while it is
    /// not stuck (no contact yet, or before the close phase).
    anchor: Option<Pose>,
}

/// The anchors of both pads, and the hook that turns them into friction targets.
#[derive(Clone, Debug)]
pub struct Stiction {
    cylinder_collider: ColliderHandle,
    cylinder_body: RigidBodyHandle,
    pads: [Pad; 2],
    /// Correction rate (1/s): [`ANCHOR_RATE`] / dt.
    rate: f32,
    /// Whether pads may stick (from the close phase on, when the setting is on).
    active: bool,
}

impl Stiction {
    /// Anchors for the two pads' colliders against the cylinder, inactive until
    /// [`Self::activate`].
    pub fn new(
        world: &PhysicsWorld,
        pads: &[Vec<ColliderHandle>; 2],
        cylinder_collider: ColliderHandle,
        dt: f64,
    ) -> Self {
        let body = |c: ColliderHandle| {
            world.colliders[c]
                .parent()
                .expect("pad and cylinder colliders have bodies")
        };
        let pad = |k: usize| Pad {
            body: body(pads[k][0]),
            colliders: pads[k].clone(),
            anchor: None,
        };
        Stiction {
            cylinder_collider,
            cylinder_body: body(cylinder_collider),
            pads: [pad(0), pad(1)],
            rate: (ANCHOR_RATE / dt) as f32,
            active: false,
        }
    }

    /// Lets pads stick from now on.
    pub fn activate(&mut self) {
        self.active = true;
    }

    /// Whether pad `k` is stuck to the cylinder now.
    pub fn stuck(&self, k: usize) -> bool {
        self.pads[k].anchor.is_some()
    }

    /// After a step: a pad whose contact is gone lets go; when a pad touches anew, or the
    /// cylinder slides (the friction of every touching pad at its Coulomb limit, or a drift
    /// past [`SLIP_RESET`]), every pad in contact sticks again where the cylinder now is.
    pub fn update(&mut self, world: &PhysicsWorld) {
        if !self.active {
            return;
        }
        let cyl = *world.bodies[self.cylinder_body].position();
        let mut renew = false;
        let mut saturated = true;
        let mut touching = [false; 2];
        for (k, pad) in self.pads.iter_mut().enumerate() {
            let contact = pad_contact(world, &pad.colliders, self.cylinder_collider);
            let pose = world.bodies[pad.body].position();
            let here = pose.inv_mul(&cyl);
            touching[k] = contact.direction.is_some();
            saturated &= contact.sliding();
            renew |= match (pad.anchor, contact.direction) {
                (_, None) => false,
                // A pad that touches anew: both anchor where they are, so they agree.
                (None, Some(_)) => true,
                // The normal in the pad's frame: drift along it is the contact's compliance.
                (Some(a), Some(n)) => {
                    tangential_drift(&a, &here, pose.inverse_transform_vector(n))
                        > SLIP_RESET as f32
                }
            };
        }
        // The cylinder slides in the grip when the friction of every pad that holds it is at
        // its Coulomb limit: one pad at its limit while the other has some to spare is the
        // solver's split of a load the two share (the first contact it solves takes the most).
        renew |= saturated && touching.iter().any(|&t| t);
        for (k, pad) in self.pads.iter_mut().enumerate() {
            pad.anchor = match (touching[k], renew) {
                (false, _) => None,
                // A rigid cylinder in two pads: both stick again where the cylinder now is
                // (an anchor left behind would pull against the other's).
                (true, true) => Some(world.bodies[pad.body].position().inv_mul(&cyl)),
                (true, false) => pad.anchor,
            };
        }
    }

    /// The pad whose colliders include `c`.
    fn pad_of(&self, c: ColliderHandle) -> Option<&Pad> {
        self.pads.iter().find(|p| p.colliders.contains(&c))
    }
}

/// The solver's impulses between the pad's colliders and the cylinder in the last step, summed:
/// a rigid pad slides as a whole, when its friction as a whole reaches the limit.
fn pad_contact(
    world: &PhysicsWorld,
    pad: &[ColliderHandle],
    cylinder: ColliderHandle,
) -> PairImpulse {
    let mut out = PairImpulse::default();
    for &c in pad {
        out.add(&contact::solver_impulse(world, c, cylinder));
    }
    out
}

/// How far the cylinder has slid in the pad's frame from pose `a` to pose `b`: the shift of
/// its centre along the contact (normal `n`, pad frame, left out) plus 5 cm times its twist
/// about the normal (a point 5 cm from the centre moves that much more). Moves along the
/// normal and tilts against it are the contact's compliance, not a slide.
fn tangential_drift(a: &Pose, b: &Pose, n: Vector) -> f32 {
    let shift = b.translation - a.translation;
    let tangential = shift - n * n.dot(shift);
    // The twist from the quaternion's vector part along n: acos of a dot product near 1 in
    // f32 reads 3e-3 rad for quaternions a rounding apart.
    let turn = a.rotation.inverse() * b.rotation;
    let twist = 2.0 * turn.xyz().dot(n).abs().atan2(turn.w.abs());
    tangential.length() + 0.05 * twist
}

impl PhysicsHooks for Stiction {
    /// Gives every contact point of a stuck pad the tangential velocity (of the cylinder
    /// relative to the pad) that takes the cylinder's material point there back towards its
    /// anchored place. `tangent_velocity` is the target of v₂ − v₁ (body 2 relative to body 1
    /// at the point; Rapier's friction row is t·(v₁ − v₂) + t·tangent_velocity → 0).
    fn modify_solver_contacts(&self, ctx: &mut ContactModificationContext) {
        let (cyl_first, other) = if ctx.collider1 == self.cylinder_collider {
            (true, ctx.collider2)
        } else if ctx.collider2 == self.cylinder_collider {
            (false, ctx.collider1)
        } else {
            return;
        };
        let Some(pad) = self.pad_of(other) else {
            return;
        };
        let Some(anchor) = pad.anchor else {
            return;
        };
        let cyl = *ctx.bodies[self.cylinder_body].position();
        let wanted = *ctx.bodies[pad.body].position() * anchor;
        let rate = self.rate;
        let Some(m) = ctx.rigid_mut() else {
            return;
        };
        let n: Vector = *m.normal;
        for sc in m.solver_contacts.iter_mut() {
            // The cylinder's side of the contact, in world space inside the hook.
            let p = if cyl_first { sc.anchor1 } else { sc.anchor2 };
            let drift = p - wanted.transform_point(cyl.inverse_transform_point(p));
            let tangential = drift - n * n.dot(drift);
            let v = -tangential * rate;
            sc.tangent_velocity = if cyl_first { -v } else { v };
        }
    }
}
