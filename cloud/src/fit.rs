//! The cylinder fit: RANSAC for the axis and radius, Gauss-Newton for the rest.

use crate::approximate::{approximate_with, percentile_extent, prepare};
use inhand_policies::{Classification, CloudError, CylinderFit, FitMethod, ObjectCatalog};
use nalgebra::{Matrix3, Matrix5, SymmetricEigen, Vector3, Vector5};
use rand::rngs::StdRng;
use rand::{Rng, SeedableRng};

/// Points RANSAC scores its hypotheses on (a random subsample of the cloud).
const SCORED: usize = 1_000;
/// The first of the scored points every hypothesis is scored on.
const PRESCORED: usize = 200;
/// Points Gauss-Newton converges on before its last steps over the whole cloud.
const REFINED: usize = 4_000;
/// Points whose normals are estimated (from their neighbours among the scored).
const ORIENTED: usize = 100;
/// Neighbours a normal is estimated from.
const NEIGHBOURS: usize = 15;
/// Angular bins of the arc-coverage histogram (5 degrees each).
const ARC_BINS: usize = 72;

/// What the fit may vary.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FitOptions {
    /// RANSAC's seed (a fit is reproducible).
    pub seed: u64,
    /// RANSAC hypotheses from pairs of oriented points.
    pub iterations: usize,
    /// A cylinder is kept when at least this fraction of the points are its inliers...
    pub min_inlier_fraction: f64,
    /// ...and they cover at least this many degrees of its circumference (a flat face
    /// fits a cylinder of huge radius over a few degrees).
    pub min_arc_degrees: f64,
}

impl Default for FitOptions {
    fn default() -> Self {
        FitOptions {
            seed: 0x1a4d,
            iterations: 256,
            min_inlier_fraction: 0.5,
            min_arc_degrees: 75.0,
        }
    }
}

/// A candidate cylinder: a point on its axis, its unit direction and radius.
#[derive(Debug, Clone, Copy)]
struct Cylinder {
    point: Vector3<f64>,
    axis: Vector3<f64>,
    radius: f64,
}

impl Cylinder {
    /// Signed distance of `p` to the surface.
    fn residual(&self, p: &Vector3<f64>) -> f64 {
        let q = p - self.point;
        (q - self.axis * q.dot(&self.axis)).norm() - self.radius
    }
}

/// Fits a cylinder to `points` (mm; a segmented object seen by a depth camera: noise,
/// one side only, outliers, any orientation), or, when none fits, the cylinder
/// approximation of the cloud ([`crate::approximate`]), saying which
/// ([`CylinderFit::method`]) and how well a cylinder fitted.
///
/// The axis and radius come from RANSAC: hypotheses from pairs of points with
/// estimated normals (two normals of a cylinder are both perpendicular to its axis)
/// and from circles fitted across each of the cloud's principal axes (a thin object's
/// normals drown in noise, its long axis does not), each scored by the points of a
/// subsample within a band of the surface (2% of the cloud's diagonal, 1 to 5 mm).
/// The best is refined by Gauss-Newton over every point in the band (re-selected
/// each iteration, the band narrowed to three times the inliers' RMS); the length is
/// the inliers' extent along the axis (1st to 99th percentile, widened to the whole).
///
/// Not real-time: it allocates the cloud's working copy (f64) and its buffers.
///
/// ```
/// use inhand_cloud::*;
/// use inhand_cloud::synthetic::{Scene, cylinder};
/// let cloud = cylinder(40.0, 130.0, &Scene { points: 4_000, ..Scene::default() });
/// let fit = fit_cylinder(&cloud.points, &FitOptions::default()).unwrap();
/// assert_eq!(fit.method, FitMethod::Cylinder);
/// assert!((fit.diameter_mm - 40.0).abs() < 2.0, "{fit:?}");
/// assert!((fit.length_mm - 130.0).abs() < 5.0, "{fit:?}");
/// ```
pub fn fit_cylinder(points: &[[f32; 3]], options: &FitOptions) -> Result<CylinderFit, CloudError> {
    let (cloud, frame) = prepare(points)?;
    let diagonal = frame.diagonal;
    let band = (0.02 * diagonal).clamp(1.0, 5.0);
    let mut rng = StdRng::seed_from_u64(options.seed);
    let scored: Vec<Vector3<f64>> = if cloud.len() <= SCORED {
        cloud.clone()
    } else {
        rand::seq::index::sample(&mut rng, cloud.len(), SCORED)
            .iter()
            .map(|i| cloud[i])
            .collect()
    };
    let inliers =
        |c: &Cylinder, points: &[Vector3<f64>]| points.iter().filter(|p| c.residual(p).abs() < band).count();
    // Preemptive scoring: a hypothesis whose inliers among the first points fall well
    // short of the best's there is not scored on the rest (the sample is random, so
    // its first points are too).
    let (head, tail) = scored.split_at(scored.len().min(PRESCORED));
    let mut best: Option<(usize, usize, Cylinder)> = None;
    let mut consider = |c: Cylinder| {
        if !(c.radius > 0.0 && c.radius < diagonal) {
            return;
        }
        let first = inliers(&c, head);
        if best.is_some_and(|(_, b, _)| 10 * first < 7 * b) {
            return;
        }
        let s = first + inliers(&c, tail);
        if best.is_none_or(|(b, _, _)| s > b) {
            best = Some((s, first, c));
        }
    };
    // Hypotheses from oriented point pairs.
    let oriented = orient(&scored);
    if oriented.len() >= 2 {
        for _ in 0..options.iterations {
            let i = rng.random_range(0..oriented.len());
            let j = rng.random_range(0..oriented.len());
            if let Some(c) = from_oriented_pair(oriented[i], oriented[j]) {
                consider(c);
            }
        }
    }
    // Hypotheses across each principal axis: circles through three projected points.
    for axis in frame.axes {
        for _ in 0..64 {
            let [a, b, c] = [0, 0, 0].map(|_| scored[rng.random_range(0..scored.len())]);
            if let Some(cyl) = circle_across(axis, a, b, c) {
                consider(cyl);
            }
        }
    }
    let Some((_, _, start)) = best else {
        return Ok(approximate_with(&cloud, &frame, 0.0, 0.0, 0.0));
    };
    let sample: Vec<Vector3<f64>> = if cloud.len() <= REFINED {
        cloud.clone()
    } else {
        rand::seq::index::sample(&mut rng, cloud.len(), REFINED)
            .iter()
            .map(|i| cloud[i])
            .collect()
    };
    let (cylinder, quality) = refine(&cloud, &sample, start, band);
    let accepted = quality.inlier_fraction >= options.min_inlier_fraction
        && quality.arc_degrees >= options.min_arc_degrees;
    if !accepted {
        return Ok(approximate_with(
            &cloud,
            &frame,
            quality.rms,
            quality.inlier_fraction,
            quality.arc_degrees,
        ));
    }
    let (t0, t1) = quality.extent;
    let centre = cylinder.point + cylinder.axis * (0.5 * (t0 + t1));
    Ok(CylinderFit {
        diameter_mm: 2.0 * cylinder.radius,
        length_mm: t1 - t0,
        axis: cylinder.axis.into(),
        centre: centre.into(),
        rms_mm: quality.rms,
        inlier_fraction: quality.inlier_fraction,
        arc_degrees: quality.arc_degrees,
        method: FitMethod::Cylinder,
    })
}

/// [`fit_cylinder`], then the class of its dimensions by the planner's classifier
/// (Table 4.4, naive Bayes).
///
/// ```
/// use inhand_cloud::*;
/// use inhand_cloud::synthetic::{Scene, cylinder};
/// let taxonomy = inhand_policies::Taxonomy::shipped();
/// let objects = inhand_policies::ObjectCatalog::shipped(&taxonomy);
/// let pen = cylinder(15.0, 130.0, &Scene { points: 3_000, ..Scene::default() });
/// let (_, class) = classify_cloud(&objects, &pen.points, &FitOptions::default()).unwrap();
/// assert_eq!(objects.class(class.class).unwrap().slug, "pen");
/// ```
pub fn classify_cloud(
    objects: &ObjectCatalog,
    points: &[[f32; 3]],
    options: &FitOptions,
) -> Result<(CylinderFit, Classification), CloudError> {
    let fit = fit_cylinder(points, options)?;
    let class = objects
        .classify(fit.diameter_mm, fit.length_mm)
        .map_err(CloudError::Classify)?;
    Ok((fit, class))
}

/// Points with their estimated unit normals: for up to [`ORIENTED`] of `scored`, the
/// direction of least spread of their [`NEIGHBOURS`] nearest among `scored`.
fn orient(scored: &[Vector3<f64>]) -> Vec<(Vector3<f64>, Vector3<f64>)> {
    if scored.len() < NEIGHBOURS + 1 {
        return Vec::new();
    }
    let mut distances: Vec<(f64, usize)> = Vec::with_capacity(scored.len());
    scored
        .iter()
        .take(ORIENTED)
        .filter_map(|p| {
            distances.clear();
            distances.extend(
                scored
                    .iter()
                    .enumerate()
                    .map(|(i, q)| ((q - p).norm_squared(), i)),
            );
            distances.select_nth_unstable_by(NEIGHBOURS, |a, b| a.0.total_cmp(&b.0));
            let near = &distances[..=NEIGHBOURS];
            let mean = near.iter().map(|&(_, i)| scored[i]).sum::<Vector3<f64>>() / near.len() as f64;
            let cov = near.iter().fold(Matrix3::zeros(), |m, &(_, i)| {
                let d = scored[i] - mean;
                m + d * d.transpose()
            });
            let eigen = SymmetricEigen::new(cov);
            let k = eigen.eigenvalues.imin();
            let normal = eigen.eigenvectors.column(k).into_owned();
            (normal.norm() > 0.5).then_some((*p, normal.normalize()))
        })
        .collect()
}

/// Two unit vectors spanning the plane perpendicular to unit `axis`.
fn perpendicular(axis: &Vector3<f64>) -> (Vector3<f64>, Vector3<f64>) {
    let helper = if axis.x.abs() < 0.9 {
        Vector3::x()
    } else {
        Vector3::y()
    };
    let u = axis.cross(&helper).normalize();
    (u, axis.cross(&u))
}

/// The cylinder two oriented points lie on: the axis is perpendicular to both normals;
/// the normal lines, seen along it, cross at the axis.
fn from_oriented_pair(
    (p, n): (Vector3<f64>, Vector3<f64>),
    (q, m): (Vector3<f64>, Vector3<f64>),
) -> Option<Cylinder> {
    let axis = n.cross(&m);
    if axis.norm() < 0.2 {
        return None; // nearly parallel normals: the axis is ill defined
    }
    let axis = axis.normalize();
    let (u, v) = perpendicular(&axis);
    let flat = |x: &Vector3<f64>| (x.dot(&u), x.dot(&v));
    let ((px, py), (nx, ny)) = (flat(&p), flat(&n));
    let ((qx, qy), (mx, my)) = (flat(&q), flat(&m));
    // p + t n = q + s m
    let det = nx * (-my) - ny * (-mx);
    if det.abs() < 1e-9 {
        return None;
    }
    let (bx, by) = (qx - px, qy - py);
    let t = (bx * (-my) - by * (-mx)) / det;
    let (cx, cy) = (px + t * nx, py + t * ny);
    let radius = 0.5 * ((px - cx).hypot(py - cy) + (qx - cx).hypot(qy - cy));
    Some(Cylinder {
        point: u * cx + v * cy,
        axis,
        radius,
    })
}

/// The cylinder about `axis` through three points (their circle seen along it).
fn circle_across(axis: Vector3<f64>, a: Vector3<f64>, b: Vector3<f64>, c: Vector3<f64>) -> Option<Cylinder> {
    let (u, v) = perpendicular(&axis);
    let flat = |x: &Vector3<f64>| (x.dot(&u), x.dot(&v));
    let ((ax, ay), (bx, by), (cx, cy)) = (flat(&a), flat(&b), flat(&c));
    let d = 2.0 * (ax * (by - cy) + bx * (cy - ay) + cx * (ay - by));
    if d.abs() < 1e-9 {
        return None;
    }
    let (a2, b2, c2) = (ax * ax + ay * ay, bx * bx + by * by, cx * cx + cy * cy);
    let ux = (a2 * (by - cy) + b2 * (cy - ay) + c2 * (ay - by)) / d;
    let uy = (a2 * (cx - bx) + b2 * (ax - cx) + c2 * (bx - ax)) / d;
    Some(Cylinder {
        point: u * ux + v * uy,
        axis,
        radius: (ax - ux).hypot(ay - uy),
    })
}

/// How well the refined cylinder fits.
struct Quality {
    rms: f64,
    inlier_fraction: f64,
    arc_degrees: f64,
    /// The inliers' extent along the axis, from the axis point.
    extent: (f64, f64),
}

/// Gauss-Newton over the points within `band` of the surface (re-selected each
/// iteration, the band narrowed to 3 RMS once the fit settles), in a frame that
/// follows the axis: parameters are the axis point's move across the axis (x, y), the
/// axis's tilt towards the frame's two perpendiculars (a, b) and the radius.
fn refine(
    cloud: &[Vector3<f64>],
    sample: &[Vector3<f64>],
    start: Cylinder,
    band: f64,
) -> (Cylinder, Quality) {
    // Converge on the sample, then polish over every point.
    let (c, threshold) = gauss_newton(sample, start, band, band, 15);
    let (c, threshold) = gauss_newton(cloud, c, threshold, band, 3);
    let quality = measure(cloud, sample, &c, threshold);
    (c, quality)
}

/// Up to `iterations` Gauss-Newton steps from `start` over the points within
/// `threshold` (at most `band`); the cylinder and the last threshold.
fn gauss_newton(
    cloud: &[Vector3<f64>],
    start: Cylinder,
    mut threshold: f64,
    band: f64,
    iterations: usize,
) -> (Cylinder, f64) {
    let mut c = start;
    for _ in 0..iterations {
        let (u, v) = perpendicular(&c.axis);
        let mut jtj = Matrix5::<f64>::zeros();
        let mut jtr = Vector5::<f64>::zeros();
        let (mut sum_sq, mut n) = (0.0, 0usize);
        for p in cloud {
            let q = p - c.point;
            let along = q.dot(&c.axis);
            let radial = q - c.axis * along;
            let rho = radial.norm();
            let r = rho - c.radius;
            if r.abs() >= threshold || rho < 1e-12 {
                continue;
            }
            let e = radial / rho;
            let (eu, ev) = (e.dot(&u), e.dot(&v));
            let j = Vector5::new(-eu, -ev, -along * eu, -along * ev, -1.0);
            jtj += j * j.transpose();
            jtr += j * r;
            sum_sq += r * r;
            n += 1;
        }
        if n < 5 {
            break;
        }
        let Some(step) = jtj.cholesky().map(|ch| ch.solve(&(-jtr))) else {
            break;
        };
        c.point += u * step[0] + v * step[1];
        c.axis = (c.axis + u * step[2] + v * step[3]).normalize();
        c.radius += step[4];
        let rms = (sum_sq / n as f64).sqrt();
        threshold = (3.0 * rms).clamp(0.25, band);
        if step.norm() < 1e-6 {
            break;
        }
    }
    (c, threshold)
}

/// The inliers of `c` within `threshold`: their RMS, fraction and extent over the
/// cloud, the arc they cover over the sample.
fn measure(cloud: &[Vector3<f64>], sample: &[Vector3<f64>], c: &Cylinder, threshold: f64) -> Quality {
    let (u, v) = perpendicular(&c.axis);
    // The arc from the sample's inliers (an angle per point costs; thousands suffice).
    let mut bins = [false; ARC_BINS];
    for p in sample {
        if c.residual(p).abs() < threshold {
            let q = p - c.point;
            let angle = q.dot(&v).atan2(q.dot(&u));
            let bin = ((angle + std::f64::consts::PI) / std::f64::consts::TAU * ARC_BINS as f64) as usize;
            bins[bin.min(ARC_BINS - 1)] = true;
        }
    }
    let mut along = Vec::with_capacity(cloud.len());
    let mut sum_sq = 0.0;
    for p in cloud {
        let r = c.residual(p);
        if r.abs() >= threshold {
            continue;
        }
        sum_sq += r * r;
        along.push((p - c.point).dot(&c.axis));
    }
    let n = along.len();
    if n == 0 {
        return Quality {
            rms: 0.0,
            inlier_fraction: 0.0,
            arc_degrees: 0.0,
            extent: (0.0, 0.0),
        };
    }
    // The longest run of empty bins, circularly; the arc is the rest.
    let mut gap = 0;
    let mut run = 0;
    for k in 0..2 * ARC_BINS {
        if bins[k % ARC_BINS] {
            run = 0;
        } else {
            run += 1;
            gap = gap.max(run.min(ARC_BINS));
        }
    }
    Quality {
        rms: (sum_sq / n as f64).sqrt(),
        inlier_fraction: n as f64 / cloud.len() as f64,
        arc_degrees: (ARC_BINS - gap) as f64 * 360.0 / ARC_BINS as f64,
        extent: percentile_extent(&mut along),
    }
}
