//! Running the command: the single run, `sweep`, `merge` and `systems`, with Ctrl-C, and every
//! failure mapped to its row of the exit-code table ([`crate::cli::exit`]).

use std::io::{IsTerminal as _, Write as _};
use std::process::ExitCode;
use std::sync::atomic::{AtomicBool, Ordering};

use clap::{ArgMatches, CommandFactory, FromArgMatches};
use endoplan_core::plan::Plan;
use endoplan_core::systems::{registry, SystemKey};
use thiserror::Error;

use crate::cli::args::{Cli, Command, MergeArgs, SinkArgs, SweepArgs, SystemsArgs};
use crate::cli::exit::{Exit, Failure};
use crate::cli::params;
use crate::cli::plan_file::{self, PlanFileError};
use crate::cli::single::{SingleRun, SingleRunError};
use crate::output::sinks;
use crate::sweep::merge::{MergeError, MergeRequest};
use crate::sweep::{SweepError, SweepRequest};

/// Why a command did not run to its end.
#[derive(Debug, Error)]
pub enum CliError {
    /// The single run's.
    #[error(transparent)]
    Single {
        /// Its error.
        #[from]
        source: SingleRunError,
    },
    /// The sweep's (or the merged sweep's outputs').
    #[error(transparent)]
    Sweep {
        /// Its error.
        #[from]
        source: SweepError,
    },
    /// The merge's.
    #[error(transparent)]
    Merge {
        /// Its error.
        #[from]
        source: MergeError,
    },
    /// A plan file's (`--plan`, `--write-plan`).
    #[error(transparent)]
    PlanFile {
        /// Its error.
        #[from]
        source: PlanFileError,
    },
    /// Printing to stdout failed (other than a closed pipe).
    #[error("cannot write to stdout: {source}")]
    Stdout {
        /// What the system said.
        #[from]
        source: std::io::Error,
    },
}

impl Failure for CliError {
    fn exit(&self) -> Exit {
        match self {
            CliError::Single { source } => source.exit(),
            CliError::Sweep { source } => source.exit(),
            CliError::Merge { source } => source.exit(),
            CliError::PlanFile { source } => source.exit(),
            CliError::Stdout { .. } => Exit::NotWritten,
        }
    }
}

/// Runs `endoplan sweep` and prints its summary (also when an output could not be written, or
/// Ctrl-C left problems out).
fn run_sweep(args: &SweepArgs) -> Result<Exit, CliError> {
    if let Some(path) = &args.write_plan {
        plan_file::write(path, &Plan::of_problems(&args.problems.set))?;
        return Ok(Exit::Done);
    }
    let request = SweepRequest {
        problems: args.problems.set.clone(),
        quiet: args.quiet,
        json: args.outputs.json.clone(),
        csv: args.outputs.csv.clone(),
        save: args.outputs.save.clone(),
    };
    let (results, written) = request.run(Some(interrupt_flag()))?;
    print_table(&results.table(), request.to_stdout())?;
    written?;
    if results.interrupted {
        eprintln!("interrupted: the sweep above covers only the problems finished before Ctrl-C");
        return Ok(Exit::Interrupted);
    }
    Ok(Exit::Done)
}

/// Runs `endoplan merge`: refuses (nothing written) unless the files are every shard of one
/// sweep, then writes the requested files and prints the summary.
fn run_merge(args: &MergeArgs) -> Result<Exit, CliError> {
    let request = MergeRequest {
        files: args.files.clone(),
        json: args.outputs.json.clone(),
        csv: args.outputs.csv.clone(),
        save: args.outputs.save.clone(),
    };
    let (results, outputs) = request.run()?;
    outputs.write(&results)?;
    print_table(&results.table(), outputs.to_stdout())?;
    Ok(Exit::Done)
}

/// Runs `endoplan systems`: the registry's table, or its keys one per line.
fn run_systems(args: &SystemsArgs) -> Result<Exit, CliError> {
    if args.keys {
        let keys: String = SystemKey::NAMES.iter().map(|k| format!("{k}\n")).collect();
        print_stdout(&keys)?;
    } else {
        print_stdout(&registry::table())?;
    }
    Ok(Exit::Done)
}

impl SinkArgs {
    /// What the sink flags ask for.
    pub fn request(&self) -> sinks::SinkRequest {
        sinks::SinkRequest {
            save: self.save.clone(),
            spawn: self.spawn,
            connect: self.connect.clone(),
            stdout: self.stdout,
        }
    }

    /// Whether any sink flag was given.
    pub fn any(&self) -> bool {
        self.save.is_some() || self.spawn || self.connect.is_some() || self.stdout
    }
}

impl Cli {
    /// Whether the single run is recorded: not with `--no-record`, nor with `--json` unless a
    /// sink flag is given.
    fn records(&self) -> bool {
        !self.no_record && (!self.json || self.sinks.any())
    }
}

/// Runs the single run of `cli`'s flags and prints its tables or JSON document.
fn run_single(cli: &Cli) -> Result<Exit, CliError> {
    let request = cli.plan.request();
    if let Some(path) = &cli.write_plan {
        plan_file::write(path, &Plan::of_request(&request))?;
        return Ok(Exit::Done);
    }
    let single = SingleRun {
        request: &request,
        record_every: cli.record_every,
        record: cli.records(),
        sinks: cli.sinks.request(),
        json: cli.json,
        require_convergence: cli.require_convergence,
        progress: std::io::stderr().is_terminal(),
        stop: interrupt_flag(),
    };
    let finished = single.run()?;
    if cli.sinks.stdout && !cli.no_record {
        // stdout carries the recording (`--stdout`): the tables go to stderr.
        eprint!("{}", finished.text);
    } else {
        print_stdout(&finished.text)?;
    }
    if finished.interrupted {
        eprintln!("interrupted: the summary above is partial");
        return Ok(Exit::Interrupted);
    }
    Ok(finished.exit)
}

/// Runs the parsed command.
pub fn run(cli: &Cli) -> Result<Exit, CliError> {
    match &cli.command {
        Some(Command::Sweep(args)) => run_sweep(args),
        Some(Command::Merge(args)) => run_merge(args),
        Some(Command::Systems(args)) => run_systems(args),
        None => run_single(cli),
    }
}

/// With `--plan FILE`: the request (or the sweep's problem set) of the file's plan with the flags
/// given beside it on top, in place of the flags' alone.
fn resolve_plans(cli: &mut Cli, m: &ArgMatches) -> Result<(), PlanFileError> {
    if let Some(path) = &cli.plan_file {
        cli.plan.request = plan_file::request(&plan_file::read(path)?, m)?;
    }
    if let (Some(Command::Sweep(args)), Some(("sweep", sm))) = (&mut cli.command, m.subcommand()) {
        if let Some(path) = &args.plan_file {
            args.problems.set = plan_file::problems(&plan_file::read(path)?, sm)?;
        }
    }
    Ok(())
}

/// The notes on flags given on the command line that change nothing here: the inert planning
/// parameters ([`params::inert_notes`]) and `--record-every` when nothing is recorded.
fn inert_flags(cli: &Cli, m: &ArgMatches) -> Vec<String> {
    match (&cli.command, m.subcommand()) {
        (Some(Command::Sweep(args)), Some(("sweep", sm))) => params::inert_notes(sm, &args.problems.set.base),
        (None, _) => {
            let mut notes = params::inert_notes(m, &cli.plan.request);
            if !cli.records() && m.value_source("record_every") == Some(clap::parser::ValueSource::CommandLine) {
                notes.push(format!(
                    "note: --record-every {} has no effect: nothing is recorded (--no-record, or --json without a sink flag)",
                    cli.record_every
                ));
            }
            notes
        }
        _ => Vec::new(),
    }
}

/// The flag Ctrl-C raises: the first press stops after the current iteration, a second one
/// exits at once.
fn interrupt_flag() -> &'static AtomicBool {
    static STOP: AtomicBool = AtomicBool::new(false);
    let installed = ctrlc::set_handler(|| {
        if STOP.swap(true, Ordering::SeqCst) {
            std::process::exit(i32::from(Exit::Interrupted.code()));
        }
        eprintln!("Ctrl-C: stopping after the current iteration (press again to quit at once)");
    });
    if let Err(e) = installed {
        eprintln!("warning: Ctrl-C handler not installed: {e}");
    }
    &STOP
}

/// Prints a summary table: to stdout, or to stderr when stdout carries a file (`--json -`).
fn print_table(table: &str, stdout_taken: bool) -> Result<(), std::io::Error> {
    if stdout_taken {
        eprint!("{table}");
        Ok(())
    } else {
        print_stdout(table)
    }
}

/// Prints to stdout; a closed pipe (`endoplan --json | head`) is not an error.
fn print_stdout(text: &str) -> Result<(), std::io::Error> {
    let mut out = std::io::stdout().lock();
    match out.write_all(text.as_bytes()).and_then(|()| out.flush()) {
        Err(e) if e.kind() != std::io::ErrorKind::BrokenPipe => Err(e),
        _ => Ok(()),
    }
}

/// A clap error as the exit-code table has it: `--help` and `--version` print and exit 0; a bad
/// flag or value prints one line and exits 2. clap's errors span several lines: those before the
/// blank line (the problem and any "[possible values: …]") are joined into one, and the "For
/// more information" tip is dropped. The explorer's command line uses it too.
pub fn clap_failure(e: &clap::Error) -> Exit {
    if !e.use_stderr() {
        let _ = e.print();
        return Exit::Done;
    }
    let text = e.to_string();
    let line: Vec<&str> = text.lines().map(str::trim).take_while(|l| !l.is_empty()).collect();
    eprintln!("{}", line.join(" "));
    Exit::BadInput
}

/// The `endoplan` command: parses the arguments, runs, and returns the exit code of the table
/// ([`crate::cli::exit`]); every error is one line on stderr.
pub fn main() -> ExitCode {
    let parsed = Cli::command().try_get_matches().and_then(|m| Cli::from_arg_matches(&m).map(|c| (c, m)));
    let (mut cli, matches) = match parsed {
        Ok(parsed) => parsed,
        Err(e) => return clap_failure(&e).into(),
    };
    if let Err(e) = resolve_plans(&mut cli, &matches) {
        eprintln!("error: {e}");
        return e.exit().into();
    }
    match run(&cli) {
        Ok(exit) => {
            // After the run: a value the run refused gets its error alone.
            for note in inert_flags(&cli, &matches) {
                eprintln!("{note}");
            }
            exit.into()
        }
        Err(e) => {
            eprintln!("error: {e}");
            e.exit().into()
        }
    }
}
