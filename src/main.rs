//! `bengal-hp`: the command-line tool. It parses arguments, calls one library
//! function per subcommand and prints the result; the library does the work.

use std::sync::atomic::{AtomicBool, Ordering};

/// Set when a message could not be written to stderr (a full device, a closed
/// descriptor): the run then exits 2, since what it had to say was lost.
static STDERR_LOST: AtomicBool = AtomicBool::new(false);

/// `eprintln!` that never panics: std's panics when stderr cannot be written
/// (exit 101 on a full device). A failed write is remembered instead, and
/// [`main`] exits 2. Shadows the std macro in every module below.
macro_rules! eprintln {
    ($($t:tt)*) => {{
        use std::io::Write as _;
        if writeln!(std::io::stderr(), $($t)*).is_err() {
            $crate::STDERR_LOST.store(true, std::sync::atomic::Ordering::Relaxed);
        }
    }};
}

mod cli;

use std::process::ExitCode;

use clap::Parser;

fn main() -> ExitCode {
    // The library words its advice around typed hints; this names their flags.
    let args = cli::Cli::parse();
    let code = match cli::run(args) {
        Ok(code) => code,
        Err(e) => {
            if cli::is_broken_pipe(&e) {
                return ExitCode::SUCCESS;
            }
            eprintln!("bengal-hp: error: {}", cli::error_text(&e));
            ExitCode::from(2)
        }
    };
    if STDERR_LOST.load(Ordering::Relaxed) {
        return ExitCode::from(2);
    }
    code
}
