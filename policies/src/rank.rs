//! Ranking candidate initial grasps by task relevance and grasp quality (5.2.2).

use crate::model::CatalogSize;
use crate::objects::ObjectId;
use crate::plan::Plan;
use crate::solver::probability_tie;
use crate::taxonomy::GraspId;
use std::cmp::Ordering;

/// Most candidates one ranking may hold.
pub const MAX_CANDIDATES: usize = 64;
/// Default quality threshold of [`MergeMethod::QualityFirst`].
pub const DEFAULT_QUALITY_THRESHOLD: f64 = 0.5;
/// Default relevance threshold of [`MergeMethod::RelevanceFirst`].
pub const DEFAULT_RELEVANCE_THRESHOLD: f64 = 0.1;
/// Default quality weight of [`MergeMethod::Weighted`].
pub const DEFAULT_QUALITY_WEIGHT: f64 = 0.5;

/// A candidate initial grasp from grasp synthesis.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Candidate {
    /// Its grasp type.
    pub grasp: GraspId,
    /// Grasp quality metric in [0, 1], if the synthesiser computed one.
    pub quality: Option<f64>,
    /// The caller's own id for the candidate, echoed back.
    pub id: Option<u64>,
}

/// How grasp quality and task relevance are merged (the three methods of 5.2.2).
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum MergeMethod {
    /// The seed's choice: candidates with quality >= threshold (or no quality given)
    /// first, ranked by relevance; then the others, ranked the same way.
    QualityFirst {
        /// Quality threshold in [0, 1].
        threshold: f64,
    },
    /// Candidates with relevance >= threshold first, ranked by quality; then the others.
    RelevanceFirst {
        /// Relevance threshold in [0, 1].
        threshold: f64,
    },
    /// Score = w * quality + (1 - w) * relevance (a missing quality counts 0).
    Weighted {
        /// Weight of quality, w in [0, 1].
        quality_weight: f64,
    },
}

impl Default for MergeMethod {
    fn default() -> Self {
        MergeMethod::QualityFirst {
            threshold: DEFAULT_QUALITY_THRESHOLD,
        }
    }
}

/// Why a ranking was refused.
#[derive(Debug, Clone, Copy, PartialEq, thiserror::Error)]
pub enum RankError {
    /// The object class index is unknown.
    #[error("object {0} is not a known object class")]
    Object(ObjectId),
    /// The task grasp is outside the taxonomy.
    #[error("task grasp {0} is not in the taxonomy")]
    Task(GraspId),
    /// A candidate's grasp is outside the taxonomy.
    #[error("candidate {index}: grasp {grasp} is not in the taxonomy")]
    CandidateGrasp {
        /// Position in the request.
        index: usize,
        /// The grasp given.
        grasp: GraspId,
    },
    /// A candidate's quality is not in [0, 1] (or is NaN).
    #[error("candidate {index}: quality {quality} is not a number in [0, 1]")]
    Quality {
        /// Position in the request.
        index: usize,
        /// The value given.
        quality: f64,
    },
    /// The method's parameter is not in [0, 1] (or is NaN).
    #[error("{name} {value} is not a number in [0, 1]")]
    Parameter {
        /// Which parameter.
        name: &'static str,
        /// The value given.
        value: f64,
    },
    /// More candidates than [`MAX_CANDIDATES`] or than the output can hold.
    #[error("{0} candidates; at most {max} per request", max = MAX_CANDIDATES)]
    TooMany(usize),
    /// No candidates.
    #[error("no candidates given")]
    Empty,
}

/// A ranking query: candidate initial grasps for reaching `task` on `object`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RankRequest<'a> {
    /// Object class.
    pub object: ObjectId,
    /// The task grasp.
    pub task: GraspId,
    /// The candidates (1 to [`MAX_CANDIDATES`]).
    pub candidates: &'a [Candidate],
    /// How quality and relevance merge.
    pub method: MergeMethod,
}

impl<'a> RankRequest<'a> {
    /// A request with the default merge method.
    pub fn new(object: ObjectId, task: GraspId, candidates: &'a [Candidate]) -> RankRequest<'a> {
        RankRequest {
            object,
            task,
            candidates,
            method: MergeMethod::default(),
        }
    }

    /// Checks the request against a catalog's size: what a planner refuses, in the
    /// order it looks (object, task, method, count, then each candidate).
    ///
    /// # Real-time
    /// No allocation.
    ///
    /// ```
    /// use inhand_policies::*;
    /// let size = CatalogSize { grasps: 33, objects: 9 };
    /// let candidates = [Candidate { grasp: grasp_id!(9), quality: Some(1.5), id: None }];
    /// let request = RankRequest::new(ObjectId(8), grasp_id!(8), &candidates);
    /// assert_eq!(request.check(size), Err(RankError::Quality { index: 0, quality: 1.5 }));
    /// ```
    pub fn check(&self, size: CatalogSize) -> Result<(), RankError> {
        if self.object.index() >= size.objects {
            return Err(RankError::Object(self.object));
        }
        if self.task.index() >= size.grasps {
            return Err(RankError::Task(self.task));
        }
        check_values(self.candidates, self.method)?;
        match self
            .candidates
            .iter()
            .enumerate()
            .find(|(_, c)| c.grasp.index() >= size.grasps)
        {
            Some((index, c)) => Err(RankError::CandidateGrasp {
                index,
                grasp: c.grasp,
            }),
            None => Ok(()),
        }
    }
}

/// What [`rank_candidates`] checks: the method's parameter, the count, the qualities.
fn check_values(candidates: &[Candidate], method: MergeMethod) -> Result<(), RankError> {
    method.validate()?;
    if candidates.is_empty() {
        return Err(RankError::Empty);
    }
    if candidates.len() > MAX_CANDIDATES {
        return Err(RankError::TooMany(candidates.len()));
    }
    for (index, c) in candidates.iter().enumerate() {
        if let Some(q) = c.quality
            && !(0.0..=1.0).contains(&q)
        {
            return Err(RankError::Quality { index, quality: q });
        }
    }
    Ok(())
}

/// One ranked candidate.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RankedCandidate {
    /// The candidate as given.
    pub candidate: Candidate,
    /// Position in the request.
    pub index: usize,
    /// Task relevance: success probability of reaching the task grasp.
    pub relevance: f64,
    /// Passed the method's threshold (always true for `Weighted`).
    pub selected: bool,
    /// The merged score for `Weighted`; the relevance otherwise.
    pub score: f64,
    /// The sequence from the candidate grasp to the task grasp.
    pub plan: Plan,
}

impl RankedCandidate {
    /// A placeholder for output arrays.
    pub const EMPTY: RankedCandidate = RankedCandidate {
        candidate: Candidate {
            grasp: crate::grasp_id!(1),
            quality: None,
            id: None,
        },
        index: 0,
        relevance: 0.0,
        selected: false,
        score: 0.0,
        plan: Plan::UNREACHABLE,
    };
}

impl MergeMethod {
    /// Checks the parameter is in [0, 1], written so that NaN fails.
    pub fn validate(self) -> Result<(), RankError> {
        let (name, value) = match self {
            MergeMethod::QualityFirst { threshold } => ("quality threshold", threshold),
            MergeMethod::RelevanceFirst { threshold } => ("relevance threshold", threshold),
            MergeMethod::Weighted { quality_weight } => ("quality weight", quality_weight),
        };
        if (0.0..=1.0).contains(&value) {
            Ok(())
        } else {
            Err(RankError::Parameter { name, value })
        }
    }
}

/// Gives every run of near-equal values (by `value`, descending) the run's first value
/// as its key: `keys[i]` for entry `i`. Sorts `order` by value on the way.
fn snap_ties(order: &mut [u8], value: impl Fn(usize) -> f64, keys: &mut [f64; MAX_CANDIDATES]) {
    order.sort_unstable_by(|&a, &b| value(usize::from(b)).total_cmp(&value(usize::from(a))));
    let mut head = f64::NAN;
    for &i in order.iter() {
        let v = value(usize::from(i));
        if !probability_tie(v, head) {
            head = v;
        }
        keys[usize::from(i)] = head;
    }
}

fn quality_desc(a: Option<f64>, b: Option<f64>) -> Ordering {
    match (a, b) {
        (Some(x), Some(y)) => y.partial_cmp(&x).unwrap_or(Ordering::Equal),
        (Some(_), None) => Ordering::Less,
        (None, Some(_)) => Ordering::Greater,
        (None, None) => Ordering::Equal,
    }
}

/// Ranks candidates given their plans to the task.
///
/// # Arguments
/// * `candidates` - up to [`MAX_CANDIDATES`], qualities in [0, 1].
/// * `plan_of` - the plan from a grasp to the task (the relevance is its probability).
/// * `method` - how quality and relevance merge.
/// * `out` - receives the ranking, best first, in `out[..candidates.len()]`.
///
/// Ties end in a fixed order: same grasp type by quality (missing last), then by grasp
/// id, then by request position, so the ranking is deterministic.
///
/// # Real-time
/// No allocation: an in-place unstable sort over `out`.
///
/// ```
/// use inhand_policies::*;
/// let plan = |g: GraspId| Plan::from_states(&[g.index() as u16], |_, _| 1.0).unwrap();
/// let candidates = [
///     Candidate { grasp: grasp_id!(9), quality: Some(0.7), id: None },
///     Candidate { grasp: grasp_id!(6), quality: Some(0.2), id: None },
/// ];
/// let mut slots = [RankedCandidate::EMPTY; 2];
/// let n = rank_candidates(&candidates, plan, MergeMethod::default(), &mut slots).unwrap();
/// assert_eq!(n, 2);
/// assert_eq!(slots[0].candidate.grasp, grasp_id!(9)); // 6 is below the quality threshold
/// ```
pub fn rank_candidates(
    candidates: &[Candidate],
    mut plan_of: impl FnMut(GraspId) -> Plan,
    method: MergeMethod,
    out: &mut [RankedCandidate],
) -> Result<usize, RankError> {
    check_values(candidates, method)?;
    if candidates.len() > out.len() {
        return Err(RankError::TooMany(candidates.len()));
    }
    for (index, (c, slot)) in candidates.iter().zip(out.iter_mut()).enumerate() {
        let plan = plan_of(c.grasp);
        let relevance = plan.probability();
        let (selected, score) = match method {
            MergeMethod::QualityFirst { threshold } => (c.quality.is_none_or(|q| q >= threshold), relevance),
            MergeMethod::RelevanceFirst { threshold } => (relevance >= threshold, relevance),
            MergeMethod::Weighted { quality_weight } => (
                true,
                quality_weight * c.quality.unwrap_or(0.0) + (1.0 - quality_weight) * relevance,
            ),
        };
        *slot = RankedCandidate {
            candidate: *c,
            index,
            relevance,
            selected,
            score,
            plan,
        };
    }
    // Sort indices, not the (large) entries, then move each entry once. Near-ties
    // (see [`probability_tie`]) are snapped to one key first, so the final comparison
    // is exact and its order total.
    let n = candidates.len();
    let ranked = &mut out[..n];
    let mut order = [0u8; MAX_CANDIDATES];
    for (i, o) in order.iter_mut().enumerate().take(n) {
        *o = i as u8;
    }
    let order = &mut order[..n];
    let mut relevance_key = [0.0f64; MAX_CANDIDATES];
    let mut score_key = [0.0f64; MAX_CANDIDATES];
    snap_ties(order, |i| ranked[i].relevance, &mut relevance_key);
    snap_ties(order, |i| ranked[i].score, &mut score_key);
    let desc = |a: f64, b: f64| b.total_cmp(&a);
    order.sort_unstable_by(|&x, &y| {
        let (a, b) = (&ranked[usize::from(x)], &ranked[usize::from(y)]);
        let (ra, rb) = (relevance_key[usize::from(x)], relevance_key[usize::from(y)]);
        let (sa, sb) = (score_key[usize::from(x)], score_key[usize::from(y)]);
        let primary = b.selected.cmp(&a.selected).then_with(|| match method {
            MergeMethod::QualityFirst { .. } => desc(ra, rb),
            MergeMethod::RelevanceFirst { .. } => {
                quality_desc(a.candidate.quality, b.candidate.quality).then_with(|| desc(ra, rb))
            }
            MergeMethod::Weighted { .. } => desc(sa, sb).then_with(|| desc(ra, rb)),
        });
        primary
            .then_with(|| quality_desc(a.candidate.quality, b.candidate.quality))
            .then_with(|| a.candidate.grasp.cmp(&b.candidate.grasp))
            .then_with(|| a.index.cmp(&b.index))
    });
    // Apply the permutation in place, cycle by cycle: entry k becomes old entry order[k].
    let mut done = 0u64;
    for start in 0..n {
        if done & (1 << start) != 0 {
            continue;
        }
        let first = ranked[start];
        let mut k = start;
        loop {
            done |= 1 << k;
            let source = usize::from(order[k]);
            if source == start {
                ranked[k] = first;
                break;
            }
            ranked[k] = ranked[source];
            k = source;
        }
    }
    Ok(candidates.len())
}
