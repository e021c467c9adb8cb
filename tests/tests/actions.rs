//! Atomic actions behind transitions, end to end: plans name each step's action
//! sequence (CLI JSON and text, offline and through the daemon); `inhand report
//! --actions` counts a trial for the sequence executed and a bad one is refused in
//! the same words in both modes; the model learns per sequence, the plan switches to
//! the sequence that works, and a restarted daemon (log replay, then a snapshot)
//! names the same one with the same model.

use inhand_tests::harness::{Daemon, inhand};
use serde_json::Value;

fn plan_steps(prefix: Option<&str>, args: &[&str]) -> Vec<Value> {
    let mut all = vec!["--json"];
    all.extend_from_slice(args);
    let (code, out, err) = inhand(prefix, &all, None);
    assert_eq!(code, 0, "{err}");
    let doc: Value = serde_json::from_str(&out).unwrap();
    doc["steps"].as_array().unwrap().clone()
}

fn actions(step: &Value) -> Vec<String> {
    step["actions"]
        .as_array()
        .unwrap()
        .iter()
        .map(|a| a.as_str().unwrap().to_string())
        .collect()
}

#[test]
fn plans_name_each_steps_actions_offline_and_through_the_daemon() {
    let args = ["plan", "--object", "pen", "--from", "8", "--to", "15"];
    let offline = plan_steps(None, &args);
    let named: Vec<Vec<String>> = offline.iter().map(actions).collect();
    assert_eq!(
        named,
        [
            vec!["synergy-gait"],
            vec!["finger-gait-thumb"],
            vec!["open-close"],
            vec!["finger-gait-thumb"]
        ]
    );
    let daemon = Daemon::start("actions-plan", "spin", "");
    let served = plan_steps(Some(&daemon.prefix), &args);
    assert_eq!(served, offline);
    let (code, text, _) = inhand(Some(&daemon.prefix), &args, None);
    assert_eq!(code, 0);
    assert!(text.contains("p = 0.800  synergy-gait"), "{text}");
    // The four-fingered hand has no little finger to gait: its 9 -> 8 is the middle
    // finger's, like the Shadow hand's, and no step names a little-finger action.
    let allegro = plan_steps(
        None,
        &[
            "--hand", "allegro", "plan", "--object", "pen", "--from", "8", "--to", "15",
        ],
    );
    assert!(!allegro.is_empty());
    assert!(
        allegro
            .iter()
            .flat_map(actions)
            .all(|a| a != "finger-gait-little")
    );
}

#[test]
fn reports_with_actions_teach_the_sequence_that_works_and_survive_restarts() {
    let mut daemon = Daemon::start("actions-learn", "spin", "");
    let prefix = daemon.prefix.clone();
    let report = |actions: Option<&str>, success: bool| {
        let mut args = vec!["report", "--object", "pen", "--from", "8", "--to", "6"];
        args.push(if success { "--success" } else { "--failure" });
        if let Some(a) = actions {
            args.extend_from_slice(&["--actions", a]);
        }
        inhand(Some(&prefix), &args, None)
    };
    // A sequence the hand does not offer for 8 -> 6 is refused, naming what it offers,
    // and the same sentence comes offline (where the check is local).
    let (code, _, err) = report(Some("rotate-z"), true);
    assert_eq!(code, 2, "{err}");
    assert!(
        err.contains("--actions: the hand offers no action sequence 'rotate-z' for 8->6: it offers synergy-gait or finger-gait-ring,finger-gait-little"),
        "{err}"
    );
    let (code, _, err) = report(Some("juggle"), true);
    assert_eq!(code, 2);
    assert!(err.contains("unknown action 'juggle'"), "{err}");

    // The synergy gait keeps failing (reports without --actions count for the
    // sequence the plan named: the synergy gait, first); finger by finger works.
    let fingers = "finger-gait-ring,finger-gait-little";
    for _ in 0..12 {
        assert_eq!(report(None, false).0, 0);
    }
    for _ in 0..16 {
        let (code, out, err) = report(Some(fingers), true);
        assert_eq!(code, 0, "{err}");
        assert!(out.contains("accepted"), "{out}");
    }
    let first_step = |prefix: &str| {
        plan_steps(
            Some(prefix),
            &["plan", "--object", "pen", "--from", "8", "--to", "6"],
        )[0]
        .clone()
    };
    let step = first_step(&prefix);
    assert_eq!(actions(&step), ["finger-gait-ring", "finger-gait-little"]);
    // p of the finger-by-finger sequence: prior 0.2 as 10 imaginary trials, 16 of 16
    // (0.69, above the 0.64 of going through 7); the synergy gait's is 8 / 22.
    let p = (10.0 * 0.2 + 16.0) / (10.0 + 16.0);
    assert!((step["p"].as_f64().unwrap() - p).abs() < 1e-12, "{step}");
    // Now a report without actions counts for finger by finger, the named one.
    assert_eq!(report(None, true).0, 0);
    let p = (10.0 * 0.2 + 17.0) / (10.0 + 17.0);
    let step = first_step(&prefix);
    assert!((step["p"].as_f64().unwrap() - p).abs() < 1e-12, "{step}");
    let fingerprint = |prefix: &str| {
        let (code, out, err) = inhand(Some(prefix), &["--json", "stats"], None);
        assert_eq!(code, 0, "{err}");
        let doc: Value = serde_json::from_str(&out).unwrap();
        doc["model_fingerprint"].clone()
    };
    let before = fingerprint(&prefix);
    assert!(!before.is_null());

    // Killed, the daemon replays its log (the trials of the other sequence are
    // records of their own kind); stopped gracefully, it writes a snapshot (with the
    // per-sequence counts) and reads it back.
    daemon.kill9();
    daemon.restart("spin");
    assert_eq!(fingerprint(&daemon.prefix), before);
    assert_eq!(
        actions(&first_step(&daemon.prefix)),
        ["finger-gait-ring", "finger-gait-little"]
    );
    assert!(daemon.terminate().success());
    assert!(
        std::fs::read_dir(daemon.state_dir()).unwrap().any(|e| e
            .unwrap()
            .file_name()
            .to_string_lossy()
            .starts_with("snapshot-")),
        "a graceful stop writes a snapshot"
    );
    daemon.restart("spin");
    assert_eq!(fingerprint(&daemon.prefix), before);
    let step = first_step(&daemon.prefix);
    assert!((step["p"].as_f64().unwrap() - p).abs() < 1e-12, "{step}");
}
