//! The cylinder fit of a point cloud (`inhand_cloud::fit_cylinder`) at 2,000, 20,000
//! and 65,536 points (the daemon's most): a can-sized cylinder (66 x 115 mm) seen from
//! one side, 1 mm noise, 20% outliers, as `inhand_cloud::synthetic` makes it; and the
//! cylinder approximation alone (what a box gets).
//!
//! `cargo bench -p inhand-benches --bench cloud`

use criterion::{BenchmarkId, Criterion, criterion_group, criterion_main};
use inhand_cloud::synthetic::{Scene, cuboid, cylinder};
use inhand_cloud::{FitOptions, approximate, fit_cylinder};
use std::hint::black_box;

fn cloud(c: &mut Criterion) {
    let mut group = c.benchmark_group("cloud");
    for points in [2_000, 20_000, 65_536] {
        let scene = Scene {
            points,
            ..Scene::default()
        };
        let can = cylinder(66.0, 115.0, &scene).points;
        group.bench_with_input(BenchmarkId::new("fit a cylinder", points), &can, |b, can| {
            b.iter(|| black_box(fit_cylinder(black_box(can), &FitOptions::default()).unwrap()))
        });
        let book = cuboid([150.0, 120.0, 15.0], &scene).points;
        group.bench_with_input(BenchmarkId::new("approximate a box", points), &book, |b, book| {
            b.iter(|| black_box(approximate(black_box(book)).unwrap()))
        });
    }
    group.finish();
}

criterion_group!(benches, cloud);
criterion_main!(benches);
