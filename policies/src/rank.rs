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
    #[error("object {0} is not a known object")]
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
pub(crate) fn check_values(candidates: &[Candidate], method: MergeMethod) -> Result<(), RankError> {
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

/// The rank of every value among runs of near-equal values, highest first:
/// `ranks[i]` for entry `i` of `values` is 0 for the run of the highest value, and a
/// later run's rank is its first entry's place in the order, each run starting when a
/// value is not a tie (see [`probability_tie`]) of the run's first.
///
/// Sorts one u64 per entry: the value's bits (in value order, every value being >= 0)
/// with the entry in their lowest 6 bits, half the cost of sorting (bits, entry)
/// pairs. Values within 64 ulps of each other may then be out of order, and a run's
/// first must be its largest: when two such neighbours differ, the pairs are sorted
/// exactly instead (rare: values that close are ties anyway).
fn tie_ranks(values: &[f64], ranks: &mut [u8; MAX_CANDIDATES]) {
    let bits = |i: usize| (values[i] + 0.0).to_bits();
    let mut order = [0u64; MAX_CANDIDATES];
    for (i, o) in order.iter_mut().enumerate().take(values.len()) {
        *o = (bits(i) & !63) | i as u64;
    }
    let order = &mut order[..values.len()];
    order.sort_unstable_by(|a, b| b.cmp(a));
    let at = |o: u64| (o & 63) as usize;
    if order
        .windows(2)
        .any(|w| w[0] >> 6 == w[1] >> 6 && bits(at(w[0])) != bits(at(w[1])))
    {
        order.sort_unstable_by_key(|&o| std::cmp::Reverse((bits(at(o)), o & 63)));
    }
    let (mut head, mut rank) = (f64::NAN, 0u8);
    for (k, &o) in order.iter().enumerate() {
        let i = at(o);
        if !probability_tie(values[i], head) {
            head = values[i];
            rank = k as u8;
        }
        ranks[i] = rank;
    }
}

/// Quality, best first and a missing one last, as an ascending key below 2^63
/// (qualities are in [0, 1], so their bits are below those of 2.0).
#[inline]
fn quality_key(q: Option<f64>) -> u64 {
    const TWO: u64 = 0x4000_0000_0000_0000;
    q.map_or(TWO + 1, |q| TWO - (q + 0.0).to_bits())
}

/// One entry's place in the order, as integer fields: the selected flag (0 first),
/// the method's ranks, the quality key, and the tail (key and position: 16 bits).
#[derive(Clone, Copy)]
struct OrderFields {
    unselected: u64,
    score_rank: u64,
    rank: u64,
    quality: u64,
    tail: u64,
}

impl OrderFields {
    /// The whole order in one integer. Field widths: flag 1, ranks 6 each (at most 64
    /// entries), quality 63, key 10 (a grasp id or a posed state), position 6: at
    /// most 93 bits.
    fn exact(self, method: MergeMethod) -> u128 {
        let (f, s, r, q, t) = (
            u128::from(self.unselected),
            u128::from(self.score_rank),
            u128::from(self.rank),
            u128::from(self.quality),
            u128::from(self.tail),
        );
        match method {
            MergeMethod::QualityFirst { .. } => (f << 86) | (r << 79) | (q << 16) | t,
            MergeMethod::RelevanceFirst { .. } => (f << 86) | (q << 23) | (r << 16) | t,
            MergeMethod::Weighted { .. } => (f << 92) | (s << 86) | (r << 79) | (q << 16) | t,
        }
    }

    /// The order in 64 bits, every field exact but the quality, cut to its top 41
    /// bits (35 with the score rank).
    fn short(self, method: MergeMethod) -> u64 {
        let (f, s, r, q, t) = (
            self.unselected,
            self.score_rank,
            self.rank,
            self.quality,
            self.tail,
        );
        match method {
            MergeMethod::QualityFirst { .. } => (f << 63) | (r << 57) | ((q >> 22) << 16) | t,
            MergeMethod::RelevanceFirst { .. } => (f << 63) | ((q >> 22) << 22) | (r << 16) | t,
            MergeMethod::Weighted { .. } => (f << 63) | (s << 57) | (r << 51) | ((q >> 28) << 16) | t,
        }
    }

    /// The lowest bit of the cut quality in [`OrderFields::short`]: two keys equal from
    /// that bit up have equal leading fields and may differ in quality below the cut.
    fn quality_cut(method: MergeMethod) -> u32 {
        match method {
            MergeMethod::RelevanceFirst { .. } => 22,
            MergeMethod::QualityFirst { .. } | MergeMethod::Weighted { .. } => 16,
        }
    }
}

/// Sorts positions `0..fields.len()` into `order` by [`OrderFields::exact`]: sorts
/// the 64-bit [`OrderFields::short`] keys (half the cost of 128-bit ones), and only
/// when two neighbours share a cut quality that differs in full, the exact keys.
fn sort_positions(fields: &[OrderFields], method: MergeMethod, order: &mut [u64; MAX_CANDIDATES]) {
    for (key, f) in order.iter_mut().zip(fields) {
        *key = f.short(method);
    }
    let keys = &mut order[..fields.len()];
    let cut = OrderFields::quality_cut(method);
    keys.sort_unstable();
    let quality = |k: u64| fields[(k & 63) as usize].quality;
    if keys
        .windows(2)
        .any(|w| w[0] >> cut == w[1] >> cut && quality(w[0]) != quality(w[1]))
    {
        keys.sort_unstable_by_key(|&k| fields[(k & 63) as usize].exact(method));
    }
}

/// The order in one sort when no near-ties need snapping, which is usually so:
/// quality-first and relevance-first entries then order by exact relevance, and one
/// u64 per entry holds the selected flag, the relevance and the quality (each cut to
/// its top bits), grasp id and position. Returns false (and the caller takes the
/// general path) when it cannot tell: a relevance outside [0, 1], the weighted
/// method, or two neighbours in the sorted order whose values differ below a cut or
/// are distinct near-ties.
///
/// Within entries of one flag (and, relevance-first, one quality) two relevances
/// share a snapped rank only if the smaller is a tie of its run's first, and then of
/// every value between: of its neighbour. So checking neighbours is enough.
fn order_without_ties(
    candidates: &[Candidate],
    keys: &[u16],
    relevance: &[f64],
    selected: &[bool],
    method: MergeMethod,
    order: &mut [u64; MAX_CANDIDATES],
) -> bool {
    /// The bits of 1.0: `ONE - bits` orders relevances in [0, 1] highest first.
    const ONE: u64 = 0x3FF0_0000_0000_0000;
    let relevance_first = match method {
        MergeMethod::QualityFirst { .. } => false,
        MergeMethod::RelevanceFirst { .. } => true,
        MergeMethod::Weighted { .. } => return false,
    };
    let n = candidates.len();
    if keys.iter().any(|&k| k > 255) {
        // A posed state's key does not fit the 8 bits the packed keys leave it.
        return false;
    }
    let mut quality = [0u64; MAX_CANDIDATES];
    for (i, ((key, c), &r)) in order.iter_mut().zip(candidates).zip(relevance).enumerate() {
        if !(0.0..=1.0).contains(&r) {
            return false;
        }
        // Cuts: relevance to 25 of its 62 bits, quality to 24 of its 63.
        let (r, q) = ((ONE - (r + 0.0).to_bits()) >> 37, quality_key(c.quality));
        quality[i] = q;
        let tail = (u64::from(keys[i]) << 6) | i as u64;
        let flag = u64::from(!selected[i]) << 63;
        *key = if relevance_first {
            flag | ((q >> 39) << 39) | (r << 14) | tail
        } else {
            flag | (r << 38) | ((q >> 39) << 14) | tail
        };
    }
    let keys = &mut order[..n];
    keys.sort_unstable();
    let at = |k: u64| (k & 63) as usize;
    // The lowest bit of each cut field: keys equal from there up agree in every field
    // before it and in its cut.
    let (quality_cut, relevance_cut) = if relevance_first { (39, 14) } else { (14, 38) };
    keys.windows(2).all(|w| {
        let (a, b) = (at(w[0]), at(w[1]));
        let same_quality = quality[a] == quality[b];
        let same_relevance = relevance[a].to_bits() == relevance[b].to_bits();
        let uncut_quality = same_quality || w[0] >> quality_cut != w[1] >> quality_cut;
        // Relevance order matters among entries of one flag (and quality).
        let group = selected[a] == selected[b] && (!relevance_first || same_quality);
        let uncut_relevance = same_relevance
            || !group
            || (w[0] >> relevance_cut != w[1] >> relevance_cut
                && !probability_tie(relevance[a], relevance[b]));
        uncut_quality && uncut_relevance
    })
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
    relevance_of: impl FnMut(GraspId) -> f64,
    method: MergeMethod,
    out: &mut [RankedCandidate],
) -> Result<usize, RankError> {
    check_values(candidates, method)?;
    rank_checked(candidates, relevance_of, method, out)
}

/// [`rank_candidates`] once the candidates and the method are checked (by
/// [`RankRequest::check`] or `check_values`): the planner checks its request once.
pub(crate) fn rank_checked(
    candidates: &[Candidate],
    mut relevance_of: impl FnMut(GraspId) -> f64,
    method: MergeMethod,
    out: &mut [RankedCandidate],
) -> Result<usize, RankError> {
    rank_keyed(
        candidates,
        |i| u16::from(candidates[i].grasp.get()),
        |i| relevance_of(candidates[i].grasp),
        method,
        out,
    )
}

/// Keys a candidate's relevance is a function of, at most this (a grasp id; a posed
/// state's index + 1 at up to 24 x 33 states).
const MAX_KEY: usize = 1023;

/// [`rank_checked`] with the candidates' identity given by `key_of(i)` (1..=1023):
/// candidates of one key share a relevance (`relevance_of` is asked once per key,
/// with the position of its first candidate), and ties end in key order, then
/// position. Grasp rankings key by grasp id; posed rankings by state.
pub(crate) fn rank_keyed(
    candidates: &[Candidate],
    key_of: impl Fn(usize) -> u16,
    mut relevance_of: impl FnMut(usize) -> f64,
    method: MergeMethod,
    out: &mut [RankedCandidate],
) -> Result<usize, RankError> {
    if candidates.len() > out.len() || candidates.len() > MAX_CANDIDATES {
        return Err(RankError::TooMany(candidates.len()));
    }
    let n = candidates.len();
    let mut keys = [0u16; MAX_CANDIDATES];
    for (i, k) in keys[..n].iter_mut().enumerate() {
        *k = key_of(i).min(MAX_KEY as u16);
    }
    let mut relevance = [0.0f64; MAX_CANDIDATES];
    let mut score = [0.0f64; MAX_CANDIDATES];
    let mut selected = [false; MAX_CANDIDATES];
    // Relevance is a function of the key: looked up, and ranked, once per key.
    let mut seen = [0u64; MAX_KEY.div_ceil(64)];
    let mut grasp_relevance = [0.0f64; MAX_CANDIDATES];
    let mut distinct = 0;
    let mut slot_of = [0u8; MAX_KEY + 1];
    for (i, c) in candidates.iter().enumerate() {
        let g = keys[i];
        let (word, bit) = (usize::from(g / 64), 1u64 << (g % 64));
        if seen[word] & bit == 0 {
            seen[word] |= bit;
            grasp_relevance[distinct] = relevance_of(i);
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
    let mut order = [0u64; MAX_CANDIDATES];
    if !order_without_ties(
        candidates,
        &keys[..n],
        &relevance[..n],
        &selected[..n],
        method,
        &mut order,
    ) {
        // Near-ties (see [`probability_tie`]) share one rank, so the final comparison is
        // exact and its order total; then an entry's whole order is a few integers
        // (`OrderFields`): selected flag, the method's ranks and quality, grasp id, position.
        // Runs of near-ties over the candidates' values are the runs over their distinct
        // values: a repeated value joins or starts a run exactly as its first copy does.
        let mut grasp_rank = [0u8; MAX_CANDIDATES];
        tie_ranks(&grasp_relevance[..distinct], &mut grasp_rank);
        let mut score_rank = [0u8; MAX_CANDIDATES];
        if matches!(method, MergeMethod::Weighted { .. }) {
            tie_ranks(&score[..n], &mut score_rank);
        }
        let mut fields = [OrderFields {
            unselected: 0,
            score_rank: 0,
            rank: 0,
            quality: 0,
            tail: 0,
        }; MAX_CANDIDATES];
        for (i, (f, c)) in fields.iter_mut().zip(candidates).enumerate() {
            *f = OrderFields {
                unselected: u64::from(!selected[i]),
                score_rank: u64::from(score_rank[i]),
                rank: u64::from(grasp_rank[usize::from(slot_of[usize::from(keys[i])])]),
                quality: quality_key(c.quality),
                tail: (u64::from(keys[i]) << 6) | i as u64,
            };
        }
        sort_positions(&fields[..n], method, &mut order);
    }
    for (slot, &key) in out.iter_mut().zip(&order[..n]) {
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
