//! `GRASP@POSE` from the command line: a plan over the augmented model names each
//! state's pose class and each step's actions; without a pose the answer is the grasp
//! plan's; a pose the object does not have and a flag not served over poses yet are
//! refused naming what to do; the daemon's `posed-plan` and `posed-alternatives`
//! services answer as offline, refuse in the same words and learn from outcomes.

use inhand_policies::{DEFAULT_PRIOR_WEIGHT, eq_4_19};
use inhand_tests::harness::{Daemon, inhand};
use serde_json::Value;

fn json(prefix: Option<&str>, args: &[&str]) -> (i32, Value, String) {
    let mut all = vec!["--json"];
    all.extend_from_slice(args);
    let (code, out, err) = inhand(prefix, &all, None);
    (code, serde_json::from_str(&out).unwrap_or(Value::Null), err)
}

#[test]
fn a_posed_plan_names_poses_and_actions() {
    let (code, doc, err) = json(
        None,
        &[
            "plan",
            "--object",
            "pen",
            "--from",
            "14@along+",
            "--to",
            "15@across-",
        ],
    );
    assert_eq!(code, 0, "{err}");
    let sequence: Vec<&str> = doc["sequence"]
        .as_array()
        .unwrap()
        .iter()
        .map(|s| s.as_str().unwrap())
        .collect();
    assert_eq!(sequence.first(), Some(&"14@along+"));
    assert_eq!(sequence.last(), Some(&"15@across-"));
    assert_eq!(doc["poses"].as_array().unwrap().len(), 6);
    let steps = doc["steps"].as_array().unwrap();
    assert_eq!(steps.len() + 1, sequence.len());
    // Each step turns the pen (a rotation) or changes the grasp, never both.
    for step in steps {
        let (a, b) = (step["from"].as_str().unwrap(), step["to"].as_str().unwrap());
        let split = |s: &str| {
            s.split_once('@')
                .map(|(g, p)| (g.to_string(), p.to_string()))
                .unwrap()
        };
        let ((ga, pa), (gb, pb)) = (split(a), split(b));
        assert!((ga == gb) != (pa == pb), "{a} -> {b}");
        let actions = step["actions"].as_array().unwrap();
        if ga == gb {
            assert!(
                actions.iter().all(|x| x.as_str().unwrap().starts_with("rotate-")),
                "{step}"
            );
        }
    }
    let product: f64 = steps.iter().map(|s| s["p"].as_f64().unwrap()).product();
    assert!((product - doc["probability"].as_f64().unwrap()).abs() < 1e-12);

    // The start's pose defaults to the class's; a task without a pose is any pose,
    // and then the plan is the grasp plan's.
    let (code, posed, _) = json(
        None,
        &["plan", "--object", "pen", "--from", "8@along+", "--to", "15"],
    );
    assert_eq!(code, 0);
    let (_, plain, _) = json(None, &["plan", "--object", "pen", "--from", "8", "--to", "15"]);
    assert_eq!(posed["probability"], plain["probability"]);
    let grasps: Vec<u64> = posed["sequence"]
        .as_array()
        .unwrap()
        .iter()
        .map(|s| s.as_str().unwrap().split('@').next().unwrap().parse().unwrap())
        .collect();
    assert_eq!(Value::from(grasps), plain["sequence"]);
}

#[test]
fn a_posed_replan_avoids_what_it_is_told_in_every_pose() {
    let (code, doc, err) = json(
        None,
        &[
            "plan",
            "--object",
            "pen",
            "--from",
            "8@across+",
            "--to",
            "15@along+",
            "--exclude",
            "6-22",
            "--avoid",
            "5",
        ],
    );
    assert_eq!(code, 0, "{err}");
    let grasps: Vec<String> = doc["sequence"]
        .as_array()
        .unwrap()
        .iter()
        .map(|s| s.as_str().unwrap().split('@').next().unwrap().to_string())
        .collect();
    assert!(!grasps.is_empty());
    assert!(!grasps.contains(&"5".to_string()), "{grasps:?}");
    assert!(
        grasps
            .windows(2)
            .all(|w| (w[0].as_str(), w[1].as_str()) != ("6", "22")),
        "{grasps:?}"
    );
}

#[test]
fn bad_poses_and_unserved_combinations_are_refused() {
    let (code, doc, err) = json(
        None,
        &[
            "plan",
            "--object",
            "pen",
            "--from",
            "14@along+",
            "--to",
            "14@across+",
            "--alternatives",
            "4",
        ],
    );
    assert_eq!(code, 0, "{err}");
    let alternatives = doc["alternatives"].as_array().unwrap();
    assert_eq!(alternatives.len(), 4);
    assert_eq!(alternatives[0]["sequence"], doc["sequence"]);
    assert!(
        alternatives
            .windows(2)
            .all(|w| w[0]["probability"].as_f64() >= w[1]["probability"].as_f64())
    );
    let (code, doc, err) = json(
        None,
        &["plan", "--object", "pen", "--from", "8@sideways", "--to", "15"],
    );
    assert_eq!(code, 2);
    assert!(
        err.contains("--from 8: unknown pose 'sideways': this object's pose classes are"),
        "{err}"
    );
    assert_eq!(doc["field"], "from");
    let (code, _, err) = json(None, &["plan", "--object", "pen", "--from", "8@", "--to", "15"]);
    assert_eq!(code, 2);
    assert!(err.contains("a pose class name follows '@'"), "{err}");
    let (code, _, err) = json(
        None,
        &[
            "plan",
            "--object",
            "pen",
            "--from",
            "8@along+",
            "--to",
            "15",
            "--alternatives",
            "2",
        ],
    );
    // Offline, the k best posed sequences come with the plan (through the daemon
    // below).
    assert_eq!(code, 0, "{err}");
    // An avoided task grasp is refused in the planner's words, as without poses.
    let (code, _, err) = json(
        None,
        &[
            "plan", "--object", "pen", "--from", "8@along+", "--to", "15", "--avoid", "15",
        ],
    );
    assert_eq!(code, 2);
    assert!(err.contains("avoided grasp 15 is the task grasp"), "{err}");
    // As without poses, a grasp the class cannot be held in is unreachable, and a
    // horizon out of range is refused in the planner's words.
    let (code, doc, _) = json(
        None,
        &["plan", "--object", "can", "--from", "8@normal+", "--to", "30"],
    );
    assert_eq!((code, doc["probability"].as_f64()), (0, Some(0.0)));
    assert_eq!(doc["sequence"], serde_json::json!([]));
    let (code, _, err) = json(
        None,
        &[
            "plan",
            "--object",
            "pen",
            "--from",
            "8@along+",
            "--to",
            "15",
            "--horizon",
            "40",
        ],
    );
    assert_eq!(code, 2);
    assert!(err.contains("40"), "{err}");
}

/// The daemon's answer and the offline one.
fn both(prefix: &str, args: &[&str]) -> ((i32, Value, String), (i32, Value, String)) {
    (json(Some(prefix), args), json(None, args))
}

#[test]
fn the_daemon_serves_posed_plans_as_offline_learns_them_and_refuses_in_the_same_words() {
    let mut daemon = Daemon::start("poses-served", "spin", "");
    let prefix = daemon.prefix.clone();
    let queries: [&[&str]; 6] = [
        &[
            "plan",
            "--object",
            "pen",
            "--from",
            "14@along+",
            "--to",
            "15@across-",
        ],
        &["plan", "--object", "pen", "--from", "8", "--to", "15"],
        &[
            "plan",
            "--object",
            "phone",
            "--from",
            "8@normal-.along+",
            "--to",
            "14@normal+.across-",
        ],
        &["plan", "--object", "orange", "--from", "8@any", "--to", "15"],
        &[
            "plan",
            "--object",
            "pen",
            "--from",
            "8@across+",
            "--to",
            "15@along+",
            "--exclude",
            "6-22",
            "--avoid",
            "5",
            "--horizon",
            "12",
        ],
        &["plan", "--object", "can", "--from", "8@normal+", "--to", "30"],
    ];
    for args in queries {
        let ((dc, daemon_doc, de), (oc, offline_doc, oe)) = both(&prefix, args);
        assert_eq!((dc, oc), (0, 0), "{args:?}: {de} {oe}");
        assert_eq!(daemon_doc, offline_doc, "{args:?}");
    }
    // The k best posed sequences, from the daemon's alternatives thread, are the
    // offline ones: in any pose or one, at 198 and 792 states, with constraints.
    let alternatives: [&[&str]; 5] = [
        &[
            "plan",
            "--object",
            "pen",
            "--from",
            "8@along+",
            "--to",
            "15",
            "--alternatives",
            "2",
        ],
        &[
            "plan",
            "--object",
            "pen",
            "--from",
            "14@along+",
            "--to",
            "14@across+",
            "--alternatives",
            "16",
        ],
        &[
            "plan",
            "--object",
            "phone",
            "--from",
            "8@normal-.along+",
            "--to",
            "14",
            "--alternatives",
            "16",
        ],
        &[
            "plan",
            "--object",
            "pen",
            "--from",
            "8@across+",
            "--to",
            "15@along+",
            "--exclude",
            "6-22",
            "--avoid",
            "5",
            "--horizon",
            "12",
            "--alternatives",
            "5",
        ],
        &[
            "plan",
            "--object",
            "orange",
            "--from",
            "8",
            "--to",
            "15",
            "--alternatives",
            "3",
        ],
    ];
    for args in alternatives {
        let ((dc, daemon_doc, de), (oc, offline_doc, oe)) = both(&prefix, args);
        assert_eq!((dc, oc), (0, 0), "{args:?}: {de} {oe}");
        assert_eq!(daemon_doc, offline_doc, "{args:?}");
        let k: usize = args.last().unwrap().parse().unwrap();
        let found = daemon_doc["alternatives"].as_array().unwrap();
        assert!(found.len() <= k, "{args:?}");
        if daemon_doc["probability"].as_f64() > Some(0.0) {
            assert!(!found.is_empty(), "{args:?}");
            assert_eq!(found[0]["sequence"], daemon_doc["sequence"], "{args:?}");
        }
    }
    // The same task again is answered from the daemon's cache: the same plan.
    let again = json(Some(&prefix), queries[0]);
    assert_eq!(again.1, json(None, queries[0]).1);

    // Refused in the same words through the daemon and offline.
    let refused: [(&[&str], &str); 3] = [
        (
            &[
                "plan",
                "--object",
                "pen",
                "--from",
                "8@along+",
                "--to",
                "15",
                "--horizon",
                "32",
            ],
            "horizon 32 is outside 1..=32",
        ),
        (
            &[
                "plan", "--object", "pen", "--from", "8@along+", "--to", "15", "--avoid", "15",
            ],
            "avoided grasp 15 is the task grasp",
        ),
        (
            &[
                "plan",
                "--object",
                "pen",
                "--from",
                "8@along+",
                "--to",
                "15",
                "--exclude",
                "6-6",
            ],
            "goes from a grasp to itself",
        ),
    ];
    for (args, words) in refused {
        let ((dc, _, de), (oc, _, oe)) = both(&prefix, args);
        assert_eq!((dc, oc), (2, 2), "{args:?}");
        assert_eq!(de, oe, "{args:?}");
        assert!(de.contains(words), "{args:?}: {de}");
    }

    // Outcomes change the daemon's posed plans as they change its grasp plans.
    let task = [
        "plan",
        "--object",
        "pen",
        "--from",
        "8@along+",
        "--to",
        "15@along+",
    ];
    let (_, before, _) = json(Some(&prefix), &task);
    let first = before["steps"][0].clone();
    let grasp = |label: &Value| label.as_str().unwrap().split('@').next().unwrap().to_string();
    let (from, to) = (grasp(&first["from"]), grasp(&first["to"]));
    assert_ne!(from, to, "the pen's plan starts with a grasp change: {before}");
    for _ in 0..12 {
        let (code, _, err) = inhand(
            Some(&prefix),
            &[
                "report",
                "--object",
                "pen",
                "--from",
                &from,
                "--to",
                &to,
                "--failure",
            ],
            None,
        );
        assert_eq!(code, 0, "{err}");
    }
    let (_, after, _) = json(Some(&prefix), &task);
    // The failed step is left for an equally likely one (the prior has many ties) or
    // a worse one.
    assert_ne!(after["steps"][0]["to"], first["to"], "{before} -> {after}");
    assert!(after["probability"].as_f64().unwrap() <= before["probability"].as_f64().unwrap());
    // Its alternatives follow what it learned.
    let mut task_alternatives = task.to_vec();
    task_alternatives.extend_from_slice(&["--alternatives", "6"]);
    let (code, learned_alternatives, err) = json(Some(&prefix), &task_alternatives);
    assert_eq!(code, 0, "{err}");
    assert_eq!(learned_alternatives["sequence"], after["sequence"]);
    let (_, stats, _) = json(Some(&prefix), &["stats"]);
    // The alternatives thread's handling is counted with the request thread's.
    assert_eq!(stats["hot_path_allocations"], 0, "{stats}");
    // Stopped, its state gives the same posed plan and alternatives offline.
    assert!(daemon.terminate().success());
    let state = daemon.state_dir();
    let mut offline = vec!["--state-dir", state.to_str().unwrap()];
    offline.extend_from_slice(&task);
    assert_eq!(json(None, &offline).1, after);
    let mut offline = vec!["--state-dir", state.to_str().unwrap()];
    offline.extend_from_slice(&task_alternatives);
    assert_eq!(json(None, &offline).1, learned_alternatives);
}

#[test]
fn posed_candidates_rank_by_their_posed_plans_offline_and_through_the_daemon() {
    let daemon = Daemon::start("poses-rank", "spin", "");
    let args = [
        "rank",
        "--object",
        "pen",
        "--task",
        "14@across+",
        "--candidate",
        "14@along+:0.9:1",
        "--candidate",
        "14@across+:0.2:2",
        "--candidate",
        "8:0.7",
        "--candidate",
        "2@normal+",
        "--candidate",
        "14@along+:0.6:5",
    ];
    let ((dc, daemon_doc, de), (oc, offline_doc, oe)) = both(&daemon.prefix, &args);
    assert_eq!((dc, oc), (0, 0), "{de} {oe}");
    assert_eq!(daemon_doc, offline_doc);
    let ranked = offline_doc["ranked"].as_array().unwrap();
    let order: Vec<&str> = ranked.iter().map(|r| r["candidate"].as_str().unwrap()).collect();
    // Quality first: 14@across+ (quality 0.2) is below the threshold although already
    // there; among the others, relevance decides (one rotation, 0.8, before two
    // steps); the same state twice shares its relevance, the better quality first.
    assert_eq!(
        order,
        ["14@along+", "14@along+", "8@along+", "2@normal+", "14@across+"]
    );
    assert_eq!(ranked[0]["id"], 1);
    assert_eq!(ranked[1]["id"], 5);
    assert_eq!(ranked[0]["relevance"], ranked[1]["relevance"]);
    assert_eq!(ranked[4]["selected"], false);
    assert_eq!(ranked[4]["relevance"], 1.0);
    for r in ranked {
        let sequence = r["sequence"].as_array().unwrap();
        assert_eq!(sequence.first().unwrap(), &r["candidate"]);
        assert_eq!(sequence.last().unwrap(), "14@across+");
    }
    // The ranking of the same candidates without poses is today's.
    let (code, plain, _) = json(
        Some(&daemon.prefix),
        &[
            "rank",
            "--object",
            "pen",
            "--task",
            "15",
            "--candidate",
            "8:0.7",
            "--candidate",
            "2",
        ],
    );
    assert_eq!(code, 0);
    assert!(plain.get("poses").is_none());
    // Refused in the same words either way.
    for (bad, words) in [
        (
            vec!["rank", "--object", "pen", "--task", "15@up", "--candidate", "8"],
            "--task 15: unknown pose 'up'",
        ),
        (
            vec![
                "rank",
                "--object",
                "pen",
                "--task",
                "15@along+",
                "--candidate",
                "8@sideways",
            ],
            "--candidate 8: unknown pose 'sideways'",
        ),
    ] {
        let ((dc, _, de), (oc, _, oe)) = both(&daemon.prefix, &bad);
        assert_eq!((dc, oc), (2, 2));
        assert_eq!(de, oe);
        assert!(de.contains(words), "{de}");
    }
}

#[test]
fn an_offline_posed_plan_turns_the_object_with_the_rotations_its_hand_offers() {
    let turn = |hand: &[&str]| {
        let mut args = hand.to_vec();
        args.extend([
            "plan",
            "--object",
            "pen",
            "--from",
            "14@along+",
            "--to",
            "14@across+",
        ]);
        let (code, doc, err) = json(None, &args);
        assert_eq!(code, 0, "{err}");
        doc["steps"]
            .as_array()
            .unwrap()
            .iter()
            .flat_map(|s| s["actions"].as_array().unwrap().clone())
            .map(|a| a.as_str().unwrap().to_string())
            .collect::<Vec<String>>()
    };
    assert_eq!(turn(&[]), ["rotate-y"]);
    // A hand of one's own without rotation about y turns the pen about the others.
    let dir = tempfile::tempdir().unwrap();
    let file = dir.path().join("no-y.toml");
    std::fs::write(
        &file,
        "name = \"no-y\"\nparts = [\"palm\", \"thumb\", \"index\", \"middle\", \"ring\", \"little\"]\nprior = \"shipped\"\n[actions]\nremove = [\"rotate-y\"]\nmax = 3\n",
    )
    .unwrap();
    let actions = turn(&["--hand", file.to_str().unwrap()]);
    assert!(
        !actions.is_empty() && !actions.iter().any(|a| a == "rotate-y"),
        "{actions:?}"
    );
    assert!(actions.iter().all(|a| a.starts_with("rotate-")), "{actions:?}");
}

#[test]
fn reported_rotations_teach_the_daemon_survive_a_crash_and_a_restart_and_read_the_same_offline() {
    let mut daemon = Daemon::start("poses-rotations", "spin", "");
    let prefix = daemon.prefix.clone();
    let task = [
        "plan",
        "--object",
        "pen",
        "--from",
        "14@along+",
        "--to",
        "14@across+",
    ];
    let (code, before, err) = json(Some(&prefix), &task);
    assert_eq!(code, 0, "{err}");
    assert_eq!(
        before["sequence"],
        serde_json::json!(["14@along+", "14@across+"]),
        "{before}"
    );
    assert_eq!(before["steps"][0]["actions"], serde_json::json!(["rotate-y"]));
    let report = |prefix: &str, extra: &[&str]| {
        let mut args = vec![
            "report",
            "--object",
            "pen",
            "--from",
            "14@along+",
            "--to",
            "14@across+",
        ];
        args.extend_from_slice(extra);
        json(Some(prefix), &args)
    };
    // The JSON echoes the poses; the rotation's named actions are accepted, others
    // refused by the daemon in the core's words.
    let (code, echoed, err) = report(&prefix, &["--failure", "--actions", "rotate-y"]);
    assert_eq!(code, 0, "{err}");
    assert_eq!(
        (echoed["from_pose"].as_str(), echoed["to_pose"].as_str()),
        (Some("along+"), Some("across+"))
    );
    let (code, _, err) = report(&prefix, &["--failure", "--actions", "rotate-x"]);
    assert_eq!(code, 2);
    assert!(
        err.contains("the hand offers no such action sequence for 14->14"),
        "{err}"
    );
    for _ in 0..5 {
        let (code, _, err) = report(&prefix, &["--failure"]);
        assert_eq!(code, 0, "{err}");
    }
    // Killed: the log replays the six.
    daemon.kill9();
    daemon.restart("spin");
    // Within one transition the plan is the turn itself: its probability is eq. 4.19
    // over the turn's prior (simple, 0.8) and the failures counted.
    let mut direct = task.to_vec();
    direct.extend_from_slice(&["--horizon", "1"]);
    let p = |doc: &Value| doc["probability"].as_f64().unwrap();
    let expected = |failures| eq_4_19(DEFAULT_PRIOR_WEIGHT, 0.8, failures, 0);
    let (_, replayed, _) = json(Some(&prefix), &direct);
    assert!((p(&replayed) - expected(6)).abs() < 1e-12, "{replayed}");
    for _ in 0..6 {
        let (code, _, err) = report(&prefix, &["--failure"]);
        assert_eq!(code, 0, "{err}");
    }
    let (_, turned, _) = json(Some(&prefix), &direct);
    assert!((p(&turned) - expected(12)).abs() < 1e-12, "{turned}");
    let (_, after, _) = json(Some(&prefix), &task);
    assert!(p(&after) < p(&before), "{before} -> {after}");
    // Twelve failed quarter turns: the plan no longer tries that turn.
    let steps = after["steps"].as_array().unwrap();
    assert!(
        !steps
            .iter()
            .any(|s| s["from"] == "14@along+" && s["to"] == "14@across+"),
        "{after}"
    );
    // A grasp change with poses counts for the grasp transition (pose kept).
    let (code, changed, err) = json(
        Some(&prefix),
        &[
            "report",
            "--object",
            "pen",
            "--from",
            "8@along+",
            "--to",
            "6",
            "--success",
        ],
    );
    assert_eq!(code, 0, "{err}");
    assert_eq!(changed["to_pose"], "along+");
    let (_, after, _) = json(Some(&prefix), &task);
    let (_, stats, _) = json(Some(&prefix), &["stats"]);
    assert_eq!(stats["hot_path_allocations"], 0, "{stats}");
    // Stopped (a snapshot), restarted: the same plan; and offline from its state.
    assert!(daemon.terminate().success());
    daemon.restart("spin");
    assert_eq!(json(Some(&prefix), &task).1, after);
    assert!(daemon.terminate().success());
    let state = daemon.state_dir();
    let mut offline = vec!["--state-dir", state.to_str().unwrap()];
    offline.extend_from_slice(&task);
    assert_eq!(json(None, &offline).1, after);
}

#[test]
fn a_rotation_report_is_refused_in_words_before_it_is_sent() {
    let refused: [(&[&str], &str); 4] = [
        (
            &["--from", "14@along+", "--to", "14@along+"],
            "from and to are both 14@3: a trial changes the grasp or the pose class",
        ),
        (
            &["--from", "14@along+", "--to", "14"],
            "a rotation names the pose class before and after (GRASP@POSE)",
        ),
        (
            &["--from", "8@along+", "--to", "6@across+"],
            "changes both the grasp and the pose class",
        ),
        (&["--from", "14@sideways", "--to", "14@along+"], "--from 14:"),
    ];
    for (ends, words) in refused {
        let mut args = vec!["report", "--object", "pen"];
        args.extend_from_slice(ends);
        args.push("--success");
        // Offline: refused for what it says before "report needs the daemon".
        let (code, _, err) = inhand(None, &args, None);
        assert_eq!(code, 2, "{args:?}: {err}");
        assert!(err.contains(words), "{args:?}: {err}");
    }
}

#[test]
fn key_states_rank_an_objects_grasps_in_its_poses_offline() {
    let (code, doc, err) = json(None, &["key-grasps", "--object", "pen"]);
    assert_eq!(code, 0, "{err}");
    assert_eq!(doc["object"], "pen");
    let ranking = doc["ranking"].as_array().unwrap();
    assert_eq!(ranking.len(), 33 * 6);
    let first = &ranking[0];
    assert_eq!(
        first["state"].as_str().unwrap(),
        format!("{}@{}", first["grasp"], first["pose"].as_str().unwrap())
    );
    let sum = |key: &str| ranking.iter().map(|e| e[key].as_f64().unwrap()).sum::<f64>();
    assert!((sum("linkability") - 100.0).abs() < 1e-6 && (sum("frequency") - 100.0).abs() < 1e-6);
    let scores: Vec<f64> = ranking.iter().map(|e| e["score"].as_f64().unwrap()).collect();
    assert!(
        scores.windows(2).all(|w| w[0] >= w[1] - 1e-9),
        "best first (near ties by state)"
    );
    // The sampled walk works over states too; the daemon says to compute it here.
    let (code, sampled, err) = json(
        None,
        &[
            "key-grasps",
            "--object",
            "pen",
            "--walk-steps",
            "2000",
            "--seed",
            "4",
        ],
    );
    assert_eq!(code, 0, "{err}");
    assert!(
        sampled["frequency_method"]
            .as_str()
            .unwrap()
            .contains("2000 steps")
    );
    let daemon = Daemon::start("poses-key-states", "spin", "");
    let (code, _, err) = inhand(Some(&daemon.prefix), &["key-grasps", "--object", "pen"], None);
    assert_eq!(code, 2, "{err}");
    assert!(err.contains("add --offline"), "{err}");
}

#[test]
fn the_demonstrated_policy_walks_over_poses_offline_from_a_robots_demonstrations() {
    let mut daemon = Daemon::start("poses-demonstrated", "spin", "");
    let prefix = daemon.prefix.clone();
    for _ in 0..6 {
        let (code, _, err) = inhand(
            Some(&prefix),
            &["demonstrate", "--object", "pen", "--sequence", "8,6,22,5,15"],
            None,
        );
        assert_eq!(code, 0, "{err}");
    }
    let walk = [
        "plan",
        "--object",
        "pen",
        "--from",
        "8@along+",
        "--to",
        "15",
        "--policy",
        "demonstrated",
    ];
    // The daemon walks it from its cached task; stopped, its state gives the same.
    let (code, served, err) = json(Some(&prefix), &walk);
    assert_eq!(code, 0, "{err}");
    let (_, stats, _) = json(Some(&prefix), &["stats"]);
    assert_eq!(stats["hot_path_allocations"], 0, "{stats}");
    assert!(daemon.terminate().success());
    let state = daemon.state_dir();
    let mut offline = vec!["--state-dir", state.to_str().unwrap()];
    offline.extend_from_slice(&walk);
    let (code, doc, err) = json(None, &offline);
    assert_eq!(code, 0, "{err}");
    assert_eq!(doc["policy"], "demonstrated");
    assert_eq!(served, doc);
    assert_eq!(
        doc["sequence"],
        serde_json::json!(["8@along+", "6@along+", "22@along+", "5@along+", "15@along+"]),
        "{doc}"
    );
    let product: f64 = doc["steps"]
        .as_array()
        .unwrap()
        .iter()
        .map(|s| s["p"].as_f64().unwrap())
        .product();
    assert_eq!(product, doc["probability"].as_f64().unwrap());
    // Without the demonstrations (no state) the walk is the prior's; alternatives are
    // the model's, not a walk's.
    let (code, prior, err) = json(None, &walk);
    assert_eq!(code, 0, "{err}");
    assert_ne!(prior["sequence"], doc["sequence"]);
    let mut both = walk.to_vec();
    both.extend_from_slice(&["--alternatives", "2"]);
    let (code, _, err) = json(None, &both);
    assert_eq!(code, 2);
    assert!(err.contains("the demonstrated policy gives one walk"), "{err}");
}

#[test]
fn posed_alternatives_through_the_client_are_the_cores_and_refused_in_its_words() {
    use inhand_client::prelude::*;
    use inhand_policies::{HandProfile, PoseCatalog, PosedModel};
    let daemon = Daemon::start("poses-k", "spin", "");
    let mut client = Client::connect(&daemon.prefix).unwrap();
    let planner = inhand_policies::Planner::shipped();
    let poses = PoseCatalog::shipped(planner.objects());
    let hand = HandProfile::default_hand(planner.taxonomy());
    for (name, from_pose, to_pose) in [
        ("pen", Some(2), None),
        ("phone", None, Some(5)),
        ("bottle", Some(4), Some(1)),
    ] {
        let object = planner.objects().resolve(name).unwrap();
        let model = PosedModel::build(&planner, object, poses.of(object), &hand);
        let excluded = [(grasp_id!(6), grasp_id!(22))];
        let avoided = [grasp_id!(13)];
        let grasps = PlanRequest {
            excluded: &excluded,
            avoided: &avoided,
            ..PlanRequest::new(object, grasp_id!(8), grasp_id!(14))
        };
        let request = PosedRequest::new(grasps, from_pose, to_pose);
        let start = request.start(model.poses().default_pose());
        let expected = model
            .alternatives(start, grasp_id!(14), to_pose, 9, &request.avoid(), 16)
            .unwrap();
        let answer = client.posed_alternatives(&request, 16).unwrap().value;
        let routes = answer.routes();
        assert_eq!(routes.len(), expected.len(), "{name}");
        assert!(!routes.is_empty(), "{name}");
        for (route, plan) in routes.iter().zip(&expected) {
            assert_eq!(route.states().collect::<Vec<_>>(), plan.states, "{name}");
            assert_eq!(route.step_probabilities(), plan.step_p.as_slice(), "{name}");
            assert_eq!(route.step_actions(), plan.actions.as_slice(), "{name}");
            assert_eq!(route.probability(), plan.probability, "{name}");
            assert_eq!(route.from_pose(), start.pose, "{name}");
        }
        // Without constraints, the best is the posed plan the request thread serves.
        let plain = PosedRequest::new(
            PlanRequest::new(object, grasp_id!(8), grasp_id!(14)),
            from_pose,
            to_pose,
        );
        let best = client.plan_posed(&plain).unwrap().value;
        let first = client.posed_alternatives(&plain, 1).unwrap().value;
        assert_eq!(first.routes()[0], best, "{name}");
    }
    // Refused before sending or by the daemon, in the core's words.
    let pen = planner.objects().resolve("pen").unwrap();
    let request = PosedRequest::new(PlanRequest::new(pen, grasp_id!(8), grasp_id!(15)), None, None);
    for k in [0, 17] {
        match client.posed_alternatives(&request, k) {
            Err(CallError::Refused(r)) => assert_eq!(r.to_string(), PlanError::Alternatives(k).to_string()),
            other => panic!("{k} alternatives: {other:?}"),
        }
    }
    let bad_pose = PosedRequest::new(PlanRequest::new(pen, grasp_id!(8), grasp_id!(15)), Some(6), None);
    let words = bad_pose.check(planner.catalog_size(), 6).unwrap_err().to_string();
    match client.posed_alternatives(&bad_pose, 3) {
        Err(CallError::Refused(r)) => assert_eq!(r.to_string(), words),
        other => panic!("pose 7 of 6: {other:?}"),
    }
    assert_eq!(client.stats().unwrap().value.hot_path_allocations, 0);
}
