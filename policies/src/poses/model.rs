//! The augmented model of one object class, states (grasp type, pose class), and its
//! solved tasks.

use super::classes::{PoseSet, TurnTable};
use crate::actions::{ActionLibrary, ActionSequence, category_of_shortest};
use crate::hand::HandProfile;
use crate::objects::ObjectId;
use crate::plan::Plan;
use crate::planner::Planner;
use crate::solver::{Listed, MAX_HORIZON, Successors, ValueTable};
use crate::taxonomy::{GraspId, GraspKind};

/// The palmar pinch, where gravity turns the object about its two contacts.
const PALMAR_PINCH: u8 = 9;

/// What a replan over the augmented model must not use (borrowed, so a request in
/// fixed arrays names it without allocating).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct Avoid<'a> {
    /// Grasp-to-grasp transitions, excluded in every pose.
    pub transitions: &'a [(GraspId, GraspId)],
    /// Grasps not to pass through, in any pose.
    pub grasps: &'a [GraspId],
    /// Posed states not to pass through.
    pub states: &'a [PosedState],
}

impl Avoid<'_> {
    /// True when it names nothing.
    pub fn is_empty(&self) -> bool {
        self.transitions.is_empty() && self.grasps.is_empty() && self.states.is_empty()
    }
}

/// A state of the augmented model: a grasp in a pose class.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub struct PosedState {
    /// The grasp type.
    pub grasp: GraspId,
    /// The pose class (index into the object's [`PoseSet`]).
    pub pose: usize,
}

/// A posed plan: states, each step's probability and actions.
#[derive(Clone, Debug, PartialEq)]
pub struct PosedPlan {
    /// The states, start first (empty: unreachable).
    pub states: Vec<PosedState>,
    /// Each transition's success probability.
    pub step_p: Vec<f64>,
    /// Each transition's action sequence.
    pub actions: Vec<ActionSequence>,
    /// The product of the steps (0 when unreachable).
    pub probability: f64,
}

/// The augmented model of one object class: 33 x P states, state `pose * 33 + grasp`.
#[derive(Clone, Debug)]
pub struct PosedModel {
    object: ObjectId,
    poses: PoseSet,
    grasps: usize,
    n: usize,
    /// The transitions with p > 0 out of each state (each links to its grasp's
    /// neighbours and its own rotations: a few percent of the cells), held only as
    /// these lists.
    succ: Successors,
    /// The action sequence of each listed transition, in listing order.
    actions: Vec<ActionSequence>,
    /// Bit g: the object can be held in grasp g + 1 (Fig. 4.6).
    pub(super) held: u64,
    /// ha of eq. 4.19, the planner's.
    pub(super) prior_weight: f64,
    /// The rotations tried, by (state before, state after): their prior and counts.
    /// Behind an `Arc`: a publish copies the model, and only rotation trials change it.
    pub(super) learned: std::sync::Arc<std::collections::BTreeMap<(u16, u16), super::trials::RotationTrials>>,
}

/// Why a posed query was refused.
#[derive(Debug, Clone, Copy, PartialEq, Eq, thiserror::Error)]
pub enum PosedError {
    /// The horizon is outside 1..=MAX_HORIZON.
    #[error("horizon {0} is outside 1..={max}", max = MAX_HORIZON)]
    Horizon(usize),
    /// A pose index outside the object's classes.
    #[error("pose {0} is not one of this object's pose classes")]
    Pose(usize),
    /// The grasp part of the request, as the grasp planner judges it.
    #[error(transparent)]
    Plan(#[from] crate::request::PlanError),
    /// The start's pose class is not one of the object's (the wire and the JSON
    /// number pose classes from 1, as the object's `poses` list them).
    #[error("from pose {} is not one of this object's pose classes", .0 + 1)]
    FromPose(usize),
    /// The task's pose class is not one of the object's.
    #[error("to pose {} is not one of this object's pose classes", .0 + 1)]
    ToPose(usize),
    /// More avoided posed states than [`MAX_AVOIDED`](crate::MAX_AVOIDED).
    #[error("{0} avoided posed states; at most {max} per request", max = crate::request::MAX_AVOIDED)]
    TooManyAvoidedStates(usize),
    /// An avoided posed state is not one of the object's states.
    #[error("avoided state {grasp}@{} (number {} of the avoided states) names a grasp outside the taxonomy or a pose that is not one of this object's pose classes", .pose + 1, .index + 1)]
    AvoidedState {
        /// Position in the request.
        index: usize,
        /// Its grasp.
        grasp: GraspId,
        /// Its pose index (0-based).
        pose: usize,
    },
    /// The avoided posed state is the task state.
    #[error("avoided state {grasp}@{} is the task state: a plan cannot avoid the state it must reach", .pose + 1)]
    TaskStateAvoided {
        /// Position in the request.
        index: usize,
        /// The task grasp.
        grasp: GraspId,
        /// Its pose index (0-based).
        pose: usize,
    },
}

impl PosedModel {
    /// The augmented model of `object` from `planner`'s current (learned) grasp model,
    /// for `hand` (which rotations it offers, how many in one transition):
    ///
    /// - (g, k) -> (g', k): the grasp model's p(g -> g') and its named actions;
    /// - (g, k) -> (g, k'): the category of the shortest sequence of 90-degree turns
    ///   from k to k' (one turn simple, more complex, none or more than the hand's
    ///   limit impossible) that `g` allows: `rotate-x/y/z` in a precision grasp (the
    ///   thesis's geometry planner "only applies to precision grasps"), and
    ///   `gravity-rotate` (about x, the axis of its two contacts) in the palmar pinch;
    ///   0 where the object cannot be held in g;
    /// - anything else: 0 (one transition changes the grasp or the pose, not both).
    ///
    /// ```
    /// use inhand_policies::*;
    /// let planner = Planner::shipped();
    /// let pen = planner.objects().resolve("pen").unwrap();
    /// let poses = PoseCatalog::shipped(planner.objects());
    /// let model = PosedModel::build(&planner, pen, poses.of(pen), &HandProfile::default_hand(planner.taxonomy()));
    /// assert_eq!(model.states(), 33 * 6);
    /// ```
    pub fn build(planner: &Planner, object: ObjectId, poses: &PoseSet, hand: &HandProfile) -> PosedModel {
        let library = ActionLibrary::shipped();
        let g = planner.taxonomy().len();
        let p = poses.len();
        let n = g * p;
        let grasp_model = planner.model();
        let mut matrix = vec![0.0; n * n];
        let mut actions = vec![ActionSequence::EMPTY; n * n];
        let code = |name: &str| library.code(name).ok().filter(|&c| hand.offers(c));
        let rotate = [code("rotate-x"), code("rotate-y"), code("rotate-z")];
        let gravity = code("gravity-rotate");
        let probabilities = planner.config().probabilities;
        // The turns a grasp allows, with the action performing each: the geometry
        // planner's rotations in precision grasps, and gravity about x in the palmar
        // pinch. Each distinct set's table of shortest turn sequences between poses is
        // computed once.
        let mut tables: Vec<(Vec<(i8, u8)>, TurnTable)> = Vec::new();
        let held = |i: usize| {
            GraspId::from_index(i).is_some_and(|id| {
                planner
                    .objects()
                    .classes()
                    .get(object.index())
                    .is_some_and(|c| c.is_compatible(id))
            })
        };
        for i in 0..g {
            let Some(grasp) = GraspId::from_index(i).and_then(|id| planner.taxonomy().grasp(id)) else {
                continue;
            };
            let row = |k: usize, j: usize| (k * g + i) * n + k * g + j;
            for k in 0..p {
                matrix[row(k, i)] = 1.0;
                for j in (0..g).filter(|&j| j != i) {
                    matrix[row(k, j)] = grasp_model.matrix(object).map_or(0.0, |m| m[i * g + j]);
                    actions[row(k, j)] = grasp_model.named_sequence_at(object, i, j);
                }
            }
            if !held(i) || p == 1 {
                continue;
            }
            let mut axes: Vec<(i8, u8)> = Vec::new();
            if grasp.kind == GraspKind::Precision {
                for (a, c) in rotate.iter().enumerate() {
                    if let Some(c) = c {
                        axes.push((a as i8 + 1, *c));
                    }
                }
            }
            if grasp.id.get() == PALMAR_PINCH
                && let Some(c) = gravity
            {
                axes.push((1, c));
            }
            if axes.is_empty() {
                continue;
            }
            let table = match tables.iter().position(|(a, _)| *a == axes) {
                Some(t) => t,
                None => {
                    tables.push((axes.clone(), poses.shortest_turns(&axes, hand.max_actions())));
                    tables.len() - 1
                }
            };
            let shortest = &tables[table].1;
            for k in 0..p {
                for k2 in (0..p).filter(|&k2| k2 != k) {
                    if let Some(first) = shortest[k * p + k2] {
                        let cell = (k * g + i) * n + k2 * g + i;
                        matrix[cell] = probabilities.of(category_of_shortest(Some(first.len())));
                        actions[cell] = first;
                    }
                }
            }
        }
        // Kept as lists: at 792 states the dense matrix alone would be 5 MB an object.
        let rows: Vec<Vec<(usize, f64)>> = (0..n)
            .map(|s| {
                (0..n)
                    .filter(|&j| j != s && matrix[s * n + j] > 0.0)
                    .map(|j| (j, matrix[s * n + j]))
                    .collect()
            })
            .collect();
        let succ = Successors::from_rows(n, &rows);
        let listed = rows
            .iter()
            .enumerate()
            .flat_map(|(s, row)| row.iter().map(move |&(j, _)| s * n + j));
        let actions = listed.map(|cell| actions[cell]).collect();
        PosedModel {
            object,
            poses: poses.clone(),
            grasps: g,
            n,
            succ,
            actions,
            held: (0..g.min(64))
                .filter(|&i| held(i))
                .fold(0, |bits, i| bits | 1 << i),
            prior_weight: grasp_model.prior_weight(),
            learned: std::sync::Arc::default(),
        }
    }

    /// The success probability of the transition between two states (1 for a stay).
    pub fn probability(&self, from: usize, to: usize) -> f64 {
        self.succ.probability(from, to)
    }

    /// The states `from` links to (p > 0), ascending.
    pub(super) fn successors(&self, from: usize) -> impl Iterator<Item = usize> + '_ {
        self.succ.of_state(from).map(|(j, _)| j)
    }

    /// The action sequence of the transition between two states (empty if none).
    pub fn actions_of(&self, from: usize, to: usize) -> ActionSequence {
        self.succ
            .position(from, to)
            .map_or(ActionSequence::EMPTY, |k| self.actions[k])
    }

    /// The row-major n x n probability matrix (state `pose * 33 + grasp`), built for
    /// the caller (allocates n x n: for checks and brute-force comparisons).
    pub fn dense_matrix(&self) -> Vec<f64> {
        let mut m = vec![0.0; self.n * self.n];
        self.dense_into(&mut m, self.n);
        m
    }

    /// Writes the model's probabilities into the row-major `size` x `size` matrix
    /// `m` (`size` at least the model's states; the rows and columns past them are
    /// zero): what [`PosedModel::dense_matrix`] returns, into storage made before.
    ///
    /// # Real-time
    /// No allocation: one pass over the `size` x `size` cells.
    pub(super) fn dense_into(&self, m: &mut [f64], size: usize) {
        m.fill(0.0);
        for s in 0..self.n.min(size) {
            m[s * size + s] = 1.0;
            for (j, p) in self.succ.of_state(s) {
                m[s * size + j] = p;
            }
        }
    }

    /// Follows the grasp model after trials from grasp `from` (what one outcome can
    /// change): the grasp transitions out of `from` in every pose take `planner`'s
    /// current probabilities and actions, edited in place in the sparse lists (a
    /// transition that becomes possible is inserted, one that becomes impossible taken
    /// out): a few binary searches and shifts per pose, no rebuild, so the learner's
    /// batch is not slowed by the posed models it keeps. Tasks solved before are
    /// stale: solve again those still wanted.
    ///
    /// ```
    /// use inhand_policies::*;
    /// let mut planner = Planner::shipped();
    /// let pen = planner.objects().resolve("pen").unwrap();
    /// let poses = PoseCatalog::shipped(planner.objects());
    /// let hand = HandProfile::default_hand(planner.taxonomy());
    /// let mut model = PosedModel::build(&planner, pen, poses.of(pen), &hand);
    /// planner.fold_outcome(Outcome { object: pen, from: grasp_id!(8), to: grasp_id!(6), success: false }).unwrap();
    /// model.update_from(&planner, grasp_id!(8));
    /// let rebuilt = PosedModel::build(&planner, pen, poses.of(pen), &hand);
    /// assert_eq!(model.dense_matrix(), rebuilt.dense_matrix());
    /// ```
    pub fn update_from(&mut self, planner: &Planner, from: GraspId) {
        let g = self.grasps;
        self.update_targets(planner, from, 0..g);
    }

    /// [`PosedModel::update_from`] for only the transitions `from -> to` of `tos`
    /// (ascending), the cells a batch of trials changed (a trial changes the
    /// probability and the named actions of its own transition only): one search per
    /// pose and target instead of a walk of every target.
    ///
    /// ```
    /// use inhand_policies::*;
    /// let mut planner = Planner::shipped();
    /// let pen = planner.objects().resolve("pen").unwrap();
    /// let poses = PoseCatalog::shipped(planner.objects());
    /// let hand = HandProfile::default_hand(planner.taxonomy());
    /// let mut model = PosedModel::build(&planner, pen, poses.of(pen), &hand);
    /// planner.fold_outcome(Outcome { object: pen, from: grasp_id!(8), to: grasp_id!(6), success: false }).unwrap();
    /// model.update_cells(&planner, grasp_id!(8), [grasp_id!(6)]);
    /// let rebuilt = PosedModel::build(&planner, pen, poses.of(pen), &hand);
    /// assert_eq!(model.dense_matrix(), rebuilt.dense_matrix());
    /// ```
    pub fn update_cells(
        &mut self,
        planner: &Planner,
        from: GraspId,
        tos: impl IntoIterator<Item = GraspId, IntoIter: Clone>,
    ) {
        self.update_targets(planner, from, tos.into_iter().map(|t| t.index()));
    }

    /// The rows out of `from`, in every pose, for the targets `js` (ascending).
    fn update_targets(&mut self, planner: &Planner, from: GraspId, js: impl Iterator<Item = usize> + Clone) {
        let (g, i) = (self.grasps, from.index());
        if i >= g {
            return;
        }
        let grasp_model = planner.model();
        let object = self.object;
        let matrix = grasp_model.matrix(object);
        let mut changes = Vec::new();
        for k in 0..self.poses.len() {
            // The row's grasp transitions are its targets in [k g, k g + g), found
            // by searching on from the last one (the targets ascend).
            let (base, targets, probabilities) = self.succ.row_mut(k * g + i);
            let mut c = 0;
            for j in js.clone().filter(|&j| j != i && j < g) {
                let p = matrix.map_or(0.0, |m| m[i * g + j]);
                c += targets[c..].partition_point(|&t| usize::from(t) < k * g + j);
                let listed = c < targets.len() && usize::from(targets[c]) == k * g + j;
                match (listed, p > 0.0) {
                    (true, true) => {
                        probabilities[c] = p;
                        self.actions[base + c] = grasp_model.named_sequence_at(object, i, j);
                    }
                    (false, false) => {}
                    _ => changes.push((k * g + i, k * g + j, p)),
                }
            }
        }
        self.splice(&changes, |_, j| grasp_model.named_sequence_at(object, i, j % g));
    }

    /// Applies `changes` (from, to, p; ascending) to the lists in one pass
    /// ([`Successors::splice`]), the actions in step: a transition inserted takes
    /// `actions(from, to)`.
    fn splice(&mut self, changes: &[(usize, usize, f64)], actions: impl Fn(usize, usize) -> ActionSequence) {
        if changes.is_empty() {
            return;
        }
        let moved = self.succ.splice(changes);
        self.actions = moved
            .iter()
            .map(|&m| match m {
                Listed::Kept(k) => self.actions[k],
                Listed::Inserted(c) => actions(changes[c].0, changes[c].1),
            })
            .collect();
    }

    /// Sets the probability of a transition between two states (inserting it, with no
    /// actions, when it was not listed).
    pub(super) fn set_probability(&mut self, from: usize, to: usize, p: f64) {
        if !self.succ.set_listed(from, to, p) {
            self.splice(&[(from, to, p)], |_, _| ActionSequence::EMPTY);
        }
    }

    /// Transitions with p > 0 (not counting stays).
    pub fn transitions(&self) -> usize {
        self.succ.transitions()
    }

    /// Bytes the model holds on the heap: the sparse lists the solver reads (next
    /// state, p, predecessor bits) and each listed transition's actions.
    pub fn heap_bytes(&self) -> usize {
        self.succ.transitions() * (2 + 8 + std::mem::size_of::<ActionSequence>())
            + (self.n + 1) * 4
            + self.n * self.n.div_ceil(64) * 8
    }

    /// A walk of one of this model's tasks (its states the model's indices) as posed
    /// states with each step's actions (allocates).
    pub fn posed_plan(&self, walked: &Plan) -> PosedPlan {
        if walked.is_unreachable() {
            return PosedPlan {
                states: Vec::new(),
                step_p: Vec::new(),
                actions: Vec::new(),
                probability: 0.0,
            };
        }
        let states: Vec<usize> = walked.states().iter().map(|&s| usize::from(s)).collect();
        PosedPlan {
            step_p: walked.step_probabilities().to_vec(),
            actions: states.windows(2).map(|w| self.actions_of(w[0], w[1])).collect(),
            probability: walked.probability(),
            states: states.iter().filter_map(|&s| self.state(s)).collect(),
        }
    }

    /// Grasp types of the model's taxonomy.
    pub(super) fn grasps(&self) -> usize {
        self.grasps
    }

    /// Number of states (33 x pose classes).
    pub fn states(&self) -> usize {
        self.n
    }

    /// The object class.
    pub fn object(&self) -> ObjectId {
        self.object
    }

    /// Its pose classes.
    pub fn poses(&self) -> &PoseSet {
        &self.poses
    }

    /// The state index of a posed state.
    pub fn index(&self, s: PosedState) -> usize {
        s.pose * self.grasps + s.grasp.index()
    }

    /// The posed state of an index.
    pub fn state(&self, index: usize) -> Option<PosedState> {
        Some(PosedState {
            grasp: GraspId::from_index(index % self.grasps)?,
            pose: index / self.grasps,
        })
    }

    /// The most likely sequence from `from` to grasp `to` in pose `pose` (`None`: any
    /// pose), within `horizon` transitions, by backward induction over the augmented
    /// model (its transitions listed sparsely: each state links to its grasp's
    /// neighbours and its own rotations). A task in any pose takes one step of the
    /// horizon's capacity: its horizon is at most MAX_HORIZON - 1.
    ///
    /// Not real-time: it allocates the tables of this one query.
    ///
    /// ```
    /// use inhand_policies::*;
    /// let planner = Planner::shipped();
    /// let pen = planner.objects().resolve("pen").unwrap();
    /// let poses = PoseCatalog::shipped(planner.objects());
    /// let model = PosedModel::build(&planner, pen, poses.of(pen), &HandProfile::default_hand(planner.taxonomy()));
    /// let along = poses.of(pen).parse("along+").unwrap();
    /// let across = poses.of(pen).parse("across+").unwrap();
    /// // Turned a quarter in a tripod grasp (14, precision): one rotation about y.
    /// let start = PosedState { grasp: grasp_id!(14), pose: along };
    /// let plan = model.plan(start, grasp_id!(14), Some(across), 9).unwrap();
    /// assert_eq!(plan.states.len(), 2);
    /// assert_eq!(ActionLibrary::shipped().describe(&plan.actions[0]), "rotate-y");
    /// ```
    pub fn plan(
        &self,
        from: PosedState,
        to: GraspId,
        pose: Option<usize>,
        horizon: usize,
    ) -> Result<PosedPlan, PosedError> {
        self.solve(to, pose, horizon)?.plan_from(self, from)
    }

    /// Solves one task (grasp `to` in pose `pose`, or any pose) once, for plans from
    /// any start ([`PosedTask::walk`], [`PosedTask::plan_from`]): a task is solved on
    /// its first query and its table kept by the caller.
    ///
    /// Allocates the task's table, O(horizon x states); the induction is
    /// O(horizon x transitions) over the sparse lists.
    pub fn solve(&self, to: GraspId, pose: Option<usize>, horizon: usize) -> Result<PosedTask, PosedError> {
        self.solve_avoiding(to, pose, horizon, &Avoid::default())
    }

    /// [`PosedModel::solve`] without the transitions and states `avoid` names (a
    /// replan after a transition turned out infeasible): a grasp-to-grasp transition
    /// excluded in every pose, a grasp avoided in every pose, posed states avoided.
    ///
    /// ```
    /// use inhand_policies::*;
    /// let planner = Planner::shipped();
    /// let pen = planner.objects().resolve("pen").unwrap();
    /// let poses = PoseCatalog::shipped(planner.objects());
    /// let model = PosedModel::build(&planner, pen, poses.of(pen), &HandProfile::default_hand(planner.taxonomy()));
    /// let start = PosedState { grasp: grasp_id!(8), pose: poses.of(pen).default_pose() };
    /// let avoid = Avoid { transitions: &[(grasp_id!(6), grasp_id!(22))], ..Avoid::default() };
    /// let plan = model.solve_avoiding(grasp_id!(15), None, 9, &avoid).unwrap().plan_from(&model, start).unwrap();
    /// assert!(plan.states.windows(2).all(|w| (w[0].grasp, w[1].grasp) != (grasp_id!(6), grasp_id!(22))));
    /// ```
    pub fn solve_avoiding(
        &self,
        to: GraspId,
        pose: Option<usize>,
        horizon: usize,
        avoid: &Avoid<'_>,
    ) -> Result<PosedTask, PosedError> {
        let mut task = PosedTask::with_capacity(self.n + 1, horizon + 1);
        self.solve_into(to, pose, horizon, avoid, &mut task)?;
        Ok(task)
    }

    /// [`PosedModel::solve_avoiding`] into storage made before
    /// ([`PosedTask::with_capacity`]): what a server solving a task on its first query
    /// uses, so that query does not allocate either.
    ///
    /// # Real-time
    /// No allocation or locking: O(horizon x transitions), bounded (0.87 ms at 792
    /// states, BENCHMARKS.md), over storage reserved at set-up. Refuses with
    /// [`PosedError::Horizon`] a task larger than the storage.
    pub fn solve_into(
        &self,
        to: GraspId,
        pose: Option<usize>,
        horizon: usize,
        avoid: &Avoid<'_>,
        out: &mut PosedTask,
    ) -> Result<(), PosedError> {
        if !(1..=MAX_HORIZON).contains(&horizon) {
            return Err(PosedError::Horizon(horizon));
        }
        if let Some(k) = pose.filter(|&k| k >= self.poses.len()) {
            return Err(PosedError::Pose(k));
        }
        if let Some(bad) = avoid.states.iter().find(|s| s.pose >= self.poses.len()) {
            return Err(PosedError::Pose(bad.pose));
        }
        // "Any pose" (of an object with several): one more state, entered with p = 1
        // from every pose of the task grasp, one step past the horizon.
        let any = pose.is_none() && self.poses.len() > 1;
        let (states, task, steps) = if any {
            (self.n + 1, self.n, horizon + 1)
        } else {
            let k = pose.unwrap_or(0);
            (self.n, self.index(PosedState { grasp: to, pose: k }), horizon)
        };
        if steps > MAX_HORIZON || !out.table.resize(states, steps) {
            return Err(PosedError::Horizon(horizon));
        }
        let (g, goal, extra) = (self.grasps, to.index(), self.n);
        let blocked_state = |j: usize| {
            j < extra
                && (avoid.grasps.iter().any(|a| a.index() == j % g)
                    || avoid.states.iter().any(|a| self.index(*a) == j))
        };
        let allowed = |s: usize, j: usize| {
            !blocked_state(j)
                && !avoid
                    .transitions
                    .iter()
                    .any(|(a, b)| a.index() == s % g && b.index() == j % g && s / g == j / g)
        };
        let solved = out.table.solve_rows(task, steps, |s| {
            let into_goal = (any && s < extra && s % g == goal).then_some((extra, 1.0));
            self.succ
                .of_state(s)
                .filter(move |&(j, _)| allowed(s, j))
                .chain(into_goal)
        });
        debug_assert!(solved, "the table was sized for this task");
        out.task = task;
        out.horizon = steps;
        out.extra = any.then_some(extra);
        out.goal_grasp = goal;
        Ok(())
    }
}

/// One solved task of a [`PosedModel`]: its value table (about
/// 11 x horizon x states bytes).
#[derive(Clone, Debug)]
pub struct PosedTask {
    pub(super) table: ValueTable,
    pub(super) task: usize,
    pub(super) horizon: usize,
    /// The goal state "any pose" adds.
    pub(super) extra: Option<usize>,
    /// The task grasp's index.
    pub(super) goal_grasp: usize,
}

/// A solved task and its model, as the walk reads them.
struct PosedChoices<'a> {
    task: &'a PosedTask,
    model: &'a PosedModel,
}

impl crate::solver::Choices for PosedChoices<'_> {
    type Error = std::convert::Infallible;
    fn value(&self, state: usize, steps: usize) -> Result<f64, Self::Error> {
        Ok(self.task.table.value(state, steps))
    }
    fn next(&self, state: usize, steps: usize) -> Result<u16, Self::Error> {
        Ok(self
            .task
            .table
            .choices_at(steps)
            .get(state)
            .copied()
            .unwrap_or(u16::MAX))
    }
    fn probability(&self, from: usize, to: usize) -> Result<f64, Self::Error> {
        Ok(if Some(to) == self.task.extra {
            1.0
        } else {
            self.model.probability(from, to)
        })
    }
}

impl PosedTask {
    /// Storage for tasks of up to `states` states (an object's 33 x P, plus one for
    /// "any pose") and `horizon` steps (plus one for "any pose"): about 11 x (horizon
    /// + 1) x states bytes. Allocates: set-up only.
    pub fn with_capacity(states: usize, horizon: usize) -> PosedTask {
        PosedTask {
            table: ValueTable::with_capacity(states, horizon),
            task: 0,
            horizon: 0,
            extra: None,
            goal_grasp: 0,
        }
    }

    /// V*: the success probability of the best sequence from `from` (what ranking
    /// candidate initial grasps reads).
    pub fn value(&self, model: &PosedModel, from: PosedState) -> f64 {
        if from.pose >= model.poses.len() {
            return 0.0;
        }
        self.table.value(model.index(from), self.horizon)
    }

    /// The plan from `from` as the solver's states (`pose * 33 + grasp`), the added
    /// goal state left out; a `Copy` plan.
    ///
    /// # Real-time
    /// No allocation or locking: at most horizon lookups.
    pub fn walk(&self, model: &PosedModel, from: PosedState) -> Plan {
        if from.pose >= model.poses.len() {
            return Plan::UNREACHABLE;
        }
        let choices = PosedChoices { task: self, model };
        let Ok(plan) = crate::solver::walk_choices(&choices, model.index(from), self.task, self.horizon);
        match self.extra {
            // The last step into the added state has p = 1: the product is unchanged.
            Some(_) if !plan.is_unreachable() => {
                let states = &plan.states()[..plan.states().len() - 1];
                Plan::from_parts(
                    states,
                    &plan.step_probabilities()[..states.len() - 1],
                    plan.probability(),
                )
                .unwrap_or(Plan::UNREACHABLE)
            }
            _ => plan,
        }
    }

    /// The most likely sequence from `from` (of `model`, the model it was solved on),
    /// as posed states with each step's actions.
    pub fn plan_from(&self, model: &PosedModel, from: PosedState) -> Result<PosedPlan, PosedError> {
        if from.pose >= model.poses.len() {
            return Err(PosedError::Pose(from.pose));
        }
        Ok(model.posed_plan(&self.walk(model, from)))
    }
}
