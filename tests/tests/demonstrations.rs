//! Human demonstrations over the daemon: `inhand demonstrate` and the client library
//! teach the demonstrated policy that `plan --policy demonstrated` walks, the counts
//! survive kill -9 and clean restarts, and `suggest` asks for what is still uncertain.

use inhand_client::{CallError, Client};
use inhand_policies::grasp_id;
use inhand_policies::{GraspId, ObjectId, Outcome, PlanRequest, Planner};
use inhand_tests::harness::{Daemon, inhand};
use serde_json::Value;

const ROUTE: [u8; 5] = [8, 6, 22, 5, 15];

fn json(prefix: Option<&str>, args: &[&str]) -> Value {
    let (code, out, err) = inhand(prefix, args, None);
    assert_eq!(code, 0, "inhand {args:?}: {err}");
    serde_json::from_str(&out).unwrap_or_else(|e| panic!("inhand {args:?}: {e}: {out}"))
}

fn sequence(doc: &Value) -> Vec<u64> {
    doc["sequence"]
        .as_array()
        .unwrap()
        .iter()
        .map(|g| g.as_u64().unwrap())
        .collect()
}

/// `plan --object pen --from 8 --to 15 --policy demonstrated`.
const DEMONSTRATED_PLAN: [&str; 9] = [
    "plan",
    "--object",
    "pen",
    "--from",
    "8",
    "--to",
    "15",
    "--policy",
    "demonstrated",
];

/// `inhand --json` with [`DEMONSTRATED_PLAN`] and `extra`.
fn demonstrated_plan(prefix: Option<&str>, extra: &[&str]) -> Value {
    let mut args = vec!["--json"];
    args.extend_from_slice(&DEMONSTRATED_PLAN);
    args.extend_from_slice(extra);
    json(prefix, &args)
}

fn route() -> Vec<GraspId> {
    ROUTE.iter().map(|&g| GraspId::new(g).unwrap()).collect()
}

/// The daemon's demonstrated walks from every grasp to 15 for the pen, as
/// (grasps, probability bits).
fn walks_to_15(client: &mut Client, pen: ObjectId) -> Vec<(Vec<u16>, u64)> {
    (1..=33)
        .map(|from| {
            let plan = client
                .plan_demonstrated(&PlanRequest::new(pen, GraspId::new(from).unwrap(), grasp_id!(15)))
                .unwrap()
                .value;
            (plan.states().to_vec(), plan.probability().to_bits())
        })
        .collect()
}

#[test]
fn demonstrations_teach_the_daemons_policy_and_survive_kill_9_and_restarts() {
    let mut daemon = Daemon::start("demonstrate", "event", "[storage]\nsnapshot_every = 25\n");
    let prefix = daemon.prefix.clone();
    let mut core = Planner::shipped();
    let pen = core.objects().resolve("pen").unwrap();
    let can = core.objects().resolve("can").unwrap();

    let before = demonstrated_plan(Some(&prefix), &[]);
    assert_eq!(before["policy"], "demonstrated");
    assert_ne!(
        sequence(&before),
        ROUTE.map(u64::from).to_vec(),
        "the prior alone does not take the route"
    );

    let first = json(
        Some(&prefix),
        &[
            "--json",
            "demonstrate",
            "--object",
            "pen",
            "--sequence",
            "8,6,22,5,15",
        ],
    );
    assert_eq!(
        (first["accepted"].as_bool(), first["transitions"].as_u64()),
        (Some(true), Some(4))
    );
    assert_eq!(first["sequence"], serde_json::json!(ROUTE));
    core.demonstrate(pen, &route()).unwrap();

    let mut client = Client::connect(&prefix).unwrap();
    let generation = first["generation"].as_u64().unwrap();
    let mut last = generation;
    for k in 0..39 {
        let answer = client.demonstrate(pen, &route()).unwrap();
        assert_eq!(answer.value, 4);
        assert!(
            answer.generation > last,
            "each acknowledged demonstration is in a newer generation"
        );
        last = answer.generation;
        core.demonstrate(pen, &route()).unwrap();
        // Outcomes of another object interleave in the same log.
        let trial = Outcome {
            object: can,
            from: grasp_id!(9),
            to: grasp_id!(8),
            success: k % 3 != 0,
        };
        client.report(trial).unwrap();
        core.fold_outcome(trial).unwrap();
    }

    let after = demonstrated_plan(Some(&prefix), &[]);
    assert_eq!(sequence(&after), ROUTE.map(u64::from).to_vec());
    let model = json(
        Some(&prefix),
        &["--json", "plan", "--object", "pen", "--from", "8", "--to", "15"],
    );
    assert_eq!(
        (sequence(&model), &model["policy"]),
        (vec![8, 6, 22, 2, 15], &Value::from("model"))
    );

    let counts = client.demonstrations(pen).unwrap().value;
    assert_eq!(counts.policy_prior_weight, 30.0);
    assert_eq!(counts.counts.transitions(), 160);
    assert_eq!(counts.counts.count(21, 14, 4), 40, "22 -> 5 on the way to 15");
    assert_eq!(&counts.counts, core.demonstrations(pen).unwrap());

    // Every walk equals the core's with the same demonstrations and outcomes.
    let mut scratch = core.scratch();
    let expected: Vec<(Vec<u16>, u64)> = (1..=33)
        .map(|from| {
            let plan = core
                .plan_demonstrated(
                    &PlanRequest::new(pen, GraspId::new(from).unwrap(), grasp_id!(15)),
                    &mut scratch,
                )
                .unwrap();
            (plan.states().to_vec(), plan.probability().to_bits())
        })
        .collect();
    assert_eq!(walks_to_15(&mut client, pen), expected);

    // Validating and queueing demonstrations, and walking them, allocate nothing.
    assert_eq!(client.stats().unwrap().value.hot_path_allocations, 0);

    let export = json(Some(&prefix), &["--json", "export-model"]);
    let class = after["object"].as_str().unwrap();
    let listed = export["demonstrations"][class].as_array().unwrap();
    assert_eq!(listed.len(), 4, "one entry per demonstrated choice: {listed:?}");
    assert!(listed.contains(&serde_json::json!({"state": 22, "task": 15, "action": 5, "count": 40})));
    assert_eq!(export["policy_prior_weight"], 30.0);

    daemon.kill9();
    daemon.restart("event");
    let mut client = Client::connect(&prefix).unwrap();
    assert_eq!(
        &client.demonstrations(pen).unwrap().value.counts,
        core.demonstrations(pen).unwrap()
    );
    assert_eq!(
        walks_to_15(&mut client, pen),
        expected,
        "after kill -9: snapshot plus replay"
    );

    assert!(daemon.terminate().success());
    let dir = daemon.state_dir();
    let dir = dir.to_str().unwrap();
    let offline = demonstrated_plan(None, &["--state-dir", dir]);
    assert_eq!(
        sequence(&offline),
        ROUTE.map(u64::from).to_vec(),
        "offline over the state directory"
    );
    daemon.restart("event");
    let mut client = Client::connect(&prefix).unwrap();
    assert_eq!(
        walks_to_15(&mut client, pen),
        expected,
        "after a clean restart: the final snapshot"
    );
}

#[test]
fn suggest_asks_for_what_demonstrations_have_not_settled() {
    let daemon = Daemon::start("suggest-demo", "event", "");
    let prefix = daemon.prefix.clone();
    let top = json(
        Some(&prefix),
        &["--json", "suggest", "--object", "orange", "--count", "1"],
    );
    let entry = &top["parent_sets"][0];
    let (state, task) = (
        entry["state"].as_u64().unwrap() as u8,
        entry["task"].as_u64().unwrap() as u8,
    );
    let entropy = entry["normalised_entropy"].as_f64().unwrap();
    assert_eq!(entry["demonstrated"], 0);
    assert_eq!(top["demonstrated_transitions"], 0);

    // A human shows the model's own route from that state to that task, many times.
    let mut client = Client::connect(&prefix).unwrap();
    let orange = Planner::shipped().objects().resolve("orange").unwrap();
    let plan = client
        .plan(&PlanRequest::new(
            orange,
            GraspId::new(state).unwrap(),
            GraspId::new(task).unwrap(),
        ))
        .unwrap()
        .value;
    let shown: Vec<GraspId> = plan.grasps().collect();
    assert!(
        shown.len() >= 2,
        "the most uncertain parent set can reach its task"
    );
    for _ in 0..20 {
        client.demonstrate(orange, &shown).unwrap();
    }
    let all = json(
        Some(&prefix),
        &["--json", "suggest", "--object", "orange", "--count", "10000"],
    );
    let sets = all["parent_sets"].as_array().unwrap();
    let same = sets
        .iter()
        .find(|e| e["state"] == u64::from(state) && e["task"] == u64::from(task))
        .expect("the parent set is still listed");
    assert_eq!(same["demonstrated"], 20);
    let now = same["normalised_entropy"].as_f64().unwrap();
    // h = 30 pseudo-demonstrations keep some uncertainty: 1.000 -> 0.881 on the shipped prior.
    assert!(
        now < entropy - 0.1,
        "entropy {entropy} -> {now} after 20 demonstrations"
    );
    let first = &sets[0];
    assert!(
        (&first["state"], &first["task"]) != (&same["state"], &same["task"]),
        "it is no longer the first thing to ask for"
    );
    // Offline knows nothing of them.
    let offline = json(None, &["--json", "suggest", "--object", "orange", "--count", "1"]);
    assert_eq!(offline["parent_sets"][0], top["parent_sets"][0]);
}

#[test]
fn bad_demonstrations_are_refused_with_a_clear_error() {
    let daemon = Daemon::start("demo-errors", "event", "");
    let prefix = daemon.prefix.clone();
    for (sequence, words) in [
        ("8", "at least two grasps"),
        ("8,99,15", "grasp 2 of the sequence"),
        ("8,6,6,15", "repeats the grasp before it"),
        ("8,15,6,15", "is the task grasp"),
    ] {
        let (code, out, err) = inhand(
            Some(&prefix),
            &["demonstrate", "--object", "pen", "--sequence", sequence],
            None,
        );
        assert_eq!(code, 2, "{sequence}: {out}{err}");
        assert!(err.contains(words), "{sequence}: {err}");
        assert_eq!(err.trim().lines().count(), 1, "{sequence}: one line: {err}");
    }
    let (code, _, err) = inhand(
        None,
        &["demonstrate", "--object", "pen", "--sequence", "8,6,15"],
        None,
    );
    assert_eq!(code, 2);
    assert!(err.contains("needs the daemon"), "{err}");
    let with_alternatives = [&DEMONSTRATED_PLAN[..], &["--alternatives", "3"]].concat();
    let (code, _, err) = inhand(Some(&prefix), &with_alternatives, None);
    assert_eq!(code, 2);
    assert!(err.contains("--policy model"), "{err}");
    // The library refuses what the daemon refuses, naming the field.
    let mut client = Client::connect(&prefix).unwrap();
    let pen = ObjectId(2);
    match client.demonstrate(pen, &[grasp_id!(8), grasp_id!(6), grasp_id!(6), grasp_id!(15)]) {
        Err(e @ CallError::Refused(_)) => {
            let r = e.rejection().unwrap();
            assert_eq!((r.field, r.index), (inhand_schemas::field::GRASPS, 2));
            // In the core's words, as offline.
            assert_eq!(
                e.to_string(),
                "grasp 6, number 3 of the sequence, repeats the grasp before it: staying is not a transition"
            );
        }
        other => panic!("expected a refusal, got {other:?}"),
    }
    assert_eq!(client.demonstrations(pen).unwrap().value.counts.transitions(), 0);
}

#[test]
fn the_policy_prior_weight_is_the_daemons_setting() {
    let daemon = Daemon::start("demo-weight", "spin", "[planner]\npolicy_prior_weight = 0.5\n");
    let mut client = Client::connect(&daemon.prefix).unwrap();
    let pen = Planner::shipped().objects().resolve("pen").unwrap();
    client.demonstrate(pen, &route()).unwrap();
    assert_eq!(client.demonstrations(pen).unwrap().value.policy_prior_weight, 0.5);
    // Half an imaginary demonstration: one real one decides the walk.
    let walk = client
        .plan_demonstrated(&PlanRequest::new(pen, grasp_id!(8), grasp_id!(15)))
        .unwrap()
        .value;
    let grasps: Vec<u8> = walk.grasps().map(GraspId::get).collect();
    assert_eq!(grasps, ROUTE);
}
