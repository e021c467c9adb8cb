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
    assert_eq!(
        many["runs"][1]["description"],
        "active: the 10 most uncertain parent sets; every transition; stochastic teacher"
    );
}

#[test]
fn several_seeds_give_the_mean_and_the_range_and_an_svg() {
    let dir = tempfile::tempdir().unwrap();
    let svg = dir.path().join("teacher.svg");
    let doc = run(&[
        "--json",
        "experiment",
        "teacher",
        "--quick",
        "--seed",
        "4",
        "--seeds",
        "3",
        "--plot",
        svg.to_str().unwrap(),
    ]);
    assert_eq!(doc["seeds"], serde_json::json!([4, 5, 6]));
    let points = doc["points"].as_array().unwrap();
    assert_eq!(points.len(), 101, "a common grid over the runs");
    for p in points {
        for key in ["euclidean", "bhattacharyya"] {
            let range = p[format!("{key}_range")].as_array().unwrap();
            let (lo, mean, hi) = (
                range[0].as_f64().unwrap(),
                p[key].as_f64().unwrap(),
                range[1].as_f64().unwrap(),
            );
            assert!(lo <= mean + 1e-12 && mean <= hi + 1e-12, "{p}");
        }
        assert!(p["beyond_horizon"].as_f64() <= p["demonstrations"].as_f64());
    }
    // The runs differ (their demonstrations do), the teacher does not: one start.
    let last = points.last().unwrap();
    let range = last["euclidean_range"].as_array().unwrap();
    assert!(range[0].as_f64() < range[1].as_f64(), "{last}");
    let first = &points[0];
    assert_eq!(first["euclidean_range"][0], first["euclidean_range"][1]);
    let text = std::fs::read_to_string(&svg).unwrap();
    assert!(
        text.contains("<svg") && text.contains("mean of runs 4-6"),
        "an SVG with its caption"
    );
    assert!(text.contains("Bhattacharyya distance to the teacher"));
    // Self-experience too.
    let trials = run(&[
        "--json",
        "experiment",
        "self-experience",
        "--quick",
        "--seeds",
        "2",
    ]);
    assert_eq!(trials["seeds"], serde_json::json!([1, 2]));
    let p = &trials["strategies"][0]["points"].as_array().unwrap()[50];
    assert!(p["relative_success_range"].as_array().is_some(), "{p}");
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

#[test]
fn pooling_experiment_json_plot_and_a_refused_strength() {
    let dir = tempfile::tempdir().unwrap();
    let png = dir.path().join("pooling.png");
    let doc = run(&[
        "--json",
        "experiment",
        "pooling",
        "--seeds",
        "2",
        "--trials",
        "6000",
        "--plot",
        png.to_str().unwrap(),
    ]);
    assert_eq!(doc["class"], "pen");
    assert_eq!(doc["objects"], 6);
    assert_eq!(doc["seeds"], serde_json::json!([1, 2]));
    let points = doc["points"].as_array().unwrap();
    let (first, last) = (&points[0], points.last().unwrap());
    assert_eq!(first["trials"], 0);
    assert_eq!(first["pooled"], first["class_only"]);
    assert_eq!(last["trials"], 6000);
    // Objects that differ (the default spread): pooling ends closest to the truth.
    let d = |key: &str| last[key].as_f64().unwrap();
    assert!(
        d("pooled") < d("class_only") && d("pooled") < d("own_only"),
        "{last}"
    );
    assert!(d("pooled") < first["pooled"].as_f64().unwrap());
    let range = last["pooled_range"].as_array().unwrap();
    assert!(range[0].as_f64() <= range[1].as_f64(), "{last}");
    assert_eq!(&std::fs::read(&png).unwrap()[..8], b"\x89PNG\r\n\x1a\n");
    // Identical objects: the per-class model is right, and the document says where
    // pooling is not the closest.
    let same = run(&[
        "--json",
        "experiment",
        "pooling",
        "--object-spread",
        "0",
        "--seeds",
        "1",
    ]);
    assert!(
        !same["pooled_not_best_at"].as_array().unwrap().is_empty(),
        "{same}"
    );
    // The strength fitted to the counts: small when objects differ, large when not.
    let fitted = |doc: &Value| {
        doc["points"].as_array().unwrap().last().unwrap()["fitted_strength"]
            .as_f64()
            .unwrap()
    };
    assert!(
        fitted(&doc) < 50.0 && fitted(&same) > 100.0,
        "{} {}",
        fitted(&doc),
        fitted(&same)
    );
    let out = std::process::Command::new(binary("inhand"))
        .args(["experiment", "pooling", "--strength", "nan"])
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(2));
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(stderr.contains("'nan' is not a pool strength"), "{stderr}");
}
