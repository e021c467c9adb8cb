//! Python, timed per call by Python itself: the seed's planner in plain Python
//! (`benches/python/seed_planner.py`, how fast the thesis's own implementation
//! answers), and the `inhand` package over shared memory (`client_bench.py`, the
//! shm-python rows).
//!
//! The interpreter is `$INHAND_PYTHON`, else `python3`; the package is the
//! repository's own `python/` tree (put first on `PYTHONPATH`), so only its
//! dependency, PyPI's `iceoryx2`, has to be installed.

use crate::measure::new_histogram;
use hdrhistogram::Histogram;
use std::path::PathBuf;
use std::process::Command;

/// A path of the repository, from the working directory or from the binary's place
/// in `target/<profile>/`.
fn repo_path(relative: &str) -> Option<PathBuf> {
    [PathBuf::from(relative), PathBuf::from("..").join(relative)]
        .into_iter()
        .find(|p| p.exists())
        .or_else(|| {
            let exe = std::env::current_exe().ok()?;
            let root = exe.ancestors().nth(3)?;
            Some(root.join(relative)).filter(|p| p.exists())
        })
}

fn interpreter() -> String {
    std::env::var("INHAND_PYTHON").unwrap_or_else(|_| "python3".into())
}

/// Why a row was not measured: the note a run prints in its place.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum RowNotMeasured {
    /// What it needs is not on this machine.
    #[error("{row} skipped: {why}")]
    Skipped {
        /// The row.
        row: String,
        /// What is missing, and how to get it.
        why: String,
    },
    /// It ran and failed.
    #[error("{row} failed: {why}")]
    Failed {
        /// The row.
        row: String,
        /// The last line it wrote, or what failed.
        why: String,
    },
}

impl RowNotMeasured {
    /// `row` skipped for `why`.
    pub fn skipped(row: &str, why: impl Into<String>) -> RowNotMeasured {
        RowNotMeasured::Skipped {
            row: row.to_string(),
            why: why.into(),
        }
    }

    /// `row` failed for `why`.
    pub fn failed(row: &str, why: impl std::fmt::Display) -> RowNotMeasured {
        RowNotMeasured::Failed {
            row: row.to_string(),
            why: why.to_string(),
        }
    }
}

/// Runs a bench script that prints its samples (ns) as a JSON list.
fn samples(row: &str, script: &str, args: &[String]) -> Result<Histogram<u64>, RowNotMeasured> {
    let script = repo_path(script).ok_or_else(|| {
        RowNotMeasured::skipped(row, format!("{script} not found (run from the repository)"))
    })?;
    let python = interpreter();
    let mut command = Command::new(&python);
    command.arg(&script).args(args);
    if let Some(package) = repo_path("python/inhand") {
        let tree = package.parent().unwrap_or(&package).to_path_buf();
        let path = std::env::var_os("PYTHONPATH").unwrap_or_default();
        let joined = std::env::join_paths(std::iter::once(tree).chain(std::env::split_paths(&path)))
            .map_err(|e| RowNotMeasured::failed(row, format!("PYTHONPATH: {e}")))?;
        command.env("PYTHONPATH", joined);
    }
    let out = command.output().map_err(|_| {
        RowNotMeasured::skipped(row, format!("no {python} on this machine (set INHAND_PYTHON)"))
    })?;
    if !out.status.success() {
        let stderr = String::from_utf8_lossy(&out.stderr);
        if stderr.contains("No module named 'iceoryx2'") {
            return Err(RowNotMeasured::skipped(
                row,
                format!(
                    "{python} has no iceoryx2 (`pip install ./python` or \
                     `pip install iceoryx2==0.10.*`, or set INHAND_PYTHON to a Python that has it)"
                ),
            ));
        }
        if stderr.contains("No module named 'zenoh'") || stderr.contains("No module named 'pycdr2'") {
            return Err(RowNotMeasured::skipped(
                row,
                format!(
                    "{python} has no eclipse-zenoh or pycdr2 (`pip install './python[test]'`, \
                     or set INHAND_PYTHON to a Python that has them)"
                ),
            ));
        }
        let last = stderr.trim().lines().last().unwrap_or("").to_string();
        return Err(RowNotMeasured::failed(row, last));
    }
    let samples: Vec<u64> = serde_json::from_slice(&out.stdout)
        .map_err(|e| RowNotMeasured::failed(row, format!("output: {e}")))?;
    let mut hist = new_histogram();
    for ns in samples {
        hist.saturating_record(ns);
    }
    Ok(hist)
}

/// The seed's planner in plain Python, timed per plan by Python itself.
pub fn python_seed(iterations: u64) -> Result<Histogram<u64>, RowNotMeasured> {
    samples(
        "python-seed",
        "benches/python/seed_planner.py",
        &[iterations.to_string()],
    )
}

/// `query` (plan or rank16) from a Python process through the `inhand` package,
/// against the daemon at `prefix`, waiting for answers as `wait` says (spin or event),
/// or through the policy-table view (`view`, plan only).
pub fn python_client(
    prefix: &str,
    query: &str,
    wait: &str,
    warmup: u64,
    iterations: u64,
) -> Result<Histogram<u64>, RowNotMeasured> {
    samples(
        &format!("shm-python-{wait}"),
        "benches/python/client_bench.py",
        &[
            prefix.to_string(),
            query.to_string(),
            wait.to_string(),
            warmup.to_string(),
            iterations.to_string(),
        ],
    )
}

/// Plan round trips through the bridge's ROS 2 service (as a ROS 2 client over
/// rmw_zenoh sends them), the bridge listening on `endpoint`.
pub fn python_ros2(endpoint: &str, warmup: u64, iterations: u64) -> Result<Histogram<u64>, RowNotMeasured> {
    samples(
        "zenoh-ros2",
        "benches/python/ros2_bench.py",
        &[endpoint.to_string(), warmup.to_string(), iterations.to_string()],
    )
}
