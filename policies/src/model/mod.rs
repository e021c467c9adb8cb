//! The learned transition model: per object, the success probability of every
//! transition as the expert prior held as pseudo-counts plus observed trials (eq. 4.19),
//! or, for objects given pools ([`TransitionModel::with_pools`]), pooled with the other
//! objects of their pool (`pooling.rs`).

use crate::actions::{ActionSequence, TransitionActions, category_of_shortest};
use crate::objects::{ObjectCatalog, ObjectId};
use crate::pooling::Pools;
use crate::prior::{CategoryProbabilities, ExpertTable};
use crate::taxonomy::{GraspId, State, Taxonomy};
use std::sync::Arc;

pub use crate::fnv::Fnv1a;
mod trials;
pub use trials::{CatalogSize, FoldError, ModelError, Observed, Outcome};

/// Default weight of the prior in imaginary attempts (ha of eq. 4.18).
///
/// 10: one failed trial of a simple transition moves it from 0.8 to 0.73 (8 / 11), so
/// a single unlucky physical trial does not reroute plans, while after about ten
/// consistent outcomes the robot's own data weighs as much as the expert's guess; a
/// complex transition (0.2) that succeeds three times in a row rises to 0.38, above
/// two simple steps' 0.64 only once it keeps succeeding. Physical trials are costly,
/// so the prior must yield within tens of trials, not hundreds.
pub const DEFAULT_PRIOR_WEIGHT: f64 = 10.0;

/// Pseudo-counts and observed counts for every transition of every object class.
#[derive(Clone, Debug, PartialEq)]
pub struct TransitionModel {
    n: usize,
    prior_weight: f64,
    /// Per object: p_init (row-major n x n).
    initial: Vec<Arc<Vec<f64>>>,
    /// Per object: attempts, successes (row-major n x n).
    attempts: Vec<Arc<Vec<u64>>>,
    successes: Vec<Arc<Vec<u64>>>,
    /// Per object: the current p, kept in step with the counts.
    p: Vec<Arc<Vec<f64>>>,
    /// The candidate action sequences of every transition.
    actions: Arc<TransitionActions>,
    /// What the categories are worth: the prior of a candidate longer than its
    /// transition's shortest is its own length's category.
    probabilities: CategoryProbabilities,
    /// Per object: (attempts, successes) of every candidate, by
    /// [`TransitionActions`]' global slot.
    sequence_counts: Vec<Arc<Vec<[u64; 2]>>>,
    /// Per object: the candidate each transition's probability is that of (the best).
    named: Vec<Arc<Vec<u8>>>,
    /// Per object: the named candidate's actions, what each plan step carries (kept
    /// so a plan reads one cell per step).
    named_actions: Vec<Arc<Vec<ActionSequence>>>,
    /// How objects pool their evidence ([`TransitionModel::with_pools`]): each
    /// object alone in its pool unless pools were given.
    pools: Arc<Pools>,
    /// Per pool: the sum of its members' (attempts, successes) per cell, and per
    /// candidate slot (empty for a pool of one, which needs no sums).
    pool_counts: Vec<Arc<Vec<[u64; 2]>>>,
    pool_sequence_counts: Vec<Arc<Vec<[u64; 2]>>>,
}

impl TransitionModel {
    /// The object-dependent prior of section 4.3.3: p_ijm = p_ij from the expert table,
    /// 0 where grasp i or j is not compatible with the object, held as `prior_weight`
    /// imaginary attempts; no observations yet.
    ///
    /// ```
    /// use inhand_policies::*;
    /// let t = Taxonomy::shipped();
    /// let objects = ObjectCatalog::shipped(&t);
    /// let model = TransitionModel::from_prior(&t, &objects, &ExpertTable::shipped(),
    ///     CategoryProbabilities::default(), DEFAULT_PRIOR_WEIGHT).unwrap();
    /// let can = objects.resolve("can").unwrap();
    /// assert_eq!(model.probability(can, grasp_id!(9), grasp_id!(8)), 0.8);
    /// ```
    pub fn from_prior(
        taxonomy: &Taxonomy,
        objects: &ObjectCatalog,
        table: &ExpertTable,
        probabilities: CategoryProbabilities,
        prior_weight: f64,
    ) -> Result<TransitionModel, ModelError> {
        // Written so that NaN fails.
        if !(prior_weight > 0.0 && prior_weight <= 1e9) {
            return Err(ModelError::PriorWeight(prior_weight));
        }
        let CategoryProbabilities { simple, complex } = probabilities;
        if !(0.0 <= complex && complex <= simple && simple <= 1.0) {
            return Err(ModelError::CategoryProbabilities { simple, complex });
        }
        if table.len() != taxonomy.len() {
            return Err(ModelError::TableSize {
                table: table.len(),
                taxonomy: taxonomy.len(),
            });
        }
        let n = taxonomy.len();
        let mut initial = Vec::with_capacity(objects.object_count());
        for class in objects.objects().iter().filter_map(|o| objects.class(o.class)) {
            let mut matrix = vec![0.0; n * n];
            for gi in taxonomy.grasps().iter().map(|g| g.id) {
                for gj in taxonomy.grasps().iter().map(|g| g.id) {
                    matrix[gi.index() * n + gj.index()] = if gi == gj {
                        1.0
                    } else if class.is_compatible(gi) && class.is_compatible(gj) {
                        probabilities.of(table.get(gi, gj))
                    } else {
                        0.0
                    };
                }
            }
            initial.push(matrix);
        }
        let mut model = TransitionModel::from_initial(n, prior_weight, initial);
        model.probabilities = probabilities;
        Ok(model)
    }

    /// A model over `n` states from explicit initial probabilities (one row-major
    /// n x n matrix per object), for synthetic models in tests and benchmarks.
    /// Values are clamped to [0, 1] (NaN to 0) and the diagonal set to 1.
    pub fn from_initial(n: usize, prior_weight: f64, mut initial: Vec<Vec<f64>>) -> TransitionModel {
        for matrix in &mut initial {
            matrix.resize(n * n, 0.0);
            for i in 0..n {
                for j in 0..n {
                    let v = &mut matrix[i * n + j];
                    *v = if i == j {
                        1.0
                    } else if v.is_nan() {
                        0.0
                    } else {
                        v.clamp(0.0, 1.0)
                    };
                }
            }
        }
        // Per object behind an Arc: a clone (what the learner publishes) shares every
        // object, and learning copies only the object it changes.
        // Every object's vectors are its own (none shared at the start), so a model
        // no clone shares folds without allocating.
        let objects = initial.len();
        let zeros = || (0..objects).map(|_| Arc::new(vec![0u64; n * n])).collect();
        TransitionModel {
            n,
            prior_weight,
            p: initial.iter().map(|m| Arc::new(m.clone())).collect(),
            initial: initial.into_iter().map(Arc::new).collect(),
            attempts: zeros(),
            successes: zeros(),
            actions: Arc::new(TransitionActions::none(n)),
            probabilities: CategoryProbabilities::default(),
            sequence_counts: (0..objects).map(|_| Arc::new(Vec::new())).collect(),
            named: (0..objects).map(|_| Arc::new(vec![0u8; n * n])).collect(),
            named_actions: (0..objects)
                .map(|_| Arc::new(vec![ActionSequence::EMPTY; n * n]))
                .collect(),
            pools: Arc::new(Pools::alone(objects)),
            pool_counts: (0..objects).map(|_| Arc::new(Vec::new())).collect(),
            pool_sequence_counts: (0..objects).map(|_| Arc::new(Vec::new())).collect(),
        }
    }

    /// Objects that pool their evidence: `pool_of[m]` is object m's pool (its class),
    /// `strength` the pool strength k of [`crate::pooled_probability`]. An object
    /// alone in its pool learns by eq. 4.19 on its own counts, as without pools; the
    /// others by the pooled estimate (`pooling.rs`), every count already held kept.
    /// Refused: a `pool_of` that does not name every object, or a strength that is
    /// not a finite number above 0.
    ///
    /// ```
    /// use inhand_policies::*;
    /// let prior = vec![1.0, 0.8, 0.8, 1.0];
    /// // Objects 0 and 1 pool; object 2 learns alone.
    /// let mut model = TransitionModel::from_initial(2, 10.0, vec![prior.clone(); 3])
    ///     .with_pools(&[0, 0, 1], 10.0).unwrap();
    /// let (a, b) = (grasp_id!(1), grasp_id!(2));
    /// for _ in 0..20 {
    ///     model.fold_outcome(Outcome { object: ObjectId(0), from: a, to: b, success: false }).unwrap();
    /// }
    /// assert!(model.probability(ObjectId(1), a, b) < 0.8); // its pool-mate failed
    /// assert_eq!(model.probability(ObjectId(2), a, b), 0.8); // alone: untouched
    /// assert_eq!(model.pool_members(ObjectId(0)), [0, 1]);
    /// ```
    pub fn with_pools(mut self, pool_of: &[usize], strength: f64) -> Result<TransitionModel, ModelError> {
        let objects = self.objects();
        if pool_of.len() != objects {
            return Err(ModelError::Pools {
                objects,
                given: pool_of.len(),
            });
        }
        if !(strength.is_finite() && strength > 0.0) {
            return Err(ModelError::PoolStrength(strength));
        }
        let pools = pool_of.iter().copied().max().map_or(0, |p| p + 1);
        let mut members = vec![Vec::new(); pools];
        for (m, &pool) in pool_of.iter().enumerate() {
            members[pool].push(m as u32);
        }
        self.pools = Arc::new(Pools {
            of: pool_of.iter().map(|&p| p as u32).collect(),
            members,
            strength,
        });
        let cells = self.n * self.n;
        let slots = self.actions.total();
        self.pool_counts = (0..pools).map(|_| Arc::new(vec![[0u64; 2]; cells])).collect();
        self.pool_sequence_counts = (0..pools).map(|_| Arc::new(vec![[0u64; 2]; slots])).collect();
        for (m, &pool) in pool_of.iter().enumerate() {
            let counts = Arc::make_mut(&mut self.pool_counts[pool]);
            for (k, c) in counts.iter_mut().enumerate() {
                c[0] += self.attempts[m][k];
                c[1] += self.successes[m][k];
            }
            let sequence = Arc::make_mut(&mut self.pool_sequence_counts[pool]);
            for (slot, c) in sequence.iter_mut().enumerate() {
                if let Some([a, s]) = self.sequence_counts[m].get(slot) {
                    c[0] += a;
                    c[1] += s;
                }
            }
        }
        for m in 0..objects {
            for k in 0..cells {
                self.update_cell(m, k);
            }
        }
        Ok(self)
    }

    /// An object's prior p_init, row-major n x n.
    pub fn initial_matrix(&self, object: ObjectId) -> Option<&[f64]> {
        self.initial.get(object.index()).map(|m| m.as_slice())
    }

    /// Adds an object with no trials: its prior `initial` (row-major n x n, as
    /// [`TransitionModel::from_initial`] takes it), in pool `pool` (its class's; a pool
    /// that does not exist yet is made). Returns the objects whose probabilities may
    /// have moved: the new one, and, when its pool had one member until now (whose
    /// estimate was then eq. 4.19 alone), that member too.
    pub fn add_object(&mut self, mut initial: Vec<f64>, pool: usize) -> Vec<u32> {
        let n = self.n;
        initial.resize(n * n, 0.0);
        for i in 0..n {
            for j in 0..n {
                let v = &mut initial[i * n + j];
                *v = if i == j {
                    1.0
                } else if v.is_nan() {
                    0.0
                } else {
                    v.clamp(0.0, 1.0)
                };
            }
        }
        let m = self.objects();
        self.p.push(Arc::new(initial.clone()));
        self.initial.push(Arc::new(initial));
        self.attempts.push(Arc::new(vec![0; n * n]));
        self.successes.push(Arc::new(vec![0; n * n]));
        self.sequence_counts
            .push(Arc::new(vec![[0; 2]; self.actions.total()]));
        self.named.push(Arc::new(vec![0; n * n]));
        self.named_actions
            .push(Arc::new(vec![ActionSequence::EMPTY; n * n]));
        let pools = Arc::make_mut(&mut self.pools);
        pools.of.push(pool as u32);
        if pools.members.len() <= pool {
            pools.members.resize(pool + 1, Vec::new());
        }
        let was = pools.members[pool].clone();
        pools.members[pool].push(m as u32);
        let (cells, slots) = (n * n, self.actions.total());
        while self.pool_counts.len() <= pool {
            self.pool_counts.push(Arc::new(Vec::new()));
            self.pool_sequence_counts.push(Arc::new(Vec::new()));
        }
        if was.len() < 2 {
            // Sums were not kept for a pool of one: its member's counts are its sums.
            let mut counts = vec![[0u64; 2]; cells];
            let mut sequence = vec![[0u64; 2]; slots];
            for &member in &was {
                let member = member as usize;
                for (k, c) in counts.iter_mut().enumerate() {
                    *c = [self.attempts[member][k], self.successes[member][k]];
                }
                for (slot, c) in sequence.iter_mut().enumerate() {
                    *c = self.sequence_counts[member]
                        .get(slot)
                        .copied()
                        .unwrap_or_default();
                }
            }
            self.pool_counts[pool] = Arc::new(counts);
            self.pool_sequence_counts[pool] = Arc::new(sequence);
        }
        let mut moved = vec![m as u32];
        if was.len() == 1 {
            moved.extend(&was);
        }
        for &o in &moved {
            for k in 0..cells {
                self.update_cell(o as usize, k);
            }
        }
        moved
    }

    /// The objects that learn with `object` (its pool, itself included, ascending):
    /// the ones whose probabilities a trial of `object` changes.
    pub fn pool_members(&self, object: ObjectId) -> &[u32] {
        self.pools
            .of
            .get(object.index())
            .map_or(&[][..], |&p| &self.pools.members[p as usize])
    }

    /// Object m's pool, when it has other members (its sums are then kept).
    fn shared_pool(&self, m: usize) -> Option<usize> {
        let pool = *self.pools.of.get(m)? as usize;
        (self.pools.members[pool].len() > 1).then_some(pool)
    }

    /// Puts action sequences behind the transitions: each candidate learns its own
    /// success (eq. 4.19 with its own counts), a transition's probability is its best
    /// candidate's, and counts already held go to each transition's first candidate.
    /// A candidate as long as the transition's shortest starts from p_init; a longer
    /// one from its own length's category, never above p_init. With one candidate per
    /// transition nothing changes: its counts are the transition's.
    ///
    /// ```
    /// use inhand_policies::*;
    /// let t = Taxonomy::shipped();
    /// let mut planner = Planner::shipped();
    /// let pen = planner.objects().resolve("pen").unwrap();
    /// // 8 -> 6: one synergy gait, or the ring and the little finger one by one.
    /// let (from, to) = (grasp_id!(8), grasp_id!(6));
    /// let model = planner.model();
    /// assert_eq!(model.actions().candidates(7, 5).len(), 2);
    /// assert_eq!(model.named_candidate(pen, from, to), 0);
    /// assert_eq!(model.sequence_probability(pen, from, to, 1), 0.2);
    /// ```
    pub fn with_actions(mut self, actions: TransitionActions) -> TransitionModel {
        assert_eq!(
            actions.states(),
            self.n,
            "action sequences for a model of another size"
        );
        self.actions = Arc::new(actions);
        for m in 0..self.objects() {
            let mut counts = vec![[0u64; 2]; self.actions.total()];
            for k in 0..self.n * self.n {
                if !self.actions.candidates(k / self.n, k % self.n).is_empty() {
                    counts[self.actions.offset(k)] = [self.attempts[m][k], self.successes[m][k]];
                }
            }
            self.sequence_counts[m] = Arc::new(counts);
            for k in 0..self.n * self.n {
                self.update_cell(m, k);
            }
        }
        if self.pools.members.iter().any(|m| m.len() > 1) {
            // The candidate slots changed: the pools' sums are made again.
            let pools = self.pools.clone();
            let pool_of: Vec<usize> = pools.of.iter().map(|&p| p as usize).collect();
            return self
                .with_pools(&pool_of, pools.strength)
                .expect("the pools were valid");
        }
        self
    }

    /// The candidate action sequences of every transition.
    pub fn actions(&self) -> &TransitionActions {
        &self.actions
    }

    /// The prior of candidate `c` of cell `k` of object `m`.
    fn candidate_prior(&self, m: usize, k: usize, c: usize) -> f64 {
        let (i, j) = (k / self.n, k % self.n);
        let candidates = self.actions.candidates(i, j);
        let initial = self.initial[m][k];
        match (candidates.first(), candidates.get(c)) {
            (Some(first), Some(this)) if this.len() > first.len() => {
                initial.min(self.probabilities.of(category_of_shortest(Some(this.len()))))
            }
            _ => initial,
        }
    }

    /// Recomputes p and the named candidate of one cell from its counts.
    fn update_cell(&mut self, m: usize, k: usize) {
        let (i, j) = (k / self.n, k % self.n);
        let count = self.actions.candidates(i, j).len();
        if i == j {
            return;
        }
        let pool = self.shared_pool(m);
        let (p, named) = if count == 0 {
            let own = [self.attempts[m][k], self.successes[m][k]];
            let p = self.pools.estimate(
                self.prior_weight,
                self.initial[m][k],
                own,
                pool.map(|p| self.pool_counts[p][k]),
            );
            (p, 0)
        } else {
            let base = self.actions.offset(k);
            let mut best = (f64::NEG_INFINITY, 0usize);
            for c in 0..count {
                let own = self.sequence_counts[m][base + c];
                let pooled = pool.map(|p| self.pool_sequence_counts[p][base + c]);
                let p = self
                    .pools
                    .estimate(self.prior_weight, self.candidate_prior(m, k, c), own, pooled);
                if p > best.0 {
                    best = (p, c);
                }
            }
            best
        };
        Arc::make_mut(&mut self.p[m])[k] = p;
        if self.named[m][k] != named as u8 {
            Arc::make_mut(&mut self.named[m])[k] = named as u8;
        }
        let sequence = self
            .actions
            .candidates(i, j)
            .get(named)
            .copied()
            .unwrap_or(ActionSequence::EMPTY);
        if self.named_actions[m][k] != sequence {
            Arc::make_mut(&mut self.named_actions[m])[k] = sequence;
        }
    }

    /// Which candidate of `from -> to` the model names (its best; 0 when there is none).
    pub fn named_candidate(&self, object: ObjectId, from: GraspId, to: GraspId) -> usize {
        self.named_candidate_at(object, from.index(), to.index())
    }

    /// [`TransitionModel::named_candidate`] by 0-based states.
    pub fn named_candidate_at(&self, object: ObjectId, i: usize, j: usize) -> usize {
        if i >= self.n || j >= self.n {
            return 0;
        }
        self.named
            .get(object.index())
            .map_or(0, |m| usize::from(m[i * self.n + j]))
    }

    /// The action sequence a plan step `i -> j` carries: the named candidate, empty when
    /// the hand offers none.
    ///
    /// # Real-time
    /// O(1), no allocation.
    pub fn named_sequence_at(&self, object: ObjectId, i: usize, j: usize) -> ActionSequence {
        if i >= self.n || j >= self.n {
            return ActionSequence::EMPTY;
        }
        self.named_actions
            .get(object.index())
            .map_or(ActionSequence::EMPTY, |m| m[i * self.n + j])
    }

    /// Candidate `candidate`'s current success probability on `from -> to` (0 when the
    /// transition has no such candidate).
    pub fn sequence_probability(
        &self,
        object: ObjectId,
        from: GraspId,
        to: GraspId,
        candidate: usize,
    ) -> f64 {
        let (i, j, m) = (from.index(), to.index(), object.index());
        if i >= self.n
            || j >= self.n
            || m >= self.objects()
            || candidate >= self.actions.candidates(i, j).len()
        {
            return 0.0;
        }
        let k = i * self.n + j;
        let slot = self.actions.offset(k) + candidate;
        let pool = self.shared_pool(m).map(|p| self.pool_sequence_counts[p][slot]);
        self.pools.estimate(
            self.prior_weight,
            self.candidate_prior(m, k, candidate),
            self.sequence_counts[m][slot],
            pool,
        )
    }

    /// Observed (attempts, successes) of one candidate of `from -> to`.
    pub fn sequence_observed(
        &self,
        object: ObjectId,
        from: GraspId,
        to: GraspId,
        candidate: usize,
    ) -> (u64, u64) {
        let (i, j, m) = (from.index(), to.index(), object.index());
        if i >= self.n
            || j >= self.n
            || m >= self.objects()
            || candidate >= self.actions.candidates(i, j).len()
        {
            return (0, 0);
        }
        let [a, s] = self.sequence_counts[m][self.actions.offset(i * self.n + j) + candidate];
        (a, s)
    }

    /// Number of states (grasp types).
    pub fn states(&self) -> usize {
        self.n
    }

    /// Number of object classes.
    pub fn objects(&self) -> usize {
        self.p.len()
    }

    /// ha, the prior's weight in imaginary attempts.
    pub fn prior_weight(&self) -> f64 {
        self.prior_weight
    }

    /// The current success probability of `from -> to` for `object`: 1 for staying,
    /// 0 for anything outside the model.
    pub fn probability(&self, object: ObjectId, from: GraspId, to: GraspId) -> f64 {
        let (i, j) = (from.index(), to.index());
        if i >= self.n || j >= self.n {
            return 0.0;
        }
        self.p.get(object.index()).map_or(0.0, |m| m[i * self.n + j])
    }

    /// The next-state distribution of action a_{from,to} taken in grasp `from`
    /// (eq. 4.9-4.12): success to `to` with p, else the failure state.
    pub fn action_outcomes(&self, object: ObjectId, from: GraspId, to: GraspId) -> [(State, f64); 2] {
        let p = self.probability(object, from, to);
        [(State::Grasp(to), p), (State::Failure, 1.0 - p)]
    }

    /// The row-major n x n probability matrix of an object (what the solver reads).
    pub fn matrix(&self, object: ObjectId) -> Option<&[f64]> {
        self.p.get(object.index()).map(|m| m.as_slice())
    }

    /// The prior probability p_init of `from -> to` for `object`.
    pub fn initial_probability(&self, object: ObjectId, from: GraspId, to: GraspId) -> f64 {
        self.initial_at(object, from.index(), to.index())
    }

    /// p_init of the 0-based states `i -> j` (0 outside the model), for models of any size.
    pub fn initial_at(&self, object: ObjectId, i: usize, j: usize) -> f64 {
        if i >= self.n || j >= self.n {
            return 0.0;
        }
        self.initial
            .get(object.index())
            .map_or(0.0, |m| m[i * self.n + j])
    }

    /// Observed (attempts, successes) of `from -> to` for `object`.
    pub fn observed(&self, object: ObjectId, from: GraspId, to: GraspId) -> (u64, u64) {
        self.observed_at(object, from.index(), to.index())
    }

    /// Observed (attempts, successes) of the 0-based states `i -> j`, for models of any size.
    pub fn observed_at(&self, object: ObjectId, i: usize, j: usize) -> (u64, u64) {
        if i >= self.n || j >= self.n || object.index() >= self.objects() {
            return (0, 0);
        }
        let k = i * self.n + j;
        (
            self.attempts[object.index()][k],
            self.successes[object.index()][k],
        )
    }

    /// Folds one trial into the model: Na += 1, Ns += success, and
    /// p = (ha * p_init + Ns) / (ha + Na) (eq. 4.19). Integer counts and one formula,
    /// so replaying the same outcomes in any order gives a bit-identical model.
    ///
    /// # Real-time
    /// O(1), no allocation; touches one matrix cell.
    ///
    /// ```
    /// use inhand_policies::*;
    /// let t = Taxonomy::shipped();
    /// let objects = ObjectCatalog::shipped(&t);
    /// let mut model = TransitionModel::from_prior(&t, &objects, &ExpertTable::shipped(),
    ///     CategoryProbabilities::default(), 10.0).unwrap();
    /// let can = objects.resolve("can").unwrap();
    /// model.fold_outcome(Outcome { object: can, from: grasp_id!(9), to: grasp_id!(8), success: false }).unwrap();
    /// assert_eq!(model.probability(can, grasp_id!(9), grasp_id!(8)), (10.0 * 0.8 + 0.0) / (10.0 + 1.0));
    /// ```
    pub fn fold_outcome(&mut self, outcome: Outcome) -> Result<(), FoldError> {
        self.fold_sequence_outcome(outcome, 0)
    }

    /// Folds one trial of candidate action sequence `candidate` of the transition
    /// ([`TransitionModel::fold_outcome`] is candidate 0, the shortest): its counts and
    /// the transition's grow, and the transition's probability becomes its best
    /// candidate's. A transition the hand offers no sequence for takes only candidate 0.
    ///
    /// # Real-time
    /// O(candidates), no allocation in a model no clone shares.
    ///
    /// ```
    /// use inhand_policies::*;
    /// let mut planner = Planner::shipped();
    /// let pen = planner.objects().resolve("pen").unwrap();
    /// let (from, to) = (grasp_id!(8), grasp_id!(6));
    /// // The finger-by-finger way keeps working; the synergy gait keeps failing.
    /// for _ in 0..40 {
    ///     planner.fold_sequence_outcome(Outcome { object: pen, from, to, success: false }, 0).unwrap();
    ///     planner.fold_sequence_outcome(Outcome { object: pen, from, to, success: true }, 1).unwrap();
    /// }
    /// let model = planner.model();
    /// assert_eq!(model.named_candidate(pen, from, to), 1);
    /// assert_eq!(model.probability(pen, from, to), model.sequence_probability(pen, from, to, 1));
    /// assert_eq!(model.observed(pen, from, to), (80, 40));
    /// ```
    pub fn fold_sequence_outcome(&mut self, outcome: Outcome, candidate: usize) -> Result<(), FoldError> {
        self.add_observed_sequence(
            Observed {
                object: outcome.object,
                from: outcome.from,
                to: outcome.to,
                attempts: 1,
                successes: u64::from(outcome.success),
            },
            candidate,
        )
    }

    /// Adds observed counts to one transition (what an import of another robot's
    /// trials does): Na += attempts, Ns += successes, then eq. 4.19. Folding N outcomes
    /// one by one and adding their totals at once give bit-identical models.
    ///
    /// # Real-time
    /// O(1), no allocation.
    ///
    /// ```
    /// use inhand_policies::*;
    /// let mut a = Planner::shipped();
    /// let mut b = Planner::shipped();
    /// let can = a.objects().resolve("can").unwrap();
    /// let (from, to) = (grasp_id!(9), grasp_id!(8));
    /// for success in [true, false, true] {
    ///     a.fold_outcome(Outcome { object: can, from, to, success }).unwrap();
    /// }
    /// b.add_observed(&[Observed { object: can, from, to, attempts: 3, successes: 2 }]).unwrap();
    /// assert_eq!(a.model().fingerprint(), b.model().fingerprint());
    /// ```
    pub fn add_observed(&mut self, observed: Observed) -> Result<(), FoldError> {
        self.add_observed_sequence(observed, 0)
    }

    /// [`TransitionModel::add_observed`] for candidate `candidate` of the transition.
    ///
    /// # Real-time
    /// O(candidates), no allocation in a model no clone shares.
    pub fn add_observed_sequence(&mut self, observed: Observed, candidate: usize) -> Result<(), FoldError> {
        self.check_candidate(observed, candidate)?;
        let m = observed.object.index();
        let k = observed.from.index() * self.n + observed.to.index();
        let attempts = Arc::make_mut(&mut self.attempts[m]);
        attempts[k] = attempts[k].saturating_add(observed.attempts);
        let successes = Arc::make_mut(&mut self.successes[m]);
        successes[k] = successes[k].saturating_add(observed.successes);
        let with_candidates = !self.actions.candidates(k / self.n, k % self.n).is_empty();
        let slot = self.actions.offset(k) + candidate;
        if with_candidates {
            let counts = &mut Arc::make_mut(&mut self.sequence_counts[m])[slot];
            counts[0] = counts[0].saturating_add(observed.attempts);
            counts[1] = counts[1].saturating_add(observed.successes);
        }
        let Some(pool) = self.shared_pool(m) else {
            self.update_cell(m, k);
            return Ok(());
        };
        let add = |c: &mut [u64; 2]| {
            c[0] = c[0].saturating_add(observed.attempts);
            c[1] = c[1].saturating_add(observed.successes);
        };
        add(&mut Arc::make_mut(&mut self.pool_counts[pool])[k]);
        if with_candidates {
            add(&mut Arc::make_mut(&mut self.pool_sequence_counts[pool])[slot]);
        }
        // The pool moved: every member's estimate of this transition with it.
        let pools = Arc::clone(&self.pools);
        for &member in &pools.members[pool] {
            self.update_cell(member as usize, k);
        }
        Ok(())
    }

    /// What [`TransitionModel::add_observed_sequence`] would refuse.
    pub fn check_candidate(&self, observed: Observed, candidate: usize) -> Result<(), FoldError> {
        observed.check(CatalogSize {
            grasps: self.n,
            objects: self.objects(),
        })?;
        let candidates = self
            .actions
            .candidates(observed.from.index(), observed.to.index())
            .len();
        if candidate > 0 && candidate >= candidates {
            return Err(FoldError::Candidate {
                from: observed.from,
                to: observed.to,
                candidate,
                candidates,
            });
        }
        Ok(())
    }
}

impl TransitionModel {
    /// A 64-bit FNV-1a fingerprint of everything the model holds (size, prior weight,
    /// prior probabilities, counts): equal models have equal fingerprints, so two
    /// robots, or a replay and the live daemon, can be compared cheaply.
    ///
    /// ```
    /// use inhand_policies::*;
    /// let mut a = Planner::shipped();
    /// let b = Planner::shipped();
    /// assert_eq!(a.model().fingerprint(), b.model().fingerprint());
    /// let can = a.objects().resolve("can").unwrap();
    /// a.fold_outcome(Outcome { object: can, from: grasp_id!(9), to: grasp_id!(8), success: true }).unwrap();
    /// assert_ne!(a.model().fingerprint(), b.model().fingerprint());
    /// ```
    pub fn fingerprint(&self) -> u64 {
        let mut hash = Fnv1a::default();
        hash.write_u64(self.n as u64);
        hash.write_u64(self.p.len() as u64);
        hash.write_u64(self.prior_weight.to_bits());
        for m in 0..self.p.len() {
            for k in 0..self.n * self.n {
                hash.write_u64(self.initial[m][k].to_bits());
                hash.write_u64(self.attempts[m][k]);
                hash.write_u64(self.successes[m][k]);
            }
            // Counts of later candidates only: a model whose trials all went to each
            // transition's first candidate hashes as it did before action sequences.
            for k in 0..self.n * self.n {
                let candidates = self.actions.candidates(k / self.n, k % self.n).len();
                for c in 1..candidates {
                    let [a, s] = self.sequence_counts[m][self.actions.offset(k) + c];
                    if a > 0 {
                        hash.write_u64((k * 256 + c) as u64);
                        hash.write_u64(a);
                        hash.write_u64(s);
                    }
                }
            }
        }
        // Pools only when some object has company: a model without pools hashes as
        // it did before them.
        if self.pools.members.iter().any(|m| m.len() > 1) {
            hash.write_u64(self.pools.strength.to_bits());
            for &pool in &self.pools.of {
                hash.write_u64(u64::from(pool));
            }
        }
        hash.finish()
    }
}

pub use crate::pooling::eq_4_19;
