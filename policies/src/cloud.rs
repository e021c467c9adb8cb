//! What a point cloud must be to be fitted: the check and the errors shared by the fit
//! (`inhand-cloud`), the daemon that runs it and the clients that send clouds, so all
//! refuse a cloud in the same words. The geometry itself is not here: a controller
//! that links the planner does not compile it.

use crate::objects::ClassifyError;

/// Most points a cloud may have (what the daemon's classify-cloud service carries).
pub const MAX_CLOUD_POINTS: usize = 65_536;
/// Fewest points a cylinder is fitted to.
pub const MIN_CLOUD_POINTS: usize = 20;

/// A cloud spanning less than this (its bounding box's diagonal, mm) is refused: no
/// object is that small, a cloud in metres read as millimetres is.
pub const MIN_SPAN_MM: f64 = 2.0;

/// How the dimensions were obtained.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum FitMethod {
    /// A cylinder fitted to the surface: its diameter and its extent along the axis.
    Cylinder,
    /// No cylinder fits (too few inliers, or too little of a circumference covered):
    /// the thesis's cylinder approximation of the cloud's extents (`inhand_cloud::approximate`).
    Approximation,
}

impl FitMethod {
    /// `"cylinder"` or `"approximation"`.
    pub fn name(self) -> &'static str {
        match self {
            FitMethod::Cylinder => "cylinder",
            FitMethod::Approximation => "approximation",
        }
    }
}

/// A cloud's cylinder, in the cloud's frame and units (mm).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CylinderFit {
    /// Diameter, mm.
    pub diameter_mm: f64,
    /// Length (extent along the axis), mm.
    pub length_mm: f64,
    /// Unit axis direction (its sign is arbitrary).
    pub axis: [f64; 3],
    /// The centre of the cylinder (on its axis, halfway along its length).
    pub centre: [f64; 3],
    /// RMS distance of the best cylinder's inliers to its surface, mm (also when the
    /// answer is the approximation: how well a cylinder fitted).
    pub rms_mm: f64,
    /// Fraction of the points within the inlier band of the best cylinder.
    pub inlier_fraction: f64,
    /// Degrees of the best cylinder's circumference its inliers cover.
    pub arc_degrees: f64,
    /// Which rule gave the dimensions.
    pub method: FitMethod,
}

/// Why a cloud cannot be fitted or classified.
#[derive(Debug, Clone, Copy, PartialEq, thiserror::Error)]
pub enum CloudError {
    /// A coordinate is NaN or infinite.
    #[error("point {index} is not finite: ({x}, {y}, {z})")]
    NotFinite {
        /// 0-based index of the point.
        index: usize,
        /// Its x.
        x: f32,
        /// Its y.
        y: f32,
        /// Its z.
        z: f32,
    },
    /// Too few points to fit a cylinder.
    #[error("{0} points: at least {MIN_CLOUD_POINTS} are needed to fit a cylinder")]
    TooFew(usize),
    /// More points than a cloud may have.
    #[error("{0} points: at most {MAX_CLOUD_POINTS} per cloud (subsample it first)")]
    TooMany(usize),
    /// The points span almost nothing (all in one place, or in metres read as mm).
    #[error(
        "the points span {0:.3} mm across: too small to fit an object (in metres? give millimetres: `inhand classify --units m` converts)"
    )]
    Degenerate(f64),
    /// The fitted dimensions are outside what the classifier accepts.
    #[error("{0}")]
    Classify(ClassifyError),
}

/// The diagonal of a cloud's bounding box, mm (0 for no points).
///
/// ```
/// assert_eq!(inhand_policies::cloud_span(&[[0.0, 0.0, 0.0], [3.0, 4.0, 0.0]]), 5.0);
/// ```
pub fn cloud_span(points: &[[f32; 3]]) -> f64 {
    let mut lo = [f64::INFINITY; 3];
    let mut hi = [f64::NEG_INFINITY; 3];
    for p in points {
        for k in 0..3 {
            lo[k] = lo[k].min(f64::from(p[k]));
            hi[k] = hi[k].max(f64::from(p[k]));
        }
    }
    if points.is_empty() {
        return 0.0;
    }
    (0..3).map(|k| (hi[k] - lo[k]).powi(2)).sum::<f64>().sqrt()
}

/// Checks a cloud's size and that every point is finite: what every fit refuses first.
///
/// # Real-time
/// No allocation: one pass over the points.
///
/// ```
/// use inhand_policies::{CloudError, check_cloud};
/// let mut points = vec![[1.0f32, 2.0, 3.0]; 30];
/// assert_eq!(check_cloud(&points), Ok(()));
/// points[7][1] = f32::NAN;
/// assert!(matches!(check_cloud(&points), Err(CloudError::NotFinite { index: 7, .. })));
/// assert_eq!(check_cloud(&points[..5]), Err(CloudError::TooFew(5)));
/// ```
pub fn check_cloud(points: &[[f32; 3]]) -> Result<(), CloudError> {
    if points.len() > MAX_CLOUD_POINTS {
        return Err(CloudError::TooMany(points.len()));
    }
    if let Some((index, p)) = points
        .iter()
        .enumerate()
        .find(|(_, p)| !p.iter().all(|c| c.is_finite()))
    {
        return Err(CloudError::NotFinite {
            index,
            x: p[0],
            y: p[1],
            z: p[2],
        });
    }
    if points.len() < MIN_CLOUD_POINTS {
        return Err(CloudError::TooFew(points.len()));
    }
    Ok(())
}
