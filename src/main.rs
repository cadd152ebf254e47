//! `bengal-hp`: the command-line tool. It parses arguments, calls one library
//! function per subcommand and prints the result; the library does the work.

mod cli;

use std::process::ExitCode;

use clap::Parser;

fn main() -> ExitCode {
    let args = cli::Cli::parse();
    match cli::run(args) {
        Ok(code) => code,
        Err(e) => {
            if cli::is_broken_pipe(&e) {
                return ExitCode::SUCCESS;
            }
            eprintln!("bengal-hp: error: {e:#}");
            ExitCode::from(2)
        }
    }
}
