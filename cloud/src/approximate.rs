//! The thesis's cylinder approximation of a shape a cylinder does not fit.
//!
//! Table 4.4 describes every class by a cylinder, boxes included: the phone is a
//! 40 x 133 mm cylinder (its 70 x 10 mm section averaged, its length the axis), the
//! book a 135 x 14.6 mm one (a disc: its two large sides averaged, its thickness the
//! axis), the orange a 64 x 64 mm one. The rule that gives all three: take the cloud's
//! extents along its principal axes, a >= b >= c; an elongated shape (a >= 1.5 b) is a
//! cylinder along a of diameter (b + c) / 2, any other a cylinder along c of diameter
//! (a + b) / 2. Extents are the 1st to 99th percentile along each axis (widened to the
//! whole) of the points in dense cells of a grid, so outliers spread over the
//! surroundings do not stretch them; they are what the
//! camera sees, so a side it cannot see (the back half of a sphere) is missing from
//! them.

use inhand_policies::{CloudError, CylinderFit, FitMethod, MIN_SPAN_MM, check_cloud, cloud_span};
use nalgebra::{Matrix3, SymmetricEigen, Vector3};
use std::collections::HashMap;

/// An elongated shape's longest extent is at least this many times its second.
const ELONGATED: f64 = 1.5;

/// A cloud's centroid, principal axes (largest spread first) and bounding diagonal.
pub(crate) struct Frame {
    pub(crate) centroid: Vector3<f64>,
    pub(crate) axes: [Vector3<f64>; 3],
    pub(crate) diagonal: f64,
}

impl Frame {
    pub(crate) fn of(cloud: &[Vector3<f64>]) -> Frame {
        let n = cloud.len().max(1) as f64;
        let centroid = cloud.iter().sum::<Vector3<f64>>() / n;
        let cov = cloud.iter().fold(Matrix3::zeros(), |m, p| {
            let d = p - centroid;
            m + d * d.transpose()
        }) / n;
        let eigen = SymmetricEigen::new(cov);
        let mut order = [0, 1, 2];
        order.sort_by(|&a, &b| eigen.eigenvalues[b].total_cmp(&eigen.eigenvalues[a]));
        let axes = order.map(|k| eigen.eigenvectors.column(k).into_owned().normalize());
        let (lo, hi) = cloud.iter().fold(
            (Vector3::repeat(f64::INFINITY), Vector3::repeat(f64::NEG_INFINITY)),
            |(lo, hi), p| (lo.inf(p), hi.sup(p)),
        );
        Frame {
            centroid,
            axes,
            diagonal: (hi - lo).norm(),
        }
    }
}

/// The 1st to 99th percentile of `values` (reordered), widened by the 2% of a uniform
/// spread they leave out: the extent, robust to a few strays.
pub(crate) fn percentile_extent(values: &mut [f64]) -> (f64, f64) {
    if values.is_empty() {
        return (0.0, 0.0);
    }
    let n = values.len();
    let at = |q: f64| ((n - 1) as f64 * q).round() as usize;
    let (lo_at, hi_at) = (at(0.01), at(0.99));
    let lo = *values.select_nth_unstable_by(lo_at, f64::total_cmp).1;
    let hi = *values.select_nth_unstable_by(hi_at, f64::total_cmp).1;
    let widen = (hi - lo) * 0.01 / 0.98;
    (lo - widen, hi + widen)
}

/// The cylinder approximation of a cloud (mm) by its extents (module doc), whatever
/// its shape; [`crate::fit_cylinder`] answers it when no cylinder fits.
///
/// ```
/// use inhand_cloud::synthetic::{Scene, cuboid};
/// // A phone seen from every side: 133 x 70 x 10 mm.
/// let scene = Scene { visible: 1.0, noise_mm: 0.0, outliers: 0.0, points: 5_000, ..Scene::default() };
/// let phone = cuboid([133.0, 70.0, 10.0], &scene);
/// let fit = inhand_cloud::approximate(&phone.points).unwrap();
/// assert!((fit.length_mm - 133.0).abs() < 4.0 && (fit.diameter_mm - 40.0).abs() < 3.0, "{fit:?}");
/// ```
pub fn approximate(points: &[[f32; 3]]) -> Result<CylinderFit, CloudError> {
    let (cloud, frame) = prepare(points)?;
    Ok(approximate_with(&cloud, &frame, 0.0, 0.0, 0.0))
}

/// What every fit starts from: the cloud checked ([`check_cloud`], the span), as f64
/// points, and its frame.
pub(crate) fn prepare(points: &[[f32; 3]]) -> Result<(Vec<Vector3<f64>>, Frame), CloudError> {
    check_cloud(points)?;
    let span = cloud_span(points);
    if span < MIN_SPAN_MM {
        return Err(CloudError::Degenerate(span));
    }
    let cloud: Vec<Vector3<f64>> = points
        .iter()
        .map(|p| Vector3::new(f64::from(p[0]), f64::from(p[1]), f64::from(p[2])))
        .collect();
    let frame = Frame::of(&cloud);
    Ok((cloud, frame))
}

/// The points in dense cells of a grid of 1/50 of the cloud's diagonal: a cell holding
/// at least a quarter of the count of a typical point's cell (and 2). A surface
/// sampled by a camera fills its cells; outliers spread over the surroundings do not,
/// and would otherwise stretch the extents.
fn dense_points(cloud: &[Vector3<f64>], diagonal: f64) -> Vec<Vector3<f64>> {
    let h = (diagonal / 50.0).max(1e-3);
    let cell = |p: &Vector3<f64>| [p.x, p.y, p.z].map(|c| (c / h).floor() as i64);
    let mut counts: HashMap<[i64; 3], u32> = HashMap::with_capacity(cloud.len());
    for p in cloud {
        *counts.entry(cell(p)).or_insert(0) += 1;
    }
    let typical = cloud.iter().map(|p| f64::from(counts[&cell(p)])).sum::<f64>() / cloud.len().max(1) as f64;
    let threshold = (0.25 * typical).max(2.0);
    let dense: Vec<Vector3<f64>> = cloud
        .iter()
        .filter(|p| f64::from(counts[&cell(p)]) >= threshold)
        .copied()
        .collect();
    if dense.len() < cloud.len() / 4 {
        cloud.to_vec() // too sparse to tell the surface from outliers
    } else {
        dense
    }
}

/// The approximation, reporting the quality of the best cylinder tried.
pub(crate) fn approximate_with(
    cloud: &[Vector3<f64>],
    frame: &Frame,
    rms_mm: f64,
    inlier_fraction: f64,
    arc_degrees: f64,
) -> CylinderFit {
    let dense = dense_points(cloud, frame.diagonal);
    let frame = &Frame::of(&dense);
    let cloud = &dense[..];
    let mut along = Vec::with_capacity(cloud.len());
    let extents = frame.axes.map(|axis| {
        along.clear();
        along.extend(cloud.iter().map(|p| (p - frame.centroid).dot(&axis)));
        percentile_extent(&mut along)
    });
    let size = |k: usize| extents[k].1 - extents[k].0;
    let (a, b, c) = (size(0), size(1), size(2));
    let (axis_k, length, diameter) = if a >= ELONGATED * b {
        (0, a, 0.5 * (b + c))
    } else {
        (2, c, 0.5 * (a + b))
    };
    let centre = frame.centroid
        + frame
            .axes
            .iter()
            .zip(&extents)
            .map(|(axis, (lo, hi))| axis * (0.5 * (lo + hi)))
            .sum::<Vector3<f64>>();
    CylinderFit {
        diameter_mm: diameter,
        length_mm: length,
        axis: frame.axes[axis_k].into(),
        centre: centre.into(),
        rms_mm,
        inlier_fraction,
        arc_degrees,
        method: FitMethod::Approximation,
    }
}
