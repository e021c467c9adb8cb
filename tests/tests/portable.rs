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
    fewer["objects"].as_array_mut().unwrap().pop();
    let mut no_origin: Value = serde_json::from_str(&good).unwrap();
    no_origin.as_object_mut().unwrap().remove("origin");
    for (name, doc, needle) in [
        ("renamed", renamed.to_string(), "another taxonomy"),
        ("fewer", fewer.to_string(), "8 object classes"),
        ("no-origin", no_origin.to_string(), "no \"origin\""),
        ("garbage", "{not json".to_string(), "not a JSON export"),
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
