//! The demonstrated policy over the augmented model (eq. 4.23 with poses): the greedy
//! walk of q = (h q0 + N_a) / (h + N) where q0 is Algorithm 1 on the augmented model
//! (proportional to Q* = p(s -> a) V*_{D-1}(a) over the posed task) and the counts are
//! the grasp demonstrations'.
//!
//! A demonstration names grasps, not poses (a person's hand is not tracked in pose
//! classes), so its choice "in grasp g, on the way to task grasp t, go to g'" counts in
//! every pose: for the move (g, k) -> (g', k) towards any state of grasp t. Rotations
//! carry no demonstrated counts and follow q0 alone. With one pose class this is the
//! grasp planner's demonstrated walk exactly.

use super::model::{Avoid, PosedError, PosedModel, PosedPlan, PosedState, PosedTask};
use crate::demonstrations::DemonstrationCounts;
use crate::learning::{DemonstratedChoices, greedy_walk};
use crate::plan::Plan;
use crate::solver::MAX_PLAN_LEN;
use crate::taxonomy::GraspId;

/// One solved posed task and the demonstrations, as the greedy walk reads them.
struct PosedDemonstrated<'a> {
    model: &'a PosedModel,
    task: &'a PosedTask,
    demonstrations: &'a DemonstrationCounts,
    weight: f64,
    avoid: &'a Avoid<'a>,
    /// The task grasp's index.
    goal: usize,
}

impl PosedDemonstrated<'_> {
    fn grasps(&self) -> usize {
        self.model.grasps()
    }

    /// The demonstrations' grasp move behind a posed move (`None`: a rotation, the
    /// added goal state, or a move that changes both).
    fn grasp_move(&self, state: usize, action: usize) -> Option<(usize, usize)> {
        let g = self.grasps();
        let n = self.model.states();
        (state < n && action < n && state / g == action / g && state % g != action % g)
            .then_some((state % g, action % g))
    }
}

impl DemonstratedChoices for PosedDemonstrated<'_> {
    fn states(&self) -> usize {
        self.model.states() + usize::from(self.task.extra.is_some())
    }
    fn weight(&self) -> f64 {
        self.weight
    }
    fn prior(&self, state: usize, _: usize, action: usize) -> f64 {
        let steps = self.task.horizon;
        if Some(action) == self.task.extra {
            // Entered with p = 1 from every pose of the task grasp; worth 1.
            return f64::from(u8::from(state % self.grasps() == self.goal));
        }
        if steps == 0 {
            return 0.0;
        }
        self.model.probability(state, action) * self.task.table.value(action, steps - 1)
    }
    fn prior_sum(&self, state: usize, task: usize) -> f64 {
        let extra = self.task.extra.into_iter();
        self.model
            .successors(state)
            .chain(extra)
            .filter(|&a| self.allowed(state, a))
            .map(|a| self.prior(state, task, a))
            .sum()
    }
    fn count(&self, state: usize, _: usize, action: usize) -> u64 {
        self.grasp_move(state, action)
            .map_or(0, |(s, a)| self.demonstrations.count(s, self.goal, a))
    }
    fn total(&self, state: usize, _: usize) -> u64 {
        if state >= self.model.states() {
            return 0;
        }
        self.demonstrations.total(state % self.grasps(), self.goal)
    }
    fn allowed(&self, state: usize, action: usize) -> bool {
        if state == action || state >= self.model.states() {
            return false;
        }
        if Some(action) == self.task.extra {
            return state % self.grasps() == self.goal;
        }
        let g = self.grasps();
        let blocked = self.avoid.grasps.iter().any(|a| a.index() == action % g)
            || self.avoid.states.iter().any(|a| self.model.index(*a) == action)
            || self
                .avoid
                .transitions
                .iter()
                .any(|(a, b)| self.grasp_move(state, action) == Some((a.index(), b.index())));
        !blocked
    }
}

impl PosedModel {
    /// The demonstrated policy's greedy walk from `from` to grasp `to` in pose `pose`
    /// (`None`: any pose), within `horizon` transitions, without what `avoid` names:
    /// q0 from this model's task solved with that horizon, the counts of
    /// `demonstrations` (the object's grasp demonstrations, counted in every pose),
    /// `weight` h of eq. 4.23. Unreachable (no states) when the walk gets stuck or
    /// runs out of steps, as the grasp planner's does.
    ///
    /// Not real-time: it solves the task (allocates).
    ///
    /// ```
    /// use inhand_policies::*;
    /// let mut planner = Planner::shipped();
    /// let pen = planner.objects().resolve("pen").unwrap();
    /// let shown = [grasp_id!(8), grasp_id!(6), grasp_id!(22), grasp_id!(5), grasp_id!(15)];
    /// for _ in 0..20 {
    ///     planner.demonstrate(pen, &shown).unwrap();
    /// }
    /// let poses = PoseCatalog::shipped(planner.objects());
    /// let model = PosedModel::build(&planner, pen, poses.of(pen), &HandProfile::default_hand(planner.taxonomy()));
    /// let start = PosedState { grasp: grasp_id!(8), pose: poses.of(pen).default_pose() };
    /// let walk = model
    ///     .plan_demonstrated(start, grasp_id!(15), None, 9, &Avoid::default(), planner.demonstrations(pen).unwrap(), 30.0)
    ///     .unwrap();
    /// let grasps: Vec<GraspId> = walk.states.iter().map(|s| s.grasp).collect();
    /// assert_eq!(grasps, shown);
    /// ```
    #[allow(clippy::too_many_arguments)]
    pub fn plan_demonstrated(
        &self,
        from: PosedState,
        to: GraspId,
        pose: Option<usize>,
        horizon: usize,
        avoid: &Avoid<'_>,
        demonstrations: &DemonstrationCounts,
        weight: f64,
    ) -> Result<PosedPlan, PosedError> {
        if from.pose >= self.poses().len() {
            return Err(PosedError::Pose(from.pose));
        }
        let task = self.solve_avoiding(to, pose, horizon, avoid)?;
        let walked = task.walk_demonstrated(self, from, avoid, demonstrations, weight);
        Ok(self.posed_plan(&walked))
    }
}

impl PosedTask {
    /// The demonstrated policy's greedy walk from `from` towards this task (solved on
    /// `model` without what `avoid` names, and walked without it too), as the
    /// solver's states ([`PosedTask::walk`]'s form): what a server that keeps solved
    /// tasks answers with ([`PosedModel::plan_demonstrated`] solves one first).
    ///
    /// # Real-time
    /// No allocation or locking: at most horizon steps over each state's successors.
    pub fn walk_demonstrated(
        &self,
        model: &PosedModel,
        from: PosedState,
        avoid: &Avoid<'_>,
        demonstrations: &DemonstrationCounts,
        weight: f64,
    ) -> Plan {
        if from.pose >= model.poses().len() {
            return Plan::UNREACHABLE;
        }
        let choices = PosedDemonstrated {
            model,
            task: self,
            demonstrations,
            weight,
            avoid,
            goal: self.goal_grasp,
        };
        let mut states = [0u16; MAX_PLAN_LEN];
        let Some(mut len) = greedy_walk(&choices, model.index(from), self.task, self.horizon, &mut states)
        else {
            return Plan::UNREACHABLE;
        };
        if self.extra.is_some() {
            len -= 1;
        }
        let mut step_p = [0.0; MAX_PLAN_LEN];
        let mut product = 1.0;
        for (k, w) in states[..len].windows(2).enumerate() {
            step_p[k] = model.probability(usize::from(w[0]), usize::from(w[1]));
            product *= step_p[k];
        }
        Plan::from_parts(&states[..len], &step_p[..len.saturating_sub(1)], product)
            .unwrap_or(Plan::UNREACHABLE)
    }
}
