//! The `drillsweep` binary: the only code that knows about flags, terminals and exit
//! codes. It parses the command line ([`cli`]), runs the command ([`commands`]) on the
//! libraries (`drillsweep-model`, `drillsweep-sweep`, `drillsweep-plot`), and maps
//! their errors to a message and an exit code ([`error`]).

mod cli;
mod commands;
mod error;
mod interrupt;
mod progress;
mod report;
mod slurm;

use clap::Parser;
use cli::Cli;
use error::EXIT_USAGE;
use std::process::ExitCode;

fn main() -> ExitCode {
    // A panic is a bug, but the user still gets one line and no backtrace.
    std::panic::set_hook(Box::new(|info| {
        let msg = info
            .payload()
            .downcast_ref::<&str>()
            .map(|s| s.to_string())
            .or_else(|| info.payload().downcast_ref::<String>().cloned())
            .unwrap_or_default();
        eprintln!("drillsweep: internal error: {msg} (please report)");
    }));
    let cli = match Cli::try_parse() {
        Ok(c) => c,
        Err(e) => return usage_error(e),
    };
    let mut out = std::io::stdout().lock();
    match commands::run(cli, &mut out) {
        Ok(()) => ExitCode::SUCCESS,
        // The reader of our stdout has gone (`drillsweep ... | head -1`): it has what it
        // wanted, and there is no one left to tell.
        Err(e) if e.is_broken_pipe() => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("drillsweep: {e}");
            ExitCode::from(e.exit_code())
        }
    }
}

/// `--help` and `--version` succeed; a bare command prints its help and is a usage
/// error; anything else is one line on stderr.
fn usage_error(e: clap::Error) -> ExitCode {
    use clap::error::ErrorKind::*;
    if matches!(
        e.kind(),
        DisplayHelp | DisplayVersion | DisplayHelpOnMissingArgumentOrSubcommand
    ) {
        let _ = e.print();
        return if e.kind() == DisplayHelpOnMissingArgumentOrSubcommand {
            ExitCode::from(EXIT_USAGE)
        } else {
            ExitCode::SUCCESS
        };
    }
    let text = e.to_string();
    let line = text.lines().next().unwrap_or("bad arguments");
    eprintln!("drillsweep: {}", line.trim_start_matches("error: "));
    ExitCode::from(EXIT_USAGE)
}
