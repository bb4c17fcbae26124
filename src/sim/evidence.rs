//! What a dynamic trial's culprit is named from, recorded while it runs: the first step an
//! arm collider touched the cylinder (with the arm's state then, so the touching link can be
//! found by name outside the physics), the pads' distances when the fingers closed, the last
//! step each pad touched during lift and hold, the arm joint farthest from the pre-grasp at
//! the reach check, and the step the outcome was decided.
//!
//! Contacts are read from the narrow phase's contact manifolds of the cylinder, which the
//! step has already computed: a touch is a manifold point within the finger contact distance.

use nalgebra::Isometry3;
use rapier3d::prelude::{ColliderHandle, PhysicsWorld, RigidBodyHandle};

/// The arm's state at its first touch of the cylinder.
#[derive(Clone, Debug, PartialEq)]
pub struct Touch {
    /// Steps of `dt` simulated when it touched.
    pub step: u64,
    /// The phase it touched in.
    pub phase: &'static str,
    /// Arm joint positions then.
    pub q: Vec<f64>,
    /// The first two gripper joints then (see [`crate::sim::simulate::StepSample::fingers`]).
    pub fingers: [f64; 2],
    /// The cylinder's pose then (Rapier's: local y is the axis).
    pub cylinder: Isometry3<f64>,
}

/// The evidence of one dynamic trial.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Evidence {
    /// The first arm contact with the cylinder before the lift (none: never touched).
    pub first_touch: Option<Touch>,
    /// Each pad's distance from the cylinder when the fingers finished closing (m).
    pub pad_distances: Option<[f64; 2]>,
    /// The last step at which each pad touched the cylinder during lift and hold (`None`:
    /// not once).
    pub pad_last_touch: [Option<u64>; 2],
    /// The phase of each pad's last touch.
    pub pad_last_phase: [&'static str; 2],
    /// At the reach check: the arm joint farthest from its pre-grasp value, and by how much
    /// (rad, or m for a prismatic joint).
    pub lag: Option<(usize, f64)>,
    /// The step the outcome was decided at (a knock, the end of a phase).
    pub decided_step: u64,
}

/// The colliders the evidence watches in one trial world.
pub(crate) struct Watched<'a> {
    /// The cylinder's collider.
    pub cylinder: ColliderHandle,
    /// Every arm body.
    pub arm_bodies: &'a [RigidBodyHandle],
    /// Each pad's colliders.
    pub pads: &'a [Vec<ColliderHandle>; 2],
    /// A manifold point this close (m) is a touch.
    pub distance: f64,
}

/// Whether a contact pair has a manifold point within `distance`.
fn touching(pair: &rapier3d::geometry::ContactPair, distance: f64) -> bool {
    pair.manifolds()
        .iter()
        .any(|m| m.points.iter().any(|p| p.dist as f64 <= distance))
}

impl Watched<'_> {
    /// Whether any arm collider touches the cylinder now.
    pub fn arm_touches(&self, world: &PhysicsWorld) -> bool {
        world.contact_pairs_with(self.cylinder).any(|pair| {
            let other = if pair.collider1 == self.cylinder {
                pair.collider2
            } else {
                pair.collider1
            };
            let on_arm = world
                .colliders
                .get(other)
                .and_then(|c| c.parent())
                .is_some_and(|b| self.arm_bodies.contains(&b));
            on_arm && touching(pair, self.distance)
        })
    }

    /// Whether pad `k` touches the cylinder now.
    pub fn pad_touches(&self, world: &PhysicsWorld, k: usize) -> bool {
        self.pads[k].iter().any(|&h| {
            world
                .contact_pair(h, self.cylinder)
                .is_some_and(|pair| touching(pair, self.distance))
        })
    }
}
