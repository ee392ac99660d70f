//! Ctrl-C during `sph run`: the first stops the run between two chunks of steps, so that the
//! frames written so far stay, no file is left half-written (or as a temporary), and
//! summary.json says where the run stopped. A second Ctrl-C ends the process at once.

use std::path::PathBuf;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Once;

/// Set by the first Ctrl-C (SIGINT) during `sph run`.
static INTERRUPTED: AtomicBool = AtomicBool::new(false);

/// Installs the handler (once per process).
pub fn catch_interrupts() {
    static ONCE: Once = Once::new();
    ONCE.call_once(|| {
        let installed = ctrlc::set_handler(|| {
            if INTERRUPTED.swap(true, Ordering::SeqCst) {
                eprintln!("\nsph run: interrupted again, quitting now");
                std::process::exit(130);
            }
            eprintln!(
                "\nsph run: interrupted: stopping after the steps in flight, then writing summary.json (Ctrl-C again to quit now)"
            );
        });
        if let Err(e) = installed {
            eprintln!("note: Ctrl-C will end the run without a summary ({e})");
        }
    });
}

/// Whether Ctrl-C was pressed.
pub fn interrupted() -> bool {
    INTERRUPTED.load(Ordering::SeqCst)
}

/// The run stopped on Ctrl-C after writing `files` particle files and its summary (the
/// process then exits with status 130).
#[derive(Debug)]
pub struct Interrupted {
    pub files: u32,
    pub planned: u32,
    pub out: PathBuf,
}

impl std::fmt::Display for Interrupted {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(
            f,
            "interrupted: {} of {} particle files written, and summary.json (\"interrupted\": true) in {}",
            self.files,
            self.planned,
            self.out.display()
        )
    }
}

impl std::error::Error for Interrupted {}
