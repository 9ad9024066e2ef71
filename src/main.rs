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
    // Before any file is made: a signal from now on cleans up what this process makes.
    interrupt::install();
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
/// error; anything else is clap's message on stderr (what is missing or unexpected,
/// clap's suggestion of a similar name, the usage line), after `drillsweep: `.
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
    eprint!("{}", usage_message(&e.render().to_string()));
    ExitCode::from(EXIT_USAGE)
}

/// clap's rendered error as one line: `drillsweep: ` for its `error: `, the names of
/// missing arguments (`... not provided: <SPEC>`) and its tips (a similar name) joined on.
fn usage_message(text: &str) -> String {
    let mut lines = text.lines().filter(|l| !l.trim().is_empty());
    let first = lines.next().unwrap_or("bad arguments");
    let mut head = format!("drillsweep: {}", first.trim_start_matches("error: "));
    let mut rest: Vec<&str> = lines.collect();
    if head.ends_with(':') {
        // The indented lines that follow are what is missing.
        let n = rest.iter().take_while(|l| l.starts_with("  ")).count();
        let missing: Vec<&str> = rest.drain(..n).map(str::trim).collect();
        head.push(' ');
        head.push_str(&missing.join(", "));
    }
    // One line: clap's tips (a similar name) joined on; its usage lines left to --help.
    let mut out = head;
    for tip in rest.iter().filter(|l| l.trim_start().starts_with("tip:")) {
        out.push_str("; ");
        out.push_str(tip.trim());
    }
    out.push('\n');
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    fn message(args: &[&str]) -> String {
        let e = Cli::try_parse_from(args).unwrap_err();
        usage_message(&e.render().to_string())
    }

    #[test]
    fn a_missing_argument_is_named() {
        let m = message(&["drillsweep", "lobes"]);
        assert!(
            m.starts_with(
                "drillsweep: the following required arguments were not provided: <SPEC>\n"
            ),
            "{m}"
        );
        assert_eq!(m.lines().count(), 1, "{m}");
        let m = message(&["drillsweep", "slurm", "s.toml"]);
        assert!(m.contains("not provided: --shards <N>"), "{m}");
        let m = message(&["drillsweep", "merge"]);
        assert!(m.contains("not provided: <DIR>"), "{m}");
    }

    #[test]
    fn a_misspelt_flag_or_command_gets_a_suggestion() {
        let m = message(&["drillsweep", "run", "--thread", "2"]);
        assert!(m.contains("'--threads'"), "{m}");
        let m = message(&["drillsweep", "simulat"]);
        assert!(m.contains("'simulate'"), "{m}");
    }
}
