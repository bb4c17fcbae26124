//! Parry contact checks between the finger colliders and the cylinder collider at their
//! current poses: which fingers touch the cylinder within a prediction distance.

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
