//! The `inhand` command in daemon mode: the same JSON documents as offline, plus
//! report and stats, and exit code 3 when the daemon goes away.

use inhand_tests::harness::{Daemon, inhand};
use serde_json::Value;

#[test]
fn daemon_answers_the_same_documents_as_offline() {
    let mut daemon = Daemon::start("cli", "event", "");
    let prefix = daemon.prefix.clone();
    for args in [
        vec!["--json", "plan", "--object", "pen", "--from", "8", "--to", "15"],
        vec![
            "--json",
            "plan",
            "--object",
            "pen",
            "--from",
            "8",
            "--to",
            "15",
            "--exclude",
            "6-22",
            "--avoid",
            "9",
            "--alternatives",
            "3",
        ],
        vec!["--json", "plan", "--object", "pen", "--from", "1", "--to", "15"],
        vec![
            "--json",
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
            "1:0.2:5",
        ],
        vec![
            "--json",
            "rank",
            "--object",
            "can",
            "--task",
            "8",
            "--candidate",
            "9:0.1",
            "--method",
            "weighted",
        ],
        vec!["--json", "classify", "--diameter-mm", "15", "--length-mm", "130"],
        vec!["--json", "key-grasps"],
        vec!["graph", "--object", "pen"],
        vec!["graph"],
        vec!["prior"],
    ] {
        let (code, daemon_out, err) = inhand(Some(&prefix), &args, None);
        assert_eq!(code, 0, "{args:?}: {err}");
        let (_, offline_out, _) = inhand(None, &args, None);
        assert_eq!(daemon_out, offline_out, "{args:?}");
    }
    // The model export: the same model; the daemon's also says whose counts they are.
    let (_, daemon_out, _) = inhand(Some(&prefix), &["--json", "export-model"], None);
    let (_, offline_out, _) = inhand(None, &["--json", "export-model"], None);
    let (d, o): (Value, Value) = (
        serde_json::from_str(&daemon_out).unwrap(),
        serde_json::from_str(&offline_out).unwrap(),
    );
    for key in ["horizon", "grasps", "objects", "p", "prior_weight", "observed"] {
        assert_eq!(d[key], o[key], "{key}");
    }
    assert_eq!(d["origin"].as_str().map(str::len), Some(32));
    assert_eq!(d["sequence"], serde_json::json!({"first": 1, "last": 0}));
    let batch = "{\"object\": \"can\", \"from\": 9, \"to\": 8}\nnot json\n{\"object\": \"pen\", \"from\": 8, \"to\": 15, \"alternatives\": 2}\n";
    let (code, daemon_out, _) = inhand(Some(&prefix), &["--json", "plan", "--batch"], Some(batch));
    assert_eq!(code, 0);
    let (_, offline_out, _) = inhand(None, &["--json", "plan", "--batch"], Some(batch));
    assert_eq!(daemon_out, offline_out);
    assert_eq!(daemon_out.lines().count(), 3);

    let (code, out, err) = inhand(
        Some(&prefix),
        &[
            "--json",
            "report",
            "--object",
            "can",
            "--from",
            "9",
            "--to",
            "8",
            "--failure",
        ],
        None,
    );
    assert_eq!(code, 0, "{err}");
    let ack: Value = serde_json::from_str(&out).unwrap();
    assert_eq!(
        (ack["accepted"].as_bool(), ack["generation"].as_u64()),
        (Some(true), Some(2))
    );
    // It echoes what it reported, as demonstrate does.
    assert_eq!(
        (&ack["object"], &ack["from"], &ack["to"], &ack["success"]),
        (
            &Value::from("can"),
            &Value::from(9),
            &Value::from(8),
            &Value::from(false)
        )
    );
    let (code, out, _) = inhand(Some(&prefix), &["--json", "stats"], None);
    assert_eq!(code, 0);
    let stats: Value = serde_json::from_str(&out).unwrap();
    assert_eq!(stats["generation"], 2);
    assert_eq!(stats["events_folded"], 1);
    assert_eq!(stats["requests"]["outcome"]["ok"], 1);
    assert_eq!(stats["pid"], daemon.pid());
    assert_eq!(stats["hot_path_allocations"], 0);
    let (_, out, _) = inhand(Some(&prefix), &["--json", "export-model"], None);
    let model: Value = serde_json::from_str(&out).unwrap();
    assert_eq!(
        model["p"]["bottle"][8][7].as_f64(),
        Some(8.0 / 11.0),
        "(10 * 0.8 + 0) / (10 + 1)"
    );
    // Suggestions come from the daemon's learned model: the reported trial counts.
    let (code, out, err) = inhand(
        Some(&prefix),
        &[
            "--json", "suggest", "--object", "can", "--trials", "--count", "500",
        ],
        None,
    );
    assert_eq!(code, 0, "{err}");
    let suggested: Value = serde_json::from_str(&out).unwrap();
    let tried = suggested["trials"]
        .as_array()
        .unwrap()
        .iter()
        .find(|t| t["from"] == 9 && t["to"] == 8)
        .unwrap();
    assert_eq!(
        (tried["attempts"].as_u64(), tried["successes"].as_u64()),
        (Some(1), Some(0))
    );
    let (code, out, _) = inhand(Some(&prefix), &["stats"], None);
    assert_eq!(code, 0);
    assert!(out.contains("events folded 1"), "{out}");

    // Bad input the command catches and the daemon refuses both exit 2.
    let (code, _, err) = inhand(
        Some(&prefix),
        &[
            "plan", "--object", "pen", "--from", "8", "--to", "15", "--avoid", "15",
        ],
        None,
    );
    assert_eq!(code, 2, "{err}");
    assert!(err.contains("avoided"), "{err}");
    // The daemon's refusal reads as the offline planner's, line and document alike.
    let avoid = [
        "--json", "plan", "--object", "pen", "--from", "8", "--to", "15", "--avoid", "9", "--avoid", "15",
    ];
    let (code, daemon_out, daemon_err) = inhand(Some(&prefix), &avoid, None);
    let (offline_code, offline_out, offline_err) = inhand(None, &avoid, None);
    assert_eq!((code, offline_code), (2, 2));
    assert_eq!(daemon_err, offline_err);
    assert_eq!(daemon_out, offline_out);
    let doc: Value = serde_json::from_str(&daemon_out).unwrap();
    assert_eq!(
        doc,
        serde_json::json!({
            "schema": "inhand.v1",
            "error": "avoided grasp 15 is the task grasp: a plan cannot avoid the grasp it must reach",
            "field": "avoided",
            "exit_code": 2
        })
    );
    let (code, _, err) = inhand(
        Some(&prefix),
        &[
            "report",
            "--object",
            "can",
            "--from",
            "9",
            "--to",
            "9",
            "--success",
        ],
        None,
    );
    assert_eq!(code, 2, "{err}");
    let (code, _, _) = inhand(
        Some(&prefix),
        &["report", "--object", "can", "--from", "9", "--to", "8"],
        None,
    );
    assert_eq!(code, 2, "--success or --failure is required");

    daemon.kill9();
    let (code, _, err) = inhand(
        Some(&prefix),
        &[
            "--timeout-ms",
            "300",
            "plan",
            "--object",
            "pen",
            "--from",
            "8",
            "--to",
            "15",
        ],
        None,
    );
    assert_eq!(code, 3, "{err}");
    assert_eq!(err.lines().count(), 1, "{err}");
}
