//! Precomputed policies: one solved [`ValueTable`] per (object, task), so a plan query
//! is a lookup walk, and the stochastic policy of Algorithm 1.

use crate::model::TransitionModel;
use crate::objects::ObjectId;
use crate::plan::Plan;
use crate::solver::{CellChange, MAX_HORIZON, Mask, ProbMatrix, Solved, Successors, ValueTable};
use std::sync::Arc;

/// Every (object, task) solved for one horizon.
///
/// Each table sits behind its own `Arc`: a clone (what the learner publishes) shares
/// them all, and re-solving copies only the tables it changes, when a published
/// generation still holds them.
#[derive(Clone, Debug)]
pub struct PolicySet {
    n: usize,
    horizon: usize,
    /// `objects[object][task]`.
    objects: Vec<Vec<Arc<ValueTable>>>,
    /// Each object's successor lists, as its tables were solved over: a constrained
    /// query repairs a table over them ([`PolicySet::solved`]).
    succ: Vec<Arc<Successors>>,
    /// Working memory of [`PolicySet::resolve_rows`], so folding allocates nothing.
    repair: Repair,
}

/// What re-solving by repair works in: the changed rows, the bit sets, an empty
/// mask and the table the repair is written to (swapped with the old one).
#[derive(Clone, Debug)]
struct Repair {
    changed: Vec<CellChange>,
    sources: Vec<u64>,
    work: Vec<u64>,
    unconstrained: Mask,
    spare: ValueTable,
}

impl PolicySet {
    /// Solves all objects x tasks of `model` (the precomputation; allocates).
    /// `horizon` is clamped to 1..=[`MAX_HORIZON`].
    ///
    /// ```
    /// use inhand_policies::*;
    /// let t = Taxonomy::shipped();
    /// let objects = ObjectCatalog::shipped(&t);
    /// let model = TransitionModel::from_prior(&t, &objects, &ExpertTable::shipped(),
    ///     CategoryProbabilities::default(), DEFAULT_PRIOR_WEIGHT).unwrap();
    /// let policies = PolicySet::solve(&model, DEFAULT_HORIZON);
    /// let can = objects.resolve("can").unwrap();
    /// let plan = policies.plan(&model, can, grasp_id!(9).index(), grasp_id!(8).index());
    /// assert_eq!(plan.states(), &[8, 7]); // grasps 9 -> 8, as 0-based states
    /// ```
    pub fn solve(model: &TransitionModel, horizon: usize) -> PolicySet {
        let horizon = horizon.clamp(1, MAX_HORIZON);
        let n = model.states();
        let mut set = PolicySet {
            n,
            horizon,
            objects: (0..model.objects())
                .map(|_| {
                    (0..n)
                        .map(|_| Arc::new(ValueTable::with_capacity(n, horizon)))
                        .collect()
                })
                .collect(),
            succ: (0..model.objects())
                .map(|_| Arc::new(Successors::with_capacity(n)))
                .collect(),
            repair: Repair {
                changed: Vec::with_capacity(n),
                sources: vec![0; n.div_ceil(64)],
                work: vec![0; 3 * n.div_ceil(64)],
                unconstrained: Mask::new(n),
                spare: ValueTable::with_capacity(n, horizon),
            },
        };
        for m in 0..model.objects() {
            set.resolve_object(model, ObjectId(m as u32));
        }
        set
    }

    /// Makes tables for the objects `model` has beyond this set's (registered since)
    /// and solves them (allocates).
    pub fn add_objects(&mut self, model: &TransitionModel) {
        let n = self.n;
        while self.objects.len() < model.objects() {
            let object = ObjectId(self.objects.len() as u32);
            self.objects.push(
                (0..n)
                    .map(|_| Arc::new(ValueTable::with_capacity(n, self.horizon)))
                    .collect(),
            );
            self.succ.push(Arc::new(Successors::with_capacity(n)));
            self.resolve_object(model, object);
        }
    }

    /// Re-solves the tasks of one object after its probabilities changed. Allocates
    /// only to copy that object's tables when another clone still shares them.
    pub fn resolve_object(&mut self, model: &TransitionModel, object: ObjectId) {
        let Some(matrix) = model.matrix(object).and_then(|p| ProbMatrix::new(self.n, p)) else {
            return;
        };
        let (Some(tables), Some(succ)) = (
            self.objects.get_mut(object.index()),
            self.succ.get_mut(object.index()),
        ) else {
            return;
        };
        Arc::make_mut(succ).build(matrix, None);
        for (task, table) in tables.iter_mut().enumerate() {
            Arc::make_mut(table).solve_sparse(succ, task, self.horizon, None);
        }
    }

    /// Re-solves the tasks of one object whose tables the changed rows can change:
    /// after probabilities changed only out of the states in `rows`, a task is solved
    /// again only when [`ValueTable::unchanged_by`] says its table would differ, and
    /// then as a repair of its old table ([`ValueTable::solve_from`], the changed
    /// rows as the sources): only cells the change reaches are recomputed. The
    /// result is exactly [`PolicySet::resolve_object`]'s. Returns how many tasks were
    /// solved again.
    pub fn resolve_rows(&mut self, model: &TransitionModel, object: ObjectId, rows: &[usize]) -> usize {
        let Some(matrix) = model.matrix(object).and_then(|p| ProbMatrix::new(self.n, p)) else {
            return 0;
        };
        let (Some(tables), Some(succ)) = (
            self.objects.get_mut(object.index()),
            self.succ.get_mut(object.index()),
        ) else {
            return 0;
        };
        let Repair {
            changed,
            sources,
            work,
            unconstrained,
            spare,
        } = &mut self.repair;
        changed.clear();
        succ.changed_cells(matrix, rows, changed);
        if changed.is_empty() {
            return 0;
        }
        Arc::make_mut(succ).update_rows(matrix, rows);
        sources.fill(0);
        for &r in rows.iter().filter(|&&r| r < self.n) {
            sources[r / 64] |= 1 << (r % 64);
        }
        let mut solved = 0;
        for (task, table) in tables.iter_mut().enumerate() {
            if !table.unchanged_by(succ, changed) {
                if !spare.solve_from(table, succ, unconstrained, sources, self.horizon, work) {
                    spare.solve_sparse(succ, task, self.horizon, None);
                }
                // The old table becomes the next spare (copied first only while a
                // published generation still holds it).
                std::mem::swap(Arc::make_mut(table), spare);
                solved += 1;
            }
        }
        solved
    }

    /// The horizon the tables were solved for.
    pub fn horizon(&self) -> usize {
        self.horizon
    }

    /// The solved table of (object, task), if both are in range.
    pub fn table(&self, object: ObjectId, task: usize) -> Option<&ValueTable> {
        if task >= self.n {
            return None;
        }
        self.objects.get(object.index())?.get(task).map(|t| &**t)
    }

    /// Whether this set and `other` hold the very same table of (object, task), one
    /// allocation shared between clones: then it is unchanged between them (a
    /// re-solve copies a table that a clone still shares before writing it). False
    /// when either has no such table.
    ///
    /// ```
    /// use inhand_policies::*;
    /// let mut planner = Planner::shipped();
    /// let before = planner.policies().clone();
    /// let pen = planner.objects().resolve("pen").unwrap();
    /// planner.fold_outcomes(&[Outcome { object: pen, from: grasp_id!(8), to: grasp_id!(6), success: false }]).unwrap();
    /// let task = grasp_id!(15).index();
    /// assert!(!planner.policies().shares_table(&before, pen, task));
    /// assert!(planner.policies().shares_table(&before, ObjectId(4), task));
    /// ```
    pub fn shares_table(&self, other: &PolicySet, object: ObjectId, task: usize) -> bool {
        fn get(set: &PolicySet, object: ObjectId, task: usize) -> Option<&Arc<ValueTable>> {
            set.objects.get(object.index())?.get(task)
        }
        match (get(self, object, task), get(other, object, task)) {
            (Some(a), Some(b)) => Arc::ptr_eq(a, b),
            _ => false,
        }
    }

    /// The solved table of (object, task) with the lists it was solved over: what a
    /// constrained query on this object starts from ([`crate::Query::solved`]).
    pub fn solved(&self, object: ObjectId, task: usize) -> Option<Solved<'_>> {
        Some(Solved {
            table: self.table(object, task)?,
            succ: self.succ.get(object.index())?,
        })
    }

    /// The optimal plan: a lookup walk over the precomputed choices.
    /// Out-of-range arguments give the unreachable plan.
    ///
    /// # Real-time
    /// No allocation, no locking, no solving: at most `horizon` table lookups.
    pub fn plan(&self, model: &TransitionModel, object: ObjectId, from: usize, to: usize) -> Plan {
        match (
            self.table(object, to),
            model.matrix(object).and_then(|p| ProbMatrix::new(self.n, p)),
        ) {
            (Some(table), Some(matrix)) => table.walk(matrix, from),
            _ => Plan::UNREACHABLE,
        }
    }

    /// The task relevance of grasp `from`: V*, the best success probability of
    /// reaching `to` within the horizon (0 out of range). It is [`PolicySet::plan`]'s
    /// probability up to rounding: the plan multiplies its steps first to last, the
    /// induction last to first, so the two may differ in the last bits (well within
    /// [`crate::TIE_TOLERANCE`]).
    ///
    /// # Real-time
    /// No allocation, no locking, no solving: one table lookup.
    pub fn relevance(&self, object: ObjectId, from: usize, to: usize) -> f64 {
        self.table(object, to)
            .map_or(0.0, |t| t.value(from, self.horizon))
    }

    /// The stochastic policy of Algorithm 1 at `state` for `task`: q_j proportional to
    /// Q*(a_{state,j}) = p(state -> j) * V*_{D-1}(j) over moves j != state, normalised.
    /// Writes q into `out[..n]` and returns the sum of Q* before normalising (0 when no
    /// move leads to the task; then `out` is all 0). At the task itself the policy is
    /// to stay, and `out` is all 0 as well.
    ///
    /// # Real-time
    /// No allocation: O(n).
    pub fn action_distribution(
        &self,
        model: &TransitionModel,
        object: ObjectId,
        state: usize,
        task: usize,
        out: &mut [f64],
    ) -> f64 {
        out.iter_mut().for_each(|q| *q = 0.0);
        let (Some(table), Some(matrix)) = (
            self.table(object, task),
            model.matrix(object).and_then(|p| ProbMatrix::new(self.n, p)),
        ) else {
            return 0.0;
        };
        if state >= self.n || state == task || out.len() < self.n {
            return 0.0;
        }
        let mut sum = 0.0;
        for (j, q) in out.iter_mut().enumerate().take(self.n) {
            if j != state {
                *q = table.action_value(matrix, state, j, self.horizon);
                sum += *q;
            }
        }
        if sum > 0.0 {
            out.iter_mut().take(self.n).for_each(|q| *q /= sum);
        }
        sum
    }
}
