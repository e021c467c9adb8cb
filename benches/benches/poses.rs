//! The augmented model (grasp, pose) as the state space grows: 33, 198 and 792 states
//! per object (pose kinds none, axis and box for every one of the 9 classes). Per
//! size: building the 9 objects' models, the first query of a task not yet solved
//! (its solve), a plan lookup in a solved task, and what one outcome costs (folded
//! into the grasp model, whose own policies are re-solved, then the object's
//! augmented rows updated; each task still wanted is then solved again, at the cost of
//! a first query), and the k best sequences (3 and 16) to a task in any pose.
//! The memory each holds is printed once per size.
//!
//! `cargo bench -p inhand-benches --bench poses`

use criterion::{BenchmarkId, Criterion, criterion_group, criterion_main};
use inhand_policies::*;
use std::hint::black_box;

/// Every class of the shipped catalog given pose kind `kind`.
fn catalog(planner: &Planner, kind: &str, default: &str) -> PoseCatalog {
    let mut text = String::new();
    for class in planner.objects().classes() {
        text.push_str(&format!(
            "[classes.{}]\nkind = \"{kind}\"\ndefault = \"{default}\"\n",
            class.slug
        ));
    }
    PoseCatalog::parse(&text, planner.objects()).expect("a pose catalog")
}

fn poses(c: &mut Criterion) {
    let planner = Planner::shipped();
    let hand = HandProfile::default_hand(planner.taxonomy());
    let pen = planner.objects().resolve("pen").unwrap();
    let mut group = c.benchmark_group("poses");
    for (kind, default) in [("none", "any"), ("axis", "along+"), ("box", "normal+.along+")] {
        let poses = catalog(&planner, kind, default);
        let states = 33 * poses.of(pen).len();
        let build_all = || -> Vec<PosedModel> {
            (0..planner.objects().object_count())
                .map(|m| PosedModel::build(&planner, ObjectId(m as u32), poses.of(ObjectId(m as u32)), &hand))
                .collect()
        };
        let models = build_all();
        let model = &models[pen.index()];
        let task = model.solve(grasp_id!(15), None, 9).unwrap();
        let start = PosedState {
            grasp: grasp_id!(8),
            pose: poses.of(pen).default_pose(),
        };
        let task_bytes = (9 + 2) * (states + 1) * (8 + 1 + 2);
        eprintln!(
            "poses/{kind}: {states} states per object, {} transitions (pen), models of 9 objects {:.1} MB, one solved task {:.1} KB, all {} tasks of 9 objects {:.0} MB",
            model.transitions(),
            models.iter().map(PosedModel::heap_bytes).sum::<usize>() as f64 / 1e6,
            task_bytes as f64 / 1e3,
            states,
            (9 * states * task_bytes) as f64 / 1e6,
        );
        group.bench_with_input(BenchmarkId::new("build 9 objects", states), &states, |b, _| {
            b.iter(|| black_box(build_all()))
        });
        group.bench_with_input(
            BenchmarkId::new("first query (solve one task)", states),
            &states,
            |b, _| b.iter(|| black_box(model.solve(black_box(grasp_id!(15)), None, 9).unwrap())),
        );
        group.bench_with_input(BenchmarkId::new("plan lookup", states), &states, |b, _| {
            b.iter(|| black_box(task.walk(model, black_box(start))))
        });
        let mut learned = planner.clone();
        let mut updated = model.clone();
        let outcome = Outcome {
            object: pen,
            from: grasp_id!(8),
            to: grasp_id!(6),
            success: false,
        };
        group.bench_with_input(
            BenchmarkId::new("one outcome: fold, update the object", states),
            &states,
            |b, _| {
                b.iter(|| {
                    learned.fold_outcome(outcome).unwrap();
                    updated.update_from(&learned, outcome.from);
                    black_box(&updated);
                })
            },
        );
        // The k best sequences to a task in any pose, over storage made before (what
        // the daemon's alternatives thread runs).
        let mut scratch = PosedAlternativesScratch::for_model(model);
        let mut out = [Plan::UNREACHABLE; MAX_ALTERNATIVES];
        for k in [3, MAX_ALTERNATIVES] {
            group.bench_with_input(
                BenchmarkId::new(format!("alternatives k={k}"), states),
                &states,
                |b, _| {
                    b.iter(|| {
                        let found = model
                            .alternatives_into(
                                black_box(start),
                                grasp_id!(15),
                                None,
                                9,
                                &Avoid::default(),
                                &mut scratch,
                                &mut out[..k],
                            )
                            .unwrap();
                        black_box(found)
                    })
                },
            );
        }
        if poses.of(pen).len() > 1 {
            // A failed quarter turn in the tripod grasp: one cell, in place.
            let rotation = Rotation {
                grasp: grasp_id!(14),
                from: 0,
                to: 1,
            };
            group.bench_with_input(
                BenchmarkId::new("one rotation outcome: fold into the object", states),
                &states,
                |b, _| {
                    b.iter(|| {
                        updated.add_rotation_trials(black_box(rotation), 1, 0).unwrap();
                        black_box(&updated);
                    })
                },
            );
        }
    }
    group.finish();
}

criterion_group!(benches, poses);
criterion_main!(benches);
