//! `P/classify-cloud`: a segmented point cloud (up to 65,536 points, x y z as f32,
//! mm), answered with its cylinder fit and object class. The client writes the points
//! straight into the loaned request; the daemon's worker thread fits them (milliseconds
//! for tens of thousands of points), off the request thread.
//!
//! The request is large (768 KiB of points), so the service takes few clients and one
//! request in flight each ([`ClassifyCloudEndpoint::max_clients`]).

use crate::contract::{Call, Endpoint};
use crate::layout::TypeLayout;
use crate::decode::{check_header};
use crate::codes::{MAX_CLASSES, field};
use crate::header::{RequestHeader, ResponseHeader, headed};
use crate::rejection::{BadResponse, Refusal, Rejection, probability};
use crate::settings::ServiceSettings;
use bytemuck::{Pod, Zeroable};
use iceoryx2::prelude::ZeroCopySend;
use inhand_policies::{
    CatalogSize, Classification, CloudError, CylinderFit, FitMethod, MAX_CLOUD_POINTS, MAX_OBJECT_CLASSES,
    MIN_SPAN_MM, ClassId, check_cloud, cloud_span,
};

/// A cloud to fit and classify.
#[derive(Debug, Clone, Copy, PartialEq, ZeroCopySend, Pod, Zeroable)]
#[type_name("inhand.ClassifyCloudRequest.v1")]
#[repr(C)]
pub struct WireClassifyCloudRequest {
    /// Version and sequence.
    pub header: RequestHeader,
    /// Points used in `points` (20..=65,536; more than the array cannot be sent).
    pub point_count: u32,
    /// 0.
    pub _reserved: u32,
    /// The points, mm: `points[..point_count]`, each finite.
    pub points: [[f32; 3]; MAX_CLOUD_POINTS],
}

/// A cloud's fit and class.
#[derive(Debug, Clone, Copy, PartialEq, ZeroCopySend, Pod, Zeroable)]
#[type_name("inhand.ClassifyCloudResponse.v1")]
#[repr(C)]
pub struct WireClassifyCloudResponse {
    /// Sequence, generation, status.
    pub header: ResponseHeader,
    /// The most probable class index.
    pub class: u32,
    /// Entries used in `posterior`.
    pub class_count: u32,
    /// 1: a cylinder was fitted; 2: none fits, the cylinder approximation of the
    /// cloud's extents (Table 4.4's rule).
    pub method: u32,
    /// 0.
    pub _reserved: u32,
    /// Diameter, mm.
    pub diameter_mm: f64,
    /// Length, mm.
    pub length_mm: f64,
    /// Unit axis.
    pub axis: [f64; 3],
    /// Centre, mm.
    pub centre_mm: [f64; 3],
    /// RMS distance of the best cylinder's inliers to it, mm.
    pub rms_mm: f64,
    /// Fraction of the points within its inlier band.
    pub inlier_fraction: f64,
    /// Degrees of its circumference the inliers cover.
    pub arc_degrees: f64,
    /// Posterior per class index.
    pub posterior: [f64; MAX_CLASSES],
}

headed!(WireRequest, RequestHeader: WireClassifyCloudRequest);
headed!(WireResponse, ResponseHeader: WireClassifyCloudResponse);

/// The cylinder fit and class of a point cloud.
#[derive(Debug, Clone, Copy)]
pub struct ClassifyCloudEndpoint;

impl Endpoint for ClassifyCloudEndpoint {
    fn layouts() -> Vec<TypeLayout> {
        vec![
            crate::wire_layout!(WireClassifyCloudRequest { header, point_count, _reserved, points }),
            crate::wire_layout!(WireClassifyCloudResponse { header, class, class_count, method, _reserved, diameter_mm, length_mm, axis, centre_mm, rms_mm, inlier_fraction, arc_degrees, posterior }),
        ]
    }
    type Request = WireClassifyCloudRequest;
    type Response = WireClassifyCloudResponse;
    const SUFFIX: &'static str = "classify-cloud";
    const KIND: u32 = 14;
    const NAME: &'static str = "classify-cloud";
    fn active_requests(_: ServiceSettings) -> usize {
        1
    }
    /// Each client port maps a 768 KiB request.
    fn max_clients(_: ServiceSettings) -> usize {
        8
    }
}

impl From<CloudError> for Rejection {
    fn from(e: CloudError) -> Rejection {
        match e {
            CloudError::TooMany(_) => Rejection::capacity(field::POINT_COUNT),
            CloudError::TooFew(_) => Rejection::invalid(field::POINT_COUNT, 0),
            CloudError::NotFinite { index, .. } => Rejection::invalid(field::POINTS, index),
            CloudError::Degenerate(_) => Rejection::invalid(field::POINTS, 0),
            CloudError::Classify(e) => e.into(),
        }
    }
}

/// The request's points, checked: the header, the reserved word, the count, every
/// point finite (a bad one named by its index), and that they span an object.
///
/// # Real-time
/// No allocation: one pass over the points, in shared memory.
pub fn decode(request: &WireClassifyCloudRequest) -> Result<&[[f32; 3]], Rejection> {
    check_header(&request.header)?;
    if request._reserved != 0 {
        return Err(Rejection::invalid(field::RESERVED, 0));
    }
    let count = request.point_count as usize;
    if count > MAX_CLOUD_POINTS {
        return Err(Rejection::capacity(field::POINT_COUNT));
    }
    let points = &request.points[..count];
    check_cloud(points)?;
    if cloud_span(points) < MIN_SPAN_MM {
        return Err(Rejection::invalid(field::POINTS, 0));
    }
    Ok(points)
}

/// Writes a fit and its class.
pub fn write_cloud_answer(fit: &CylinderFit, class: &Classification, out: &mut WireClassifyCloudResponse) {
    out.class = u32::from(class.class.0);
    out.class_count = class.count.min(MAX_CLASSES) as u32;
    out.posterior[..out.class_count as usize].copy_from_slice(&class.posterior[..out.class_count as usize]);
    out.method = match fit.method {
        FitMethod::Cylinder => 1,
        FitMethod::Approximation => 2,
    };
    out.diameter_mm = fit.diameter_mm;
    out.length_mm = fit.length_mm;
    out.axis = fit.axis;
    out.centre_mm = fit.centre;
    out.rms_mm = fit.rms_mm;
    out.inlier_fraction = fit.inlier_fraction;
    out.arc_degrees = fit.arc_degrees;
}

/// A cloud's fit and class, as a client reads them.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CloudClassification {
    /// The cylinder (or approximation) and how well a cylinder fitted.
    pub fit: CylinderFit,
    /// The class of its dimensions.
    pub classification: Classification,
}

/// Reads a cloud answer, checking every field.
pub fn read_cloud_answer(r: &WireClassifyCloudResponse) -> Result<CloudClassification, BadResponse> {
    let count = r.class_count as usize;
    if count == 0 || count > MAX_CLASSES || count > MAX_OBJECT_CLASSES || r.class as usize >= count {
        return Err(BadResponse("classification out of range"));
    }
    if !r.posterior[..count].iter().all(|p| probability(*p)) {
        return Err(BadResponse("posterior outside [0, 1]"));
    }
    let method = match r.method {
        1 => FitMethod::Cylinder,
        2 => FitMethod::Approximation,
        _ => return Err(BadResponse("fit method outside the contract")),
    };
    let finite = [r.diameter_mm, r.length_mm, r.rms_mm, r.arc_degrees]
        .iter()
        .chain(&r.axis)
        .chain(&r.centre_mm)
        .all(|x| x.is_finite());
    if !finite || !probability(r.inlier_fraction) || r._reserved != 0 {
        return Err(BadResponse("fit values outside the contract"));
    }
    let mut posterior = [0.0; MAX_OBJECT_CLASSES];
    posterior[..count].copy_from_slice(&r.posterior[..count]);
    Ok(CloudClassification {
        fit: CylinderFit {
            diameter_mm: r.diameter_mm,
            length_mm: r.length_mm,
            axis: r.axis,
            centre: r.centre_mm,
            rms_mm: r.rms_mm,
            inlier_fraction: r.inlier_fraction,
            arc_degrees: r.arc_degrees,
            method,
        },
        classification: Classification {
            class: ClassId(r.class as u8),
            posterior,
            count,
        },
    })
}

/// The core's words for what a cloud request is refused for, rebuilt from the points.
fn cloud_refusal(points: &[[f32; 3]]) -> Option<CloudError> {
    check_cloud(points).err().or_else(|| {
        let span = cloud_span(points);
        (span < MIN_SPAN_MM).then_some(CloudError::Degenerate(span))
    })
}

impl Call for ClassifyCloudEndpoint {
    type Args<'a> = &'a [[f32; 3]];
    type Output = CloudClassification;

    /// More points than the request holds are refused here, never truncated.
    fn precheck(points: &&[[f32; 3]], _: CatalogSize) -> Result<(), Refusal> {
        if points.len() > MAX_CLOUD_POINTS {
            return Err(Refusal::Cloud(CloudError::TooMany(points.len())));
        }
        Ok(())
    }

    /// Copies the points straight into the loaned request.
    fn fill(points: &&[[f32; 3]], r: &mut WireClassifyCloudRequest) {
        let n = points.len().min(MAX_CLOUD_POINTS);
        r.point_count = n as u32;
        r.points[..n].copy_from_slice(&points[..n]);
    }

    fn read(_: &&[[f32; 3]], r: &WireClassifyCloudResponse) -> Result<CloudClassification, BadResponse> {
        read_cloud_answer(r)
    }

    fn refusal(points: &&[[f32; 3]], rejection: Rejection, _: CatalogSize) -> Refusal {
        Refusal::matching(rejection, cloud_refusal(points))
    }
}
