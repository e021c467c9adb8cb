//! The fit's accuracy on synthetic clouds (`inhand_cloud::synthetic`): cylinders of
//! the nine classes' mean sizes (Table 4.4) seen from one side, with noise, 20%
//! outliers and random orientations; cuboids and spheres by the cylinder
//! approximation. Each test prints its table (`cargo test -p inhand-cloud -- --nocapture`)
//! and asserts the figures the README states.

use inhand_cloud::synthetic::{Scene, cuboid, cylinder, sphere};
use inhand_cloud::*;
use inhand_policies::{ObjectCatalog, Taxonomy};

fn catalog() -> ObjectCatalog {
    ObjectCatalog::shipped(&Taxonomy::shipped())
}

/// The nine classes' (slug, mean diameter, mean length).
fn classes(objects: &ObjectCatalog) -> Vec<(String, f64, f64)> {
    objects
        .classes()
        .iter()
        .map(|c| (c.slug.clone(), c.diameter_mm.mean, c.length_mm.mean))
        .collect()
}

struct Errors {
    diameter: Vec<f64>,
    /// The diameter errors of the clouds fitted as cylinders (not approximated).
    fitted: Vec<f64>,
    length: Vec<f64>,
    same_class: usize,
    fits: usize,
    cylinders: usize,
}

fn run(objects: &ObjectCatalog, noise: f64, visible: f64, seeds: u64, points: usize) -> Errors {
    let mut e = Errors {
        diameter: vec![],
        fitted: vec![],
        length: vec![],
        same_class: 0,
        fits: 0,
        cylinders: 0,
    };
    for (_, d, l) in classes(objects) {
        let truth = objects.classify(d, l).unwrap().class;
        for seed in 0..seeds {
            let scene = Scene {
                points,
                noise_mm: noise,
                visible,
                outliers: 0.2,
                seed: seed + 100,
            };
            let cloud = cylinder(d, l, &scene);
            let (fit, class) = classify_cloud(objects, &cloud.points, &FitOptions::default()).unwrap();
            e.diameter.push((fit.diameter_mm - d).abs());
            if fit.method == FitMethod::Cylinder {
                e.fitted.push((fit.diameter_mm - d).abs());
            }
            e.length.push((fit.length_mm - l).abs());
            e.same_class += usize::from(class.class == truth);
            e.cylinders += usize::from(fit.method == FitMethod::Cylinder);
            e.fits += 1;
        }
    }
    e
}

fn median(v: &[f64]) -> f64 {
    let mut v = v.to_vec();
    v.sort_by(f64::total_cmp);
    v[v.len() / 2]
}

fn max(v: &[f64]) -> f64 {
    v.iter().copied().fold(0.0, f64::max)
}

#[test]
fn half_visible_cylinders_with_1_mm_noise_are_within_2_mm_of_their_diameter() {
    let objects = catalog();
    let e = run(&objects, 1.0, 0.5, 4, 5_000);
    println!(
        "1 mm noise, half visible, 20% outliers: diameter error median {:.2} max {:.2} mm, \
         length error median {:.2} max {:.2} mm, class {}/{}, fitted as cylinders {}/{}",
        median(&e.diameter),
        max(&e.diameter),
        median(&e.length),
        max(&e.length),
        e.same_class,
        e.fits,
        e.cylinders,
        e.fits
    );
    // The goal, over the nine classes and four orientations each.
    assert!(max(&e.diameter) <= 2.0, "{:?}", e.diameter);
    assert!(median(&e.length) <= 5.0, "{:?}", e.length);
    assert_eq!(e.same_class, e.fits);
    // The book's class is a disc (135 x 14.6 mm) whose face is most of what a camera
    // sees: no side of it to fit, so it is approximated (and still classed right).
    assert!(e.cylinders >= e.fits - 4, "{}", e.cylinders);
}

#[test]
fn accuracy_falls_with_noise_and_with_less_of_the_surface_in_view() {
    let objects = catalog();
    println!(
        "noise mm | visible | diameter error median / max mm (fitted as cylinders: max) | length error median mm | class"
    );
    let mut worst = Vec::new();
    for noise in [0.0, 1.0, 2.0] {
        for visible in [0.35, 0.5, 1.0] {
            let e = run(&objects, noise, visible, 2, 3_000);
            println!(
                "{noise:.1} | {visible:.2} | {:.2} / {:.2} ({:.2}) | {:.2} | {}/{}",
                median(&e.diameter),
                max(&e.diameter),
                max(&e.fitted),
                median(&e.length),
                e.same_class,
                e.fits
            );
            worst.push((
                noise,
                visible,
                max(&e.fitted),
                max(&e.diameter),
                e.same_class,
                e.fits,
            ));
        }
    }
    for (noise, visible, fitted, diameter, same, fits) in worst {
        // Without noise a fitted cylinder is exact up to the sampling; with half the
        // surface or more in view the diameter is within twice the noise (1 mm at
        // least); every setting classes nearly every cylinder as its true dimensions do.
        if noise == 0.0 {
            assert!(fitted < 0.5, "{visible}: {fitted}");
        }
        if visible >= 0.5 {
            assert!(diameter <= 2.0 * noise.max(1.5), "{noise} {visible}: {diameter}");
        }
        assert!(same + 2 >= fits, "{noise} {visible}: {same}/{fits}");
    }
}

#[test]
fn cuboids_and_spheres_get_the_theses_cylinder_approximation() {
    let objects = catalog();
    let slug = |fit: &CylinderFit| {
        let c = objects.classify(fit.diameter_mm, fit.length_mm).unwrap().class;
        objects.class(c).unwrap().slug.clone()
    };
    for seed in 0..4 {
        let all = Scene {
            visible: 1.0,
            points: 5_000,
            seed,
            ..Scene::default()
        };
        let half = Scene {
            points: 5_000,
            seed,
            ..Scene::default()
        };
        // A phone, 133 x 70 x 10 mm: Table 4.4's 40 x 133 mm cylinder.
        let phone = fit_cylinder(&cuboid([133.0, 70.0, 10.0], &all).points, &FitOptions::default()).unwrap();
        println!("phone, all sides: {phone:?}");
        assert_eq!(phone.method, FitMethod::Approximation);
        // Noise widens the extents (the 10 mm side most): a few mm over.
        assert!(
            (phone.diameter_mm - 40.0).abs() < 6.0 && (phone.length_mm - 133.0).abs() < 6.0,
            "{phone:?}"
        );
        assert_eq!(slug(&phone), "phone");
        // A book, 150 x 120 x 15 mm: the 135 x 14.6 mm disc.
        let book = fit_cylinder(
            &cuboid([150.0, 120.0, 15.0], &half).points,
            &FitOptions::default(),
        )
        .unwrap();
        println!("book, the sides facing the camera: {book:?}");
        assert_eq!(book.method, FitMethod::Approximation);
        assert!((book.diameter_mm - 135.0).abs() < 8.0, "{book:?}");
        assert_eq!(slug(&book), "book");
        // An orange, 64 mm, seen whole.
        let orange = fit_cylinder(&sphere(64.0, &all).points, &FitOptions::default()).unwrap();
        println!("orange, all round: {orange:?}");
        assert!(
            (orange.diameter_mm - 64.0).abs() < 4.0 && (orange.length_mm - 64.0).abs() < 6.0,
            "{orange:?}"
        );
        assert_eq!(slug(&orange), "orange");
    }
}

#[test]
fn bad_clouds_are_refused_naming_the_point_or_the_count() {
    let mut points = cylinder(
        15.0,
        130.0,
        &Scene {
            points: 100,
            ..Scene::default()
        },
    )
    .points;
    points[42] = [1.0, f32::INFINITY, 0.0];
    let e = fit_cylinder(&points, &FitOptions::default()).unwrap_err();
    assert_eq!(e.to_string(), "point 42 is not finite: (1, inf, 0)");
    assert_eq!(
        fit_cylinder(&points[..5], &FitOptions::default()).unwrap_err(),
        CloudError::TooFew(5)
    );
    let many = vec![[0.0f32; 3]; MAX_CLOUD_POINTS + 1];
    assert_eq!(
        fit_cylinder(&many, &FitOptions::default()).unwrap_err(),
        CloudError::TooMany(MAX_CLOUD_POINTS + 1)
    );
    let still = vec![[1.0f32, 2.0, 3.0]; 50];
    assert!(matches!(
        fit_cylinder(&still, &FitOptions::default()),
        Err(CloudError::Degenerate(_))
    ));
    // A fit is reproducible: the same cloud and seed give the same cylinder.
    let cloud = cylinder(
        40.0,
        130.0,
        &Scene {
            points: 2_000,
            ..Scene::default()
        },
    )
    .points;
    assert_eq!(
        fit_cylinder(&cloud, &FitOptions::default()).unwrap(),
        fit_cylinder(&cloud, &FitOptions::default()).unwrap()
    );
}
