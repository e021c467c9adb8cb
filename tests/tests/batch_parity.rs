//! One validation, the same answers: a batch over every object, start and task grasp,
//! with random exclusions (a->a among them), avoided grasps (the start and the task
//! among them), alternatives and both policies, gets the same JSON line from the daemon
//! and from `inhand --offline --state-dir` on the same learned state, error texts and
//! all.

use inhand_client::Client;
use inhand_policies::{GraspId, ObjectId, Outcome};
use inhand_tests::harness::{Daemon, inhand};
use rand::{Rng, SeedableRng};
use serde_json::{Value, json};

fn grasp(rng: &mut impl Rng) -> u8 {
    rng.random_range(1..=33)
}

/// The learned state: seeded trials and demonstrations.
fn teach(client: &mut Client, rng: &mut impl Rng) {
    let shipped = inhand_policies::Planner::shipped();
    for _ in 0..300 {
        let (from, to) = (grasp(rng), grasp(rng));
        let object = ObjectId(rng.random_range(0..9));
        let class = &shipped.objects().class_of(object).unwrap();
        let (from, to) = (GraspId::new(from).unwrap(), GraspId::new(to).unwrap());
        if from == to || !class.is_compatible(from) || !class.is_compatible(to) {
            continue; // refused: the class cannot be held in it
        }
        let outcome = Outcome {
            object,
            from,
            to,
            success: rng.random_bool(0.6),
        };
        client.report(outcome).unwrap();
    }
    let pen = client.object("pen").unwrap();
    let route: Vec<GraspId> = [8, 6, 22, 5, 15].map(|g| GraspId::new(g).unwrap()).to_vec();
    for _ in 0..5 {
        client.demonstrate(pen, &route).unwrap();
    }
    let orange = client.object("orange").unwrap();
    // Three grasps an orange can be held in.
    let route: Vec<GraspId> = shipped.objects().class_of(orange).unwrap().compatible_grasps()[..3].to_vec();
    client.demonstrate(orange, &route).unwrap();
}

/// Every (object, from, to) with random constraints.
fn batch(rng: &mut impl Rng) -> String {
    let objects = [
        "key",
        "mug handle",
        "pen",
        "ladle",
        "mug body",
        "phone",
        "orange",
        "book",
        "can",
    ];
    let mut lines = String::new();
    for object in objects {
        for from in 1..=33u8 {
            for to in 1..=33u8 {
                let mut request = json!({"object": object, "from": from, "to": to});
                let exclude: Vec<[u8; 2]> = (0..rng.random_range(0..3))
                    .map(|_| {
                        let a = grasp(rng);
                        // An exclusion a->a now and then, which the planner refuses.
                        let b = if rng.random_bool(0.1) { a } else { grasp(rng) };
                        [a, b]
                    })
                    .collect();
                if !exclude.is_empty() {
                    request["exclude"] = json!(exclude);
                }
                let avoid: Vec<u8> = (0..rng.random_range(0..3))
                    .map(|_| match rng.random_range(0..10) {
                        0 => from,
                        1 => to,
                        _ => grasp(rng),
                    })
                    .collect();
                if !avoid.is_empty() {
                    request["avoid"] = json!(avoid);
                }
                if rng.random_bool(0.15) {
                    request["alternatives"] = json!(rng.random_range(1..=4));
                }
                if rng.random_bool(0.3) {
                    request["policy"] = json!("demonstrated");
                }
                if rng.random_bool(0.05) {
                    request["horizon"] = json!(rng.random_range(1..=12));
                }
                lines.push_str(&format!("{request}\n"));
            }
        }
    }
    lines
}

#[test]
fn the_daemon_and_the_offline_planner_answer_every_line_alike() {
    let mut rng = rand::rngs::StdRng::seed_from_u64(10);
    let mut daemon = Daemon::start("parity", "spin", "[storage]\ndurability = \"os\"\n");
    teach(&mut Client::connect(&daemon.prefix).unwrap(), &mut rng);
    // The same learned state on both sides: stop the daemon (it writes its
    // snapshot), copy its state for the offline planner, serve the original again.
    assert!(daemon.terminate().success());
    let copy = tempfile::tempdir().unwrap();
    for entry in std::fs::read_dir(daemon.state_dir()).unwrap() {
        let entry = entry.unwrap();
        if entry.file_name() != "LOCK" {
            std::fs::copy(entry.path(), copy.path().join(entry.file_name())).unwrap();
        }
    }
    std::fs::write(copy.path().join("LOCK"), "").unwrap();
    daemon.restart("spin");

    let input = batch(&mut rng);
    let (code, daemon_out, err) = inhand(Some(&daemon.prefix), &["--json", "plan", "--batch"], Some(&input));
    assert_eq!(code, 0, "{err}");
    let state_dir = copy.path().to_str().unwrap();
    let (code, offline_out, err) = inhand(
        None,
        &["--state-dir", state_dir, "--json", "plan", "--batch"],
        Some(&input),
    );
    assert_eq!(code, 0, "{err}");
    let (daemon_lines, offline_lines): (Vec<&str>, Vec<&str>) =
        (daemon_out.lines().collect(), offline_out.lines().collect());
    assert_eq!(daemon_lines.len(), 9 * 33 * 33);
    assert_eq!(offline_lines.len(), daemon_lines.len());
    let mut differ = Vec::new();
    for (k, (d, o)) in daemon_lines.iter().zip(&offline_lines).enumerate() {
        if d != o {
            differ.push(format!(
                "line {k}: {}\n  daemon:  {d}\n  offline: {o}",
                input.lines().nth(k).unwrap_or("")
            ));
        }
    }
    assert!(
        differ.is_empty(),
        "{} of {} lines differ:\n{}",
        differ.len(),
        daemon_lines.len(),
        differ[..differ.len().min(5)].join("\n")
    );

    // The batch reached every kind of answer it was made for.
    let docs: Vec<Value> = daemon_lines
        .iter()
        .map(|l| serde_json::from_str(l).unwrap())
        .collect();
    let errors: Vec<&str> = docs.iter().filter_map(|d| d["error"].as_str()).collect();
    let count = |needle: &str| errors.iter().filter(|e| e.contains(needle)).count();
    assert!(count("goes from a grasp to itself") > 100, "a->a exclusions");
    assert!(count("is the task grasp") > 100, "the task avoided");
    assert!(
        count("demonstrated policy gives one walk") > 50,
        "alternatives of the demonstrated policy"
    );
    let plans = docs.iter().filter(|d| d["sequence"].is_array()).count();
    let reachable = docs
        .iter()
        .filter(|d| d["sequence"].as_array().is_some_and(|s| s.len() > 1))
        .count();
    let demonstrated = docs.iter().filter(|d| d["policy"] == "demonstrated").count();
    let alternatives = docs.iter().filter(|d| d["alternatives"].is_array()).count();
    assert!(
        plans > 6000 && reachable > 1000 && demonstrated > 1000 && alternatives > 500,
        "plans {plans}, reachable {reachable}, demonstrated {demonstrated}, with alternatives {alternatives}"
    );
    // Errors carry the field, as on the wire.
    let stay = docs
        .iter()
        .find(|d| d["error"].as_str().is_some_and(|e| e.contains("itself")))
        .unwrap();
    assert_eq!(
        (stay["field"].as_str(), stay["exit_code"].as_u64()),
        (Some("excluded"), Some(2))
    );
}
