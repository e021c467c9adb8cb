//! The seed's planner in plain Python (`benches/python/seed_planner.py`), timed per
//! plan by Python itself: how fast the thesis's own implementation answers.

use crate::measure::new_histogram;
use hdrhistogram::Histogram;
use std::process::Command;

/// The seed's planner in plain Python, timed per plan by Python itself.
pub fn python_seed(iterations: u64) -> Result<Histogram<u64>, String> {
    let script = [
        "benches/python/seed_planner.py",
        "../benches/python/seed_planner.py",
    ]
    .into_iter()
    .map(std::path::PathBuf::from)
    .find(|p| p.exists())
    .or_else(|| {
        let exe = std::env::current_exe().ok()?;
        let root = exe.ancestors().nth(3)?;
        Some(root.join("benches/python/seed_planner.py")).filter(|p| p.exists())
    })
    .ok_or("python-seed skipped: benches/python/seed_planner.py not found (run from the repository)")?;
    let out = Command::new("python3")
        .arg(&script)
        .arg(iterations.to_string())
        .output()
        .map_err(|_| "python-seed skipped: no python3 on this machine".to_string())?;
    if !out.status.success() {
        return Err(format!(
            "python-seed failed: {}",
            String::from_utf8_lossy(&out.stderr).trim()
        ));
    }
    let samples: Vec<u64> =
        serde_json::from_slice(&out.stdout).map_err(|e| format!("python-seed output: {e}"))?;
    let mut hist = new_histogram();
    for ns in samples {
        hist.saturating_record(ns);
    }
    Ok(hist)
}
