//! The k best distinct posed sequences: Yen's algorithm ([`k_best`]) over the
//! augmented model made dense, with the "any pose" goal state added as a row.

use super::model::{Avoid, PosedError, PosedModel, PosedPlan, PosedState};
use crate::plan::Plan;
use crate::solver::{MAX_ALTERNATIVES, MAX_HORIZON, ProbMatrix, Query, Scratch, SolveError, k_best};
use crate::taxonomy::GraspId;

impl PosedModel {
    /// The `k` best distinct sequences (1..=16) from `from` to grasp `to` in pose
    /// `pose` (`None`: any pose) within `horizon` transitions, without what `avoid`
    /// names, best first; fewer when fewer exist. Two sequences are distinct when
    /// their states differ, so one grasp sequence may come back in two poses.
    ///
    /// Not real-time: it builds the model's dense matrix (n x n, 5 MB at 792 states)
    /// and a scratch for it, for one query (what `inhand --offline plan
    /// --alternatives` runs).
    ///
    /// ```
    /// use inhand_policies::*;
    /// let planner = Planner::shipped();
    /// let pen = planner.objects().resolve("pen").unwrap();
    /// let poses = PoseCatalog::shipped(planner.objects());
    /// let model = PosedModel::build(&planner, pen, poses.of(pen), &HandProfile::default_hand(planner.taxonomy()));
    /// let start = PosedState { grasp: grasp_id!(8), pose: poses.of(pen).default_pose() };
    /// let plans = model.alternatives(start, grasp_id!(15), None, 9, &Avoid::default(), 3).unwrap();
    /// assert_eq!(plans.len(), 3);
    /// assert!(plans.windows(2).all(|w| w[0].probability >= w[1].probability));
    /// let best = model.plan(start, grasp_id!(15), None, 9).unwrap();
    /// assert_eq!(plans[0].probability, best.probability);
    /// ```
    pub fn alternatives(
        &self,
        from: PosedState,
        to: GraspId,
        pose: Option<usize>,
        horizon: usize,
        avoid: &Avoid<'_>,
        k: usize,
    ) -> Result<Vec<PosedPlan>, PosedError> {
        let classes = self.poses().len();
        if !(1..=MAX_HORIZON).contains(&horizon) {
            return Err(PosedError::Horizon(horizon));
        }
        if from.pose >= classes {
            return Err(PosedError::FromPose(from.pose));
        }
        if let Some(p) = pose.filter(|&p| p >= classes) {
            return Err(PosedError::ToPose(p));
        }
        let k = k.clamp(1, MAX_ALTERNATIVES);
        let n = self.states();
        let g = n / classes;
        let any = pose.is_none() && classes > 1;
        let size = n + usize::from(any);
        let steps = horizon + usize::from(any);
        if steps > MAX_HORIZON {
            return Err(PosedError::Horizon(horizon));
        }
        let dense = self.dense_matrix();
        let mut matrix = vec![0.0; size * size];
        for s in 0..n {
            matrix[s * size..s * size + n].copy_from_slice(&dense[s * n..(s + 1) * n]);
        }
        let task = if any {
            matrix[n * size + n] = 1.0;
            for p in 0..classes {
                matrix[(p * g + to.index()) * size + n] = 1.0;
            }
            n
        } else {
            self.index(PosedState {
                grasp: to,
                pose: pose.unwrap_or(0),
            })
        };
        let excluded: Vec<(u16, u16)> = avoid
            .transitions
            .iter()
            .flat_map(|&(a, b)| {
                (0..classes).map(move |p| ((p * g + a.index()) as u16, (p * g + b.index()) as u16))
            })
            .collect();
        let mut avoided: Vec<u16> = avoid
            .grasps
            .iter()
            .flat_map(|a| (0..classes).map(move |p| (p * g + a.index()) as u16))
            .collect();
        for s in avoid.states {
            if s.pose >= classes {
                return Err(PosedError::Pose(s.pose));
            }
            avoided.push(self.index(*s) as u16);
        }
        let query = Query {
            matrix: ProbMatrix::new(size, &matrix).ok_or(PosedError::Horizon(horizon))?,
            from: self.index(from),
            to: task,
            horizon: steps,
            excluded: &excluded,
            avoided: &avoided,
            solved: None,
        };
        let mut scratch = Scratch::new(size, steps);
        let mut out = [Plan::UNREACHABLE; MAX_ALTERNATIVES];
        let found = match k_best(&query, k, &mut scratch, &mut out) {
            Ok(found) => found,
            // The task among the avoided states: nothing reaches it.
            Err(SolveError::TaskAvoided) => 0,
            Err(_) => return Err(PosedError::Horizon(horizon)),
        };
        Ok(out[..found]
            .iter()
            .map(|plan| {
                let mut states: Vec<usize> = plan.states().iter().map(|&s| usize::from(s)).collect();
                let mut step_p = plan.step_probabilities().to_vec();
                if any {
                    // The step into the added goal state has p = 1.
                    states.pop();
                    step_p.pop();
                }
                PosedPlan {
                    actions: states.windows(2).map(|w| self.actions_of(w[0], w[1])).collect(),
                    probability: plan.probability(),
                    step_p,
                    states: states.iter().filter_map(|&s| self.state(s)).collect(),
                }
            })
            .collect())
    }
}
