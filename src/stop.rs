//! A request to stop work early (SIGINT/SIGTERM): the long loops inside one trial (IK
//! iterations and restarts, the candidate sweep, line waypoints, physics steps) check it,
//! so a stop takes effect within a fraction of a second at any point of a trial.

use std::sync::atomic::{AtomicBool, Ordering};

/// Where a stop request is read from: a flag set by a signal handler, or nothing (work that
/// is never stopped, e.g. a replay). Checking it is one relaxed atomic load.
#[derive(Clone, Copy, Debug, Default)]
pub struct Stop<'a>(Option<&'a AtomicBool>);

/// Work that was stopped before it finished; its partial result means nothing and is
/// discarded (an interrupted run writes only finished trials).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Stopped;

impl<'a> Stop<'a> {
    /// Never requested.
    pub const NEVER: Stop<'static> = Stop(None);

    /// Requested once `flag` is set.
    pub fn on(flag: &'a AtomicBool) -> Self {
        Stop(Some(flag))
    }

    /// Whether a stop has been requested (once true, it stays true).
    #[inline]
    pub fn requested(self) -> bool {
        self.0.is_some_and(|f| f.load(Ordering::Relaxed))
    }

    /// `Err(Stopped)` once a stop has been requested.
    #[inline]
    pub fn check(self) -> Result<(), Stopped> {
        if self.requested() {
            Err(Stopped)
        } else {
            Ok(())
        }
    }
}
