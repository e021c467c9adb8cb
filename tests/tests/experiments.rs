//! `inhand experiment` produces the documented JSON and readable PNG plots.

use inhand_tests::harness::binary;
use serde_json::Value;

fn run(args: &[&str]) -> Value {
    let out = std::process::Command::new(binary("inhand"))
        .args(args)
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{args:?}: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    // The progress bar is for terminals: on a pipe, nothing but the document.
    assert!(
        out.stderr.is_empty(),
        "{args:?}: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    serde_json::from_slice(&out.stdout).unwrap()
}

#[test]
fn teacher_experiment_json_and_plot() {
    let dir = tempfile::tempdir().unwrap();
    let png = dir.path().join("teacher.png");
    let doc = run(&[
        "--json",
        "experiment",
        "teacher",
        "--quick",
        "--seed",
        "3",
        "--plot",
        png.to_str().unwrap(),
    ]);
    assert_eq!(doc["object"], "orange");
    assert!(doc["parent_sets"].as_u64().unwrap() > 100);
    for key in ["euclidean", "bhattacharyya"] {
        assert!(doc["initial"][key].as_f64().unwrap() > 0.0);
    }
    assert!(doc["teacher_entropy"].as_f64().unwrap() > 0.0);
    let points = doc["points"].as_array().unwrap();
    assert!(points.len() >= 5, "{}", points.len());
    let (first, last) = (&points[0], points.last().unwrap());
    assert_eq!(first["observed"], 0);
    assert!(last["observed"].as_u64().unwrap() >= 5_000);
    assert!(last["euclidean"].as_f64() < first["euclidean"].as_f64());
    let bytes = std::fs::read(&png).unwrap();
    assert_eq!(&bytes[..8], b"\x89PNG\r\n\x1a\n");
    // Same seed, same curve.
    let again = run(&["--json", "experiment", "teacher", "--quick", "--seed", "3"]);
    assert_eq!(again["points"], doc["points"]);
    // Several configurations overlay: one document per configuration.
    let many = run(&[
        "--json",
        "experiment",
        "teacher",
        "--quick",
        "--selection",
        "batch",
        "--selection",
        "active",
        "--set-size",
        "10",
    ]);
    assert_eq!(many["runs"].as_array().unwrap().len(), 2);
}

#[test]
fn self_experience_json_has_every_strategy() {
    let doc = run(&[
        "--json",
        "experiment",
        "self-experience",
        "--quick",
        "--seed",
        "2",
    ]);
    let strategies = doc["strategies"].as_array().unwrap();
    let names: Vec<&str> = strategies
        .iter()
        .map(|s| s["strategy"].as_str().unwrap())
        .collect();
    assert_eq!(names, ["random", "active", "policy-counts"]);
    for s in strategies {
        let points = s["points"].as_array().unwrap();
        assert_eq!(points.last().unwrap()["trials"], 200);
        for p in points {
            let v = p["relative_success"].as_f64().unwrap();
            assert!((0.0..=1.0 + 1e-9).contains(&v), "{p}");
        }
    }
}
