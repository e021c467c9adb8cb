//! The query hot path does not allocate: plan lookups, constrained replans, k-best,
//! demonstrated walks, ranking, classification and folding, counted by a counting global allocator.

use inhand_policies::*;
use std::alloc::{GlobalAlloc, Layout, System};
use std::cell::Cell;
use std::sync::atomic::{AtomicUsize, Ordering};

struct Counting;

static ALLOCATIONS: AtomicUsize = AtomicUsize::new(0);

thread_local! {
    // Only the measuring thread counts: the test harness allocates on its own threads.
    static ARMED: Cell<bool> = const { Cell::new(false) };
}

unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        if ARMED.with(Cell::get) {
            ALLOCATIONS.fetch_add(1, Ordering::Relaxed);
        }
        unsafe { System.alloc(layout) }
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        unsafe { System.dealloc(ptr, layout) }
    }
    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        if ARMED.with(Cell::get) {
            ALLOCATIONS.fetch_add(1, Ordering::Relaxed);
        }
        unsafe { System.realloc(ptr, layout, new_size) }
    }
}

#[global_allocator]
static GLOBAL: Counting = Counting;

fn allocations_in(f: impl FnOnce()) -> usize {
    let before = ALLOCATIONS.load(Ordering::Relaxed);
    ARMED.with(|a| a.set(true));
    f();
    ARMED.with(|a| a.set(false));
    ALLOCATIONS.load(Ordering::Relaxed) - before
}

#[test]
fn the_counter_sees_allocations() {
    assert!(allocations_in(|| drop(std::hint::black_box(vec![1u8; 64]))) >= 1);
}

#[test]
fn queries_do_not_allocate() {
    let mut planner = Planner::shipped();
    // Solved before the measured queries, as a server does (they are solved lazily).
    let _ = planner.policies();
    let mut scratch = planner.scratch();
    let pen = planner.objects().resolve("pen").unwrap();
    let can = planner.objects().resolve("can").unwrap();
    let excluded = [(grasp_id!(6), grasp_id!(22)), (grasp_id!(9), grasp_id!(22))];
    let avoided = [grasp_id!(13)];
    let candidates: Vec<Candidate> = (1..=33)
        .cycle()
        .take(MAX_CANDIDATES)
        .enumerate()
        .map(|(i, g)| Candidate {
            grasp: GraspId::new(g).unwrap(),
            quality: Some((i % 10) as f64 / 10.0),
            id: Some(i as u64),
        })
        .collect();
    let mut ranked = [RankedCandidate::EMPTY; MAX_CANDIDATES];
    let mut alternatives = [Plan::UNREACHABLE; MAX_ALTERNATIVES];
    let mut q = [0.0; 33];
    let mut checksum = 0.0;
    // Demonstrations allocate their table once, at set-up.
    planner
        .demonstrate(
            pen,
            &[
                grasp_id!(8),
                grasp_id!(6),
                grasp_id!(22),
                grasp_id!(5),
                grasp_id!(15),
            ],
        )
        .unwrap();
    let count = allocations_in(|| {
        for from in 1..=33 {
            for to in 1..=33 {
                let plan = planner
                    .plan(
                        &PlanRequest::new(pen, GraspId::new(from).unwrap(), GraspId::new(to).unwrap()),
                        &mut scratch,
                    )
                    .unwrap();
                checksum += plan.probability();
            }
        }
        let replan = PlanRequest {
            excluded: &excluded,
            avoided: &avoided,
            ..PlanRequest::new(pen, grasp_id!(8), grasp_id!(15))
        };
        checksum += planner.plan(&replan, &mut scratch).unwrap().probability();
        for from in 1..=33 {
            let walk = planner
                .plan_demonstrated(
                    &PlanRequest::new(pen, GraspId::new(from).unwrap(), grasp_id!(15)),
                    &mut scratch,
                )
                .unwrap();
            checksum += walk.probability();
        }
        checksum += planner
            .plan_demonstrated(&replan, &mut scratch)
            .unwrap()
            .probability();
        let n = planner
            .alternatives(&replan, MAX_ALTERNATIVES, &mut scratch, &mut alternatives)
            .unwrap();
        checksum += n as f64;
        for method in [
            MergeMethod::default(),
            MergeMethod::RelevanceFirst { threshold: 0.1 },
            MergeMethod::Weighted { quality_weight: 0.3 },
        ] {
            let n = planner
                .rank(
                    &RankRequest {
                        object: can,
                        task: grasp_id!(8),
                        candidates: &candidates,
                        method,
                    },
                    &mut ranked,
                )
                .unwrap();
            checksum += ranked[..n][0].relevance;
        }
        let c = planner.objects().classify(15.0, 130.0).unwrap();
        checksum += c.posterior[0];
        checksum += planner
            .policies()
            .action_distribution(planner.model(), pen, 7, 14, &mut q);
        planner
            .fold_outcome(Outcome {
                object: can,
                from: grasp_id!(9),
                to: grasp_id!(8),
                success: true,
            })
            .unwrap();
    });
    assert!(checksum > 0.0);
    assert_eq!(count, 0, "the hot path allocated {count} times");
}

#[test]
fn posed_alternatives_into_storage_made_before_do_not_allocate() {
    let planner = Planner::shipped();
    let _ = planner.policies();
    let hand = HandProfile::default_hand(planner.taxonomy());
    let models = PosedModels::build(&planner, PoseCatalog::shipped(planner.objects()), hand);
    let mut scratch = PosedAlternativesScratch::for_models(&models);
    let mut out = [Plan::UNREACHABLE; MAX_ALTERNATIVES];
    // The wire's limits: every exclusion, avoided grasp and avoided state it carries.
    let excluded: Vec<(GraspId, GraspId)> = (1..=MAX_EXCLUDED as u8)
        .map(|g| (GraspId::new(g).unwrap(), GraspId::new(g + 1).unwrap()))
        .collect();
    let grasps: Vec<GraspId> = (20..20 + MAX_AVOIDED as u8)
        .map(|g| GraspId::new(g % 33 + 1).unwrap())
        .collect();
    for name in ["pen", "phone", "orange"] {
        let object = planner.objects().resolve(name).unwrap();
        let (model, _) = models.get(object).unwrap();
        let states: Vec<PosedState> = (0..MAX_AVOIDED)
            .map(|i| PosedState {
                grasp: GraspId::new(3 + i as u8).unwrap(),
                pose: i % model.poses().len(),
            })
            .collect();
        let start = PosedState {
            grasp: grasp_id!(8),
            pose: model.poses().default_pose(),
        };
        let full = Avoid {
            transitions: &excluded,
            grasps: &grasps[..2],
            states: &states[..1],
        };
        let wide = Avoid {
            transitions: &excluded,
            grasps: &grasps,
            states: &states,
        };
        for (avoid, pose) in [
            (Avoid::default(), None),
            (Avoid::default(), Some(0)),
            (full, None),
            (wide, Some(0)),
        ] {
            let mut found = 0;
            let allocations = allocations_in(|| {
                found = model
                    .alternatives_into(start, grasp_id!(15), pose, 9, &avoid, &mut scratch, &mut out)
                    .unwrap();
            });
            assert_eq!(
                allocations,
                0,
                "{name}, task pose {pose:?}, {} avoided",
                avoid.grasps.len()
            );
            // The same plans as the allocating call, which makes its own storage.
            let expected = model
                .alternatives(start, grasp_id!(15), pose, 9, &avoid, MAX_ALTERNATIVES)
                .unwrap();
            let got: Vec<PosedPlan> = out[..found].iter().map(|p| model.posed_plan(p)).collect();
            assert_eq!(got, expected, "{name}, task pose {pose:?}");
            if avoid.is_empty() && name != "orange" {
                assert_eq!(found, MAX_ALTERNATIVES, "{name}");
            }
        }
    }
}
