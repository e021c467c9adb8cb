//! What a point cloud must be to be fitted: the check and the errors shared by the fit
//! (`inhand-cloud`), the daemon that runs it and the clients that send clouds, so all
//! refuse a cloud in the same words. The geometry itself is not here: a controller
//! that links the planner does not compile it.

use crate::objects::ClassifyError;

/// Most points a cloud may have (what the daemon's classify-cloud service carries).
pub const MAX_CLOUD_POINTS: usize = 65_536;
/// Fewest points a cylinder is fitted to.
pub const MIN_CLOUD_POINTS: usize = 20;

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
