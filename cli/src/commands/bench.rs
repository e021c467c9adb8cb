//! `inhand bench`: runs the `inhand-bench` harness (crate `inhand-benches`) next to
//! this binary with the same flags, so the user command links no histograms, core
//! pinning or daemon handlers.

use crate::output::Failure;

/// Runs the harness with `args` (and the global `--json` and `--service-prefix` when
/// given before `bench`); returns its exit code.
pub fn run(args: &[String], json: bool, service_prefix: &str) -> Result<u8, Failure> {
    let harness = std::env::current_exe()
        .map_err(|e| Failure::other(format!("finding inhand-bench: {e}")))?
        .with_file_name("inhand-bench");
    let mut command = std::process::Command::new(&harness);
    command.args(args);
    // Global flags given before `bench`; after it they are already in `args`.
    let given = |flag: &str| {
        args.iter()
            .any(|a| a == flag || a.starts_with(&format!("{flag}=")))
    };
    if !given("--service-prefix") {
        command.args(["--service-prefix", service_prefix]);
    }
    if json && !given("--json") {
        command.arg("--json");
    }
    let status = command.status().map_err(|e| {
        Failure::other(format!(
            "inhand bench runs {}: {e}; build it with `cargo build -p inhand-benches`",
            harness.display()
        ))
    })?;
    Ok(status.code().and_then(|c| u8::try_from(c).ok()).unwrap_or(1))
}
