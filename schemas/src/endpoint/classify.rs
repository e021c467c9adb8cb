//! `P/classify`: the naive Bayes object class of a cylinder.

use crate::contract::{Call, Endpoint};
use crate::layout::TypeLayout;
use crate::decode::{check_header};
use crate::codes::{MAX_CLASSES, field};
use crate::header::{RequestHeader, ResponseHeader, headed};
use crate::rejection::{BadResponse, Refusal, Rejection, probability};
use bytemuck::{Pod, Zeroable};
use iceoryx2::prelude::ZeroCopySend;
use inhand_policies::{
    CatalogSize, ClassId, Classification, ClassifyError, MAX_OBJECT_CLASSES, check_cylinder,
};

/// Classify a cylinder.
#[derive(Debug, Clone, Copy, PartialEq, Default, ZeroCopySend, Pod, Zeroable)]
#[type_name("inhand.ClassifyRequest.v1")]
#[repr(C)]
pub struct WireClassifyRequest {
    /// Version and sequence.
    pub header: RequestHeader,
    /// Diameter, mm, in (0, 10000].
    pub diameter_mm: f64,
    /// Length, mm, in (0, 10000].
    pub length_mm: f64,
}

/// The class and the posterior.
#[derive(Debug, Clone, Copy, PartialEq, Default, ZeroCopySend, Pod, Zeroable)]
#[type_name("inhand.ClassifyResponse.v1")]
#[repr(C)]
pub struct WireClassifyResponse {
    /// Sequence, generation, status.
    pub header: ResponseHeader,
    /// The most probable class index.
    pub class: u32,
    /// Entries used in `posterior`.
    pub class_count: u32,
    /// Posterior per class index.
    pub posterior: [f64; MAX_CLASSES],
}

headed!(WireRequest, RequestHeader: WireClassifyRequest);
headed!(WireResponse, ResponseHeader: WireClassifyResponse);

/// Object classification.
#[derive(Debug, Clone, Copy)]
pub struct ClassifyEndpoint;

impl Endpoint for ClassifyEndpoint {
    fn layouts() -> Vec<TypeLayout> {
        vec![
            crate::wire_layout!(WireClassifyRequest { header, diameter_mm, length_mm }),
            crate::wire_layout!(WireClassifyResponse { header, class, class_count, posterior }),
        ]
    }
    type Request = WireClassifyRequest;
    type Response = WireClassifyResponse;
    const SUFFIX: &'static str = "classify";
    const KIND: u32 = 3;
    const NAME: &'static str = "classify";
}

/// Decodes a classification request: (diameter, length) in mm, the header checked
/// (the dimensions are the catalog's to judge).
pub fn decode(request: &WireClassifyRequest) -> Result<(f64, f64), Rejection> {
    check_header(&request.header)?;
    Ok((request.diameter_mm, request.length_mm))
}

impl From<ClassifyError> for Rejection {
    fn from(e: ClassifyError) -> Rejection {
        match e {
            ClassifyError::Diameter(_) => Rejection::invalid(field::DIAMETER, 0),
            ClassifyError::Length(_) => Rejection::invalid(field::LENGTH, 0),
        }
    }
}

/// Writes a classification.
///
/// # Real-time
/// No allocation.
pub fn write_classification(c: &Classification, out: &mut WireClassifyResponse) {
    out.class = u32::from(c.class.0);
    let count = c.count.min(MAX_CLASSES);
    out.class_count = count as u32;
    out.posterior[..count].copy_from_slice(&c.posterior[..count]);
}

/// A cylinder's dimensions, in mm.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Cylinder {
    /// Diameter.
    pub diameter_mm: f64,
    /// Length.
    pub length_mm: f64,
}

impl Call for ClassifyEndpoint {
    type Args<'a> = Cylinder;
    type Output = Classification;

    fn fill(args: &Cylinder, r: &mut WireClassifyRequest) {
        r.diameter_mm = args.diameter_mm;
        r.length_mm = args.length_mm;
    }

    fn read(_: &Cylinder, r: &WireClassifyResponse) -> Result<Classification, BadResponse> {
        let count = r.class_count as usize;
        if count == 0 || count > MAX_CLASSES || r.class as usize >= count {
            return Err(BadResponse("classification out of range"));
        }
        if !r.posterior[..count].iter().all(|p| probability(*p)) {
            return Err(BadResponse("posterior outside [0, 1]"));
        }
        let mut posterior = [0.0; MAX_OBJECT_CLASSES];
        posterior[..count].copy_from_slice(&r.posterior[..count]);
        Ok(Classification {
            class: ClassId(r.class as u8),
            posterior,
            count,
        })
    }

    fn refusal(args: &Cylinder, rejection: Rejection, _: CatalogSize) -> Refusal {
        Refusal::matching(rejection, check_cylinder(args.diameter_mm, args.length_mm).err())
    }
}
