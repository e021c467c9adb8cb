//! Exact backward induction for the finite-horizon MDP of section 4.1, the plan walk,
//! constrained replanning and k-best alternatives (Yen's algorithm over the DP).
//!
//! States are 0-based indices into a row-major n x n probability matrix, so the same
//! code serves the 33-grasp taxonomy and synthetic models of any size.
//!
//! Value of a chain = product of its transition probabilities (eq. 4.16). With
//! staying free and failure absorbing, V_k(s) = max(V_{k-1}(s), max_j p_sj V_{k-1}(j))
//! is the best success probability of reaching the task within k transitions.
//! Ties: higher probability, then fewer transitions, then the lexicographically
//! smaller sequence; probabilities within a relative 1e-12 count as equal, because
//! the same factors multiplied in another order differ in the last bits.

/// Largest planning horizon (transitions) supported.
pub const MAX_HORIZON: usize = 32;
/// Longest plan, in grasps.
pub const MAX_PLAN_LEN: usize = MAX_HORIZON + 1;
/// The seed's horizon D (at most 10 grasps, 9 transitions).
pub const DEFAULT_HORIZON: usize = 9;
/// Most alternatives one query may ask for.
pub const MAX_ALTERNATIVES: usize = 16;
/// Relative tolerance under which two probabilities are a tie.
pub const TIE_TOLERANCE: f64 = 1e-12;

const NONE: u16 = u16::MAX;

/// True when `a` and `b` are equal up to [`TIE_TOLERANCE`] (relative).
pub fn probability_tie(a: f64, b: f64) -> bool {
    (a - b).abs() <= TIE_TOLERANCE * a.abs().max(b.abs())
}

/// A grasp sequence and its success probability; fixed capacity, `Copy`, no heap.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Plan {
    probability: f64,
    len: u8,
    states: [u16; MAX_PLAN_LEN],
    step_p: [f64; MAX_HORIZON],
}

impl Plan {
    /// The "unreachable" answer: probability 0, empty sequence.
    pub const UNREACHABLE: Plan = Plan {
        probability: 0.0,
        len: 0,
        states: [0; MAX_PLAN_LEN],
        step_p: [0.0; MAX_HORIZON],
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

    /// The states (0-based), first = start, last = task. Empty if unreachable.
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

/// A row-major n x n matrix of transition success probabilities.
#[derive(Clone, Copy, Debug)]
pub struct ProbMatrix<'a> {
    n: usize,
    p: &'a [f64],
}

impl<'a> ProbMatrix<'a> {
    /// Wraps a row-major slice of n * n probabilities; `None` if the length is wrong
    /// or n exceeds 65534 states.
    pub fn new(n: usize, p: &'a [f64]) -> Option<ProbMatrix<'a>> {
        (p.len() == n * n && n < usize::from(NONE)).then_some(ProbMatrix { n, p })
    }

    /// Number of states.
    pub fn states(&self) -> usize {
        self.n
    }

    /// p(i -> j).
    #[inline]
    pub fn get(&self, i: usize, j: usize) -> f64 {
        self.p[i * self.n + j]
    }
}

/// Transitions and states a plan must not use, as bit masks (built once per query).
#[derive(Clone, Debug)]
pub struct Mask {
    n: usize,
    words_per_row: usize,
    edges: Vec<u64>,
    nodes: Vec<u64>,
}

impl Mask {
    /// An empty mask over `n` states (allocates; do it at set-up).
    pub fn new(n: usize) -> Mask {
        let words_per_row = n.div_ceil(64);
        Mask {
            n,
            words_per_row,
            edges: vec![0; n * words_per_row],
            nodes: vec![0; words_per_row],
        }
    }

    /// Clears every bit.
    pub fn clear(&mut self) {
        self.edges.fill(0);
        self.nodes.fill(0);
    }

    /// Copies another mask of the same size.
    pub fn copy_from(&mut self, other: &Mask) {
        self.edges.copy_from_slice(&other.edges);
        self.nodes.copy_from_slice(&other.nodes);
    }

    /// Forbids the transition i -> j (ignored when out of range).
    pub fn block_edge(&mut self, i: usize, j: usize) {
        if i < self.n && j < self.n {
            self.edges[i * self.words_per_row + j / 64] |= 1 << (j % 64);
        }
    }

    /// Forbids entering state j (ignored when out of range).
    pub fn block_node(&mut self, j: usize) {
        if j < self.n {
            self.nodes[j / 64] |= 1 << (j % 64);
        }
    }

    /// True when i -> j may be used.
    #[inline]
    pub fn allows(&self, i: usize, j: usize) -> bool {
        self.nodes[j / 64] & (1 << (j % 64)) == 0
            && self.edges[i * self.words_per_row + j / 64] & (1 << (j % 64)) == 0
    }

    /// True when state j may be entered.
    pub fn allows_node(&self, j: usize) -> bool {
        self.nodes[j / 64] & (1 << (j % 64)) == 0
    }
}

/// The optimal values of every state at every number of remaining steps, for one task.
#[derive(Clone, Debug)]
pub struct ValueTable {
    n: usize,
    horizon: usize,
    /// Levels actually stored: once a level equals the one before, every later level
    /// would too (same inputs), so the induction stops and lookups clamp to it.
    levels: usize,
    task: usize,
    value: Vec<f64>,
    len: Vec<u8>,
    next: Vec<u16>,
}

impl ValueTable {
    /// Storage for `n` states and horizons up to `max_horizon` (allocates; set-up only).
    pub fn with_capacity(n: usize, max_horizon: usize) -> ValueTable {
        let cells = (max_horizon.min(MAX_HORIZON) + 1) * n;
        ValueTable {
            n,
            horizon: 0,
            levels: 0,
            task: 0,
            value: vec![0.0; cells],
            len: vec![0; cells],
            next: vec![NONE; cells],
        }
    }

    /// Solves task `task` with `horizon` transitions by backward induction.
    ///
    /// # Arguments
    /// * `matrix` - success probabilities, n x n, same n as the table.
    /// * `task` - the goal state (0-based).
    /// * `horizon` - at most this many transitions; at most the capacity given at creation.
    /// * `mask` - transitions and states to avoid (`None`: none).
    ///
    /// Returns false (and leaves the table unusable) when sizes do not fit.
    ///
    /// # Real-time
    /// No allocation or locking: O(horizon * n^2) over storage reserved at creation.
    ///
    /// ```
    /// use inhand_policies::{ProbMatrix, ValueTable};
    /// let p = [1.0, 0.5, 0.0, 1.0];
    /// let mut table = ValueTable::with_capacity(2, 3);
    /// assert!(table.solve(ProbMatrix::new(2, &p).unwrap(), 1, 3, None));
    /// assert_eq!(table.value(0, 3), 0.5);
    /// ```
    pub fn solve(
        &mut self,
        matrix: ProbMatrix<'_>,
        task: usize,
        horizon: usize,
        mask: Option<&Mask>,
    ) -> bool {
        let n = self.n;
        if matrix.states() != n || task >= n || (horizon + 1) * n > self.value.len() {
            return false;
        }
        self.horizon = horizon;
        self.levels = horizon;
        self.task = task;
        for s in 0..n {
            self.value[s] = if s == task { 1.0 } else { 0.0 };
            self.len[s] = 0;
            self.next[s] = NONE;
        }
        for k in 1..=horizon {
            let (before, after) = self.value.split_at_mut(k * n);
            let prev_v = &before[(k - 1) * n..];
            let cur_v = &mut after[..n];
            let (len_before, len_after) = self.len.split_at_mut(k * n);
            let prev_l = &len_before[(k - 1) * n..];
            let cur_l = &mut len_after[..n];
            let (next_before, next_after) = self.next.split_at_mut(k * n);
            let prev_n = &next_before[(k - 1) * n..];
            let cur_n = &mut next_after[..n];
            for s in 0..n {
                // Staying: the best chain of at most k - 1 transitions.
                let (mut best_v, mut best_l, mut best_n) = (prev_v[s], prev_l[s], prev_n[s]);
                if s != task {
                    for j in 0..n {
                        if j == s || prev_v[j] <= 0.0 {
                            continue;
                        }
                        let p = matrix.get(s, j);
                        if p <= 0.0 || mask.is_some_and(|m| !m.allows(s, j)) {
                            continue;
                        }
                        let v = p * prev_v[j];
                        let l = prev_l[j] + 1;
                        let better = if probability_tie(v, best_v) {
                            l < best_l || (l == best_l && (j as u16) < best_n)
                        } else {
                            v > best_v
                        };
                        if better {
                            (best_v, best_l, best_n) = (v, l, j as u16);
                        }
                    }
                }
                cur_v[s] = best_v;
                cur_l[s] = best_l;
                cur_n[s] = best_n;
            }
            if cur_v == prev_v && cur_l == prev_l && cur_n == prev_n {
                // A fixed point: level k equals level k - 1, and so would all later ones.
                self.levels = k - 1;
                break;
            }
        }
        true
    }

    /// The stored level for `steps` transitions left.
    #[inline]
    fn level(&self, steps: usize) -> usize {
        steps.min(self.levels)
    }

    /// Horizon of the last solve.
    pub fn horizon(&self) -> usize {
        self.horizon
    }

    /// Task of the last solve.
    pub fn task(&self) -> usize {
        self.task
    }

    /// V*: best success probability from `state` with `steps` transitions left (0 out of range).
    pub fn value(&self, state: usize, steps: usize) -> f64 {
        if state >= self.n || steps > self.horizon {
            return 0.0;
        }
        self.value[self.level(steps) * self.n + state]
    }

    /// Q*(a_{state,next}) with `steps` transitions left, including the move itself:
    /// p(state -> next) * V*_{steps-1}(next).
    pub fn action_value(&self, matrix: ProbMatrix<'_>, state: usize, next: usize, steps: usize) -> f64 {
        if steps == 0 || state >= self.n || next >= self.n {
            return 0.0;
        }
        if state == next {
            return self.value(state, steps - 1);
        }
        matrix.get(state, next) * self.value(next, steps - 1)
    }

    /// The optimal plan from `from` with the full horizon: a walk along the stored
    /// choices, its probability multiplied along the sequence in order.
    ///
    /// # Real-time
    /// No allocation or locking: at most `horizon` steps, writing into a `Copy` plan.
    pub fn walk(&self, matrix: ProbMatrix<'_>, from: usize) -> Plan {
        if from >= self.n || self.value(from, self.horizon) <= 0.0 {
            return Plan::UNREACHABLE;
        }
        let mut plan = Plan::UNREACHABLE;
        plan.probability = 1.0;
        plan.states[0] = from as u16;
        plan.len = 1;
        let (mut s, mut k) = (from, self.horizon);
        while s != self.task && k > 0 {
            let next = self.next[self.level(k) * self.n + s];
            if next == NONE {
                return Plan::UNREACHABLE;
            }
            let p = matrix.get(s, usize::from(next));
            plan.step_p[usize::from(plan.len) - 1] = p;
            plan.probability *= p;
            plan.states[usize::from(plan.len)] = next;
            plan.len += 1;
            s = usize::from(next);
            k -= 1;
        }
        if s == self.task { plan } else { Plan::UNREACHABLE }
    }
}

/// Working memory for constrained queries, reserved once so queries do not allocate.
#[derive(Clone, Debug)]
pub struct Scratch {
    n: usize,
    table: ValueTable,
    base: Mask,
    spur: Mask,
    candidates: Vec<Plan>,
}

/// Why a constrained query was refused.
#[derive(Debug, Clone, Copy, PartialEq, Eq, thiserror::Error)]
pub enum SolveError {
    /// The horizon is 0 or above the scratch's capacity.
    #[error("horizon {0} is outside 1..={max}", max = MAX_HORIZON)]
    Horizon(usize),
    /// A state index is outside the model.
    #[error("state {0} is outside the model")]
    State(usize),
    /// The scratch was made for another number of states.
    #[error("scratch space was made for another model size")]
    ScratchSize,
    /// More alternatives than [`MAX_ALTERNATIVES`] or than the output can hold.
    #[error("{0} alternatives asked; at most {max} per query", max = MAX_ALTERNATIVES)]
    Alternatives(usize),
    /// The task state is in the avoid list.
    #[error("the task grasp is in the avoid list")]
    TaskAvoided,
}

impl Scratch {
    /// Working memory for `n` states, horizons up to `max_horizon` (clamped to
    /// [`MAX_HORIZON`]) and up to [`MAX_ALTERNATIVES`] alternatives.
    pub fn new(n: usize, max_horizon: usize) -> Scratch {
        let max_horizon = max_horizon.min(MAX_HORIZON);
        Scratch {
            n,
            table: ValueTable::with_capacity(n, max_horizon),
            base: Mask::new(n),
            spur: Mask::new(n),
            candidates: Vec::with_capacity(MAX_ALTERNATIVES * MAX_HORIZON + 1),
        }
    }

    fn horizon_capacity(&self) -> usize {
        self.table.value.len() / self.n.max(1) - 1
    }

    fn load_constraints(&mut self, excluded: &[(u16, u16)], avoided: &[u16]) {
        self.base.clear();
        for &(i, j) in excluded {
            self.base.block_edge(usize::from(i), usize::from(j));
        }
        for &g in avoided {
            self.base.block_node(usize::from(g));
        }
    }

    fn check(
        &self,
        matrix: ProbMatrix<'_>,
        from: usize,
        to: usize,
        horizon: usize,
    ) -> Result<(), SolveError> {
        if matrix.states() != self.n {
            return Err(SolveError::ScratchSize);
        }
        if horizon == 0 || horizon > self.horizon_capacity() {
            return Err(SolveError::Horizon(horizon));
        }
        for s in [from, to] {
            if s >= self.n {
                return Err(SolveError::State(s));
            }
        }
        Ok(())
    }
}

/// A constrained query on one model, in solver states.
#[derive(Clone, Copy, Debug)]
pub struct Query<'a> {
    /// The object's success probabilities.
    pub matrix: ProbMatrix<'a>,
    /// Start state (0-based).
    pub from: usize,
    /// Task state (0-based).
    pub to: usize,
    /// Most transitions allowed (1..=the scratch's capacity).
    pub horizon: usize,
    /// Directed transitions (i, j) not to use.
    pub excluded: &'a [(u16, u16)],
    /// States not to enter (the start may be one: the hand is already there).
    pub avoided: &'a [u16],
}

/// The best plan under constraints, solved on the fly.
///
/// # Arguments
/// * `query` - model, start, task, horizon and constraints.
/// * `scratch` - working memory from [`Scratch::new`] for this model size.
///
/// # Real-time
/// No allocation or locking: one backward induction over `scratch`.
///
/// ```
/// use inhand_policies::{ProbMatrix, Query, Scratch, plan_constrained};
/// // 0 -> 1 -> 2 (0.9 * 0.9) beats 0 -> 2 (0.5) until 1 -> 2 is excluded.
/// let p = [1.0, 0.9, 0.5,  0.0, 1.0, 0.9,  0.0, 0.0, 1.0];
/// let matrix = ProbMatrix::new(3, &p).unwrap();
/// let mut scratch = Scratch::new(3, 9);
/// let query = Query { matrix, from: 0, to: 2, horizon: 9, excluded: &[], avoided: &[] };
/// assert_eq!(plan_constrained(&query, &mut scratch).unwrap().states(), &[0, 1, 2]);
/// let query = Query { excluded: &[(1, 2)], ..query };
/// assert_eq!(plan_constrained(&query, &mut scratch).unwrap().states(), &[0, 2]);
/// ```
pub fn plan_constrained(query: &Query<'_>, scratch: &mut Scratch) -> Result<Plan, SolveError> {
    Ok(solve_constrained(query, scratch)?.walk(query.matrix, query.from))
}

/// Solves the query's task under its constraints into `scratch` and returns the
/// table (its `from` is not used): the values a constrained policy acts on.
///
/// # Real-time
/// No allocation or locking: one backward induction over `scratch`.
pub fn solve_constrained<'s>(
    query: &Query<'_>,
    scratch: &'s mut Scratch,
) -> Result<&'s ValueTable, SolveError> {
    let &Query {
        matrix,
        from,
        to,
        horizon,
        excluded,
        avoided,
    } = query;
    scratch.check(matrix, from, to, horizon)?;
    if avoided.iter().any(|&a| usize::from(a) == to) && from != to {
        return Err(SolveError::TaskAvoided);
    }
    scratch.load_constraints(excluded, avoided);
    let Scratch { table, base, .. } = scratch;
    table.solve(matrix, to, horizon, Some(base));
    Ok(table)
}

/// The `k` best distinct loopless sequences from `from` to `to` with at most
/// `horizon` transitions, best first (Yen's algorithm; each spur path is one
/// backward induction with the root's states and the used deviations masked).
/// Writes them to `out[..returned]`; fewer than `k` when fewer sequences exist.
///
/// # Arguments
/// * `query` - as for [`plan_constrained`].
/// * `k` - how many (1..=[`MAX_ALTERNATIVES`], at most `out.len()`).
/// * `scratch` - working memory from [`Scratch::new`].
/// * `out` - receives the sequences.
///
/// # Real-time
/// No allocation or locking: candidates live in `scratch`, reserved at creation;
/// O(k * horizon) backward inductions.
///
/// ```
/// use inhand_policies::{ProbMatrix, Query, Scratch, Plan, k_best};
/// let p = [1.0, 0.9, 0.5,  0.0, 1.0, 0.9,  0.0, 0.0, 1.0];
/// let matrix = ProbMatrix::new(3, &p).unwrap();
/// let mut scratch = Scratch::new(3, 9);
/// let mut out = [Plan::UNREACHABLE; 3];
/// let query = Query { matrix, from: 0, to: 2, horizon: 9, excluded: &[], avoided: &[] };
/// let found = k_best(&query, 3, &mut scratch, &mut out).unwrap();
/// assert_eq!(found, 2);
/// assert_eq!(out[1].states(), &[0, 2]);
/// ```
pub fn k_best(
    query: &Query<'_>,
    k: usize,
    scratch: &mut Scratch,
    out: &mut [Plan],
) -> Result<usize, SolveError> {
    if k == 0 || k > MAX_ALTERNATIVES || k > out.len() {
        return Err(SolveError::Alternatives(k));
    }
    let &Query {
        matrix,
        from,
        to,
        horizon,
        ..
    } = query;
    let first = plan_constrained(query, scratch)?;
    if first.is_unreachable() {
        return Ok(0);
    }
    out[0] = first;
    let mut found = 1;
    if from == to {
        return Ok(found);
    }
    scratch.candidates.clear();
    while found < k {
        let last = out[found - 1];
        let last_states = last.states();
        for r in 0..last_states.len() - 1 {
            let spur_node = usize::from(last_states[r]);
            let root = &last_states[..=r];
            let budget = horizon - r;
            let Scratch {
                table,
                base,
                spur,
                candidates,
                ..
            } = &mut *scratch;
            spur.copy_from(base);
            for &s in &root[..r] {
                spur.block_node(usize::from(s));
            }
            for plan in &out[..found] {
                let states = plan.states();
                if states.len() > r + 1 && &states[..=r] == root {
                    spur.block_edge(spur_node, usize::from(states[r + 1]));
                }
            }
            table.solve(matrix, to, budget, Some(spur));
            let spur_plan = table.walk(matrix, spur_node);
            if spur_plan.is_unreachable() || spur_plan.transitions() == 0 {
                continue;
            }
            let mut states = [0u16; MAX_PLAN_LEN];
            states[..root.len()].copy_from_slice(root);
            let total_len = r + spur_plan.states().len();
            states[root.len()..total_len].copy_from_slice(&spur_plan.states()[1..]);
            let Some(candidate) = Plan::from_states(&states[..total_len], |i, j| matrix.get(i, j)) else {
                continue;
            };
            let known = candidates.iter().any(|c| c.states() == candidate.states())
                || out[..found].iter().any(|c| c.states() == candidate.states());
            if !known && candidates.len() < candidates.capacity() {
                candidates.push(candidate);
            }
        }
        let candidates = &mut scratch.candidates;
        let Some(best) = (0..candidates.len()).min_by(|&a, &b| candidates[a].rank_cmp(&candidates[b])) else {
            break;
        };
        out[found] = candidates.swap_remove(best);
        found += 1;
    }
    Ok(found)
}
