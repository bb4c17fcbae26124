//! Panics that are data, not crashes: a trial's panic becomes an `unstable` record, and a
//! third-party parser's panic on hostile input becomes an error. Their messages stay off
//! the terminal (the harness prints one line per error).

use std::panic::{catch_unwind, AssertUnwindSafe};

/// Runs `f` with the panic hook silenced; the previous hook is restored afterwards.
pub fn with_quiet_panics<T>(f: impl FnOnce() -> T) -> T {
    let old_hook = std::panic::take_hook();
    std::panic::set_hook(Box::new(|_| {}));
    let out = f();
    std::panic::set_hook(old_hook);
    out
}

/// Runs `f`, turning a panic inside it into `Err(message)`, without printing it.
pub fn catch_quietly<T>(f: impl FnOnce() -> T) -> Result<T, String> {
    with_quiet_panics(|| catch_unwind(AssertUnwindSafe(f))).map_err(|p| panic_message(&p))
}

/// The text of a panic payload (`&str` or `String`), else `unknown panic`.
pub fn panic_message(payload: &Box<dyn std::any::Any + Send>) -> String {
    if let Some(s) = payload.downcast_ref::<&str>() {
        s.to_string()
    } else if let Some(s) = payload.downcast_ref::<String>() {
        s.clone()
    } else {
        "unknown panic".to_string()
    }
}
