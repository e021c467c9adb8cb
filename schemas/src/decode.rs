//! Daemon side: requests from shared memory to validated core values.
//!
//! Every function takes a *copy* of the request (the peer may keep writing the shared
//! memory while we read it) and checks every field, answering which one was bad.

use crate::wire::*;
use inhand_policies::{
    Candidate, Demonstration, DemonstrationError, GraspId, MAX_HORIZON, MergeMethod, ObjectId, Outcome,
    Planner,
};

/// Why a request was refused: a status and the field (and list position) at fault.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Rejection {
    /// A [`status`] code other than OK.
    pub status: u32,
    /// A [`field`] code.
    pub field: u32,
    /// Position in a list field, else 0.
    pub index: u32,
}

impl Rejection {
    /// An INVALID_FIELD rejection.
    pub fn invalid(field: u32, index: usize) -> Rejection {
        Rejection {
            status: status::INVALID_FIELD,
            field,
            index: index as u32,
        }
    }

    /// A verdict about no field in particular: OK, busy, shutting down, storage failed.
    pub fn status(status: u32) -> Rejection {
        Rejection {
            status,
            field: field::NONE,
            index: 0,
        }
    }

    fn capacity(field: u32) -> Rejection {
        Rejection {
            status: status::CAPACITY_EXCEEDED,
            field,
            index: 0,
        }
    }
}

/// Checks the schema version and the reserved word.
pub fn header(h: &RequestHeader) -> Result<(), Rejection> {
    if h.version != SCHEMA_VERSION {
        return Err(Rejection {
            status: status::UNSUPPORTED_VERSION,
            field: field::VERSION,
            index: 0,
        });
    }
    if h._reserved != 0 {
        return Err(Rejection::invalid(field::RESERVED, 0));
    }
    Ok(())
}

fn object(planner: &Planner, value: u32) -> Result<ObjectId, Rejection> {
    match u8::try_from(value) {
        Ok(v) if (v as usize) < planner.objects().len() => Ok(ObjectId(v)),
        _ => Err(Rejection::invalid(field::OBJECT, 0)),
    }
}

fn grasp(planner: &Planner, value: u32, field: u32, index: usize) -> Result<GraspId, Rejection> {
    match u8::try_from(value) {
        Ok(v) if GraspId::new(v).is_ok_and(|g| planner.taxonomy().grasp(g).is_some()) => {
            GraspId::new(v).map_err(|_| Rejection::invalid(field, index))
        }
        _ => Err(Rejection::invalid(field, index)),
    }
}

/// A validated plan request.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PlanQuery {
    /// Object class.
    pub object: ObjectId,
    /// Current grasp.
    pub from: GraspId,
    /// Task grasp.
    pub to: GraspId,
    /// `None` for the daemon's horizon.
    pub horizon: Option<usize>,
    /// 0 for the plan only.
    pub alternatives: usize,
    /// `excluded[..excluded_count]`.
    pub excluded: [(GraspId, GraspId); MAX_EXCLUDED],
    /// Entries used in `excluded`.
    pub excluded_count: usize,
    /// `avoided[..avoided_count]`.
    pub avoided: [GraspId; MAX_AVOIDED],
    /// Entries used in `avoided`.
    pub avoided_count: usize,
    /// Follow the demonstrated policy instead of the model's.
    pub demonstrated: bool,
}

/// Validates a plan request.
///
/// # Real-time
/// No allocation: fixed arrays.
pub fn plan(request: &PlanRequest, planner: &Planner) -> Result<PlanQuery, Rejection> {
    header(&request.header)?;
    let demonstrated = match request.policy {
        policy::MODEL => false,
        policy::DEMONSTRATED => true,
        _ => return Err(Rejection::invalid(field::POLICY, 0)),
    };
    let object = object(planner, request.object)?;
    let from = grasp(planner, request.from, field::FROM, 0)?;
    let to = grasp(planner, request.to, field::TO, 0)?;
    let horizon = match request.horizon as usize {
        0 => None,
        h if h <= MAX_HORIZON => Some(h),
        _ => return Err(Rejection::invalid(field::HORIZON, 0)),
    };
    let alternatives = request.alternatives as usize;
    if alternatives > MAX_ALTERNATIVES {
        return Err(Rejection::capacity(field::ALTERNATIVES));
    }
    if demonstrated && alternatives > 0 {
        // A greedy walk has one sequence; ranked alternatives are the model's.
        return Err(Rejection::invalid(field::POLICY, 0));
    }
    let excluded_count = request.excluded_count as usize;
    if excluded_count > MAX_EXCLUDED {
        return Err(Rejection::capacity(field::EXCLUDED_COUNT));
    }
    let avoided_count = request.avoided_count as usize;
    if avoided_count > MAX_AVOIDED {
        return Err(Rejection::capacity(field::AVOIDED_COUNT));
    }
    let mut excluded = [(inhand_policies::grasp_id!(1), inhand_policies::grasp_id!(1)); MAX_EXCLUDED];
    for (i, [a, b]) in request.excluded[..excluded_count].iter().enumerate() {
        let pair = (
            grasp(planner, *a, field::EXCLUDED, i)?,
            grasp(planner, *b, field::EXCLUDED, i)?,
        );
        if pair.0 == pair.1 {
            return Err(Rejection::invalid(field::EXCLUDED, i));
        }
        excluded[i] = pair;
    }
    let mut avoided = [inhand_policies::grasp_id!(1); MAX_AVOIDED];
    for (i, g) in request.avoided[..avoided_count].iter().enumerate() {
        avoided[i] = grasp(planner, *g, field::AVOIDED, i)?;
        if avoided[i] == to && from != to {
            return Err(Rejection::invalid(field::AVOIDED, i));
        }
    }
    Ok(PlanQuery {
        object,
        from,
        to,
        horizon,
        alternatives,
        excluded,
        excluded_count,
        avoided,
        avoided_count,
        demonstrated,
    })
}

/// A validated ranking request.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RankQuery {
    /// Object class.
    pub object: ObjectId,
    /// Task grasp.
    pub task: GraspId,
    /// Merge method with its parameter.
    pub method: MergeMethod,
    /// `candidates[..count]`.
    pub candidates: [Candidate; MAX_CANDIDATES],
    /// Entries used.
    pub count: usize,
}

/// Validates a ranking request.
///
/// # Real-time
/// No allocation: fixed arrays.
pub fn rank(request: &RankRequest, planner: &Planner) -> Result<RankQuery, Rejection> {
    header(&request.header)?;
    let object = object(planner, request.object)?;
    let task = grasp(planner, request.task, field::TO, 0)?;
    let p = request.parameter;
    // Written so that NaN fails.
    if !(0.0..=1.0).contains(&p) {
        return Err(Rejection::invalid(field::PARAMETER, 0));
    }
    let method = match request.method {
        method::QUALITY_FIRST => MergeMethod::QualityFirst { threshold: p },
        method::RELEVANCE_FIRST => MergeMethod::RelevanceFirst { threshold: p },
        method::WEIGHTED => MergeMethod::Weighted { quality_weight: p },
        _ => return Err(Rejection::invalid(field::METHOD, 0)),
    };
    let count = request.candidate_count as usize;
    if count > MAX_CANDIDATES {
        return Err(Rejection::capacity(field::CANDIDATE_COUNT));
    }
    if count == 0 {
        return Err(Rejection::invalid(field::CANDIDATE_COUNT, 0));
    }
    let mut candidates = [Candidate {
        grasp: inhand_policies::grasp_id!(1),
        quality: None,
        id: None,
    }; MAX_CANDIDATES];
    for (i, c) in request.candidates[..count].iter().enumerate() {
        if c._reserved != 0 {
            return Err(Rejection::invalid(field::RESERVED, i));
        }
        let quality = match c.has_quality {
            0 => None,
            1 if (0.0..=1.0).contains(&c.quality) => Some(c.quality),
            _ => return Err(Rejection::invalid(field::CANDIDATE_QUALITY, i)),
        };
        let id = match c.has_id {
            0 => None,
            1 => Some(c.id),
            _ => return Err(Rejection::invalid(field::CANDIDATE_ID, i)),
        };
        candidates[i] = Candidate {
            grasp: grasp(planner, c.grasp, field::CANDIDATE_GRASP, i)?,
            quality,
            id,
        };
    }
    Ok(RankQuery {
        object,
        task,
        method,
        candidates,
        count,
    })
}

/// Validates a classification request: (diameter, length) in mm.
pub fn classify(request: &ClassifyRequest) -> Result<(f64, f64), Rejection> {
    header(&request.header)?;
    let valid = |x: f64| x > 0.0 && x <= 10_000.0;
    if !valid(request.diameter_mm) {
        return Err(Rejection::invalid(field::DIAMETER, 0));
    }
    if !valid(request.length_mm) {
        return Err(Rejection::invalid(field::LENGTH, 0));
    }
    Ok((request.diameter_mm, request.length_mm))
}

/// Validates an outcome event.
pub fn outcome(request: &OutcomeRequest, planner: &Planner) -> Result<Outcome, Rejection> {
    header(&request.header)?;
    let object = object(planner, request.object)?;
    let from = grasp(planner, request.from, field::FROM, 0)?;
    let to = grasp(planner, request.to, field::TO, 0)?;
    if from == to {
        return Err(Rejection::invalid(field::TO, 0));
    }
    let success = match request.success {
        0 => false,
        1 => true,
        _ => return Err(Rejection::invalid(field::SUCCESS, 0)),
    };
    Ok(Outcome {
        object,
        from,
        to,
        success,
    })
}

/// Validates a demonstration event.
///
/// # Real-time
/// No allocation: a fixed array.
pub fn demonstration(request: &DemonstrationRequest, planner: &Planner) -> Result<Demonstration, Rejection> {
    header(&request.header)?;
    if request._reserved != 0 {
        return Err(Rejection::invalid(field::RESERVED, 0));
    }
    let object = object(planner, request.object)?;
    let len = request.grasp_count as usize;
    if len > MAX_PLAN_GRASPS {
        return Err(Rejection::capacity(field::GRASP_COUNT));
    }
    if len < 2 {
        return Err(Rejection::invalid(field::GRASP_COUNT, 0));
    }
    let mut grasps = [inhand_policies::grasp_id!(1); MAX_PLAN_GRASPS];
    for (i, g) in request.grasps[..len].iter().enumerate() {
        grasps[i] = grasp(planner, *g, field::GRASPS, i)?;
    }
    let rejection = |e: DemonstrationError| match e {
        DemonstrationError::Grasp { index, .. }
        | DemonstrationError::Repeated { index, .. }
        | DemonstrationError::TaskBeforeEnd { index, .. } => Rejection::invalid(field::GRASPS, index),
        DemonstrationError::Object(_) => Rejection::invalid(field::OBJECT, 0),
        DemonstrationError::Length { .. } | DemonstrationError::Count => {
            Rejection::invalid(field::GRASP_COUNT, 0)
        }
    };
    let d = Demonstration::new(object, &grasps[..len]).map_err(rejection)?;
    planner
        .check_demonstration(object, d.sequence())
        .map_err(rejection)?;
    Ok(d)
}

/// Validates a request for an object's demonstration counts.
pub fn demonstrations(request: &DemonstrationsRequest, planner: &Planner) -> Result<ObjectId, Rejection> {
    header(&request.header)?;
    if request._reserved != 0 {
        return Err(Rejection::invalid(field::RESERVED, 0));
    }
    object(planner, request.object)
}
