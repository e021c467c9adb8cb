//! The `inhand` command: JSON contracts, batch mode and every kind of invalid input.

use assert_cmd::Command;
use serde_json::Value;

fn inhand(args: &[&str]) -> assert_cmd::assert::Assert {
    Command::cargo_bin("inhand").unwrap().args(args).assert()
}

/// What a successful command printed.
fn stdout(args: &[&str]) -> String {
    String::from_utf8(inhand(args).success().get_output().stdout.clone()).unwrap()
}

fn json(args: &[&str]) -> Value {
    let out = inhand(args).success().get_output().stdout.clone();
    serde_json::from_slice(&out)
        .unwrap_or_else(|e| panic!("{args:?}: {e}: {}", String::from_utf8_lossy(&out)))
}

/// Runs, expects exit 2 and exactly one line on stderr containing every `needles`.
fn invalid(args: &[&str], needles: &[&str]) {
    let out = inhand(args).code(2).get_output().clone();
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(stderr.lines().count(), 1, "{args:?}: {stderr}");
    for needle in needles {
        assert!(stderr.contains(needle), "{args:?}: {stderr:?} lacks {needle:?}");
    }
    assert!(out.stdout.is_empty(), "{args:?} printed on stdout");
}

#[test]
fn plan_json_is_the_pipette_sequence() {
    let doc = json(&[
        "--offline",
        "plan",
        "--object",
        "pen",
        "--from",
        "8",
        "--to",
        "15",
        "--json",
    ]);
    assert_eq!(doc["object"], "pen");
    assert_eq!((doc["from"].as_u64(), doc["to"].as_u64()), (Some(8), Some(15)));
    assert_eq!(doc["sequence"], serde_json::json!([8, 6, 22, 2, 15]));
    assert!((doc["probability"].as_f64().unwrap() - 0.4096).abs() < 1e-12);
    let steps = doc["steps"].as_array().unwrap();
    assert_eq!(steps.len(), 4);
    assert_eq!(
        steps[0],
        serde_json::json!({"from": 8, "to": 6, "p": 0.8, "actions": ["synergy-gait"]})
    );
    // Absent values are null, never left out.
    assert!(doc.get("alternatives").is_some_and(|a| a.is_null()), "{doc}");
}

#[test]
fn plan_with_constraints_and_alternatives() {
    let doc = json(&[
        "--offline",
        "--json",
        "plan",
        "--object",
        "test tube",
        "--from",
        "prismatic-2-finger",
        "--to",
        "15",
        "--exclude",
        "6-22",
        "--avoid",
        "9",
        "--alternatives",
        "3",
        "--horizon",
        "9",
    ]);
    let alternatives = doc["alternatives"].as_array().unwrap();
    assert_eq!(alternatives.len(), 3);
    assert_eq!(alternatives[0]["sequence"], doc["sequence"]);
    for a in alternatives {
        let seq: Vec<u64> = a["sequence"]
            .as_array()
            .unwrap()
            .iter()
            .map(|v| v.as_u64().unwrap())
            .collect();
        assert!(!seq.contains(&9), "{seq:?}");
        assert!(!seq.windows(2).any(|w| w == [6, 22]), "{seq:?}");
    }
    let p: Vec<f64> = alternatives
        .iter()
        .map(|a| a["probability"].as_f64().unwrap())
        .collect();
    assert!(p.windows(2).all(|w| w[0] >= w[1]));
}

#[test]
fn unreachable_is_a_normal_answer() {
    let doc = json(&[
        "--offline",
        "--json",
        "plan",
        "--object",
        "pen",
        "--from",
        "1",
        "--to",
        "15",
    ]);
    assert_eq!(doc["probability"].as_f64(), Some(0.0));
    assert_eq!(doc["sequence"], serde_json::json!([]));
    let text = inhand(&[
        "--offline",
        "plan",
        "--object",
        "pen",
        "--from",
        "1",
        "--to",
        "15",
    ])
    .success();
    assert!(String::from_utf8_lossy(&text.get_output().stdout).contains("unreachable"));
    let same = json(&[
        "--offline",
        "--json",
        "plan",
        "--object",
        "can",
        "--from",
        "9",
        "--to",
        "9",
    ]);
    assert_eq!(
        (same["probability"].as_f64(), same["sequence"].clone()),
        (Some(1.0), serde_json::json!([9]))
    );
}

#[test]
fn batch_answers_each_line_in_order() {
    let input = concat!(
        "{\"object\": \"can\", \"from\": 9, \"to\": 8}\n",
        "{\"object\": \"can\", \"from\": 9, \"to\": 8, \"exclude\": [[9, 8]], \"avoid\": [22], \"alternatives\": 2}\n",
        "not json\n",
        "{\"object\": \"anvil\", \"from\": 9, \"to\": 8}\n",
        "{\"object\": \"pen\", \"from\": 0, \"to\": 8}\n",
        "{\"object\": \"pen\", \"from\": \"tip-pinch\", \"to\": 8, \"horizon\": 40}\n",
        "{\"object\": \"pen\", \"from\": 8, \"to\": 15, \"colour\": 1}\n",
        "{\"object\": \"pen\", \"from\": 8, \"to\": 15}\n",
    );
    let out = Command::cargo_bin("inhand")
        .unwrap()
        .args(["--offline", "--json", "plan", "--batch"])
        .write_stdin(input)
        .assert()
        .success()
        .get_output()
        .stdout
        .clone();
    let lines: Vec<Value> = String::from_utf8(out)
        .unwrap()
        .lines()
        .map(|l| serde_json::from_str(l).unwrap())
        .collect();
    assert_eq!(lines.len(), 8);
    assert_eq!(lines[0]["sequence"], serde_json::json!([9, 8]));
    let alternatives = lines[1]["alternatives"].as_array().unwrap();
    assert_eq!(alternatives.len(), 2);
    assert_ne!(lines[1]["sequence"], serde_json::json!([9, 8]));
    for (i, needle) in [
        (2, "bad request"),
        (3, "anvil"),
        (4, "from"),
        (5, "horizon"),
        (6, "colour"),
    ] {
        let e = lines[i]["error"]
            .as_str()
            .unwrap_or_else(|| panic!("line {i}: {}", lines[i]));
        assert!(e.contains(needle), "line {i}: {e}");
    }
    assert_eq!(lines[7]["sequence"], serde_json::json!([8, 6, 22, 2, 15]));
}

#[test]
fn rank_json() {
    let doc = json(&[
        "--offline",
        "rank",
        "--object",
        "can",
        "--task",
        "8",
        "--candidate",
        "9:0.7",
        "--candidate",
        "6:0.9",
        "--candidate",
        "1:0.3:42",
        "--json",
    ]);
    let ranked = doc["ranked"].as_array().unwrap();
    assert_eq!(ranked.len(), 3);
    assert_eq!(ranked[0]["grasp"], 6, "equal relevance 0.8: higher quality first");
    assert_eq!(
        ranked[1],
        serde_json::json!({"grasp": 9, "quality": 0.7, "relevance": 0.8, "sequence": [9, 8], "selected": true, "score": 0.8, "id": null})
    );
    assert_eq!(ranked[2]["id"], 42);
    assert_eq!(ranked[2]["selected"], false);
    let weighted = json(&[
        "--offline",
        "--json",
        "rank",
        "--object",
        "can",
        "--task",
        "8",
        "--candidate",
        "9:0.1",
        "--candidate",
        "1:1.0",
        "--method",
        "weighted",
        "--quality-weight",
        "1",
    ]);
    assert_eq!(weighted["ranked"][0]["grasp"], 1);
}

#[test]
fn classify_json() {
    let doc = json(&[
        "--offline",
        "classify",
        "--diameter-mm",
        "15",
        "--length-mm",
        "130",
        "--json",
    ]);
    assert_eq!(doc["class"], "pen");
    let posterior = doc["posterior"].as_object().unwrap();
    assert_eq!(posterior.len(), 9);
    let sum: f64 = posterior.values().map(|v| v.as_f64().unwrap()).sum();
    assert!((sum - 1.0).abs() < 1e-12);
}

#[test]
fn key_grasps_json() {
    let doc = json(&["--offline", "key-grasps", "--json"]);
    let ranking = doc["ranking"].as_array().unwrap();
    assert_eq!(ranking.len(), 33);
    let top10: Vec<u64> = ranking[..10]
        .iter()
        .map(|r| r["grasp"].as_u64().unwrap())
        .collect();
    for g in [9, 22, 24, 31, 33] {
        assert!(top10.contains(&g), "{top10:?}");
    }
    for field in ["linkability", "frequency", "score"] {
        let sum: f64 = ranking.iter().map(|r| r[field].as_f64().unwrap()).sum();
        assert!(
            (sum - if field == "score" { 200.0 } else { 100.0 }).abs() < 1e-9,
            "{field} sums to {sum}"
        );
    }
    assert!(doc["frequency_method"].as_str().unwrap().contains("long-run"));
    // The seed's own method: a sampled walk, whose frequencies carry sampling noise.
    let sampled = json(&[
        "--offline",
        "--json",
        "key-grasps",
        "--walk-steps",
        "10000",
        "--seed",
        "3",
    ]);
    assert!(
        sampled["frequency_method"]
            .as_str()
            .unwrap()
            .contains("sampled random walk of 10000 steps")
    );
    let rows = sampled["ranking"].as_array().unwrap();
    let sum: f64 = rows.iter().map(|r| r["frequency"].as_f64().unwrap()).sum();
    assert!((sum - 100.0).abs() < 1e-9, "sampled frequencies sum to {sum}");
    assert!(
        rows.iter()
            .any(|r| (r["frequency"].as_f64().unwrap() - r["linkability"].as_f64().unwrap()).abs() > 0.1),
        "a 10,000-step walk differs from the exact frequency somewhere"
    );
}

#[test]
fn export_model_json() {
    let doc = json(&["--offline", "export-model", "--json"]);
    assert_eq!(doc["horizon"], 9);
    assert_eq!(doc["grasps"].as_array().unwrap().len(), 33);
    assert_eq!(
        doc["grasps"][0],
        serde_json::json!({"id": 1, "name": "Large Diameter"})
    );
    let objects = doc["objects"].as_array().unwrap();
    assert_eq!(objects.len(), 19);
    assert_eq!(
        objects[10],
        serde_json::json!({"id": 10, "name": "test tube", "class": "pen", "diameter_mm": 20.0, "length_mm": 170.0})
    );
    let classes = doc["classes"].as_array().unwrap();
    assert_eq!(
        classes[2],
        serde_json::json!({"name": "pen", "members": ["pen", "spoon", "test tube"]})
    );
    let p = doc["p"].as_object().unwrap();
    assert_eq!(p.len(), 19);
    for (slug, rows) in p {
        let rows = rows.as_array().unwrap();
        assert_eq!(rows.len(), 33, "{slug}");
        for (i, row) in rows.iter().enumerate() {
            let row = row.as_array().unwrap();
            assert_eq!(row.len(), 33);
            assert_eq!(row[i].as_f64(), Some(1.0));
        }
    }
    // Row i / column j = p(grasp i+1 -> grasp j+1): can 9 -> 8 is 0.8.
    assert_eq!(p["bottle"][8][7].as_f64(), Some(0.8));
    assert_eq!(
        p["pen"][0][1].as_f64(),
        Some(0.0),
        "grasp 1 is not compatible with a pen"
    );
}

#[test]
fn graph_is_dot() {
    let dot = stdout(&["--offline", "graph", "--object", "pen"]);
    assert!(dot.starts_with("graph \"Pen, Spoon, Test tube\" {"), "{dot}");
    assert!(dot.contains("g8 -- g9 [];"));
    assert!(!dot.contains("g1 --"), "grasp 1 is not compatible with a pen");
    assert!(dot.contains("subgraph cluster_hub"));
    assert!(dot.trim_end().ends_with('}'));
    let prior = stdout(&["--offline", "graph"]);
    assert!(prior.contains("g1 -- g2"));
    // The pipette plan drawn in: four steps, each in bold.
    let planned = stdout(&["--offline", "graph", "--object", "pen", "--plan", "8", "15"]);
    assert!(planned.contains("plan 8 -> 15, p = 0.4096"), "{planned}");
    for step in 1..=4 {
        assert!(planned.contains(&format!("step {step}")), "step {step}");
    }
    // Flags checked before anything is drawn.
    inhand(&["--offline", "graph", "--plan", "8", "15"])
        .failure()
        .code(2);
    inhand(&["--offline", "graph", "--min-p", "NaN"])
        .failure()
        .code(2);
    inhand(&["--offline", "graph", "--learned"]).failure().code(2);
    let fewer = stdout(&[
        "--offline",
        "graph",
        "--object",
        "pen",
        "--min-p",
        "0.5",
        "--learned",
    ]);
    assert!(
        !fewer.contains("style=dashed"),
        "--min-p 0.5 drops the complex pairs"
    );
    assert!(fewer.contains("changes from the prior"));
}

#[test]
fn prior_prints_explains_and_loads_tables() {
    let out = inhand(&["--offline", "prior"])
        .success()
        .get_output()
        .stdout
        .clone();
    let text = String::from_utf8(out).unwrap();
    assert!(text.contains("grasps 33"));
    let derived = inhand(&["--offline", "prior", "--derive"])
        .success()
        .get_output()
        .stdout
        .clone();
    assert_eq!(text, String::from_utf8(derived).unwrap());
    let explain = json(&["--offline", "--json", "prior", "--explain", "22-2"]);
    assert_eq!(explain["category"], "a");
    assert!(
        explain["reasons"]
            .as_array()
            .unwrap()
            .iter()
            .any(|r| r.as_str().unwrap().contains("through grasp 22"))
    );

    // A user's table where 9 <-> 8 is impossible: the coke-can plan takes two steps.
    let dir = std::env::temp_dir().join(format!("inhand-cli-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join("prior.txt");
    let edited: String = text
        .lines()
        .map(|l| {
            if l.starts_with(" 9 |") {
                " 9 | h h h N N a a N".to_string()
            } else {
                l.to_string()
            }
        })
        .collect::<Vec<_>>()
        .join("\n");
    std::fs::write(&path, edited).unwrap();
    let doc = json(&[
        "--offline",
        "--json",
        "--prior",
        path.to_str().unwrap(),
        "plan",
        "--object",
        "can",
        "--from",
        "9",
        "--to",
        "8",
    ]);
    assert_eq!(doc["sequence"].as_array().unwrap().len(), 3);
    // Global flags may follow the subcommand; --prior still needs --offline.
    let after = json(&[
        "--offline",
        "--json",
        "plan",
        "--object",
        "can",
        "--from",
        "9",
        "--to",
        "8",
        "--prior",
        path.to_str().unwrap(),
    ]);
    assert_eq!(after["sequence"], doc["sequence"]);
    invalid(
        &[
            "plan", "--object", "can", "--from", "9", "--to", "8", "--prior", "/x",
        ],
        &["--prior needs --offline"],
    );
    invalid(
        &["export-model", "--state-dir", "/x"],
        &["--state-dir needs --offline"],
    );
    // A malformed one is refused with line and column.
    std::fs::write(&path, "grasps 33\n2 | a\n3 | a q\n").unwrap();
    invalid(
        &[
            "--offline",
            "--prior",
            path.to_str().unwrap(),
            "plan",
            "--object",
            "can",
            "--from",
            "9",
            "--to",
            "8",
        ],
        &["--prior", "line 3, column 7", "'q'"],
    );
    invalid(
        &["--offline", "--prior", "/nonexistent/prior.txt", "key-grasps"],
        &["--prior", "/nonexistent/prior.txt"],
    );
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn grasps_and_objects_list() {
    let grasps = json(&["--json", "grasps"]);
    assert_eq!(grasps["grasps"].as_array().unwrap().len(), 33);
    assert_eq!(grasps["grasps"][23]["slug"], "tip-pinch");
    let objects = json(&["--json", "objects"]);
    assert_eq!(
        objects["classes"][8]["members"],
        serde_json::json!(["bottle", "can", "spray"])
    );
    assert_eq!(objects["objects"].as_array().unwrap().len(), 19);
    assert_eq!(
        objects["objects"][10],
        serde_json::json!({"id": 10, "name": "test tube", "class": "pen", "diameter_mm": 20.0, "length_mm": 170.0})
    );
    let text = String::from_utf8(inhand(&["objects"]).success().get_output().stdout.clone()).unwrap();
    assert!(
        text.lines()
            .any(|l| l.split_whitespace().collect::<Vec<_>>()
                == ["14", "remote", "control", "phone", "50", "140"]),
        "{text}"
    );
}

#[test]
fn human_output_reads_well() {
    let out = inhand(&["--offline", "plan", "--object", "can", "--from", "9", "--to", "8"])
        .success()
        .get_output()
        .stdout
        .clone();
    let text = String::from_utf8(out).unwrap();
    assert!(
        text.contains("9 Palmar Pinch") && text.contains("8 Prismatic 2 Finger") && text.contains("0.8000"),
        "{text}"
    );
}

#[test]
fn invalid_input_exits_2_with_one_clear_line() {
    let plan = |extra: &[&str]| {
        let mut args = vec![
            "--offline",
            "plan",
            "--object",
            "pen",
            "--from",
            "8",
            "--to",
            "15",
        ];
        args.extend_from_slice(extra);
        args.into_iter().map(String::from).collect::<Vec<_>>()
    };
    let run = |args: Vec<String>, needles: &[&str]| {
        let refs: Vec<&str> = args.iter().map(String::as_str).collect();
        invalid(&refs, needles)
    };
    invalid(
        &[
            "--offline",
            "plan",
            "--object",
            "pen",
            "--from",
            "0",
            "--to",
            "15",
        ],
        &["--from", "'0'"],
    );
    invalid(
        &[
            "--offline",
            "plan",
            "--object",
            "pen",
            "--from",
            "8",
            "--to",
            "34",
        ],
        &["--to", "'34'"],
    );
    invalid(
        &[
            "--offline",
            "plan",
            "--object",
            "pen",
            "--from",
            "abc",
            "--to",
            "15",
        ],
        &["--from", "'abc'"],
    );
    invalid(
        &[
            "--offline",
            "plan",
            "--object",
            "anvil",
            "--from",
            "8",
            "--to",
            "15",
        ],
        &["--object", "'anvil'"],
    );
    run(plan(&["--from", "9"]), &["--from", "multiple times"]);
    run(plan(&["--exclude", "6"]), &["--exclude", "'6'"]);
    run(plan(&["--exclude", "6-6"]), &["--exclude", "itself"]);
    run(plan(&["--exclude", "6-40"]), &["--exclude", "'40'"]);
    run(plan(&["--avoid", "x"]), &["--avoid", "'x'"]);
    run(plan(&["--avoid", "15"]), &["avoid"]);
    run(plan(&["--alternatives", "0"]), &["--alternatives", "'0'"]);
    run(plan(&["--alternatives", "17"]), &["--alternatives", "'17'"]);
    run(plan(&["--horizon", "0"]), &["--horizon", "'0'"]);
    run(plan(&["--horizon", "nine"]), &["--horizon", "'nine'"]);
    run(plan(&["--horizon", "-3"]), &["--horizon", "'-3'"]);
    run(plan(&["--batch"]), &["--batch"]);
    invalid(
        &["--offline", "plan", "--object", "pen", "--from", "8"],
        &["--to"],
    );
    let rank_with = |extra: &[&str]| {
        let mut args = vec!["--offline", "rank", "--object", "can", "--task", "8"];
        args.extend_from_slice(extra);
        args.into_iter().map(String::from).collect::<Vec<_>>()
    };
    let rank = |candidate: &str| rank_with(&["--candidate", candidate]);
    run(rank("9:NaN"), &["--candidate", "'9:NaN'", "quality"]);
    run(rank("9:-0.1"), &["--candidate", "'9:-0.1'"]);
    run(rank("9:1.5"), &["--candidate", "'9:1.5'"]);
    run(rank("34:0.5"), &["--candidate", "'34:0.5'"]);
    run(rank("9:0.5:x"), &["--candidate", "id"]);
    run(rank("9:0.5:1:2"), &["--candidate"]);
    invalid(
        &["--offline", "rank", "--object", "can", "--task", "8"],
        &["--candidate"],
    );
    run(
        rank_with(&["--candidate", "9", "--method", "best"]),
        &["--method", "'best'"],
    );
    run(
        rank_with(&["--candidate", "9", "--quality-threshold", "NaN"]),
        &["--quality-threshold", "'NaN'"],
    );
    invalid(
        &["classify", "--diameter-mm", "NaN", "--length-mm", "10"],
        &["--diameter-mm", "'NaN'"],
    );
    invalid(
        &["classify", "--diameter-mm", "-5", "--length-mm", "10"],
        &["--diameter-mm", "'-5'"],
    );
    invalid(
        &["classify", "--diameter-mm", "5", "--length-mm", "0"],
        &["--length-mm", "'0'"],
    );
    run(
        rank_with(&["--candidate", "9", "--quality-weight", "-1"]),
        &["--quality-weight", "'-1'"],
    );
    invalid(&["--offline", "teleport"], &["teleport"]);
}

#[test]
fn without_a_daemon_commands_exit_3_and_say_how_to_start_one() {
    let prefix = format!("inhand-cli-none-{}", std::process::id());
    for args in [
        vec!["plan", "--object", "pen", "--from", "8", "--to", "15"],
        vec!["stats"],
        vec![
            "report",
            "--object",
            "can",
            "--from",
            "9",
            "--to",
            "8",
            "--success",
        ],
    ] {
        let mut all = vec!["--service-prefix", prefix.as_str()];
        all.extend(args);
        let out = inhand(&all).code(3).get_output().clone();
        let stderr = String::from_utf8_lossy(&out.stderr);
        assert_eq!(stderr.lines().count(), 1, "{stderr}");
        assert!(
            stderr.contains(&format!("inhandd --service-prefix {prefix}")),
            "{stderr}"
        );
    }
}

#[test]
fn suggest_lists_parent_sets_and_trials() {
    let doc = json(&[
        "--offline",
        "--json",
        "suggest",
        "--object",
        "orange",
        "--count",
        "5",
    ]);
    let sets = doc["parent_sets"].as_array().unwrap();
    assert_eq!(sets.len(), 5);
    let h: Vec<f64> = sets
        .iter()
        .map(|s| s["normalised_entropy"].as_f64().unwrap())
        .collect();
    assert!(h.windows(2).all(|w| w[0] >= w[1]), "highest H' first: {h:?}");
    assert!(h.iter().all(|x| (0.0..=1.0).contains(x)));
    let doc = json(&[
        "--offline",
        "--json",
        "suggest",
        "--object",
        "can",
        "--trials",
        "--count",
        "3",
    ]);
    let trials = doc["trials"].as_array().unwrap();
    assert_eq!(trials.len(), 3);
    let scores: Vec<f64> = trials.iter().map(|t| t["score"].as_f64().unwrap()).collect();
    assert!(scores.windows(2).all(|w| w[0] >= w[1]), "{scores:?}");
    invalid(
        &["--offline", "suggest", "--object", "anvil"],
        &["--object", "'anvil'"],
    );
    invalid(
        &["--offline", "suggest", "--object", "can", "--count", "0"],
        &["--count", "'0'"],
    );
}

/// Every subcommand's help: its own flags, then the global ones, the required flags in
/// the usage line, and at the end two examples and the exit codes.
#[test]
fn every_help_lists_its_flags_first_and_ends_with_examples_and_exit_codes() {
    let top = String::from_utf8(inhand(&["--help"]).success().get_output().stdout.clone()).unwrap();
    let first = top.lines().next().unwrap();
    assert!(first.starts_with("inhand: ") && first.ends_with('.'), "{first}");
    assert_eq!(first.matches(". ").count(), 0, "one sentence: {first}");
    let required: &[(&[&str], &[&str])] = &[
        (
            &["plan"],
            &["--object <OBJECT>", "--from <GRASP>", "--to <GRASP>"],
        ),
        (
            &["rank"],
            &["--object <OBJECT>", "--task <GRASP[@POSE]>", "--candidate"],
        ),
        (&["classify"], &["--diameter-mm", "--length-mm"]),
        (
            &["report"],
            &["--object", "--from", "--to", "<--success|--failure>"],
        ),
        (&["demonstrate"], &["--object", "--sequence"]),
        (&["suggest"], &["--object"]),
        (&["graph"], &[]),
        (&["prior"], &[]),
        (&["key-grasps"], &[]),
        (&["export-model"], &[]),
        (&["stats"], &[]),
        (&["watch"], &[]),
        (&["completions"], &["<SHELL>"]),
        (&["man"], &[]),
        (&["grasps"], &[]),
        (&["objects"], &[]),
        (&["experiment"], &[]),
        (&["experiment", "teacher"], &[]),
        (&["experiment", "self-experience"], &[]),
        (&["experiment", "pooling"], &[]),
    ];
    for (command, flags) in required {
        let mut args = command.to_vec();
        args.push("--help");
        let help = String::from_utf8(inhand(&args).success().get_output().stdout.clone()).unwrap();
        let usage = help.lines().find(|l| l.starts_with("Usage:")).unwrap_or("");
        for flag in *flags {
            assert!(
                usage.contains(flag),
                "{command:?}: {flag} not in the usage line: {usage}"
            );
        }
        let global = help
            .find("Global options:")
            .unwrap_or_else(|| panic!("{command:?}: no global options: {help}"));
        assert!(help[global..].contains("--offline") && help[global..].contains("--json"));
        if let Some(own) = help.find("\nOptions:") {
            assert!(own < global, "{command:?}: its own options come first");
        }
        let examples = help
            .find("Examples:")
            .unwrap_or_else(|| panic!("{command:?}: no examples: {help}"));
        assert!(examples > global, "{command:?}: examples at the end");
        let shown: Vec<&str> = help[examples..]
            .lines()
            .filter(|l| l.trim_start().starts_with("inhand "))
            .collect();
        assert_eq!(shown.len(), 2, "{command:?}: two examples: {shown:?}");
        assert!(
            help.trim_end()
                .ends_with("(in use by a daemon, missing, damaged, unsafe)."),
            "{command:?}: ends with the exit codes"
        );
    }
}

/// With --json a failure is also a JSON document on stdout, naming the field.
#[test]
fn with_json_an_error_is_a_document_on_stdout_too() {
    let cases: &[(&[&str], &str, Option<&str>, u64)] = &[
        (
            &[
                "--offline",
                "--json",
                "plan",
                "--object",
                "pen",
                "--from",
                "8",
                "--to",
                "99",
            ],
            "'99'",
            Some("to"),
            2,
        ),
        (
            &[
                "--offline",
                "--json",
                "plan",
                "--object",
                "anvil",
                "--from",
                "8",
                "--to",
                "15",
            ],
            "anvil",
            Some("object"),
            2,
        ),
        (
            &[
                "--offline",
                "--json",
                "plan",
                "--object",
                "pen",
                "--from",
                "8",
                "--to",
                "15",
                "--avoid",
                "15",
            ],
            "avoided grasp 15 is the task grasp",
            Some("avoided"),
            2,
        ),
        (
            &[
                "--offline",
                "--json",
                "rank",
                "--object",
                "can",
                "--task",
                "8",
                "--candidate",
                "9:1.5",
            ],
            "quality",
            Some("candidate"),
            2,
        ),
        (&["--offline", "--json", "stats"], "daemon", None, 2),
        (
            &["--json", "--service-prefix", "inhand-cli-json-none", "stats"],
            "inhandd --service-prefix inhand-cli-json-none",
            None,
            3,
        ),
    ];
    for (args, needle, field, code) in cases {
        let out = inhand(args).code(*code as i32).get_output().clone();
        let stderr = String::from_utf8_lossy(&out.stderr);
        assert_eq!(stderr.lines().count(), 1, "{args:?}: {stderr}");
        let doc: Value = serde_json::from_slice(&out.stdout).unwrap_or_else(|e| panic!("{args:?}: {e}"));
        let error = doc["error"].as_str().unwrap();
        assert!(error.contains(needle), "{args:?}: {error}");
        assert!(stderr.contains(error), "the same line: {stderr} / {error}");
        assert_eq!(doc["field"].as_str(), *field, "{args:?}");
        assert_eq!(doc["exit_code"].as_u64(), Some(*code), "{args:?}");
    }
}
