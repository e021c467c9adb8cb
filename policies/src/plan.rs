//! A grasp sequence with its success probability: what every planning query answers.

use crate::actions::ActionSequence;
use crate::limits::{MAX_HORIZON, MAX_PLAN_LEN, probability_tie};
use crate::taxonomy::GraspId;

/// A grasp sequence and its success probability; fixed capacity, `Copy`, no heap.
///
/// [`Plan::grasps`] gives the sequence as the taxonomy's 1-based grasp ids;
/// [`Plan::states`] gives the solver's 0-based states (the same thing for a model of the
/// taxonomy, and what a synthetic model of another size has). `Debug` shows the grasps
/// and the probability.
///
/// ```
/// use inhand_policies::*;
/// let planner = Planner::shipped();
/// let pen = planner.objects().resolve("pen").unwrap();
/// let plan = planner.plan(&PlanRequest::new(pen, grasp_id!(8), grasp_id!(15)), &mut planner.scratch()).unwrap();
/// let grasps: Vec<u8> = plan.grasps().map(|g| g.get()).collect();
/// assert_eq!(grasps, [8, 6, 22, 2, 15]);
/// assert_eq!(format!("{plan:?}"), "Plan { grasps: [8, 6, 22, 2, 15], probability: 0.40960000000000013 }");
/// ```
#[derive(Clone, Copy, PartialEq)]
pub struct Plan {
    pub(crate) probability: f64,
    pub(crate) len: u8,
    pub(crate) states: [u16; MAX_PLAN_LEN],
    pub(crate) step_p: [f64; MAX_HORIZON],
    /// Each transition's action sequence (empty where none is known).
    pub(crate) actions: [ActionSequence; MAX_HORIZON],
}

impl std::fmt::Debug for Plan {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        // 1-based, as grasp ids are (for a synthetic model: state + 1).
        let numbers: Vec<u32> = self.states().iter().map(|&s| u32::from(s) + 1).collect();
        f.debug_struct("Plan")
            .field("grasps", &numbers)
            .field("probability", &self.probability)
            .finish()
    }
}

impl Plan {
    /// The "unreachable" answer: probability 0, empty sequence.
    pub const UNREACHABLE: Plan = Plan {
        probability: 0.0,
        len: 0,
        states: [0; MAX_PLAN_LEN],
        step_p: [0.0; MAX_HORIZON],
        actions: [ActionSequence::EMPTY; MAX_HORIZON],
    };

    /// Builds a plan from a state sequence, multiplying `p(i, j)` along it in order.
    /// Returns `None` when the sequence is empty or longer than [`MAX_PLAN_LEN`].
    pub fn from_states(states: &[u16], p: impl Fn(usize, usize) -> f64) -> Option<Plan> {
        if states.is_empty() || states.len() > MAX_PLAN_LEN {
            return None;
        }
        let mut plan = Plan::UNREACHABLE;
        plan.probability = 1.0;
        for (k, &s) in states.iter().enumerate() {
            plan.states[k] = s;
            if k > 0 {
                let step = p(usize::from(states[k - 1]), usize::from(s));
                plan.step_p[k - 1] = step;
                plan.probability *= step;
            }
        }
        plan.len = states.len() as u8;
        Some(plan)
    }

    /// Rebuilds a plan from its parts (as sent over the wire): the states, each
    /// transition's probability (one fewer) and the whole sequence's probability.
    /// `None` when the lengths do not fit or the probability is not the product of
    /// the steps (up to [`TIE_TOLERANCE`]).
    ///
    /// ```
    /// let plan = inhand_policies::Plan::from_parts(&[8, 7], &[0.8], 0.8).unwrap();
    /// assert_eq!((plan.probability(), plan.transitions()), (0.8, 1));
    /// assert!(inhand_policies::Plan::from_parts(&[8, 7], &[0.8], 0.5).is_none());
    /// ```
    pub fn from_parts(states: &[u16], step_p: &[f64], probability: f64) -> Option<Plan> {
        if states.is_empty() || states.len() > MAX_PLAN_LEN || states.len() != step_p.len() + 1 {
            return None;
        }
        let mut product = 1.0;
        for p in step_p {
            product *= p;
        }
        if !probability_tie(product, probability) {
            return None;
        }
        let mut plan = Plan::UNREACHABLE;
        plan.states[..states.len()].copy_from_slice(states);
        plan.step_p[..step_p.len()].copy_from_slice(step_p);
        plan.probability = probability;
        plan.len = states.len() as u8;
        Some(plan)
    }

    /// Success probability of the whole sequence (1 for a one-grasp plan, 0 if unreachable).
    pub fn probability(&self) -> f64 {
        self.probability
    }

    /// True for the "unreachable" answer.
    pub fn is_unreachable(&self) -> bool {
        self.len == 0
    }

    /// The grasps, first = start, last = task, as the taxonomy's ids. Empty if
    /// unreachable. (States beyond the taxonomy, of a larger synthetic model, have no
    /// grasp id and are left out: read [`Plan::states`] for those.)
    pub fn grasps(&self) -> impl Iterator<Item = GraspId> + '_ {
        self.states()
            .iter()
            .filter_map(|&s| GraspId::from_index(usize::from(s)))
    }

    /// The solver's 0-based states, first = start, last = task. Empty if unreachable.
    pub fn states(&self) -> &[u16] {
        &self.states[..usize::from(self.len)]
    }

    /// Number of transitions.
    pub fn transitions(&self) -> usize {
        usize::from(self.len).saturating_sub(1)
    }

    /// Each transition's success probability, in order.
    pub fn step_probabilities(&self) -> &[f64] {
        &self.step_p[..self.transitions()]
    }

    /// Each transition's action sequence, in order: what the low level executes. Plans
    /// from a [`crate::Planner`] carry the sequence the model names for each step
    /// ([`crate::TransitionModel::named_sequence_at`]); a step the hand offers no
    /// sequence for, and plans built from states alone, carry empty ones.
    ///
    /// ```
    /// use inhand_policies::*;
    /// let planner = Planner::shipped();
    /// let pen = planner.objects().resolve("pen").unwrap();
    /// let plan = planner.plan(&PlanRequest::new(pen, grasp_id!(8), grasp_id!(15)), &mut planner.scratch()).unwrap();
    /// let library = ActionLibrary::shipped();
    /// let steps: Vec<String> = plan.step_actions().iter().map(|s| library.describe(s)).collect();
    /// assert_eq!(steps, ["synergy-gait", "finger-gait-thumb", "open-close", "finger-gait-thumb"]);
    /// ```
    pub fn step_actions(&self) -> &[ActionSequence] {
        &self.actions[..self.transitions()]
    }

    /// The transitions in order, each with its grasps, probability and actions.
    ///
    /// ```
    /// use inhand_policies::*;
    /// let planner = Planner::shipped();
    /// let can = planner.objects().resolve("can").unwrap();
    /// let plan = planner.plan(&PlanRequest::new(can, grasp_id!(9), grasp_id!(8)), &mut planner.scratch()).unwrap();
    /// let step = plan.steps().next().unwrap();
    /// assert_eq!((step.from(), step.to(), step.probability()), (Some(grasp_id!(9)), Some(grasp_id!(8)), 0.8));
    /// assert_eq!(ActionLibrary::shipped().describe(step.actions()), "finger-gait-middle");
    /// ```
    pub fn steps(&self) -> impl Iterator<Item = Step> + '_ {
        (0..self.transitions()).map(|k| Step {
            from: self.states[k],
            to: self.states[k + 1],
            probability: self.step_p[k],
            actions: self.actions[k],
        })
    }

    /// This plan with step k's actions `sequence(state k, state k + 1)`.
    ///
    /// # Real-time
    /// No allocation.
    #[inline]
    pub fn with_actions(mut self, sequence: impl Fn(usize, usize) -> ActionSequence) -> Plan {
        for k in 0..self.transitions() {
            self.actions[k] = sequence(usize::from(self.states[k]), usize::from(self.states[k + 1]));
        }
        self
    }

    /// Sets one step's actions (a plan read from the wire); ignored past the last step.
    pub fn set_step_actions(&mut self, step: usize, sequence: ActionSequence) {
        if step < self.transitions() {
            self.actions[step] = sequence;
        }
    }

    /// The tie-breaking order: `Less` means `self` is the better plan.
    pub fn rank_cmp(&self, other: &Plan) -> std::cmp::Ordering {
        use std::cmp::Ordering;
        if !probability_tie(self.probability, other.probability) {
            return other
                .probability
                .partial_cmp(&self.probability)
                .unwrap_or(Ordering::Equal);
        }
        self.len
            .cmp(&other.len)
            .then_with(|| self.states().cmp(other.states()))
    }
}

/// One transition of a [`Plan`]: [`Plan::steps`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Step {
    from: u16,
    to: u16,
    probability: f64,
    actions: ActionSequence,
}

impl Step {
    /// The grasp before (`None` for a state beyond the taxonomy).
    pub fn from(&self) -> Option<GraspId> {
        GraspId::from_index(usize::from(self.from))
    }

    /// The grasp aimed at.
    pub fn to(&self) -> Option<GraspId> {
        GraspId::from_index(usize::from(self.to))
    }

    /// The 0-based states (before, after).
    pub fn states(&self) -> (u16, u16) {
        (self.from, self.to)
    }

    /// Its success probability.
    pub fn probability(&self) -> f64 {
        self.probability
    }

    /// The action sequence to execute (names: [`crate::ActionLibrary::describe`]);
    /// empty when the hand offers none for this transition.
    pub fn actions(&self) -> &ActionSequence {
        &self.actions
    }
}
