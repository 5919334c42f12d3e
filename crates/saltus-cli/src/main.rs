//! `saltus`: the command-line program. A thin layer over the `saltus` library: it parses flags,
//! validates them into library types, runs, and writes outputs atomically.

mod assess_cmd;
mod basins_cmd;
mod calibrate_cmd;
mod cli;
mod commands;
mod continuation_cmd;
mod lyapunov_cmd;
mod map_cmd;
mod orbit_cmd;
mod output;
mod scenario_analyses;
mod scenario_cmds;
mod simulate_cmd;
mod study_cmd;
mod subject;
mod sweep_cmd;

use clap::{CommandFactory, Parser};
use std::ffi::OsString;
use std::io::Write;
use std::process::ExitCode;

fn main() -> ExitCode {
    let argv = renamed(std::env::args_os().collect());
    let args = match cli::Cli::try_parse_from(join_hyphen_values(argv)) {
        Ok(args) => args,
        Err(e) => {
            use clap::error::ErrorKind;
            if matches!(e.kind(), ErrorKind::DisplayHelp | ErrorKind::DisplayVersion) {
                let _ = e.print();
                return ExitCode::SUCCESS;
            }
            if e.kind() == ErrorKind::DisplayHelpOnMissingArgumentOrSubcommand {
                let _ = e.print();
                return ExitCode::from(2);
            }
            if e.kind() == ErrorKind::MissingRequiredArgument {
                if let Some(clap::error::ContextValue::Strings(missing)) =
                    e.get(clap::error::ContextKind::InvalidArg)
                {
                    eprintln!(
                        "saltus: missing required argument{}: {}",
                        if missing.len() == 1 { "" } else { "s" },
                        missing.join(", ")
                    );
                    return ExitCode::from(2);
                }
            }
            // One line: clap's first line ("error: ...") without the usage block.
            let rendered = e.render().to_string();
            let mut lines = rendered.lines();
            let first = lines.next().unwrap_or("error: invalid arguments");
            let mut line = first.trim_start_matches("error: ").trim().to_string();
            if line.ends_with(':') {
                // A list follows on indented lines (a conflict with a group of flags): join it.
                let items: Vec<&str> = lines
                    .take_while(|l| l.starts_with("  "))
                    .map(str::trim)
                    .collect();
                line = format!("{} {}", line, items.join(", "));
            }
            eprintln!("saltus: {line}");
            return ExitCode::from(2);
        }
    };
    if let Err(err) = output::install_interrupt_handler() {
        eprintln!("saltus: {err:#}");
        return ExitCode::FAILURE;
    }
    let result = commands::run(args);
    // Interrupted: the command stopped through its error path (or ended just as the signal
    // came); exit as a shell reports a SIGINT, silently, as the handler itself would.
    if output::CANCEL.is_cancelled() {
        return ExitCode::from(output::INTERRUPTED as u8);
    }
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(err) => {
            if is_broken_pipe(&err) {
                return ExitCode::SUCCESS;
            }
            let _ = std::io::stdout().flush();
            eprintln!("saltus: {err:#}");
            if err.downcast_ref::<output::Usage>().is_some() {
                return ExitCode::from(2);
            }
            ExitCode::FAILURE
        }
    }
}

fn is_broken_pipe(err: &anyhow::Error) -> bool {
    use std::io::ErrorKind::BrokenPipe;
    err.chain().any(|cause| {
        cause
            .downcast_ref::<std::io::Error>()
            .is_some_and(|e| e.kind() == BrokenPipe)
            || cause
                .downcast_ref::<serde_json::Error>()
                .is_some_and(|e| e.io_error_kind() == Some(BrokenPipe))
    })
}

/// Joins a flag that takes a value and a following number-like token starting with '-' (`-inf`,
/// `-nan`, `-1/2`, `-1e300,0`) into `--flag=value`: clap would otherwise read the token as a flag
/// (clap's negative numbers are only decimal ones), so `--eta -inf` would fail with "unexpected
/// argument '-i'" instead of the value's own error.
/// Commands renamed by docs/conventions.md: `(old, new)`.
const RENAMED_COMMANDS: [(&str, &str); 2] =
    [("continue", "continuation"), ("grazing", "grazing-eta")];

/// Flags renamed by docs/conventions.md, by command: `(commands, old, new)`.
const RENAMED_FLAGS: [(&[&str], &str, &str); 11] = [
    (&["sweep", "continuation"], "from", "start"),
    (&["sweep", "continuation"], "to", "stop"),
    (&["sweep", "map", "basins"], "keep", "periods"),
    (&["orbit", "continuation"], "state", "guess"),
    (&["map"], "x", "x-axis"),
    (&["map"], "y", "y-axis"),
    (&["basins"], "z", "i-range"),
    (&["basins"], "zdot", "j-range"),
    (&["calibrate"], "damping", "person-damping"),
    (&["calibrate", "simulate"], "g", "gravity-m-s2"),
    (&["simulate"], "state", "initial"),
];

/// The command line with the names docs/conventions.md replaced (old command names and flags,
/// kept for one release): each old name given is rewritten to the new one with a one-line
/// warning on stderr, so that the old spellings need no flag of their own and stay out of
/// `--help`. `continuation --start z,zdot` (a two-component value: the old Newton start) is
/// `--guess z,zdot`; `--start N` is the range's start.
fn renamed(args: Vec<OsString>) -> Vec<OsString> {
    let mut out = Vec::with_capacity(args.len());
    let mut it = args.into_iter();
    out.extend(it.next());
    let mut command: Option<String> = None;
    let mut guess_next = false;
    while let Some(arg) = it.next() {
        let Some(text) = arg.to_str().map(str::to_string) else {
            out.push(arg);
            continue;
        };
        if text == "--" {
            out.push(arg);
            out.extend(it);
            break;
        }
        let Some(cmd) = command.as_deref() else {
            if !text.starts_with('-') {
                let new = RENAMED_COMMANDS
                    .iter()
                    .find(|(old, _)| *old == text)
                    .map(|&(old, new)| {
                        eprintln!(
                            "saltus: warning: `saltus {old}` is deprecated, use `saltus {new}`"
                        );
                        new.to_string()
                    })
                    .unwrap_or(text);
                out.push(OsString::from(&new));
                command = Some(new);
            } else {
                out.push(arg);
            }
            continue;
        };
        if std::mem::take(&mut guess_next) {
            out.push(arg);
            continue;
        }
        let (flag, value) = match text.strip_prefix("--") {
            Some(f) => match f.split_once('=') {
                Some((f, v)) => (f.to_string(), Some(v.to_string())),
                None => (f.to_string(), None),
            },
            None => {
                out.push(arg);
                continue;
            }
        };
        if cmd == "continuation" && flag == "start" {
            // The old Newton start is two numbers, the range's start one.
            let v = value.clone().or_else(|| {
                it.as_slice()
                    .first()
                    .and_then(|v| v.to_str())
                    .map(str::to_string)
            });
            if v.is_some_and(|v| v.contains(',')) {
                cli::deprecated("start z,zdot", "guess z,zdot");
                guess_next = value.is_none();
                out.push(OsString::from(match value {
                    Some(v) => format!("--guess={v}"),
                    None => "--guess".to_string(),
                }));
                continue;
            }
        }
        match RENAMED_FLAGS
            .iter()
            .find(|(cmds, old, _)| *old == flag && cmds.contains(&cmd))
        {
            Some((_, old, new)) => {
                cli::deprecated(old, new);
                out.push(OsString::from(match value {
                    Some(v) => format!("--{new}={v}"),
                    None => format!("--{new}"),
                }));
            }
            None => out.push(arg),
        }
    }
    out
}

fn join_hyphen_values(args: Vec<OsString>) -> Vec<OsString> {
    let cli = cli::Cli::command();
    let mut sub: Option<&clap::Command> = None;
    let mut out: Vec<OsString> = Vec::with_capacity(args.len());
    let mut takes_value = false;
    let mut it = args.into_iter();
    out.extend(it.next());
    while let Some(arg) = it.next() {
        let text = arg.to_str();
        if std::mem::take(&mut takes_value) {
            if let Some(value) = text.filter(|t| is_number_like(t)) {
                let flag = out.pop().unwrap_or_default();
                let mut joined = flag;
                joined.push("=");
                joined.push(value);
                out.push(joined);
                continue;
            }
        }
        match text {
            Some("--") => {
                out.push(arg);
                out.extend(it);
                break;
            }
            Some(t) if t.starts_with("--") && !t.contains('=') => {
                takes_value = sub.is_some_and(|c| {
                    c.get_arguments()
                        .any(|a| a.get_long() == Some(&t[2..]) && a.get_action().takes_values())
                });
            }
            Some(t) if sub.is_none() && !t.starts_with('-') => sub = cli.find_subcommand(t),
            _ => {}
        }
        out.push(arg);
    }
    out
}

/// `-` followed by a digit, a point or `inf`/`nan` (any case).
fn is_number_like(t: &str) -> bool {
    let Some(rest) = t.strip_prefix('-') else {
        return false;
    };
    let lower = rest.to_ascii_lowercase();
    rest.starts_with(|c: char| c.is_ascii_digit() || c == '.')
        || lower.starts_with("inf")
        || lower.starts_with("nan")
}
