//! `GRASP@POSE` from the command line: a plan over the augmented model names each
//! state's pose class and each step's actions; without a pose the answer is the grasp
//! plan's; a pose the object does not have, a flag not served over poses yet, and a
//! daemon (which does not serve poses yet) are refused naming what to do.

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
    assert_eq!(code, 2);
    assert!(err.contains("--alternatives with GRASP@POSE"), "{err}");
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
    let daemon = Daemon::start("poses-daemon", "spin", "");
    let (code, _, err) = json(
        Some(&daemon.prefix),
        &["plan", "--object", "pen", "--from", "8@along+", "--to", "15"],
    );
    assert_eq!(code, 2);
    assert!(err.contains("GRASP@POSE needs --offline"), "{err}");
}
