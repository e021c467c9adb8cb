//! Candidate initial states of a posed task ranked as initial grasps are (5.2.2): the
//! same merge of quality and relevance, each candidate a grasp in a pose.

use super::model::{PosedModel, PosedState};
use crate::rank::{Candidate, MergeMethod, RankError, RankedCandidate, check_values, rank_keyed};

impl PosedModel {
    /// Ranks `candidates`, candidate `i` held in pose `poses[i]` (indices into the model's
    /// pose classes), by `method`: relevance is `relevance_of(state)`, asked once per
    /// distinct state (the success probability of the best sequence from it, e.g. a
    /// solved task's walk), and ties end in state order, then position. A pose outside
    /// the model's classes counts as relevance 0 (callers parse poses by the model's
    /// names, [`PosedModel::poses`]); `poses` shorter or longer than `candidates` is
    /// refused as too many.
    ///
    /// # Real-time
    /// No allocation: fixed arrays, as [`rank_candidates`](crate::rank_candidates).
    ///
    /// ```
    /// use inhand_policies::*;
    /// let planner = Planner::shipped();
    /// let pen = planner.objects().resolve("pen").unwrap();
    /// let poses = PoseCatalog::shipped(planner.objects());
    /// let model = PosedModel::build(&planner, pen, poses.of(pen), &HandProfile::default_hand(planner.taxonomy()));
    /// let task = model.solve(grasp_id!(14), Some(poses.of(pen).parse("across+").unwrap()), 9).unwrap();
    /// let along = poses.of(pen).parse("along+").unwrap();
    /// let across = poses.of(pen).parse("across+").unwrap();
    /// // One grasp, two poses: already across ranks first.
    /// let candidates = [Candidate { grasp: grasp_id!(14), quality: None, id: Some(1) }; 2];
    /// let mut out = [RankedCandidate::EMPTY; 2];
    /// let n = model
    ///     .rank(&candidates, &[along, across], |s| task.walk(&model, s).probability(), MergeMethod::default(), &mut out)
    ///     .unwrap();
    /// assert_eq!((n, out[0].index, out[0].relevance), (2, 1, 1.0));
    /// ```
    pub fn rank(
        &self,
        candidates: &[Candidate],
        poses: &[usize],
        mut relevance_of: impl FnMut(PosedState) -> f64,
        method: MergeMethod,
        out: &mut [RankedCandidate],
    ) -> Result<usize, RankError> {
        if poses.len() != candidates.len() {
            return Err(RankError::TooMany(poses.len().max(candidates.len())));
        }
        let classes = self.poses().len();
        rank_posed(
            candidates,
            |i| poses[i].min(classes),
            |i| {
                let s = PosedState {
                    grasp: candidates[i].grasp,
                    pose: poses[i],
                };
                if s.pose < classes { relevance_of(s) } else { 0.0 }
            },
            method,
            out,
        )
    }
}

/// [`PosedModel::rank`] without a model, for a client whose relevances come from a
/// daemon's posed plans: candidate `i` is in pose `pose_of(i)` (0-based, at most 30)
/// and has relevance `relevance_of(i)`, asked once per distinct state.
///
/// # Real-time
/// No allocation.
pub fn rank_posed(
    candidates: &[Candidate],
    pose_of: impl Fn(usize) -> usize,
    relevance_of: impl FnMut(usize) -> f64,
    method: MergeMethod,
    out: &mut [RankedCandidate],
) -> Result<usize, RankError> {
    check_values(candidates, method)?;
    let grasps = usize::from(crate::taxonomy::GraspId::MAX);
    rank_keyed(
        candidates,
        |i| (pose_of(i) * grasps + candidates[i].grasp.index() + 1).min(usize::from(u16::MAX)) as u16,
        relevance_of,
        method,
        out,
    )
}
