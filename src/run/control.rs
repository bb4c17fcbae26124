//! A caller's hold on a run it started (a library caller that handles its own signals, such
//! as the Python package): a stop flag it may set instead of the SIGINT/SIGTERM handler the
//! command line installs, and the count of the run's finished trials it may read while the
//! run goes on (for its own progress display).

use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};
use std::sync::Arc;

/// A stop flag and a progress count shared between a run and its caller; clones share them.
///
/// ```
/// use grasp_harness::run::control::RunControl;
///
/// let c = RunControl::default();
/// let seen_by_run = c.clone();
/// c.stop();
/// assert!(seen_by_run.stop_requested());
/// assert_eq!(c.progress(), (0, 0));
/// ```
#[derive(Debug, Clone, Default)]
pub struct RunControl {
    stop: Arc<AtomicBool>,
    done: Arc<AtomicU64>,
    total: Arc<AtomicU64>,
}

impl RunControl {
    /// Asks the run to stop: it finishes no further trial, writes the rows finished so far
    /// (a folder `--resume` continues) and returns [`crate::error::HarnessError::Interrupted`].
    pub fn stop(&self) {
        self.stop.store(true, Ordering::SeqCst);
    }

    /// Whether [`RunControl::stop`] was called.
    pub fn stop_requested(&self) -> bool {
        self.stop.load(Ordering::SeqCst)
    }

    /// The flag the run's trials check.
    pub fn stop_flag(&self) -> Arc<AtomicBool> {
        self.stop.clone()
    }

    /// (trials finished, trials in the run or shard): resumed rows count as finished; (0, 0)
    /// before the run has started.
    pub fn progress(&self) -> (u64, u64) {
        (
            self.done.load(Ordering::Relaxed),
            self.total.load(Ordering::Relaxed),
        )
    }

    /// Records the run's size and the trials already finished when it starts.
    pub(crate) fn start(&self, total: u64, already: u64) {
        self.total.store(total, Ordering::Relaxed);
        self.done.store(already, Ordering::Relaxed);
    }

    /// Counts one more finished trial.
    pub(crate) fn finished_one(&self) {
        self.done.fetch_add(1, Ordering::Relaxed);
    }
}

/// Two controls are equal when they share their flag (options compare equal only when they
/// control the same run).
impl PartialEq for RunControl {
    fn eq(&self, other: &Self) -> bool {
        Arc::ptr_eq(&self.stop, &other.stop)
    }
}
