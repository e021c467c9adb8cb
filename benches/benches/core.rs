//! Micro-benchmarks of the planning core, with the horizon and the number of states as
//! parameters so they show how the cost grows with the work.
//!
//! `cargo bench -p inhand-benches --bench core`

use criterion::{BenchmarkId, Criterion, criterion_group, criterion_main};
use inhand_policies::*;
use rand::{Rng, SeedableRng};
use std::hint::black_box;

/// A synthetic model: `n` states, each linked to about 8 others with p in (0.05, 0.95).
fn synthetic(n: usize, seed: u64) -> TransitionModel {
    let mut rng = rand::rngs::StdRng::seed_from_u64(seed);
    let mut p = vec![0.0; n * n];
    for i in 0..n {
        for _ in 0..8 {
            let j = rng.random_range(0..n);
            let v = rng.random_range(0.05..0.95);
            p[i * n + j] = v;
            p[j * n + i] = v;
        }
    }
    TransitionModel::from_initial(n, DEFAULT_PRIOR_WEIGHT, vec![p])
}

fn shipped(c: &mut Criterion) {
    let planner = Planner::shipped();
    let mut scratch = planner.scratch();
    let pen = planner.objects().resolve("pen").unwrap();
    let can = planner.objects().resolve("can").unwrap();
    c.bench_function("plan lookup walk (pen 8 -> 15)", |b| {
        let request = PlanRequest::new(pen, grasp_id!(8), grasp_id!(15));
        b.iter(|| black_box(planner.plan(black_box(&request), &mut scratch).unwrap()))
    });
    c.bench_function("replan with 2 exclusions and 1 avoided grasp", |b| {
        let excluded = [(grasp_id!(6), grasp_id!(22)), (grasp_id!(9), grasp_id!(22))];
        let avoided = [grasp_id!(13)];
        let request = PlanRequest {
            excluded: &excluded,
            avoided: &avoided,
            ..PlanRequest::new(pen, grasp_id!(8), grasp_id!(15))
        };
        b.iter(|| black_box(planner.plan(black_box(&request), &mut scratch).unwrap()))
    });
    let mut taught = planner.clone();
    for _ in 0..3 {
        taught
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
    }
    c.bench_function("demonstrated walk (pen 8 -> 15, 3 demonstrations)", |b| {
        let request = PlanRequest::new(pen, grasp_id!(8), grasp_id!(15));
        b.iter(|| {
            black_box(
                taught
                    .plan_demonstrated(black_box(&request), &mut scratch)
                    .unwrap(),
            )
        })
    });
    c.bench_function("demonstrated walk avoiding grasp 2", |b| {
        let avoided = [grasp_id!(2)];
        let request = PlanRequest {
            avoided: &avoided,
            ..PlanRequest::new(pen, grasp_id!(8), grasp_id!(15))
        };
        b.iter(|| {
            black_box(
                taught
                    .plan_demonstrated(black_box(&request), &mut scratch)
                    .unwrap(),
            )
        })
    });
    c.bench_function("k-best, k = 3", |b| {
        let request = PlanRequest::new(pen, grasp_id!(8), grasp_id!(15));
        let mut out = [Plan::UNREACHABLE; 3];
        b.iter(|| {
            black_box(
                planner
                    .alternatives(black_box(&request), 3, &mut scratch, &mut out)
                    .unwrap(),
            )
        })
    });
    for n in [16usize, 64] {
        let candidates: Vec<Candidate> = (0..n)
            .map(|i| Candidate {
                grasp: GraspId::new(1 + (i % 33) as u8).unwrap(),
                quality: Some((i % 10) as f64 / 10.0),
                id: Some(i as u64),
            })
            .collect();
        let mut out = vec![RankedCandidate::EMPTY; n];
        c.bench_with_input(BenchmarkId::new("rank candidates", n), &n, |b, _| {
            b.iter(|| {
                black_box(
                    planner
                        .rank(
                            &RankRequest {
                                object: can,
                                task: grasp_id!(8),
                                candidates: black_box(&candidates),
                                method: MergeMethod::default(),
                            },
                            &mut out,
                        )
                        .unwrap(),
                )
            })
        });
    }
    c.bench_function("classify", |b| {
        b.iter(|| {
            black_box(
                planner
                    .objects()
                    .classify(black_box(15.0), black_box(130.0))
                    .unwrap(),
            )
        })
    });
    c.bench_function("fold one outcome (model only)", |b| {
        let mut model = planner.model().clone();
        let outcome = Outcome {
            object: can,
            from: grasp_id!(9),
            to: grasp_id!(8),
            success: true,
        };
        b.iter(|| model.fold_outcome(black_box(outcome)).unwrap())
    });
    // What the learner does per batch: fold a few outcomes and re-solve what they
    // change, while the published generation still shares every table.
    c.bench_function("fold 4 outcomes and re-solve (a learner batch)", |b| {
        let mut learner = planner.clone();
        let outcome = |object, from, to| Outcome {
            object,
            from: GraspId::new(from).unwrap(),
            to: GraspId::new(to).unwrap(),
            success: true,
        };
        let batch = [
            outcome(can, 9, 8),
            outcome(pen, 8, 6),
            outcome(pen, 6, 22),
            outcome(pen, 22, 2),
        ];
        let mut flip = false;
        b.iter(|| {
            let published = learner.clone();
            flip = !flip;
            let outcomes = batch.map(|o| Outcome {
                success: o.success ^ flip,
                ..o
            });
            learner.fold_outcomes(&outcomes).unwrap();
            black_box(published)
        })
    });
    // The daemon learner's model work per batch of 8 (`fold_and_resolve`): fold the
    // outcomes, re-solve what they change and follow them in the posed models, while
    // the published generation still shares planner and posed models. Outcomes of
    // transitions the prior calls impossible among them, as the durability bench
    // sends.
    // Every transition between grasps each object's class can hold.
    let pairs: Vec<Outcome> = (0..planner.objects().object_count())
        .flat_map(|m| {
            let grasps = planner
                .objects()
                .class_of(ObjectId(m as u32))
                .unwrap()
                .compatible_grasps();
            let all: Vec<_> = grasps
                .iter()
                .flat_map(|&a| grasps.iter().filter(move |&&b| b != a).map(move |&b| (a, b)))
                .collect();
            all.into_iter().map(move |(from, to)| Outcome {
                object: ObjectId(m as u32),
                from,
                to,
                success: true,
            })
        })
        .collect();
    c.bench_function("a learner batch of 8 with posed models (daemon)", |b| {
        let mut learner = planner.clone();
        let hand = HandProfile::default_hand(planner.taxonomy());
        let mut posed = PosedModels::build(&planner, PoseCatalog::shipped(planner.objects()), hand);
        let mut k = 0usize;
        b.iter(|| {
            let published = (learner.clone(), posed.clone());
            let batch: [Outcome; 8] = std::array::from_fn(|c| {
                k += 1;
                let o = pairs[(k * 7919) % pairs.len()];
                Outcome {
                    success: !(k + c).is_multiple_of(3),
                    ..o
                }
            });
            learner.fold_outcomes(&batch).unwrap();
            for o in &batch {
                posed.follow_outcomes(&learner, o.object, o.from, [o.to]);
            }
            black_box(published)
        })
    });
    // An outcome stream's batch: a few hundred outcomes over every object, so nearly
    // every row of every object changes.
    c.bench_function("fold and re-solve a stream batch of 256 outcomes", |b| {
        let mut learner = planner.clone();
        let mut k = 0usize;
        b.iter(|| {
            let published = learner.clone();
            let batch: Vec<Outcome> = (0..256)
                .map(|c| {
                    k += 1;
                    let o = pairs[(k * 7919) % pairs.len()];
                    Outcome {
                        success: !(k + c).is_multiple_of(3),
                        ..o
                    }
                })
                .collect();
            learner.fold_outcomes(&batch).unwrap();
            black_box(published)
        })
    });
    c.bench_function("re-solve one object (33 tasks)", |b| {
        let mut policies = planner.policies().clone();
        b.iter(|| policies.resolve_object(planner.model(), black_box(can)))
    });
    c.bench_function("solve all (9 objects x 33 tasks)", |b| {
        b.iter(|| black_box(PolicySet::solve(planner.model(), DEFAULT_HORIZON)))
    });
    c.bench_function("clone the planner (what a publish copies)", |b| {
        b.iter(|| black_box(planner.clone()))
    });
    policy_tables(c, &planner);
}

/// The policy tables a daemon publishes: encoding them (all, or only what a fold
/// changed), copying the image into a sample (the publisher thread's work per
/// generation) and a plan read from one (what a client's view does).
fn policy_tables(c: &mut Criterion, planner: &Planner) {
    use inhand_schemas::{PoliciesLayout, PoliciesStamp, PolicyTables, TablesImage};
    let layout = PoliciesLayout::new(planner.catalog_size(), planner.horizon()).unwrap();
    let mut image = TablesImage::new(layout);
    c.bench_function("encode the policy tables (all 9 objects)", |b| {
        b.iter(|| black_box(image.update(black_box(planner), None)))
    });
    let pen = planner.objects().resolve("pen").unwrap();
    let mut folded = planner.clone();
    let outcome = Outcome {
        object: pen,
        from: grasp_id!(8),
        to: grasp_id!(6),
        success: false,
    };
    folded.fold_outcomes(&[outcome; 4]).unwrap();
    let changed = image.update(&folded, Some(planner)).unwrap();
    c.bench_function(
        &format!("encode the policy tables after a fold ({changed} tables changed)"),
        |b| b.iter(|| black_box(image.update(black_box(&folded), Some(planner)))),
    );
    let mut sample = vec![0u64; layout.words()];
    c.bench_function("copy the policy tables into a sample", |b| {
        b.iter(|| black_box(image.write_to(black_box(&mut sample))))
    });
    c.bench_function("model fingerprint (written into every sample)", |b| {
        b.iter(|| black_box(planner.model().fingerprint()))
    });
    image.update(planner, None).unwrap();
    let header = image.header(PoliciesStamp::default());
    let tables = PolicyTables::new(&header, image.words()).unwrap();
    c.bench_function("plan through the policy tables (pen 8 -> 15)", |b| {
        b.iter(|| black_box(tables.plan(black_box(pen), grasp_id!(8), grasp_id!(15)).unwrap()))
    });
}

fn scaling(c: &mut Criterion) {
    let mut group = c.benchmark_group("solve one task");
    for n in [33usize, 66, 132, 264] {
        let model = synthetic(n, n as u64);
        let matrix = ProbMatrix::new(n, model.matrix(ObjectId(0)).unwrap()).unwrap();
        for horizon in [5usize, 9, 17] {
            let mut table = ValueTable::with_capacity(n, horizon);
            group.bench_with_input(
                BenchmarkId::new(format!("states {n}"), horizon),
                &horizon,
                |b, &h| b.iter(|| table.solve(matrix, black_box(n / 2), h, None)),
            );
        }
    }
    group.finish();
    let mut group = c.benchmark_group("k-best k = 3");
    for n in [33usize, 66, 132, 264] {
        let model = synthetic(n, 7 + n as u64);
        let matrix = ProbMatrix::new(n, model.matrix(ObjectId(0)).unwrap()).unwrap();
        let mut scratch = Scratch::new(n, 17);
        let mut out = [Plan::UNREACHABLE; 3];
        let policies = PolicySet::solve(&model, 9);
        for horizon in [5usize, 9, 17] {
            let query = Query {
                matrix,
                from: 0,
                to: n / 2,
                horizon,
                excluded: &[],
                avoided: &[],
                solved: None,
            };
            group.bench_with_input(
                BenchmarkId::new(format!("states {n}"), horizon),
                &horizon,
                |b, _| b.iter(|| black_box(k_best(black_box(&query), 3, &mut scratch, &mut out).unwrap())),
            );
        }
        // As the planner serves it: spurs over the solved task (each a lazy walk, or a
        // repair where the walk needs much of the table).
        let query = Query {
            matrix,
            from: 0,
            to: n / 2,
            horizon: 9,
            excluded: &[],
            avoided: &[],
            solved: policies.solved(ObjectId(0), n / 2),
        };
        group.bench_with_input(BenchmarkId::new(format!("states {n} repaired"), 9), &9, |b, _| {
            b.iter(|| black_box(k_best(black_box(&query), 3, &mut scratch, &mut out).unwrap()))
        });
    }
    group.finish();
    // The served lookups by model size: a plan is a walk of the solved table, a
    // ranking one value per distinct grasp (candidates among the states a grasp id
    // can name).
    let mut group = c.benchmark_group("lookups, horizon 9");
    for n in [33usize, 66, 132, 264] {
        let model = synthetic(n, 13 + n as u64);
        let policies = PolicySet::solve(&model, 9);
        let (object, to) = (ObjectId(0), n / 2);
        group.bench_with_input(BenchmarkId::new("plan walk", n), &n, |b, _| {
            b.iter(|| black_box(policies.plan(&model, object, black_box(0), to)))
        });
        let candidates: Vec<Candidate> = (0..64)
            .map(|i| Candidate {
                grasp: GraspId::from_index(i * 7 % n.min(usize::from(GraspId::MAX))).unwrap(),
                quality: Some((i % 10) as f64 / 10.0),
                id: Some(i as u64),
            })
            .collect();
        let mut out = vec![RankedCandidate::EMPTY; 64];
        group.bench_with_input(BenchmarkId::new("rank 64", n), &n, |b, _| {
            b.iter(|| {
                black_box(rank_candidates(
                    black_box(&candidates),
                    |g| policies.relevance(object, g.index(), to),
                    MergeMethod::default(),
                    &mut out,
                ))
            })
        });
    }
    group.finish();
    // The constrained solve as replans run it (successor lists), by model size.
    // "states": solved from scratch over successor lists; "repaired": the served
    // path, the solved task's table repaired where the exclusion reaches.
    let mut group = c.benchmark_group("replan (sparse solve), horizon 9");
    for n in [33usize, 66, 132, 264] {
        let model = synthetic(n, 11 + n as u64);
        let matrix = ProbMatrix::new(n, model.matrix(ObjectId(0)).unwrap()).unwrap();
        let policies = PolicySet::solve(&model, 9);
        let mut scratch = Scratch::new(n, 9);
        let query = Query {
            matrix,
            from: 0,
            to: n / 2,
            horizon: 9,
            excluded: &[(0, 1)],
            avoided: &[],
            solved: None,
        };
        group.bench_with_input(BenchmarkId::new("states", n), &n, |b, _| {
            b.iter(|| black_box(plan_constrained(black_box(&query), &mut scratch).unwrap()))
        });
        let query = Query {
            solved: policies.solved(ObjectId(0), n / 2),
            ..query
        };
        group.bench_with_input(BenchmarkId::new("repaired", n), &n, |b, _| {
            b.iter(|| black_box(plan_constrained(black_box(&query), &mut scratch).unwrap()))
        });
    }
    group.finish();
    // And by the number of excluded transitions, on the pen (8 -> 15): the first k
    // feasible transitions of the pen's model, in row order.
    let planner = Planner::shipped();
    let pen = planner.objects().resolve("pen").unwrap();
    let p = planner.model().matrix(pen).unwrap();
    let edges: Vec<(u16, u16)> = (0..33 * 33)
        .filter(|&k| k / 33 != k % 33 && p[k] > 0.0)
        .map(|k| ((k / 33) as u16, (k % 33) as u16))
        .collect();
    let matrix = ProbMatrix::new(33, p).unwrap();
    let mut scratch = Scratch::new(33, 9);
    let mut group = c.benchmark_group("replan pen 8 -> 15, exclusions");
    for k in [0usize, 1, 2, 4, 8, 16] {
        let query = Query {
            matrix,
            from: 7,
            to: 14,
            horizon: 9,
            excluded: &edges[..k],
            avoided: &[],
            solved: None,
        };
        group.bench_with_input(BenchmarkId::new("excluded", k), &k, |b, _| {
            b.iter(|| black_box(plan_constrained(black_box(&query), &mut scratch).unwrap()))
        });
        let query = Query {
            solved: planner.policies().solved(pen, 14),
            ..query
        };
        group.bench_with_input(BenchmarkId::new("excluded, repaired", k), &k, |b, _| {
            b.iter(|| black_box(plan_constrained(black_box(&query), &mut scratch).unwrap()))
        });
    }
    group.finish();
}

criterion_group!(benches, shipped, scaling);
criterion_main!(benches);
