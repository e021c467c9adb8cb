//! Ranking candidate initial grasps by task relevance and grasp quality (5.2.2).

use crate::model::CatalogSize;
use crate::objects::ObjectId;
use crate::solver::probability_tie;
use crate::taxonomy::GraspId;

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
    /// Task relevance: V*, the best success probability of reaching the task grasp
    /// from this one within the horizon (its plan's probability, up to rounding).
    pub relevance: f64,
    /// Passed the method's threshold (always true for `Weighted`).
    pub selected: bool,
    /// The merged score for `Weighted`; the relevance otherwise.
    pub score: f64,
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

/// The dense rank of every value among runs of near-equal values, highest first:
/// `ranks[i]` for entry `i` of `values` is 0 for the run of the highest value, 1 for
/// the next run, and so on, each run starting a new rank when a value is not a tie
/// (see [`probability_tie`]) of the run's first. Sorts (value bits, entry) pairs,
/// which order as the values do since every value is >= 0.
fn tie_ranks(values: &[f64], ranks: &mut [u8; MAX_CANDIDATES]) {
    let mut order = [0u128; MAX_CANDIDATES];
    for (i, (o, v)) in order.iter_mut().zip(values).enumerate() {
        *o = (u128::from((v + 0.0).to_bits()) << 64) | i as u128;
    }
    let order = &mut order[..values.len()];
    order.sort_unstable_by(|a, b| b.cmp(a));
    let (mut head, mut rank) = (f64::NAN, 0u8);
    for (k, &o) in order.iter().enumerate() {
        let i = o as u64 as usize;
        if !probability_tie(values[i], head) {
            head = values[i];
            rank = k as u8;
        }
        ranks[i] = rank;
    }
}

/// Sorts `keys` (at most [`MAX_CANDIDATES`], each below 2^(shift + 8)) ascending:
/// a counting sort on the 8 bits from `shift` up (the selected flag and a rank),
/// then each bucket, usually a few entries, sorted on its own.
fn bucket_sort(keys: &mut [u128], shift: u32) {
    let mut start = [0u8; 257];
    for &k in keys.iter() {
        start[(k >> shift) as usize + 1] += 1;
    }
    for b in 0..256 {
        start[b + 1] += start[b];
    }
    let mut next = start;
    let mut sorted = [0u128; MAX_CANDIDATES];
    for &k in keys.iter() {
        let b = (k >> shift) as usize;
        sorted[usize::from(next[b])] = k;
        next[b] += 1;
    }
    for b in 0..256 {
        let (lo, hi) = (usize::from(start[b]), usize::from(start[b + 1]));
        if hi - lo > 1 {
            sorted[lo..hi].sort_unstable();
        }
    }
    keys.copy_from_slice(&sorted[..keys.len()]);
}

/// Quality, best first and a missing one last, as an ascending key below 2^63
/// (qualities are in [0, 1], so their bits are below those of 2.0).
#[inline]
fn quality_key(q: Option<f64>) -> u128 {
    const TWO: u64 = 0x4000_0000_0000_0000;
    u128::from(q.map_or(TWO + 1, |q| TWO - (q + 0.0).to_bits()))
}

/// Ranks candidates given their task relevance.
///
/// # Arguments
/// * `candidates` - up to [`MAX_CANDIDATES`], qualities in [0, 1].
/// * `relevance_of` - the success probability of reaching the task from a grasp
///   (the probability of its plan: [`crate::Planner::rank`] gives the lookup walk's).
/// * `method` - how quality and relevance merge.
/// * `out` - receives the ranking, best first, in `out[..candidates.len()]`.
///
/// Ties end in a fixed order: same grasp type by quality (missing last), then by grasp
/// id, then by request position, so the ranking is deterministic.
///
/// # Real-time
/// No allocation: sorts of integer keys on the stack.
///
/// ```
/// use inhand_policies::*;
/// let candidates = [
///     Candidate { grasp: grasp_id!(9), quality: Some(0.7), id: None },
///     Candidate { grasp: grasp_id!(6), quality: Some(0.2), id: None },
/// ];
/// let mut slots = [RankedCandidate::EMPTY; 2];
/// let n = rank_candidates(&candidates, |_| 1.0, MergeMethod::default(), &mut slots).unwrap();
/// assert_eq!(n, 2);
/// assert_eq!(slots[0].candidate.grasp, grasp_id!(9)); // 6 is below the quality threshold
/// ```
pub fn rank_candidates(
    candidates: &[Candidate],
    mut relevance_of: impl FnMut(GraspId) -> f64,
    method: MergeMethod,
    out: &mut [RankedCandidate],
) -> Result<usize, RankError> {
    check_values(candidates, method)?;
    if candidates.len() > out.len() {
        return Err(RankError::TooMany(candidates.len()));
    }
    let n = candidates.len();
    let mut relevance = [0.0f64; MAX_CANDIDATES];
    let mut score = [0.0f64; MAX_CANDIDATES];
    let mut selected = [false; MAX_CANDIDATES];
    // Relevance is a function of the grasp: looked up, and ranked, once per grasp.
    let mut seen = [0u64; 4];
    let mut grasp_relevance = [0.0f64; MAX_CANDIDATES];
    let mut distinct = 0;
    let mut slot_of = [0u8; 256];
    for (i, c) in candidates.iter().enumerate() {
        let g = c.grasp.get();
        let (word, bit) = (usize::from(g / 64), 1u64 << (g % 64));
        if seen[word] & bit == 0 {
            seen[word] |= bit;
            grasp_relevance[distinct] = relevance_of(c.grasp);
            slot_of[usize::from(g)] = distinct as u8;
            distinct += 1;
        }
        let r = grasp_relevance[usize::from(slot_of[usize::from(g)])];
        (selected[i], score[i]) = match method {
            MergeMethod::QualityFirst { threshold } => (c.quality.is_none_or(|q| q >= threshold), r),
            MergeMethod::RelevanceFirst { threshold } => (r >= threshold, r),
            MergeMethod::Weighted { quality_weight } => (
                true,
                quality_weight * c.quality.unwrap_or(0.0) + (1.0 - quality_weight) * r,
            ),
        };
        relevance[i] = r;
    }
    // Near-ties (see [`probability_tie`]) share one rank, so the final comparison is
    // exact and its order total; then an entry's whole order fits in one integer:
    // selected flag, the method's ranks and quality, grasp id, position.
    // Runs of near-ties over the candidates' values are the runs over their distinct
    // values: a repeated value joins or starts a run exactly as its first copy does.
    let mut grasp_rank = [0u8; MAX_CANDIDATES];
    tie_ranks(&grasp_relevance[..distinct], &mut grasp_rank);
    let mut score_rank = [0u8; MAX_CANDIDATES];
    if matches!(method, MergeMethod::Weighted { .. }) {
        tie_ranks(&score[..n], &mut score_rank);
    }
    let mut keys = [0u128; MAX_CANDIDATES];
    for (i, (key, c)) in keys.iter_mut().zip(candidates).enumerate() {
        let unselected = u128::from(!selected[i]);
        let rank = grasp_rank[usize::from(slot_of[usize::from(c.grasp.get())])];
        let (r, q) = (u128::from(rank), quality_key(c.quality));
        let tail = (u128::from(c.grasp.get()) << 6) | i as u128;
        // Field widths: flag 1, ranks 6 each (at most 64 entries), quality 63, grasp
        // 8, position 6: at most 91 bits.
        *key = match method {
            MergeMethod::QualityFirst { .. } => (unselected << 84) | (r << 77) | (q << 14) | tail,
            MergeMethod::RelevanceFirst { .. } => (unselected << 84) | (q << 21) | (r << 14) | tail,
            MergeMethod::Weighted { .. } => {
                (unselected << 90) | (u128::from(score_rank[i]) << 84) | (r << 77) | (q << 14) | tail
            }
        };
    }
    let keys = &mut keys[..n];
    // Up to 32 keys the standard small sort is faster than the buckets' fixed cost.
    match method {
        MergeMethod::QualityFirst { .. } if n > 32 => bucket_sort(keys, 77),
        MergeMethod::Weighted { .. } if n > 32 => bucket_sort(keys, 84),
        _ => keys.sort_unstable(),
    }
    for (slot, &key) in out.iter_mut().zip(keys.iter()) {
        let i = (key & 63) as usize;
        *slot = RankedCandidate {
            candidate: candidates[i],
            index: i,
            relevance: relevance[i],
            selected: selected[i],
            score: score[i],
        };
    }
    Ok(n)
}
