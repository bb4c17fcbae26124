//! Text for the person at the terminal: summaries, verdicts and "wrote …" lines on stdout,
//! errors and progress on stderr.
//!
//! A closed stdout (`grasp-harness … | head -1`) is not an error and never a panic: the
//! results are in the run folder, and the exit code (a `check` verdict above all) must
//! still say what happened. Rust ignores SIGPIPE, so a closed pipe shows up as a write
//! error here, which is dropped.

use std::io::Write;

/// Writes `text` to stdout as is; a failed write (closed pipe, full disk) is ignored.
pub fn say(text: &str) {
    let mut out = std::io::stdout().lock();
    let _ = out.write_all(text.as_bytes()).and_then(|_| out.flush());
}

/// Writes `line` and a newline to stdout; a failed write is ignored.
pub fn say_line(line: &str) {
    say(&format!("{line}\n"));
}

/// Writes `line` and a newline to stderr (errors, warnings, progress); a failed write is
/// ignored, for the same reason as on stdout.
pub fn warn_line(line: &str) {
    let mut err = std::io::stderr().lock();
    let _ = err.write_all(format!("{line}\n").as_bytes());
}
