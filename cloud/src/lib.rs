//! # inhand-cloud: from a depth camera's point cloud to an object class
//!
//! The planner needs an object class, and the thesis gets it from the object's
//! cylinder approximation (diameter and length, Table 4.4, naive Bayes). A robot has a
//! segmented point cloud instead; this crate fits the cylinder ([`fit_cylinder`]) and
//! hands its dimensions to the planner's classifier ([`classify_cloud`]).
//!
//! Why it is shaped this way:
//! - **Pure and in its own crate.** No I/O, no transport (files are parsed from their
//!   bytes, [`read_points`]: PLY, PCD, XYZ): the CLI and the daemon call
//!   the same function on points they read or received, so both answer alike; the
//!   planning core and a controller that never sees a cloud do not compile the
//!   geometry.
//! - **Robust to what a camera gives.** RANSAC on pairs of oriented points (two
//!   surface normals span a plane perpendicular to a cylinder's axis) and on the
//!   cloud's principal axes (which a thin object's normals, swamped by noise, cannot
//!   find), scored on a subsample; then Gauss-Newton over every inlier with an
//!   analytic Jacobian. One side visible, noise, a fifth of the points outliers and any
//!   orientation are the cases the tests measure ([`synthetic`] makes them).
//! - **Every answer says how well a cylinder fits** (RMS residual, inlier fraction),
//!   and a shape a cylinder does not fit gets the thesis's approximation instead
//!   ([`approximate`]), saying so.
//!
//! Dependencies: `nalgebra` (the 3x3 eigen decompositions and the 5x5 normal
//! equations), `rand` (RANSAC's samples, seeded so a fit is reproducible; and
//! `rand_distr` for the synthetic clouds' noise), `thiserror` (errors),
//! `inhand-policies` (the classifier).

#![warn(missing_docs)]

mod approximate;
mod fit;
mod formats;
pub mod synthetic;

pub use approximate::approximate;
pub use fit::{FitOptions, classify_cloud, fit_cylinder};
pub use formats::{ReadError, read_points};
/// The cloud's check, errors and fit type live in the planner, so a client refuses a
/// cloud in the fit's words and reads a fit without compiling the geometry.
pub use inhand_policies::{
    CloudError, CylinderFit, FitMethod, MAX_CLOUD_POINTS, MIN_CLOUD_POINTS, MIN_SPAN_MM, check_cloud,
    cloud_span,
};
