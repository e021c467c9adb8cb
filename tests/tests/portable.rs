//! Portable models: export on one robot, import on another, import again; refuse an
//! export of another taxonomy or object set.

use inhand_client::Client;
use inhand_policies::grasp_id;
use inhand_policies::{ObjectId, Outcome};
use inhand_tests::harness::{Daemon, binary};
use serde_json::Value;
use std::process::Command;

fn export(prefix: &str) -> String {
    let out = Command::new(binary("inhand"))
        .args(["--service-prefix", prefix, "--json", "export-model"])
        .output()
        .unwrap();
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    String::from_utf8(out.stdout).unwrap()
}

fn report(client: &mut Client, n: u64) {
    for k in 0..n {
        let o = Outcome {
            object: ObjectId(8),
            from: grasp_id!(9),
            to: grasp_id!(8),
            success: k % 4 != 0,
        };
        client.report(o).unwrap();
        let o = Outcome {
            object: ObjectId(2),
            from: grasp_id!(8),
            to: grasp_id!(6),
            success: k % 2 == 0,
        };
        client.report(o).unwrap();
    }
}

fn attempts(client: &mut Client, object: usize, from: usize, to: usize) -> (u32, u32) {
    let m = client.model().unwrap().value;
    let cell = (object * 33 + from - 1) * 33 + to - 1;
    (m.attempts[cell], m.successes[cell])
}

#[test]
fn export_import_and_import_again_count_once() {
    let mut a = Daemon::start("robot-a", "event", "");
    let mut client_a = Client::connect(&a.prefix).unwrap();
    report(&mut client_a, 10);
    let first = export(&a.prefix);
    let doc: Value = serde_json::from_str(&first).unwrap();
    assert_eq!(doc["prior_weight"], 10.0);
    assert_eq!(doc["sequence"], serde_json::json!({"first": 1, "last": 20}));
    let can = doc["observed"]["bottle"].as_array().unwrap();
    assert_eq!(
        can,
        &vec![serde_json::json!({"from": 9, "to": 8, "attempts": 10, "successes": 7})]
    );
    let dir = tempfile::tempdir().unwrap();
    let file = dir.path().join("a.json");
    std::fs::write(&file, &first).unwrap();
    let file = file.to_str().unwrap().to_string();

    // Robot B imports A's export: same counts, same model.
    let mut b = Daemon::start("robot-b", "event", "");
    b.kill9();
    b.restart_with("event", &["--import", &file]);
    let mut client_b = Client::connect(&b.prefix).unwrap();
    assert_eq!(attempts(&mut client_b, 8, 9, 8), (10, 7));
    assert_eq!(attempts(&mut client_b, 2, 8, 6), (10, 5));
    let fingerprint_a = client_a.stats().unwrap().value.model_fingerprint;
    assert_eq!(client_b.stats().unwrap().value.model_fingerprint, fingerprint_a);
    // B's export carries only B's own counts, so counts never travel in circles.
    let b_doc: Value = serde_json::from_str(&export(&b.prefix)).unwrap();
    assert_eq!(b_doc["observed"], serde_json::json!({}));
    assert_ne!(b_doc["origin"], doc["origin"]);

    // The same export again, on a restart: nothing added.
    drop(client_b);
    assert!(b.terminate().success());
    b.restart_with("event", &["--import", &file]);
    assert!(b.log().contains("already imported"), "{}", b.log());
    let mut client_b = Client::connect(&b.prefix).unwrap();
    assert_eq!(attempts(&mut client_b, 8, 9, 8), (10, 7));

    // A learns more; its newer export adds only the difference.
    report(&mut client_a, 5);
    let second = dir.path().join("a2.json");
    std::fs::write(&second, export(&a.prefix)).unwrap();
    drop(client_b);
    b.kill9();
    b.restart_with(
        "event",
        &["--import", second.to_str().unwrap(), "--import", &file],
    );
    let mut client_b = Client::connect(&b.prefix).unwrap();
    assert_eq!(attempts(&mut client_b, 8, 9, 8), (15, 10));
    assert_eq!(
        client_b.stats().unwrap().value.model_fingerprint,
        client_a.stats().unwrap().value.model_fingerprint
    );

    // Offline, from A's state directory, the same export as A's daemon gave.
    let live = export(&a.prefix);
    drop(client_a);
    assert!(a.terminate().success());
    let out = Command::new(binary("inhand"))
        .args([
            "--offline",
            "--state-dir",
            a.state_dir().to_str().unwrap(),
            "--json",
            "export-model",
        ])
        .output()
        .unwrap();
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    assert_eq!(String::from_utf8(out.stdout).unwrap(), live);
}

#[test]
fn an_export_of_another_taxonomy_or_object_set_is_refused() {
    let a = Daemon::start("robot-src", "event", "");
    let good = export(&a.prefix);
    let dir = tempfile::tempdir().unwrap();
    let mut renamed: Value = serde_json::from_str(&good).unwrap();
    renamed["grasps"][4]["name"] = "Heavy Tool".into();
    let mut fewer: Value = serde_json::from_str(&good).unwrap();
    fewer["classes"].as_array_mut().unwrap().pop();
    // An export of the per-class days: classes listed as "objects", no "classes".
    let mut per_class: Value = serde_json::from_str(&good).unwrap();
    per_class.as_object_mut().unwrap().remove("classes");
    per_class["objects"] = serde_json::json!([{"name": "pen", "members": ["pen", "spoon", "test tube"]}]);
    let mut no_origin: Value = serde_json::from_str(&good).unwrap();
    no_origin.as_object_mut().unwrap().remove("origin");
    // Sequence and rotation trials that cannot be: an action outside the library,
    // more trials than the transition has, a sequence this hand does not offer for
    // it, a rotation to the same pose class.
    let with = |key: &str, class_entries: Value| {
        let mut doc: Value = serde_json::from_str(&good).unwrap();
        doc["observed"] = serde_json::json!({"pen": [{"from": 8, "to": 6, "attempts": 4, "successes": 2}]});
        doc[key] = class_entries;
        doc.to_string()
    };
    let sequence = |actions: &[&str], attempts: u64| serde_json::json!({"pen": [{"from": 8, "to": 6, "actions": actions, "attempts": attempts, "successes": 1}]});
    let unknown_action = with("sequences", sequence(&["juggle"], 2));
    let too_many = with(
        "sequences",
        sequence(&["finger-gait-ring", "finger-gait-little"], 5),
    );
    let not_offered = with("sequences", sequence(&["rotate-x"], 2));
    let same_pose = with(
        "rotations",
        serde_json::json!({"pen": [{"grasp": 14, "from": "along+", "to": "along+", "attempts": 1, "successes": 0}]}),
    );
    for (name, doc, needle) in [
        ("renamed", renamed.to_string(), "another taxonomy"),
        ("fewer", fewer.to_string(), "8 object classes"),
        ("no-origin", no_origin.to_string(), "no \"origin\""),
        ("garbage", "{not json".to_string(), "not a JSON export"),
        (
            "per-class",
            per_class.to_string(),
            "export it again with this build",
        ),
        (
            "unknown-action",
            unknown_action,
            "sequences.pen: entry from 8 to 6 (juggle)",
        ),
        ("too-many", too_many, "more than the transition's 4"),
        ("not-offered", not_offered, "no such action sequence for 8->6"),
        (
            "same-pose",
            same_pose,
            "rotations.pen: entry out of range: grasp 14 from 'along+' to 'along+'",
        ),
    ] {
        let path = dir.path().join(format!("{name}.json"));
        std::fs::write(&path, doc).unwrap();
        let b = Daemon::start(&format!("refuse-{name}"), "event", "");
        let (status, stderr) = b.run_once_on_copy(&["--import", path.to_str().unwrap()]);
        assert!(!status.success(), "{name}");
        assert!(stderr.contains(needle), "{name}: {stderr}");
    }
    // A robot cannot import its own export.
    let own = dir.path().join("own.json");
    std::fs::write(&own, &good).unwrap();
    let (status, stderr) = a.run_once_on_copy(&["--import", own.to_str().unwrap()]);
    assert!(!status.success());
    assert!(stderr.contains("made by this robot itself"), "{stderr}");
}

/// `inhand` with `args`, as JSON (exit code 0 asserted).
fn cli_json(prefix: Option<&str>, args: &[&str]) -> Value {
    let mut command = Command::new(binary("inhand"));
    match prefix {
        Some(prefix) => command.args(["--service-prefix", prefix]),
        None => command.arg("--offline"),
    };
    let out = command.arg("--json").args(args).output().unwrap();
    assert!(
        out.status.success(),
        "{args:?}: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    serde_json::from_slice(&out.stdout).unwrap()
}

#[test]
fn an_export_of_a_robots_state_carries_its_sequence_and_rotation_trials_and_an_import_plans_the_same() {
    use inhand_policies::{ActionLibrary, PoseCatalog, Taxonomy};
    let mut a = Daemon::start("robot-a-detail", "event", "");
    let mut client = Client::connect(&a.prefix).unwrap();
    let pen = ObjectId(2);
    let fingers = ActionLibrary::shipped()
        .parse_sequence("finger-gait-ring,finger-gait-little")
        .unwrap();
    // The first candidate of 8 -> 6 (synergy-gait, the one plans name) fails; then
    // the fingers one by one work, and plans name them.
    for _ in 0..10 {
        let o = Outcome {
            object: pen,
            from: grasp_id!(8),
            to: grasp_id!(6),
            success: false,
        };
        client.report(o).unwrap();
    }
    for success in [true; 6] {
        let o = Outcome {
            object: pen,
            from: grasp_id!(8),
            to: grasp_id!(6),
            success,
        };
        client.report_actions(o, fingers).unwrap();
    }
    let poses = PoseCatalog::shipped(&inhand_policies::ObjectCatalog::shipped(&Taxonomy::shipped()));
    let set = poses.of(pen);
    let (along, across) = (set.parse("along+").unwrap(), set.parse("across+").unwrap());
    for _ in 0..5 {
        let o = Outcome {
            object: pen,
            from: grasp_id!(14),
            to: grasp_id!(14),
            success: false,
        };
        client.report_posed(o, along, across, None).unwrap();
    }
    // The daemon's model endpoint carries totals only.
    let totals: Value = serde_json::from_str(&export(&a.prefix)).unwrap();
    assert!(
        totals.get("sequences").is_none() && totals.get("rotations").is_none(),
        "{totals}"
    );
    drop(client);
    assert!(a.terminate().success());
    let state_a = a.state_dir();
    let state_a = state_a.to_str().unwrap();
    let doc = cli_json(None, &["--state-dir", state_a, "export-model"]);
    assert_eq!(
        doc["sequences"]["pen"],
        serde_json::json!([{"from": 8, "to": 6, "actions": ["finger-gait-ring", "finger-gait-little"], "attempts": 6, "successes": 6}])
    );
    assert_eq!(
        doc["rotations"]["pen"],
        serde_json::json!([{"grasp": 14, "from": "along+", "to": "across+", "attempts": 5, "successes": 0}])
    );
    let dir = tempfile::tempdir().unwrap();
    let file = dir.path().join("a.json");
    std::fs::write(&file, serde_json::to_string(&doc).unwrap()).unwrap();
    let file = file.to_str().unwrap().to_string();

    let grasp_plan = [
        "plan",
        "--object",
        "pen",
        "--from",
        "8",
        "--to",
        "6",
        "--horizon",
        "1",
    ];
    let turn = [
        "plan",
        "--object",
        "pen",
        "--from",
        "14@along+",
        "--to",
        "14@across+",
        "--horizon",
        "1",
    ];
    let offline = |args: &[&str]| {
        let mut all = vec!["--state-dir", state_a];
        all.extend_from_slice(args);
        cli_json(None, &all)
    };
    let learned_plan = offline(&grasp_plan);
    assert_eq!(
        learned_plan["steps"][0]["actions"],
        serde_json::json!(["finger-gait-ring", "finger-gait-little"])
    );
    // The fingers' eq. 4.19: (10 x 0.2 + 6) / (10 + 6).
    assert!(
        (learned_plan["probability"].as_f64().unwrap() - 0.5).abs() < 1e-12,
        "{learned_plan}"
    );
    let learned_turn = offline(&turn);
    assert!(learned_turn["probability"].as_f64().unwrap() < 0.8);

    // Robot B imports the file: its daemon plans as A's state does, and again after a
    // restart that replays the import record (and the same file again adds nothing).
    let mut b = Daemon::start("robot-b-detail", "event", "");
    b.kill9();
    b.restart_with("event", &["--import", &file]);
    assert_eq!(cli_json(Some(&b.prefix), &grasp_plan), learned_plan);
    assert_eq!(cli_json(Some(&b.prefix), &turn), learned_turn);
    b.kill9();
    b.restart_with("event", &["--import", &file]);
    assert!(b.log().contains("already imported"), "{}", b.log());
    assert_eq!(cli_json(Some(&b.prefix), &grasp_plan), learned_plan);
    assert_eq!(cli_json(Some(&b.prefix), &turn), learned_turn);
    assert!(b.terminate().success());
    let state_b = b.state_dir();
    let mut offline_b = vec!["--state-dir", state_b.to_str().unwrap()];
    offline_b.extend_from_slice(&turn);
    assert_eq!(cli_json(None, &offline_b), learned_turn);
    // B's own export carries none of A's trials.
    let b_doc = cli_json(None, &["--state-dir", state_b.to_str().unwrap(), "export-model"]);
    assert!(
        b_doc.get("sequences").is_none() && b_doc.get("rotations").is_none(),
        "{b_doc}"
    );
}
