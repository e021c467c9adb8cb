//! `inhand bench --spawn --quick --json` produces every row and field of the contract.

use inhand_tests::harness::binary;
use serde_json::Value;

#[test]
fn the_quick_benchmark_produces_every_row() {
    let out = std::process::Command::new(binary("inhand"))
        .args(["bench", "--spawn", "--quick", "--json"])
        .output()
        .unwrap();
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let doc: Value = serde_json::from_slice(&out.stdout).unwrap();
    assert!(doc["machine"]["cpus"].as_u64().unwrap() > 0);
    let runs = doc["runs"].as_array().unwrap();
    let has = |q: &str, t: &str, clients: u64, rate: u64| {
        runs.iter().any(|r| {
            r["query"] == q && r["transport"] == t && r["clients"] == clients && r["events_per_s"] == rate
        })
    };
    for t in [
        "shm-spin",
        "shm-event",
        "shm-adaptive",
        "shm-echo",
        "uds",
        "inproc",
    ] {
        for q in ["plan", "replan", "alternatives", "rank16", "rank64", "classify"] {
            assert!(has(q, t, 1, 0), "{q} over {t} missing");
        }
    }
    for t in ["shm-spin", "shm-event", "shm-adaptive"] {
        assert!(has("classify-cloud", t, 1, 0), "classify-cloud over {t} missing");
        assert!(
            has("plan", t, 4, 0) && has("plan", t, 1, 200) && has("plan", t, 4, 200),
            "load variants of {t}"
        );
    }
    assert!(has("pingpong", "core-pingpong", 1, 0));
    assert!(
        has("plan", "shm-view", 1, 0) && has("first-use", "shm-view", 1, 0),
        "the policy-table view's rows"
    );
    let view = &doc["view_memory_kib"];
    assert_eq!(
        view["sample_kib"], 2263,
        "19 objects at horizon 9: 289,675 words (with actions)"
    );
    assert!(view["rss"]["after_reading_all"].as_u64() >= view["rss"]["before"].as_u64());
    let python = std::process::Command::new("python3")
        .arg("--version")
        .output()
        .is_ok_and(|o| o.status.success());
    assert_eq!(
        has("plan", "python-seed", 1, 0),
        python,
        "python-seed runs exactly when python3 is there"
    );
    // The shm-python rows run exactly when the interpreter has iceoryx2 (CI's pytest
    // runs the bench again with its virtual environment's, which has).
    let interpreter = std::env::var("INHAND_PYTHON").unwrap_or_else(|_| "python3".into());
    let iceoryx2 = std::process::Command::new(&interpreter)
        .args(["-c", "import iceoryx2"])
        .output()
        .is_ok_and(|o| o.status.success());
    for (q, t) in [
        ("plan", "shm-python-spin"),
        ("rank16", "shm-python-spin"),
        ("plan", "shm-python-event"),
        ("rank16", "shm-python-event"),
        ("plan", "shm-python-view"),
    ] {
        assert_eq!(
            has(q, t, 1, 0),
            iceoryx2,
            "{q} over {t} runs exactly when {interpreter} has iceoryx2"
        );
    }
    let ros2 = std::process::Command::new(&interpreter)
        .args(["-c", "import zenoh, pycdr2"])
        .output()
        .is_ok_and(|o| o.status.success());
    assert_eq!(
        has("plan", "zenoh-ros2", 1, 0),
        ros2,
        "zenoh-ros2 runs exactly when {interpreter} has eclipse-zenoh and pycdr2"
    );
    assert_eq!(doc["schema"], "inhand.v1");
    let quick_note =
        doc["notes"].as_array().unwrap().iter().any(|n| {
            n.as_str().unwrap().starts_with("--quick: ") && n.as_str().unwrap().contains("adaptive")
        });
    assert!(
        quick_note,
        "a quick run says its event and adaptive figures are too short: {}",
        doc["notes"]
    );
    if !iceoryx2 {
        let notes = doc["notes"].as_array().unwrap();
        assert!(
            notes
                .iter()
                .any(|n| n.as_str().unwrap().starts_with("shm-python-spin skipped")),
            "a note says why the Python rows are missing: {notes:?}"
        );
    }
    for r in runs {
        for key in ["n", "mean_us", "p50_us", "p90_us", "p99_us", "p999_us", "max_us"] {
            assert!(r[key].as_f64().is_some(), "{key} in {r}");
        }
        assert!(
            r["p50_us"].as_f64() <= r["p99_us"].as_f64() && r["p99_us"].as_f64() <= r["max_us"].as_f64(),
            "{r}"
        );
        assert!(r["n"].as_u64().unwrap() > 0);
    }
    assert!(doc["freshness_us"]["p99"].as_f64().is_some());
    assert!(doc["resolve_us"]["object"].as_f64().unwrap() > 0.0);
    assert!(doc["rss_kib"].as_u64().unwrap() > 0);
    assert_eq!(doc["hot_path_allocations"], 0);
}

/// `inhand bench --in-process` measures the core alone: every query in process, no
/// daemon started or needed, nothing else.
#[test]
fn the_in_process_benchmark_runs_without_a_daemon() {
    let out = std::process::Command::new(binary("inhand"))
        .args(["bench", "--in-process", "--quick", "--json"])
        .output()
        .unwrap();
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let doc: Value = serde_json::from_slice(&out.stdout).unwrap();
    let runs = doc["runs"].as_array().unwrap();
    let queries: Vec<&str> = runs.iter().map(|r| r["query"].as_str().unwrap()).collect();
    assert_eq!(
        queries,
        ["plan", "replan", "alternatives", "rank16", "rank64", "classify"]
    );
    assert!(
        runs.iter()
            .all(|r| r["transport"] == "inproc" && r["n"].as_u64().unwrap() > 0)
    );
}
