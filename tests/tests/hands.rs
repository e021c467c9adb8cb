//! `inhand hands` and `--hand`: the shipped profiles are listed with what each holds
//! and why not the rest; an offline plan for the four-fingered hand avoids what it
//! cannot hold; a profile file works; a bad hand is refused naming it.

use inhand_tests::harness::{Daemon, inhand};
use serde_json::Value;

#[test]
fn hands_lists_the_profiles_and_why_a_grasp_is_not_held() {
    let (code, out, err) = inhand(None, &["--json", "hands"], None);
    assert_eq!(code, 0, "{err}");
    let doc: Value = serde_json::from_str(&out).unwrap();
    let hands = doc["hands"].as_array().unwrap();
    assert_eq!(hands[0]["name"], "shadow");
    assert_eq!(hands[0]["default"], true);
    assert_eq!(hands[0]["holds"].as_array().unwrap().len(), 33);
    let allegro = &hands[1];
    assert_eq!(allegro["name"], "allegro");
    let lost: Vec<u64> = allegro["does_not_hold"]
        .as_array()
        .unwrap()
        .iter()
        .map(|n| n["grasp"].as_u64().unwrap())
        .collect();
    assert_eq!(lost, [6, 12, 13, 17, 19, 22]);
    assert!(
        allegro["does_not_hold"][0]["why"]
            .as_str()
            .unwrap()
            .contains("little")
    );
    let (code, table, _) = inhand(None, &["hands"], None);
    assert_eq!(code, 0);
    assert!(
        table.contains("allegro: four-fingered hand") && table.contains("holds 27 of 33 grasps"),
        "{table}"
    );
}

#[test]
fn an_offline_plan_for_another_hand_avoids_what_it_cannot_hold() {
    let plan = |hand: &[&str]| {
        let mut args = vec!["--json"];
        args.extend_from_slice(hand);
        args.extend_from_slice(&["plan", "--object", "pen", "--from", "8", "--to", "15"]);
        let (code, out, err) = inhand(None, &args, None);
        assert_eq!(code, 0, "{err}");
        let doc: Value = serde_json::from_str(&out).unwrap();
        doc["sequence"]
            .as_array()
            .unwrap()
            .iter()
            .map(|g| g.as_u64().unwrap())
            .collect::<Vec<_>>()
    };
    assert_eq!(plan(&[]), [8, 6, 22, 2, 15]);
    assert_eq!(plan(&["--hand", "shadow"]), [8, 6, 22, 2, 15]);
    let allegro = plan(&["--hand", "allegro"]);
    assert!(
        !allegro.contains(&6) && !allegro.contains(&22) && allegro.last() == Some(&15),
        "{allegro:?}"
    );
    // A profile file of one's own: the Shadow hand's parts, minus grasp 6.
    let dir = tempfile::tempdir().unwrap();
    let file = dir.path().join("mine.toml");
    std::fs::write(
        &file,
        "name = \"mine\"\nparts = [\"palm\", \"thumb\", \"index\", \"middle\", \"ring\", \"little\"]\n[grasps]\nremove = [6]\n",
    )
    .unwrap();
    let mine = plan(&["--hand", file.to_str().unwrap()]);
    assert!(!mine.contains(&6) && mine.last() == Some(&15), "{mine:?}");
}

#[test]
fn a_bad_hand_is_refused_naming_it() {
    // (`inhand` of the harness adds --offline; the last case names a prefix instead.)
    for (args, says) in [
        (
            vec![
                "--hand", "barrett", "plan", "--object", "pen", "--from", "8", "--to", "15",
            ],
            "--hand barrett: unknown hand 'barrett'",
        ),
        (
            vec![
                "--hand",
                "/no/such/hand.toml",
                "plan",
                "--object",
                "pen",
                "--from",
                "8",
                "--to",
                "15",
            ],
            "--hand /no/such/hand.toml:",
        ),
    ] {
        let (code, _, err) = inhand(None, &args, None);
        assert_eq!(code, 2, "{args:?}: {err}");
        assert!(err.contains(says), "{args:?}: {err}");
    }
}

#[test]
fn a_daemon_plans_for_its_configured_hand() {
    let offline = |hand: &str| {
        let (code, out, err) = inhand(
            None,
            &[
                "--json", "--hand", hand, "plan", "--object", "pen", "--from", "8", "--to", "15",
            ],
            None,
        );
        assert_eq!(code, 0, "{err}");
        serde_json::from_str::<Value>(&out).unwrap()["sequence"].clone()
    };
    let daemon = Daemon::start("hand-daemon", "spin", "[planner]\nhand = \"allegro\"\n");
    let (code, out, err) = inhand(
        Some(&daemon.prefix),
        &["--json", "plan", "--object", "pen", "--from", "8", "--to", "15"],
        None,
    );
    assert_eq!(code, 0, "{err}");
    let served: Value = serde_json::from_str(&out).unwrap();
    assert_eq!(served["sequence"], offline("allegro"));
    assert_ne!(served["sequence"], offline("shadow"));
    // An outcome on a grasp the hand cannot hold is refused, naming it.
    let (code, _, err) = inhand(
        Some(&daemon.prefix),
        &[
            "report",
            "--object",
            "pen",
            "--from",
            "8",
            "--to",
            "6",
            "--success",
        ],
        None,
    );
    assert_eq!(code, 2, "{err}");
    assert!(err.contains('6'), "{err}");
    // An unknown hand stops a daemon before it serves (exit 1, as a bad prior file).
    let (status, log) = daemon.run_once_on_copy(&["--hand", "barrett"]);
    assert_eq!(status.code(), Some(1), "{log}");
    assert!(log.contains("hand barrett: unknown hand 'barrett'"), "{log}");
}

#[test]
fn an_export_records_its_hand_and_another_hand_refuses_it() {
    let a = Daemon::start("hand-export", "spin", "[planner]\nhand = \"allegro\"\n");
    let (code, _, err) = inhand(
        Some(&a.prefix),
        &[
            "report",
            "--object",
            "can",
            "--from",
            "9",
            "--to",
            "8",
            "--success",
        ],
        None,
    );
    assert_eq!(code, 0, "{err}");
    let (code, out, err) = inhand(Some(&a.prefix), &["--json", "export-model"], None);
    assert_eq!(code, 0, "{err}");
    let doc: Value = serde_json::from_str(&out).unwrap();
    assert_eq!(doc["hand"], "allegro");
    let dir = tempfile::tempdir().unwrap();
    let file = dir.path().join("allegro.json");
    std::fs::write(&file, &out).unwrap();
    // A Shadow-hand robot refuses it, naming both hands; another allegro takes it.
    let shadow = Daemon::start("hand-import-shadow", "spin", "");
    let (status, log) = shadow.run_once_on_copy(&["--import", file.to_str().unwrap()]);
    assert!(!status.success(), "{log}");
    assert!(
        log.contains("the export is of hand 'allegro', this daemon plans for hand 'shadow': another hand"),
        "{log}"
    );
    let mut other = Daemon::start("hand-import-allegro", "spin", "[planner]\nhand = \"allegro\"\n");
    assert!(other.terminate().success());
    other.restart_with("spin", &["--import", file.to_str().unwrap()]);
    let (code, out, err) = inhand(Some(&other.prefix), &["--json", "export-model"], None);
    assert_eq!(code, 0, "{err}");
    assert_eq!(serde_json::from_str::<Value>(&out).unwrap()["hand"], "allegro");
    // An export without a hand (made before hand profiles) is the Shadow hand's.
    let mut old: Value = doc.clone();
    old.as_object_mut().unwrap().remove("hand");
    let old_file = dir.path().join("old.json");
    std::fs::write(&old_file, old.to_string()).unwrap();
    // (The copy runs without the config file: the hand is given again.)
    let (status, log) =
        other.run_once_on_copy(&["--hand", "allegro", "--import", old_file.to_str().unwrap()]);
    assert!(
        !status.success() && log.contains("the export is of hand 'shadow'"),
        "{log}"
    );
}

#[test]
fn a_daemon_on_a_hand_file_of_its_own_is_used_with_that_file_and_refused_without_it() {
    // A thumb and two fingers: another catalog than any shipped hand's.
    let dir = tempfile::tempdir().unwrap();
    let file = dir.path().join("three.toml");
    std::fs::write(
        &file,
        "name = \"three\"\nparts = [\"palm\", \"thumb\", \"index\", \"middle\"]\nprior = \"derived\"\n",
    )
    .unwrap();
    let hand = file.to_str().unwrap();
    let config = format!("[planner]\nhand = \"{hand}\"\n");
    let daemon = Daemon::start("hand-file-daemon", "spin", &config);
    let task = ["--json", "plan", "--object", "pen", "--from", "8", "--to", "15"];
    let (code, _, err) = inhand(Some(&daemon.prefix), &task, None);
    assert_eq!(code, 3, "{err}");
    assert!(err.contains("give it with --hand FILE"), "{err}");
    let mut with_hand = vec!["--hand", hand];
    with_hand.extend_from_slice(&task);
    let (code, served, err) = inhand(Some(&daemon.prefix), &with_hand, None);
    assert_eq!(code, 0, "{err}");
    let (code, offline, err) = inhand(None, &with_hand, None);
    assert_eq!(code, 0, "{err}");
    assert_eq!(
        serde_json::from_str::<Value>(&served).unwrap(),
        serde_json::from_str::<Value>(&offline).unwrap()
    );
    // Another hand than the daemon's is refused, naming it.
    let (code, _, err) = inhand(
        Some(&daemon.prefix),
        &[
            "--hand", "allegro", "plan", "--object", "pen", "--from", "8", "--to", "15",
        ],
        None,
    );
    assert_eq!(code, 3, "{err}");
    assert!(
        err.contains("of hand 'allegro' (--hand): it was started with another hand"),
        "{err}"
    );
}
