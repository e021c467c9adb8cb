//! How results and failures reach the user: a command's result is printed as JSON
//! (`--json`) or as its table; a failure is one line on stderr, its exit code, and with
//! `--json` also a JSON document on stdout. Progress bars for long runs.

use inhand_schemas::{Refusal, Rejection};
use serde::Serialize;
use std::fmt::Display;
use std::io::Write;

/// An error meant for the user: one line, the field it is about, and the exit code.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Failure {
    /// The exit code ([`EXIT_CODES`]).
    pub code: u8,
    /// The line.
    pub message: String,
    /// The field (a flag's name, or the wire field a daemon named), when the failure
    /// is about one.
    pub field: Option<String>,
}

/// The exit codes, for help texts (the README's table says the same).
pub const EXIT_CODES: &str = "Exit codes: 0 answered (an unreachable task is an answer; a closed stdout ends quietly), 1 any other failure (writing a file or a plot), 2 invalid input (flags, values, the prefix, a request the planner refuses), 3 the daemon cannot be used (not running, another version or catalog, another user's, full), 4 the --state-dir cannot be used (in use by a daemon, missing, damaged, unsafe).";

/// Exit code of a closed stdout: the reader had what it wanted (`| head`).
pub const CLOSED_STDOUT: u8 = 0;

impl Failure {
    /// Invalid input (exit 2).
    pub fn input(message: impl Into<String>) -> Failure {
        Failure {
            code: 2,
            message: message.into(),
            field: None,
        }
    }

    /// Anything else (exit 1).
    pub fn other(message: impl Into<String>) -> Failure {
        Failure {
            code: 1,
            message: message.into(),
            field: None,
        }
    }

    /// The daemon could not be reached (exit 3).
    pub fn unreachable(message: impl Into<String>) -> Failure {
        Failure {
            code: 3,
            message: message.into(),
            field: None,
        }
    }

    /// The state directory cannot be used (exit 4).
    pub fn state(message: impl Into<String>) -> Failure {
        Failure {
            code: 4,
            message: message.into(),
            field: Some("state-dir".into()),
        }
    }

    /// Stdout was closed by its reader: the command ends quietly.
    pub fn closed_stdout() -> Failure {
        Failure {
            code: CLOSED_STDOUT,
            message: String::new(),
            field: None,
        }
    }

    /// True for [`Failure::closed_stdout`]: nothing to print.
    pub fn is_quiet(&self) -> bool {
        self.message.is_empty()
    }

    /// A request the planner refused (exit 2), in its words and naming its field as
    /// the wire does, whether the planner is in this process or the daemon.
    pub fn refused(refusal: impl Into<Refusal>) -> Failure {
        let refusal = refusal.into();
        let rejection: Rejection = refusal.rejection();
        Failure {
            code: 2,
            message: refusal.to_string(),
            field: rejection.field_name().map(str::to_string),
        }
    }

    /// The same failure, about `field`.
    pub fn about(mut self, field: &str) -> Failure {
        self.field = Some(field.to_string());
        self
    }

    /// The JSON document of the failure: `{"schema", "error", "field", "exit_code"}`.
    pub fn document(&self) -> serde_json::Value {
        serde_json::json!({"schema": JSON_SCHEMA, "error": self.message, "field": self.field, "exit_code": self.code})
    }
}

/// Writes `text` to stdout and flushes it.
pub fn write(text: &str) -> Result<(), Failure> {
    let mut out = std::io::stdout().lock();
    out.write_all(text.as_bytes())
        .and_then(|_| out.flush())
        .map_err(|e| {
            if e.kind() == std::io::ErrorKind::BrokenPipe {
                Failure::closed_stdout()
            } else {
                Failure::other(format!("writing output: {e}"))
            }
        })
}

/// The version of every JSON document's shape, its first key `"schema"`: a reader
/// checks it before reading the rest. Raised when a key changes meaning or goes;
/// added keys keep it.
pub const JSON_SCHEMA: &str = "inhand.v1";

/// `value` with `"schema"` first, when it is an object.
fn stamped(value: serde_json::Value) -> serde_json::Value {
    match value {
        serde_json::Value::Object(map) => {
            let mut out = serde_json::Map::with_capacity(map.len() + 1);
            out.insert("schema".into(), JSON_SCHEMA.into());
            out.extend(map.into_iter().filter(|(k, _)| k != "schema"));
            serde_json::Value::Object(out)
        }
        other => other,
    }
}

/// A command's JSON document: its result, `"schema"` first.
pub fn document(result: &impl Serialize) -> Result<serde_json::Value, Failure> {
    serde_json::to_value(result)
        .map(stamped)
        .map_err(|e| Failure::other(format!("writing JSON: {e}")))
}

/// Prints a command's result: its JSON document on one line with `json`, else its
/// table.
pub fn print(result: &(impl Serialize + Display), json: bool) -> Result<(), Failure> {
    if json {
        write(&format!("{}\n", document(result)?))
    } else {
        write(&result.to_string())
    }
}

/// A progress bar on a terminal's stderr; hidden on a pipe and in --json mode.
pub fn progress_bar(len: u64, json_out: bool) -> indicatif::ProgressBar {
    if !std::io::IsTerminal::is_terminal(&std::io::stderr()) || json_out {
        return indicatif::ProgressBar::hidden();
    }
    let bar = indicatif::ProgressBar::new(len);
    bar.set_style(
        indicatif::ProgressStyle::with_template("{bar:30} {pos}/{len} {msg} ({eta} left)")
            .unwrap_or_else(|_| indicatif::ProgressStyle::default_bar()),
    );
    bar
}
