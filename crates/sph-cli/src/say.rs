//! Printing results on stdout that a closed stdout cannot break.
//!
//! `sph run … | head -1` closes the pipe after one line; `println!` would then panic ("failed
//! printing to stdout: Broken pipe", exit 101) and lose the run. Every line `sph` prints on
//! stdout goes through [`say!`](macro@crate::say) instead: a line that cannot be written is dropped,
//! and the command goes on, writes its files and exits as it would have. After the first failed
//! write nothing more is tried, so a closed stdout costs no further work.

use std::io::Write;
use std::sync::atomic::{AtomicBool, Ordering};

/// Set once a write to stdout failed (a closed pipe, a full disk behind `>`).
static CLOSED: AtomicBool = AtomicBool::new(false);

/// Writes `args` and a newline to stdout, unless stdout is known to be closed; a failure
/// marks it closed.
pub fn line(args: std::fmt::Arguments<'_>) {
    text(format_args!("{args}\n"));
}

/// Writes `args` to stdout as they are (no newline added), flushed, as [`line()`] does.
pub fn text(args: std::fmt::Arguments<'_>) {
    if CLOSED.load(Ordering::Relaxed) {
        return;
    }
    let mut out = std::io::stdout().lock();
    if out.write_fmt(args).and_then(|()| out.flush()).is_err() {
        CLOSED.store(true, Ordering::Relaxed);
    }
}

/// `println!` for results: a closed stdout drops the line instead of panicking.
#[macro_export]
macro_rules! say {
    () => {
        $crate::say::line(format_args!(""))
    };
    ($($arg:tt)*) => {
        $crate::say::line(format_args!($($arg)*))
    };
}

/// Writes `args` and a newline to stderr; a closed stderr drops the line (`eprintln!` would
/// panic on a broken pipe and end the run).
pub fn warn_line(args: std::fmt::Arguments<'_>) {
    let _ = writeln!(std::io::stderr().lock(), "{args}");
}

/// `eprintln!` for warnings and notes: a closed stderr drops the line instead of panicking.
#[macro_export]
macro_rules! warn {
    ($($arg:tt)*) => {
        $crate::say::warn_line(format_args!($($arg)*))
    };
}
