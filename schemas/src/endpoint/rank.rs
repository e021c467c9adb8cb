//! `P/rank`: candidate initial grasps ranked for a task.

use super::plan::{WirePlan, read_plan, write_plan};
use crate::contract::{Call, Endpoint};
use crate::layout::TypeLayout;
use crate::decode::{check_header, grasp, object};
use crate::codes::{MAX_CANDIDATES, field, method};
use crate::header::{RequestHeader, ResponseHeader, headed};
use crate::rejection::{BadResponse, Refusal, Rejection, probability};
use bytemuck::{Pod, Zeroable};
use iceoryx2::prelude::ZeroCopySend;
use inhand_policies::{
    Candidate, CatalogSize, DEFAULT_QUALITY_THRESHOLD, GraspId, MergeMethod, ObjectId, Plan, RankError,
    RankRequest, RankedCandidate,
};

/// One candidate initial grasp.
#[derive(Debug, Clone, Copy, PartialEq, Default, ZeroCopySend, Pod, Zeroable)]
#[type_name("inhand.WireCandidate.v1")]
#[repr(C)]
pub struct WireCandidate {
    /// Grasp id (1-33).
    pub grasp: u32,
    /// 1 when `quality` is given, 0 when not.
    pub has_quality: u32,
    /// Grasp quality in [0, 1].
    pub quality: f64,
    /// The caller's id, echoed.
    pub id: u64,
    /// 1 when `id` is given, 0 when not.
    pub has_id: u32,
    /// 0.
    pub _reserved: u32,
}

impl From<&Candidate> for WireCandidate {
    fn from(c: &Candidate) -> WireCandidate {
        WireCandidate {
            grasp: u32::from(c.grasp.get()),
            has_quality: u32::from(c.quality.is_some()),
            quality: c.quality.unwrap_or(0.0),
            id: c.id.unwrap_or(0),
            has_id: u32::from(c.id.is_some()),
            _reserved: 0,
        }
    }
}

/// Rank candidate initial grasps for a task.
#[derive(Debug, Clone, Copy, PartialEq, ZeroCopySend, Pod, Zeroable)]
#[type_name("inhand.RankRequest.v1")]
#[repr(C)]
pub struct WireRankRequest {
    /// Version and sequence.
    pub header: RequestHeader,
    /// Object class index.
    pub object: u32,
    /// Task grasp id.
    pub task: u32,
    /// A [`method`] code.
    pub method: u32,
    /// Entries used in `candidates`.
    pub candidate_count: u32,
    /// The method's threshold or weight, in [0, 1].
    pub parameter: f64,
    /// The candidates.
    pub candidates: [WireCandidate; MAX_CANDIDATES],
}

impl Default for WireRankRequest {
    fn default() -> Self {
        WireRankRequest {
            header: RequestHeader::new(0),
            method: method::QUALITY_FIRST,
            parameter: DEFAULT_QUALITY_THRESHOLD,
            ..Zeroable::zeroed()
        }
    }
}

/// One ranked candidate.
#[derive(Debug, Clone, Copy, PartialEq, ZeroCopySend, Pod, Zeroable)]
#[type_name("inhand.WireRanked.v2")]
#[repr(C)]
pub struct WireRanked {
    /// The candidate as sent.
    pub candidate: WireCandidate,
    /// Its position in the request.
    pub request_index: u32,
    /// 1 when it passed the method's threshold.
    pub selected: u32,
    /// Success probability of reaching the task grasp.
    pub relevance: f64,
    /// The merged score (weighted) or the relevance.
    pub score: f64,
    /// The sequence to the task grasp.
    pub plan: WirePlan,
}

/// The ranking, best first.
#[derive(Debug, Clone, Copy, PartialEq, ZeroCopySend, Pod, Zeroable)]
#[type_name("inhand.RankResponse.v2")]
#[repr(C)]
pub struct WireRankResponse {
    /// Sequence, generation, status.
    pub header: ResponseHeader,
    /// Entries used in `ranked`.
    pub count: u32,
    /// 0.
    pub _reserved: u32,
    /// Best first.
    pub ranked: [WireRanked; MAX_CANDIDATES],
}

headed!(WireRequest, RequestHeader: WireRankRequest);
headed!(WireResponse, ResponseHeader: WireRankResponse);

/// Ranking candidate initial grasps.
#[derive(Debug, Clone, Copy)]
pub struct RankEndpoint;

impl Endpoint for RankEndpoint {
    fn layouts() -> Vec<TypeLayout> {
        vec![
            crate::wire_layout!(WireRankRequest { header, object, task, method, candidate_count, parameter, candidates }),
            crate::wire_layout!(WireCandidate { grasp, has_quality, quality, id, has_id, _reserved }),
            crate::wire_layout!(WireRankResponse { header, count, _reserved, ranked }),
            crate::wire_layout!(WireRanked { candidate, request_index, selected, relevance, score, plan }),
        ]
    }
    type Request = WireRankRequest;
    type Response = WireRankResponse;
    const SUFFIX: &'static str = "rank";
    const KIND: u32 = 2;
    const NAME: &'static str = "rank";
}

/// A ranking request as the daemon decoded it (structure checked).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RankQuery {
    /// Object class.
    pub object: ObjectId,
    /// Task grasp.
    pub task: GraspId,
    /// Merge method with its parameter.
    pub method: MergeMethod,
    candidates: [Candidate; MAX_CANDIDATES],
    count: usize,
}

impl RankQuery {
    /// The core's request.
    pub fn request(&self) -> RankRequest<'_> {
        RankRequest {
            object: self.object,
            task: self.task,
            candidates: &self.candidates[..self.count],
            method: self.method,
        }
    }
}

/// Decodes a ranking request, checking its structure: version and reserved words, the
/// method code, the count within the array, flags that are 0 or 1, grasp ids.
///
/// # Real-time
/// No allocation: fixed arrays.
pub fn decode(request: &WireRankRequest) -> Result<RankQuery, Rejection> {
    check_header(&request.header)?;
    let p = request.parameter;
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
    let task = grasp(request.task, field::TO, 0)?;
    let mut query = RankQuery {
        object: object(request.object)?,
        task,
        method,
        candidates: [Candidate {
            grasp: task,
            quality: None,
            id: None,
        }; MAX_CANDIDATES],
        count,
    };
    for (i, c) in request.candidates[..count].iter().enumerate() {
        if c._reserved != 0 {
            return Err(Rejection::invalid(field::RESERVED, i));
        }
        let quality = match c.has_quality {
            0 => None,
            1 => Some(c.quality),
            _ => return Err(Rejection::invalid(field::CANDIDATE_QUALITY, i)),
        };
        let id = match c.has_id {
            0 => None,
            1 => Some(c.id),
            _ => return Err(Rejection::invalid(field::CANDIDATE_ID, i)),
        };
        query.candidates[i] = Candidate {
            grasp: grasp(c.grasp, field::CANDIDATE_GRASP, i)?,
            quality,
            id,
        };
    }
    Ok(query)
}

impl From<RankError> for Rejection {
    fn from(e: RankError) -> Rejection {
        match e {
            RankError::Object(_) => Rejection::invalid(field::OBJECT, 0),
            RankError::Task(_) => Rejection::invalid(field::TO, 0),
            RankError::CandidateGrasp { index, .. } => Rejection::invalid(field::CANDIDATE_GRASP, index),
            RankError::Quality { index, .. } => Rejection::invalid(field::CANDIDATE_QUALITY, index),
            RankError::Parameter { .. } => Rejection::invalid(field::PARAMETER, 0),
            RankError::TooMany(_) => Rejection::capacity(field::CANDIDATE_COUNT),
            RankError::Empty => Rejection::invalid(field::CANDIDATE_COUNT, 0),
        }
    }
}

/// Writes a ranking, best first, with each entry's sequence from `plan_of` (the
/// planner's [`inhand_policies::Planner::ranked_plan`]). A plan is a function of the
/// candidate's grasp (the sequence from it to the task), so `plan_of` is called once
/// per distinct grasp and its wire plan copied to the other candidates of that grasp.
///
/// # Real-time
/// No allocation: each plan built once, on the stack, and written in place.
pub fn write_ranking(
    ranked: &[RankedCandidate],
    mut plan_of: impl FnMut(&RankedCandidate) -> Plan,
    out: &mut WireRankResponse,
) {
    // The entry holding each grasp's wire plan (u8::MAX: none yet).
    let mut written = [u8::MAX; 256];
    for (k, r) in ranked.iter().enumerate().take(MAX_CANDIDATES) {
        let slot = &mut out.ranked[k];
        slot.candidate = WireCandidate::from(&r.candidate);
        slot.request_index = r.index as u32;
        slot.selected = u32::from(r.selected);
        slot.relevance = r.relevance;
        slot.score = r.score;
        let first = &mut written[usize::from(r.candidate.grasp.get())];
        if *first == u8::MAX {
            *first = k as u8;
            write_plan(&plan_of(r), &mut slot.plan);
        } else {
            out.ranked[k].plan = out.ranked[usize::from(*first)].plan;
        }
    }
    out.count = ranked.len().min(MAX_CANDIDATES) as u32;
}

/// A ranking, best first, with each candidate's sequence to the task.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Ranking {
    count: usize,
    ranked: [RankedCandidate; MAX_CANDIDATES],
    plans: [Plan; MAX_CANDIDATES],
}

impl Ranking {
    /// The ranked candidates, best first.
    pub fn ranked(&self) -> &[RankedCandidate] {
        &self.ranked[..self.count]
    }

    /// The sequence from each ranked candidate's grasp to the task, in the order of
    /// [`Ranking::ranked`]: its probability is the candidate's relevance (up to
    /// rounding in the last bits: the relevance is V*, the plan's product is taken
    /// first step to last).
    pub fn plans(&self) -> &[Plan] {
        &self.plans[..self.count]
    }
}

impl Call for RankEndpoint {
    type Args<'a> = RankRequest<'a>;
    type Output = Ranking;

    fn precheck(args: &RankRequest<'_>, size: CatalogSize) -> Result<(), Refusal> {
        if args.candidates.len() > MAX_CANDIDATES {
            return args.check(size).map_err(Refusal::Rank);
        }
        Ok(())
    }

    fn fill(args: &RankRequest<'_>, r: &mut WireRankRequest) {
        let (code, parameter) = match args.method {
            MergeMethod::QualityFirst { threshold } => (method::QUALITY_FIRST, threshold),
            MergeMethod::RelevanceFirst { threshold } => (method::RELEVANCE_FIRST, threshold),
            MergeMethod::Weighted { quality_weight } => (method::WEIGHTED, quality_weight),
        };
        r.object = args.object.0;
        r.task = u32::from(args.task.get());
        r.method = code;
        r.parameter = parameter;
        r.candidate_count = args.candidates.len() as u32;
        for (slot, c) in r.candidates.iter_mut().zip(args.candidates) {
            *slot = WireCandidate::from(c);
        }
    }

    fn read(args: &RankRequest<'_>, r: &WireRankResponse) -> Result<Ranking, BadResponse> {
        let n = r.count as usize;
        if n != args.candidates.len() {
            return Err(BadResponse(
                "ranking has another number of entries than candidates",
            ));
        }
        let mut out = Ranking {
            count: n,
            ranked: [RankedCandidate::EMPTY; MAX_CANDIDATES],
            plans: [Plan::UNREACHABLE; MAX_CANDIDATES],
        };
        // Candidates of one grasp carry the same plan (see `write_ranking`): a wire plan
        // byte for byte the one decoded before for that grasp is not decoded again.
        let mut decoded = [u8::MAX; 256];
        for (k, w) in r.ranked[..n].iter().enumerate() {
            let index = w.request_index as usize;
            if index >= n || w.selected > 1 || !probability(w.relevance) || !w.score.is_finite() {
                return Err(BadResponse("ranked entry out of range"));
            }
            let candidate = args.candidates[index];
            out.ranked[k] = RankedCandidate {
                candidate,
                index,
                relevance: w.relevance,
                selected: w.selected == 1,
                score: w.score,
            };
            let earlier = &mut decoded[usize::from(candidate.grasp.get())];
            let j = usize::from(*earlier);
            out.plans[k] = if j < k && bytemuck::bytes_of(&r.ranked[j].plan) == bytemuck::bytes_of(&w.plan) {
                out.plans[j]
            } else {
                *earlier = k as u8;
                read_plan(&w.plan)?
            };
        }
        Ok(out)
    }

    fn refusal(args: &RankRequest<'_>, rejection: Rejection, size: CatalogSize) -> Refusal {
        Refusal::matching(rejection, args.check(size).err())
    }
}
