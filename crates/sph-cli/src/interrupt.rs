//! Ctrl-C (SIGINT) and SIGTERM during `sph run` and a `sph mesh` sequence: the first stops the
//! work at the next safe point (between two chunks of steps, bounded in wall time; between two
//! meshes), so that the files written so far stay, no file is left half-written (or as a
//! temporary), and `sph run`'s summary.json says where the run stopped. The process then exits
//! with status 130 (128 + SIGINT) for either signal, as a shell reports a Ctrl-C: a SIGTERM is
//! taken as the same polite request to stop. A second signal ends the process at once.

use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Once;

/// Set by the first Ctrl-C or SIGTERM once [`catch_interrupts`] ran.
static INTERRUPTED: AtomicBool = AtomicBool::new(false);

/// The exit status of an interrupted command (either signal).
pub const EXIT_STATUS: u8 = 130;

/// Installs the handler (once per process); `command` ("sph run") and `what` (what is done
/// before stopping) make its message.
pub fn catch_interrupts(command: &'static str, what: &'static str) {
    static ONCE: Once = Once::new();
    ONCE.call_once(|| {
        let installed = ctrlc::set_handler(move || {
            // eprint! would panic on a closed stderr, in the handler's thread.
            use std::io::Write;
            let mut err = std::io::stderr();
            if INTERRUPTED.swap(true, Ordering::SeqCst) {
                let _ = writeln!(err, "\n{command}: interrupted again, quitting now");
                std::process::exit(EXIT_STATUS.into());
            }
            let _ = writeln!(
                err,
                "\n{command}: interrupted: {what} (Ctrl-C again to quit now)"
            );
        });
        if let Err(e) = installed {
            crate::warn!("note: Ctrl-C will end {command} at once ({e})");
        }
    });
}

/// Whether Ctrl-C (or SIGTERM) came.
pub fn interrupted() -> bool {
    INTERRUPTED.load(Ordering::SeqCst)
}

/// A command stopped on Ctrl-C or SIGTERM after keeping what it finished (the process then
/// exits with [`EXIT_STATUS`]); the text says what was kept.
#[derive(Debug)]
pub struct Interrupted(pub String);

impl std::fmt::Display for Interrupted {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "interrupted: {}", self.0)
    }
}

impl std::error::Error for Interrupted {}
