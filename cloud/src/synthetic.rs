//! Synthetic clouds as a depth camera sees an object: the side facing the camera
//! only, Gaussian noise on every coordinate, a fraction of outliers spread over the
//! object's surroundings (a rough segmentation), in a random orientation. The tests
//! and benchmarks measure the fit on them; nothing here is used to fit.
//!
//! The camera looks along -z from far away (an orthographic view): a surface patch is
//! visible when its outward normal has a positive z after the object is turned.

use nalgebra::{UnitQuaternion, Vector3};
use rand::rngs::StdRng;
use rand::{Rng, SeedableRng};
use rand_distr::{Distribution, Normal, StandardNormal};
use std::f64::consts::{PI, TAU};

/// How a cloud is seen.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Scene {
    /// Points in the cloud, outliers included.
    pub points: usize,
    /// Standard deviation of the noise on each coordinate, mm.
    pub noise_mm: f64,
    /// Fraction of a cylinder's circumference seen (0.5: the half facing the camera),
    /// of a sphere's great circle, or for a cuboid: 1 sees every face, less the faces
    /// facing the camera.
    pub visible: f64,
    /// Fraction of the points that are outliers.
    pub outliers: f64,
    /// The orientation and every sample follow from it.
    pub seed: u64,
}

impl Default for Scene {
    /// 20,000 points, 1 mm noise, half visible, 20% outliers.
    fn default() -> Self {
        Scene {
            points: 20_000,
            noise_mm: 1.0,
            visible: 0.5,
            outliers: 0.2,
            seed: 1,
        }
    }
}

/// A synthetic cloud and the object's true pose.
#[derive(Debug, Clone, PartialEq)]
pub struct Cloud {
    /// The points, mm.
    pub points: Vec<[f32; 3]>,
    /// The object's axis (a cylinder's; a cuboid's first side; a sphere's is any).
    pub axis: [f64; 3],
}

/// The orientation of a scene and a sampler.
fn start(scene: &Scene) -> (StdRng, UnitQuaternion<f64>) {
    let mut rng = StdRng::seed_from_u64(scene.seed);
    let q: [f64; 4] = [0; 4].map(|_| StandardNormal.sample(&mut rng));
    let turn = UnitQuaternion::from_quaternion(nalgebra::Quaternion::new(q[0], q[1], q[2], q[3]));
    (rng, turn)
}

/// Turns the surface samples, adds noise and outliers.
fn finish(rng: &mut StdRng, turn: UnitQuaternion<f64>, surface: Vec<Vector3<f64>>, scene: &Scene) -> Cloud {
    let noise = Normal::new(0.0, scene.noise_mm.max(0.0)).expect("a finite noise");
    let mut points: Vec<Vector3<f64>> = surface
        .into_iter()
        .map(|p| turn * p + Vector3::from_fn(|_, _| noise.sample(rng)))
        .collect();
    let (lo, hi) = points.iter().fold(
        (Vector3::repeat(f64::INFINITY), Vector3::repeat(f64::NEG_INFINITY)),
        |(lo, hi), p| (lo.inf(p), hi.sup(p)),
    );
    let margin = Vector3::repeat(0.1 * (hi - lo).norm());
    let (lo, hi) = (lo - margin, hi + margin);
    while points.len() < scene.points {
        points.push(Vector3::from_fn(|k, _| rng.random_range(lo[k]..=hi[k])));
    }
    Cloud {
        points: points
            .iter()
            .map(|p| [p.x as f32, p.y as f32, p.z as f32])
            .collect(),
        axis: (turn * Vector3::z()).into(),
    }
}

/// Surface samples wanted: the points less the outliers.
fn surface_count(scene: &Scene) -> usize {
    ((scene.points as f64) * (1.0 - scene.outliers.clamp(0.0, 1.0))).round() as usize
}

/// A cylinder of `diameter` and `length` (mm) along its local z: the visible arc of
/// its side and the cap facing the camera (both caps when all is visible).
///
/// ```
/// use inhand_cloud::synthetic::{Scene, cylinder};
/// let cloud = cylinder(15.0, 130.0, &Scene { points: 100, ..Scene::default() });
/// assert_eq!(cloud.points.len(), 100);
/// ```
pub fn cylinder(diameter: f64, length: f64, scene: &Scene) -> Cloud {
    let (mut rng, turn) = start(scene);
    let r = 0.5 * diameter;
    let view = turn.inverse() * Vector3::z();
    let facing = view.y.atan2(view.x);
    let visible = scene.visible.clamp(0.0, 1.0);
    let side = TAU * r * length * visible;
    let all = visible >= 1.0;
    let caps: Vec<f64> = if all {
        vec![1.0, -1.0]
    } else if view.z.abs() > 0.05 {
        vec![view.z.signum()]
    } else {
        vec![]
    };
    let cap_area = PI * r * r * caps.len() as f64;
    let n = surface_count(scene);
    let surface = (0..n)
        .map(|_| {
            if rng.random::<f64>() * (side + cap_area) < side {
                let theta = facing + (rng.random::<f64>() - 0.5) * TAU * visible;
                let z = (rng.random::<f64>() - 0.5) * length;
                Vector3::new(r * theta.cos(), r * theta.sin(), z)
            } else {
                let sign = caps[rng.random_range(0..caps.len())];
                let rho = r * rng.random::<f64>().sqrt();
                let theta = rng.random::<f64>() * TAU;
                Vector3::new(rho * theta.cos(), rho * theta.sin(), sign * 0.5 * length)
            }
        })
        .collect();
    finish(&mut rng, turn, surface, scene)
}

/// A cuboid of `sides` (mm, along its local x, y, z): every face when all is visible,
/// else the faces turned towards the camera.
pub fn cuboid(sides: [f64; 3], scene: &Scene) -> Cloud {
    let (mut rng, turn) = start(scene);
    let view = turn.inverse() * Vector3::z();
    let half = Vector3::from(sides) * 0.5;
    // Faces: (axis, sign, area).
    let faces: Vec<(usize, f64, f64)> = (0..3)
        .flat_map(|k| [(k, 1.0), (k, -1.0)])
        .filter(|&(k, s)| scene.visible >= 1.0 || s * view[k] > 0.0)
        .map(|(k, s)| (k, s, sides[(k + 1) % 3] * sides[(k + 2) % 3]))
        .collect();
    let total: f64 = faces.iter().map(|f| f.2).sum();
    let n = surface_count(scene);
    let surface = (0..n)
        .map(|_| {
            let mut pick = rng.random::<f64>() * total;
            let &(k, s, _) = faces
                .iter()
                .find(|f| {
                    pick -= f.2;
                    pick <= 0.0
                })
                .unwrap_or(&faces[faces.len() - 1]);
            Vector3::from_fn(|i, _| {
                if i == k {
                    s * half[k]
                } else {
                    (rng.random::<f64>() - 0.5) * sides[i]
                }
            })
        })
        .collect();
    finish(&mut rng, turn, surface, scene)
}

/// A sphere of `diameter` (mm): the cap facing the camera, `visible` of a great circle
/// wide (0.5: the near hemisphere).
pub fn sphere(diameter: f64, scene: &Scene) -> Cloud {
    let (mut rng, turn) = start(scene);
    let view = turn.inverse() * Vector3::z();
    let min_cos = (PI * scene.visible.clamp(0.0, 1.0)).cos();
    let n = surface_count(scene);
    let mut surface = Vec::with_capacity(n);
    while surface.len() < n {
        let d: Vector3<f64> = Vector3::from_fn(|_, _| StandardNormal.sample(&mut rng));
        let d = d.normalize();
        if d.dot(&view) >= min_cos {
            surface.push(d * (0.5 * diameter));
        }
    }
    finish(&mut rng, turn, surface, scene)
}
