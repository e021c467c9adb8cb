//! The policy tables a real inhandd publishes in shared memory: a client's view walks
//! them to exactly the plans the daemon's plan service answers, for all 9 x 33 x 33
//! queries, before and after learning; it refuses what the plan service refuses, in
//! the same words; it picks up new generations; and a plan through it allocates
//! nothing.

use inhand_client::{CallError, Client, ConnectError, Policies};
use inhand_policies::{GraspId, ObjectId, Outcome, Planner};
use inhand_tests::harness::Daemon;
use std::alloc::{GlobalAlloc, Layout, System};
use std::cell::Cell;
use std::time::{Duration, Instant};

/// Counts the allocations of the thread that asked for it.
struct Counting;

thread_local! {
    static COUNTING: Cell<bool> = const { Cell::new(false) };
    static COUNT: Cell<u64> = const { Cell::new(0) };
}

fn note() {
    if COUNTING.try_with(Cell::get).unwrap_or(false) {
        let _ = COUNT.try_with(|c| c.set(c.get() + 1));
    }
}

// SAFETY: forwards to the system allocator; counting has no effect on the memory.
unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        note();
        unsafe { System.alloc(layout) }
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        unsafe { System.dealloc(ptr, layout) }
    }
    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        note();
        unsafe { System.realloc(ptr, layout, new_size) }
    }
}

#[global_allocator]
static ALLOCATOR: Counting = Counting;

/// Allocations `f` makes on this thread.
fn allocations(f: impl FnOnce()) -> u64 {
    COUNT.with(|c| c.set(0));
    COUNTING.with(|c| c.set(true));
    f();
    COUNTING.with(|c| c.set(false));
    COUNT.with(Cell::get)
}

fn grasp(id: u8) -> GraspId {
    GraspId::new(id).unwrap()
}

/// Every (object, from, to): the view's plan is the plan service's, on the same
/// generation, bit for bit.
fn assert_view_matches_service(client: &mut Client, view: &mut Policies, generation: u64) {
    let objects = client.daemon().object_count;
    assert_eq!(objects, 19);
    for m in 0..objects {
        for from in 1..=33 {
            for to in 1..=33 {
                let (object, from, to) = (ObjectId(m), grasp(from), grasp(to));
                let served = client
                    .plan(&inhand_policies::PlanRequest::new(object, from, to))
                    .unwrap();
                let viewed = view.plan(object, from, to).unwrap();
                assert_eq!((served.generation, viewed.generation), (generation, generation));
                // Grasps, probabilities and each step's named actions, bit for bit.
                assert_eq!(served.value, viewed.value, "object {m}, {from} -> {to}");
                assert_eq!(
                    served.value.probability().to_bits(),
                    viewed.value.probability().to_bits(),
                    "object {m}, {from} -> {to}"
                );
            }
        }
    }
}

/// Refreshes until the view holds `generation`, at most 5 s.
fn wait_for(view: &mut Policies, generation: u64) {
    let deadline = Instant::now() + Duration::from_secs(5);
    while view.generation() < generation {
        assert!(
            Instant::now() < deadline,
            "the view did not reach generation {generation}"
        );
        view.refresh().unwrap();
        std::thread::sleep(Duration::from_millis(1));
    }
    assert_eq!(view.generation(), generation);
}

#[test]
fn the_view_plans_what_the_plan_service_answers_before_and_after_learning() {
    let daemon = Daemon::start("view-equivalence", "spin", "");
    let mut client = Client::connect(&daemon.prefix).unwrap();
    let mut view = client.policies().unwrap();
    // The current tables at once (history 1), with the daemon's fingerprints.
    assert_eq!(view.generation(), 1);
    let stats = client.stats().unwrap().value;
    assert_eq!(view.header().fingerprint, stats.model_fingerprint);
    assert_eq!(view.header().catalog_fingerprint, stats.catalog_fingerprint);
    assert_view_matches_service(&mut client, &mut view, 1);

    // Every value and next grasp is the core's, at every number of steps left.
    let core = Planner::shipped();
    let tables = view.tables();
    for m in 0..19u32 {
        for task in 1..=33 {
            let table = core.policies().table(ObjectId(m), grasp(task).index()).unwrap();
            for steps in 0..=core.horizon() {
                for state in 1..=33 {
                    let (object, s, t) = (ObjectId(m), grasp(state), grasp(task));
                    let value = table.values_at(steps)[s.index()];
                    assert_eq!(tables.value_at(object, s, t, steps).to_bits(), value.to_bits());
                    let next = table.choices_at(steps)[s.index()];
                    assert_eq!(
                        tables.next(object, s, t, steps).map(|g| g.index() as u16),
                        (next != u16::MAX).then_some(next)
                    );
                }
            }
            for from in 1..=33 {
                let p =
                    core.model().matrix(ObjectId(m)).unwrap()[grasp(from).index() * 33 + grasp(task).index()];
                assert_eq!(tables.probability(ObjectId(m), grasp(from), grasp(task)), p);
            }
        }
    }

    // Learning: outcomes on three objects, some of them failures of the plans' steps.
    let mut generation = 1;
    for (m, from, to, success) in [
        (0, 8, 6, false),
        (0, 6, 22, false),
        (0, 8, 6, false),
        (4, 9, 8, true),
        (8, 24, 16, false),
        (8, 1, 2, true),
    ] {
        let outcome = Outcome {
            object: ObjectId(m),
            from: grasp(from),
            to: grasp(to),
            success,
        };
        let class = core.objects().class_of(ObjectId(m)).unwrap();
        if !class.is_compatible(outcome.from) || !class.is_compatible(outcome.to) {
            continue;
        }
        generation = client.report(outcome).unwrap().generation;
    }
    assert!(generation > 1, "no outcome was taken");
    wait_for(&mut view, generation);
    assert_eq!(
        view.header().fingerprint,
        client.stats().unwrap().value.model_fingerprint
    );
    assert_view_matches_service(&mut client, &mut view, generation);

    // What the tables cannot answer, a client solves in process over the shared
    // probabilities: the daemon's replan, bit for bit.
    let mut scratch = core.scratch();
    let excluded = [(grasp(6), grasp(22)), (grasp(8), grasp(6))];
    let avoided = [grasp(2)];
    for m in 0..19u32 {
        for (from, to) in [(8, 15), (9, 8), (24, 16), (1, 33)] {
            let request = inhand_policies::PlanRequest {
                excluded: &excluded,
                avoided: &avoided,
                ..inhand_policies::PlanRequest::new(ObjectId(m), grasp(from), grasp(to))
            };
            let served = client.plan(&request).unwrap().value;
            let wire = |e: &[(GraspId, GraspId)]| {
                e.iter()
                    .map(|(a, b)| (a.index() as u16, b.index() as u16))
                    .collect::<Vec<_>>()
            };
            let avoided: Vec<u16> = avoided.iter().map(|g| g.index() as u16).collect();
            let query = inhand_policies::Query {
                matrix: view.tables().matrix(ObjectId(m)).unwrap(),
                from: grasp(from).index(),
                to: grasp(to).index(),
                horizon: core.horizon(),
                excluded: &wire(&excluded),
                avoided: &avoided,
                solved: None,
            };
            let solved = inhand_policies::plan_constrained(&query, &mut scratch).unwrap();
            // The core's constrained solve gives grasps and probabilities; actions are
            // the planner's to attach.
            let served = served.with_actions(|_, _| inhand_policies::ActionSequence::EMPTY);
            assert_eq!(served, solved, "object {m}, {from} -> {to} with constraints");
        }
    }
}

#[test]
fn the_view_walks_at_the_daemons_horizon() {
    // A short horizon, where many plans need every step of it.
    let daemon = Daemon::start("view-horizon", "spin", "[planner]\nhorizon = 3\n");
    let mut client = Client::connect(&daemon.prefix).unwrap();
    let mut view = client.policies().unwrap();
    assert_eq!(view.tables().horizon(), 3);
    assert_view_matches_service(&mut client, &mut view, 1);
}

#[test]
fn a_view_follows_the_daemon_through_a_restart() {
    // The view keeps the services open, so the restarted daemon publishes into them.
    for stop in ["terminate", "kill"] {
        let mut daemon = Daemon::start("view-restart", "spin", "");
        let mut view = Policies::subscribe(&daemon.prefix).unwrap();
        assert_eq!(view.generation(), 1);
        if stop == "kill" {
            daemon.kill9();
        } else {
            assert!(daemon.terminate().success());
        }
        daemon.restart_with("spin", &[]);
        let mut client = Client::connect(&daemon.prefix).unwrap();
        let can = client.object("can").unwrap();
        let outcome = Outcome {
            object: can,
            from: grasp(9),
            to: grasp(8),
            success: false,
        };
        let generation = client.report(outcome).unwrap().generation;
        wait_for(&mut view, generation);
        assert_view_matches_service(&mut client, &mut view, generation);
    }
}

#[test]
fn after_a_burst_of_outcomes_the_view_holds_the_last_generation() {
    // Reports faster than the publisher's duty cycle lets it publish each
    // generation: the ones in between may be skipped, the last one never is.
    let daemon = Daemon::start("view-burst", "spin", "");
    let mut client = Client::connect(&daemon.prefix).unwrap();
    let mut view = client.policies().unwrap();
    let core = Planner::shipped();
    let can = core.objects().resolve("can").unwrap();
    let mut generation = 1;
    for k in 0..300u64 {
        let outcome = Outcome {
            object: can,
            from: grasp(9),
            to: grasp(8),
            success: k.is_multiple_of(4),
        };
        generation = client.report(outcome).unwrap().generation;
        let _ = view.plan(can, grasp(9), grasp(8)).unwrap();
    }
    assert_eq!(generation, 301);
    wait_for(&mut view, generation);
    assert_eq!(
        view.header().fingerprint,
        client.stats().unwrap().value.model_fingerprint
    );
    assert_view_matches_service(&mut client, &mut view, generation);
}

#[test]
fn the_view_refuses_what_the_plan_service_refuses_in_the_same_words() {
    let daemon = Daemon::start("view-refusals", "spin", "");
    let mut client = Client::connect(&daemon.prefix).unwrap();
    let mut view = client.policies().unwrap();
    for object in [ObjectId(19), ObjectId(25), ObjectId(255)] {
        let request = inhand_policies::PlanRequest::new(object, grasp(8), grasp(15));
        let served = client.plan(&request).unwrap_err();
        let viewed = view.plan(object, grasp(8), grasp(15)).unwrap_err();
        assert!(matches!(viewed, CallError::Refused(_)), "{viewed:?}");
        assert_eq!(viewed.to_string(), served.to_string());
        assert!(viewed.to_string().contains(&object.0.to_string()), "{viewed}");
    }
    // Out-of-range ids read nothing: the lookups answer 0 / none.
    let tables = view.tables();
    assert_eq!(tables.value(ObjectId(200), grasp(8), grasp(15)), 0.0);
    assert_eq!(tables.value_at(ObjectId(0), grasp(8), grasp(15), 1_000), 0.0);
    assert_eq!(tables.next(ObjectId(0), grasp(8), grasp(15), 1_000), None);
    assert_eq!(tables.probability(ObjectId(16), grasp(8), grasp(15)), 0.0);
}

#[test]
fn a_plan_through_the_view_allocates_nothing() {
    let daemon = Daemon::start("view-allocations", "event", "");
    let client = Client::connect(&daemon.prefix).unwrap();
    let mut view = client.policies().unwrap();
    let (pen, from, to) = (ObjectId(0), grasp(8), grasp(15));
    view.plan(pen, from, to).unwrap();
    let mut plans = 0;
    let counted = allocations(|| {
        for _ in 0..1_000 {
            plans += view.plan(pen, from, to).map_or(0, |p| p.value.transitions());
            plans += view
                .plan_held(ObjectId(4), grasp(9), grasp(8))
                .map_or(0, |p| p.value.transitions());
        }
    });
    assert!(plans > 1_000);
    assert_eq!(counted, 0, "allocations in 2,000 plans through the view");
}

#[test]
fn no_tables_is_a_clear_error() {
    let daemon = Daemon::start("view-off", "event", "[serving]\npolicy_tables = false\n");
    let client = Client::connect(&daemon.prefix).unwrap();
    let error = client.policies().unwrap_err();
    assert!(matches!(error, ConnectError::NoTables { .. }), "{error:?}");
    assert!(
        error.to_string().contains("serving.policy_tables = true"),
        "{error}"
    );
    let error = Policies::subscribe_with("inhand-test-nobody-here", Duration::from_millis(50)).unwrap_err();
    assert!(matches!(error, ConnectError::NoTables { .. }), "{error:?}");
}
