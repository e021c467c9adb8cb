//! The k best distinct posed sequences: Yen's algorithm ([`k_best`]) over the
//! augmented model made dense, with the "any pose" goal state added as a row.
//!
//! The working memory ([`PosedAlternativesScratch`]) is made once for the models a
//! server holds, so a query does not allocate; it still runs O(k x horizon) solves of
//! the augmented model (milliseconds to tens of milliseconds at 792 states,
//! BENCHMARKS.md), which is why the daemon answers it on a thread of its own.

use super::cache::PosedModels;
use super::model::{Avoid, PosedError, PosedModel, PosedPlan, PosedState};
use crate::plan::Plan;
use crate::request::{MAX_AVOIDED, MAX_EXCLUDED};
use crate::solver::{
    MAX_ALTERNATIVES, MAX_HORIZON, ProbMatrix, Query, Scratch, SolveError, Solved, Successors, ValueTable,
    k_best,
};
use crate::taxonomy::GraspId;

/// Working memory for [`PosedModel::alternatives_into`]: per model size it was made
/// for (a model's states, and one more for a task in any pose) a solver scratch, the
/// unconstrained lists and the task's unconstrained table (from which Yen's search
/// bounds and repairs its spurs instead of solving each from scratch); a dense matrix
/// of the largest; the constraint lists, sized for the wire's limits
/// ([`MAX_EXCLUDED`] transitions, [`MAX_AVOIDED`] grasps and as many posed states).
#[derive(Clone, Debug)]
pub struct PosedAlternativesScratch {
    dense: Vec<f64>,
    sizes: Vec<SizedScratch>,
    excluded: Vec<(u16, u16)>,
    avoided: Vec<u16>,
}

/// What queries on models of `n` states (with the goal state, if any) work in.
#[derive(Clone, Debug)]
struct SizedScratch {
    n: usize,
    solver: Scratch,
    succ: Successors,
    table: ValueTable,
}

impl PosedAlternativesScratch {
    /// Room for queries on every model of `models` (allocates: set-up only; about
    /// 5 MB of dense matrix and 0.6 MB of solver tables at 792 states).
    ///
    /// ```
    /// use inhand_policies::*;
    /// let planner = Planner::shipped();
    /// let hand = HandProfile::default_hand(planner.taxonomy());
    /// let models = PosedModels::build(&planner, PoseCatalog::shipped(planner.objects()), hand);
    /// let mut scratch = PosedAlternativesScratch::for_models(&models);
    /// let pen = planner.objects().resolve("pen").unwrap();
    /// let (model, _) = models.get(pen).unwrap();
    /// let start = PosedState { grasp: grasp_id!(8), pose: model.poses().default_pose() };
    /// let mut out = [Plan::UNREACHABLE; 3];
    /// let found = model
    ///     .alternatives_into(start, grasp_id!(15), None, 9, &Avoid::default(), &mut scratch, &mut out)
    ///     .unwrap();
    /// assert_eq!(found, 3);
    /// ```
    pub fn for_models(models: &PosedModels) -> PosedAlternativesScratch {
        let mut sizes: Vec<(usize, usize)> = models.iter().map(|m| (m.states(), m.poses().len())).collect();
        sizes.sort_unstable();
        sizes.dedup();
        PosedAlternativesScratch::for_sizes(&sizes)
    }

    /// Room for queries on `model` alone (allocates).
    pub fn for_model(model: &PosedModel) -> PosedAlternativesScratch {
        PosedAlternativesScratch::for_sizes(&[(model.states(), model.poses().len())])
    }

    /// For models of the given (states, pose classes).
    fn for_sizes(models: &[(usize, usize)]) -> PosedAlternativesScratch {
        let mut sizes: Vec<usize> = models
            .iter()
            .flat_map(|&(n, classes)| [Some(n), (classes > 1).then_some(n + 1)])
            .flatten()
            .collect();
        sizes.sort_unstable();
        sizes.dedup();
        let largest = sizes.last().copied().unwrap_or(0);
        let classes = models.iter().map(|m| m.1).max().unwrap_or(1);
        PosedAlternativesScratch {
            dense: vec![0.0; largest * largest],
            sizes: sizes
                .iter()
                .map(|&n| SizedScratch {
                    n,
                    solver: Scratch::new(n, MAX_HORIZON),
                    succ: Successors::with_capacity(n),
                    table: ValueTable::with_capacity(n, MAX_HORIZON),
                })
                .collect(),
            excluded: Vec::with_capacity(MAX_EXCLUDED * classes),
            avoided: Vec::with_capacity(MAX_AVOIDED * (classes + 1)),
        }
    }
}

impl PosedModel {
    /// The `k` best distinct sequences (1..=16) from `from` to grasp `to` in pose
    /// `pose` (`None`: any pose) within `horizon` transitions, without what `avoid`
    /// names, best first; fewer when fewer exist. Two sequences are distinct when
    /// their states differ, so one grasp sequence may come back in two poses.
    ///
    /// Not real-time: it builds the model's dense matrix (n x n, 5 MB at 792 states)
    /// and a scratch for it, for one query (what `inhand --offline plan
    /// --alternatives` runs). A server uses [`PosedModel::alternatives_into`].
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
        let mut scratch = PosedAlternativesScratch::for_model(self);
        let mut out = [Plan::UNREACHABLE; MAX_ALTERNATIVES];
        let k = k.clamp(1, MAX_ALTERNATIVES);
        let found = self.alternatives_into(from, to, pose, horizon, avoid, &mut scratch, &mut out[..k])?;
        Ok(out[..found].iter().map(|plan| self.posed_plan(plan)).collect())
    }

    /// [`PosedModel::alternatives`] into `out` (as many as it holds, 1..=16), over
    /// working memory made before: the plans' states are the model's indices
    /// ([`PosedModel::state`]) and each step names its actions; returns how many were
    /// found.
    ///
    /// # Real-time
    /// No allocation or locking within the wire's limits (the scratch's lists are
    /// sized for them); a scratch made for other model sizes refuses with
    /// [`PosedError::Horizon`]. Not fast: O(k x horizon) solves of the augmented
    /// model, so a server answers it off its request thread.
    #[allow(clippy::too_many_arguments)]
    pub fn alternatives_into(
        &self,
        from: PosedState,
        to: GraspId,
        pose: Option<usize>,
        horizon: usize,
        avoid: &Avoid<'_>,
        scratch: &mut PosedAlternativesScratch,
        out: &mut [Plan],
    ) -> Result<usize, PosedError> {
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
        if let Some(s) = avoid.states.iter().find(|s| s.pose >= classes) {
            return Err(PosedError::Pose(s.pose));
        }
        let k = out.len().min(MAX_ALTERNATIVES);
        if k == 0 {
            return Ok(0);
        }
        let n = self.states();
        let g = n / classes;
        let any = pose.is_none() && classes > 1;
        let size = n + usize::from(any);
        let steps = horizon + usize::from(any);
        if steps > MAX_HORIZON {
            return Err(PosedError::Horizon(horizon));
        }
        let PosedAlternativesScratch {
            dense,
            sizes,
            excluded,
            avoided,
        } = scratch;
        let (Some(matrix), Some(sized)) = (
            dense.get_mut(..size * size),
            sizes.iter_mut().find(|s| s.n == size),
        ) else {
            return Err(PosedError::Horizon(horizon));
        };
        self.dense_into(matrix, size);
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
        excluded.clear();
        excluded.extend(avoid.transitions.iter().flat_map(|&(a, b)| {
            (0..classes).map(move |p| ((p * g + a.index()) as u16, (p * g + b.index()) as u16))
        }));
        avoided.clear();
        avoided.extend(
            avoid
                .grasps
                .iter()
                .flat_map(|a| (0..classes).map(move |p| (p * g + a.index()) as u16)),
        );
        avoided.extend(avoid.states.iter().map(|s| self.index(*s) as u16));
        let matrix = ProbMatrix::new(size, matrix).ok_or(PosedError::Horizon(horizon))?;
        let SizedScratch {
            solver, succ, table, ..
        } = sized;
        if !succ.build(matrix, None) || !table.solve_sparse(succ, task, steps, None) {
            return Err(PosedError::Horizon(horizon));
        }
        let query = Query {
            matrix,
            from: self.index(from),
            to: task,
            horizon: steps,
            excluded,
            avoided,
            solved: Some(Solved { table, succ }),
        };
        let found = match k_best(&query, k, solver, out) {
            Ok(found) => found,
            // The task among the avoided states: nothing reaches it.
            Err(SolveError::TaskAvoided) => 0,
            Err(_) => return Err(PosedError::Horizon(horizon)),
        };
        for plan in &mut out[..found] {
            let mut states = plan.states();
            let mut step_p = plan.step_probabilities();
            if any {
                // The step into the added goal state has p = 1.
                states = &states[..states.len() - 1];
                step_p = &step_p[..step_p.len() - 1];
            }
            let kept = Plan::from_parts(states, step_p, plan.probability()).unwrap_or(Plan::UNREACHABLE);
            *plan = kept.with_actions(|i, j| self.actions_of(i, j));
        }
        Ok(found)
    }
}
