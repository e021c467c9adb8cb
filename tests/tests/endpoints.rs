//! The endpoint list (`schemas/src/endpoint/mod.rs`) walked: every endpoint is in
//! PROTOCOL.md's service table, in `schemas/layout.json` and the Python package's
//! generated endpoint table, has a typed call in the Rust client and a method in the
//! Python package, and is counted in the daemon's statistics when called, while
//! the request thread allocates nothing over a run that mixes every one of them.

use inhand_client::prelude::*;
use inhand_schemas::endpoint::{EndpointInfo, all};
use inhand_schemas::{Runs, kind, status};
use inhand_tests::harness::Daemon;
use std::path::{Path, PathBuf};
use std::time::Duration;

fn root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("..")
}

fn read(path: &str) -> String {
    std::fs::read_to_string(root().join(path)).unwrap_or_else(|e| panic!("{path}: {e}"))
}

/// `posed_plan` as the endpoint type's name, `PosedPlanEndpoint`.
fn type_name(e: &EndpointInfo) -> String {
    let camel: String = e
        .field
        .split('_')
        .map(|w| {
            let mut c = w.chars();
            c.next()
                .map(|f| f.to_ascii_uppercase().to_string() + c.as_str())
                .unwrap_or_default()
        })
        .collect();
    camel + "Endpoint"
}

#[test]
fn every_endpoint_is_documented_generated_and_reachable_from_rust_and_python() {
    let protocol = read("schemas/PROTOCOL.md");
    let layout: serde_json::Value = serde_json::from_str(&read("schemas/layout.json")).unwrap();
    let wire = read("python/inhand/_wire.py");
    let client = read("client/src/client.rs");
    let python: String = std::fs::read_dir(root().join("python/inhand"))
        .unwrap()
        .flatten()
        .filter(|f| f.path().extension().is_some_and(|x| x == "py"))
        .map(|f| std::fs::read_to_string(f.path()).unwrap())
        .collect();
    let mut missing = Vec::new();
    for e in all() {
        let s = e.suffix;
        if !protocol.contains(&format!("| `P/{s}` |")) {
            missing.push(format!("P/{s}: no row in PROTOCOL.md's service table"));
        }
        if !layout["endpoints"]
            .as_array()
            .unwrap()
            .iter()
            .any(|x| x["service"] == s)
        {
            missing.push(format!("P/{s}: not in schemas/layout.json"));
        }
        if !wire.contains(&format!("\"{s}\": Endpoint(\"{s}\"")) {
            missing.push(format!("P/{s}: not in python/inhand/_wire.py's ENDPOINTS"));
        }
        let typed = type_name(&e);
        if !client.contains(&format!("call::<{typed}>")) {
            missing.push(format!("P/{s}: no typed call of {typed} in client/src/client.rs"));
        }
        // `_call("plan", ...)`, `_event("outcome", ...)`, or the name chosen for a
        // `_call(endpoint, ...)` (`endpoint = "posed-alternatives" if ... else ...`).
        let quoted = format!("\"{s}\"");
        let called = python.lines().any(|l| {
            l.contains(&format!("_call({quoted}"))
                || l.contains(&format!("_event({quoted}"))
                || (l.trim_start().starts_with("endpoint = ") && l.contains(&quoted))
        });
        if !called {
            missing.push(format!("P/{s}: no method of the Python package calls it"));
        }
    }
    assert!(
        missing.is_empty(),
        "endpoints missing from the places made from the list:\n{}",
        missing.join("\n")
    );
    // The generated tables follow the list's order and kinds.
    let listed: Vec<&str> = all().iter().map(|e| e.suffix).collect();
    let generated: Vec<&str> = layout["endpoints"]
        .as_array()
        .unwrap()
        .iter()
        .map(|x| x["service"].as_str().unwrap())
        .collect();
    assert_eq!(listed, generated);
    for e in all() {
        assert_eq!(kind::name(e.kind.0), e.kind.1, "{}", e.suffix);
        assert!((e.kind.0 as usize) < kind::COUNT);
    }
}

#[test]
fn kinds_are_unique_and_every_one_named() {
    let mut codes: Vec<u32> = all()
        .iter()
        .flat_map(|e| std::iter::once(e.kind).chain(e.other_kinds.iter().copied()))
        .map(|(code, _)| code)
        .collect();
    codes.sort_unstable();
    let n = codes.len();
    codes.dedup();
    assert_eq!(codes.len(), n, "two endpoints count as one kind");
    assert_eq!(
        codes,
        (0..kind::COUNT as u32).collect::<Vec<_>>(),
        "kinds are 0..COUNT"
    );
    assert!(kind::all().all(|(_, name)| name != "unknown-kind"));
}

/// One call of every endpoint the daemon serves, through the Rust client's typed
/// calls; the posed plan twice (its first query is the worker's, the second the
/// request thread's), and a replan (the worker's own table).
fn call_every_endpoint(client: &mut Client, import: &WireImportRequest, cloud: &[[f32; 3]]) {
    let pen = client.object("pen").unwrap();
    let (from, to) = (grasp_id!(8), grasp_id!(15));
    for e in all() {
        match e.field {
            "plan" => {
                client.plan(&PlanRequest::new(pen, from, to)).unwrap();
                client.alternatives(&PlanRequest::new(pen, from, to), 3).unwrap();
            }
            "posed_plan" => {
                let posed = PosedRequest::new(PlanRequest::new(pen, from, to), None, None);
                let first = client.plan_posed(&posed).unwrap();
                assert_eq!(client.plan_posed(&posed).unwrap().value, first.value);
                let avoided = [grasp_id!(6)];
                let replan = PlanRequest {
                    avoided: &avoided,
                    ..PlanRequest::new(pen, from, to)
                };
                client.plan_posed(&PosedRequest::new(replan, None, None)).unwrap();
            }
            "rank" => {
                let candidates = [Candidate {
                    grasp: grasp_id!(9),
                    quality: Some(0.7),
                    id: None,
                }];
                client.rank(&RankRequest::new(pen, to, &candidates)).unwrap();
            }
            "classify" => {
                client.classify(15.0, 130.0).unwrap();
            }
            "stats" => {
                client.stats().unwrap();
            }
            "imports" => {
                client.imports().unwrap();
            }
            "outcome" => {
                client
                    .report(Outcome {
                        object: pen,
                        from,
                        to: grasp_id!(6),
                        success: true,
                    })
                    .unwrap();
            }
            "demonstration" => {
                client
                    .demonstrate(pen, &[from, grasp_id!(6), grasp_id!(22), grasp_id!(5), to])
                    .unwrap();
            }
            "outcome_stream" => {
                let outcome = Outcome {
                    object: pen,
                    from,
                    to: grasp_id!(6),
                    success: false,
                };
                let mut stream = client.outcome_stream(Default::default()).unwrap();
                for _ in 0..100 {
                    stream.send(outcome).unwrap();
                }
                assert_eq!(stream.flush().unwrap(), 100);
            }
            "posed_alternatives" => {
                let posed = PosedRequest::new(PlanRequest::new(pen, from, to), None, None);
                client.posed_alternatives(&posed, 3).unwrap();
            }
            "classify_cloud" => {
                client.classify_cloud(cloud).unwrap();
            }
            "demonstrations" => {
                client.demonstrations(pen).unwrap();
            }
            "model" => {
                client.model().unwrap();
            }
            "import" => {
                client.import(import).unwrap();
            }
            // Served by a bridge; none runs here.
            "fleet" => assert_eq!(client.fleet().unwrap_err(), CallError::NoBridge),
            other => panic!("no call for endpoint {other} in this test: add its client call here"),
        }
    }
}

#[test]
fn every_endpoint_is_counted_and_the_request_thread_allocates_nothing_over_all_of_them() {
    let daemon = Daemon::start("endpoints", "adaptive", "[serving]\nposed_tasks = 2\n");
    let mut client = Client::connect(&daemon.prefix).unwrap();
    // Another robot's counts: this robot's own model under another origin.
    let model = client.model().unwrap().value;
    let mut import = import_request(&model);
    import.origin_hi = 0x5eed;
    let cloud = inhand_cloud::synthetic::cylinder(
        15.0,
        130.0,
        &inhand_cloud::synthetic::Scene {
            points: 2_000,
            ..Default::default()
        },
    )
    .points;
    // Plans from a second client all along, while every endpoint is called.
    let prefix = daemon.prefix.clone();
    let stop = std::sync::Arc::new(std::sync::atomic::AtomicBool::new(false));
    let planner = {
        let stop = stop.clone();
        std::thread::spawn(move || {
            let mut other = Client::connect(&prefix).unwrap();
            let mut plans = 0u64;
            let deadline = std::time::Instant::now() + Duration::from_secs(60);
            while !stop.load(std::sync::atomic::Ordering::Relaxed) && std::time::Instant::now() < deadline {
                other
                    .plan(&PlanRequest::new(ObjectId(2), grasp_id!(8), grasp_id!(15)))
                    .unwrap();
                plans += 1;
            }
            plans
        })
    };
    for _ in 0..3 {
        call_every_endpoint(&mut client, &import, &cloud);
    }
    stop.store(true, std::sync::atomic::Ordering::Relaxed);
    assert!(planner.join().unwrap() > 0);
    let stats = client.stats().unwrap().value;
    assert_eq!(stats.hot_path_allocations, 0, "the request thread allocated");
    assert_eq!(stats.kind_count as usize, kind::COUNT);
    let total = |k: u32| -> u64 { stats.requests[k as usize].iter().sum() };
    for e in all() {
        let counted = total(e.kind.0);
        match e.runs {
            Runs::Bridge => assert_eq!(counted, 0, "{}: the daemon does not serve it", e.suffix),
            _ => assert!(counted >= 3, "P/{}: counted {counted} times", e.suffix),
        }
        if e.runs != Runs::Bridge {
            assert!(
                stats.latency[e.kind.0 as usize].max_ns > 0,
                "P/{}: no latency recorded",
                e.suffix
            );
        }
    }
    assert!(total(kind::ALTERNATIVES) >= 3);
    // Only the answers the daemon meant: every request counted as OK.
    for e in all().iter().filter(|e| e.runs != Runs::Bridge) {
        let row = stats.requests[e.kind.0 as usize];
        assert_eq!(
            row[status::OK as usize],
            row.iter().sum::<u64>(),
            "P/{}: {row:?}",
            e.suffix
        );
    }
}
