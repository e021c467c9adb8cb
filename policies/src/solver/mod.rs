//! The solver of the finite-horizon MDP of section 4.1, one algorithm per file:
//! [`backward_induction`] (exact values and the plan walk), [`constrained`] (replanning
//! with excluded transitions and avoided grasps) and [`k_best`] (Yen's algorithm over
//! the backward induction). This module holds what they share: the probability matrix,
//! the constraint masks, the scratch space and the query.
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

pub use crate::limits::{
    DEFAULT_HORIZON, MAX_ALTERNATIVES, MAX_HORIZON, MAX_PLAN_LEN, TIE_TOLERANCE, probability_tie,
};

mod backward_induction;
mod constrained;
mod incremental;
mod k_best;
mod spur;
mod walk;

pub use backward_induction::ValueTable;
pub use constrained::{plan_constrained, solve_constrained};
pub use k_best::k_best;
pub use walk::{Choices, walk_choices};

use crate::plan::Plan;

/// "No next state" in the stored choices.
const NONE: u16 = u16::MAX;

/// One transition whose probability moved: what a re-solve must check
/// ([`Successors::changed_cells`], [`ValueTable::unchanged_by`]).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct CellChange {
    /// The state the transition leaves.
    pub from: usize,
    /// The state it reaches.
    pub to: usize,
    /// Its probability before (0 when it was not listed).
    pub before: f64,
    /// Its probability after (0 when it is no longer listed).
    pub after: f64,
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

/// The transitions with p > 0 out of every state, in ascending order of the next
/// state (compressed rows), with any masked transitions left out. The backward
/// induction walks these lists instead of whole rows: the shipped objects use 2-20%
/// of the n x n cells, and the order is the dense loop's, so ties break the same way.
#[derive(Clone, Debug)]
pub struct Successors {
    n: usize,
    /// Row s is `next[start[s]..start[s + 1]]`.
    start: Vec<u32>,
    next: Vec<u16>,
    p: Vec<f64>,
    /// The predecessors of each state as a bit set: row j (`words` u64s) has bit s
    /// when s -> j is in the lists. The incremental solve spreads changes with these.
    before: Vec<u64>,
    words: usize,
}

impl Successors {
    /// Room for `n` states and every transition between them (allocates; set-up only).
    pub fn with_capacity(n: usize) -> Successors {
        let words = n.div_ceil(64);
        Successors {
            n,
            start: vec![0; n + 1],
            next: Vec::with_capacity(n * n),
            p: Vec::with_capacity(n * n),
            before: vec![0; n * words],
            words,
        }
    }

    /// The lists of `matrix`, leaving out what `mask` forbids.
    ///
    /// ```
    /// use inhand_policies::{ProbMatrix, Successors};
    /// let p = [1.0, 0.9, 0.0,  0.0, 1.0, 0.5,  0.2, 0.0, 1.0];
    /// let succ = Successors::of(ProbMatrix::new(3, &p).unwrap());
    /// assert_eq!(succ.of_state(0).collect::<Vec<_>>(), [(1, 0.9)]);
    /// assert_eq!(succ.of_state(2).collect::<Vec<_>>(), [(0, 0.2)]);
    /// ```
    pub fn of(matrix: ProbMatrix<'_>) -> Successors {
        let mut succ = Successors::with_capacity(matrix.states());
        succ.build(matrix, None);
        succ
    }

    /// Rebuilds the lists for `matrix` (same n as the capacity) without `mask`'s
    /// transitions and states; false when the sizes differ.
    ///
    /// # Real-time
    /// No allocation (the capacity is n x n): one pass over the n x n cells.
    pub fn build(&mut self, matrix: ProbMatrix<'_>, mask: Option<&Mask>) -> bool {
        let n = self.n;
        if matrix.states() != n {
            return false;
        }
        self.next.clear();
        self.p.clear();
        self.before.fill(0);
        for s in 0..n {
            self.start[s] = self.next.len() as u32;
            let row = &matrix.p[s * n..(s + 1) * n];
            for (j, &p) in row.iter().enumerate() {
                if j != s && p > 0.0 && mask.is_none_or(|m| m.allows(s, j)) {
                    self.next.push(j as u16);
                    self.p.push(p);
                    self.before[j * self.words + s / 64] |= 1 << (s % 64);
                }
            }
        }
        self.start[n] = self.next.len() as u32;
        true
    }

    /// The cells of the rows `rows` whose probability in `matrix` is not the listed
    /// one (an unlisted transition reads 0, as does a p <= 0 in `matrix`), appended to
    /// `out` by row and target: read before [`Successors::update_rows`], what
    /// [`ValueTable::unchanged_by`] checks. Out-of-range rows are skipped.
    ///
    /// # Real-time
    /// No allocation while `out` has room: one pass over each row.
    ///
    /// ```
    /// use inhand_policies::{CellChange, ProbMatrix, Successors};
    /// let mut p = [1.0, 0.5, 0.0, 0.25, 1.0, 0.0, 0.0, 0.0, 1.0];
    /// let succ = Successors::of(ProbMatrix::new(3, &p).unwrap());
    /// p[1] = 0.75;
    /// p[2] = 0.5;
    /// let mut changed = Vec::new();
    /// succ.changed_cells(ProbMatrix::new(3, &p).unwrap(), &[0, 1], &mut changed);
    /// assert_eq!(changed, [
    ///     CellChange { from: 0, to: 1, before: 0.5, after: 0.75 },
    ///     CellChange { from: 0, to: 2, before: 0.0, after: 0.5 },
    /// ]);
    /// ```
    pub fn changed_cells(&self, matrix: ProbMatrix<'_>, rows: &[usize], out: &mut Vec<CellChange>) {
        let n = self.n;
        if matrix.states() != n {
            return;
        }
        for &s in rows.iter().filter(|&&s| s < n) {
            let range = self.range(s);
            let mut listed = self.next[range.clone()].iter().zip(&self.p[range]).peekable();
            for (j, &p) in matrix.p[s * n..(s + 1) * n].iter().enumerate() {
                if j == s {
                    continue;
                }
                let before = match listed.peek() {
                    Some(&(&k, &q)) if usize::from(k) == j => {
                        listed.next();
                        q
                    }
                    _ => 0.0,
                };
                let after = if p > 0.0 { p } else { 0.0 };
                if before.to_bits() != after.to_bits() {
                    out.push(CellChange {
                        from: s,
                        to: j,
                        before,
                        after,
                    });
                }
            }
        }
    }

    /// [`Successors::build`] (without a mask) for `matrix` when only the rows `rows`
    /// changed since the lists were built: each such row whose transitions are the same
    /// ones (only their probabilities moved, the common case after an outcome) is
    /// written in place; otherwise everything is built again. The lists equal
    /// `build(matrix, None)`'s either way. False when the sizes differ.
    ///
    /// # Real-time
    /// No allocation: one pass over each changed row.
    ///
    /// ```
    /// use inhand_policies::{ProbMatrix, Successors};
    /// let mut p = [1.0, 0.5, 0.0, 0.25, 1.0, 0.0, 0.0, 0.0, 1.0];
    /// let mut succ = Successors::of(ProbMatrix::new(3, &p).unwrap());
    /// p[1] = 0.75; // the same transition, another probability
    /// assert!(succ.update_rows(ProbMatrix::new(3, &p).unwrap(), &[0]));
    /// assert_eq!(succ.probability(0, 1), 0.75);
    /// p[2] = 0.5; // a new transition
    /// assert!(succ.update_rows(ProbMatrix::new(3, &p).unwrap(), &[0]));
    /// assert_eq!(succ.of_state(0).collect::<Vec<_>>(), [(1, 0.75), (2, 0.5)]);
    /// assert_eq!(succ.predecessors(2), [0b1]);
    /// ```
    pub fn update_rows(&mut self, matrix: ProbMatrix<'_>, rows: &[usize]) -> bool {
        let n = self.n;
        if matrix.states() != n {
            return false;
        }
        let same_transitions = |s: usize| {
            let mut listed = self.next[self.range(s)].iter();
            let row = &matrix.p[s * n..(s + 1) * n];
            row.iter()
                .enumerate()
                .filter(|&(j, &p)| j != s && p > 0.0)
                .all(|(j, _)| listed.next().is_some_and(|&k| usize::from(k) == j))
                && listed.next().is_none()
        };
        if !rows.iter().all(|&s| s >= n || same_transitions(s)) {
            return self.build(matrix, None);
        }
        for &s in rows.iter().filter(|&&s| s < n) {
            for k in self.range(s) {
                self.p[k] = matrix.p[s * n + usize::from(self.next[k])];
            }
        }
        true
    }

    /// Lists given row by row: `rows[s]` is (next state, p) with p > 0, no stay,
    /// ascending in the next state (for models whose rows are built directly, too
    /// large to be read from a dense matrix).
    ///
    /// ```
    /// use inhand_policies::Successors;
    /// let succ = Successors::from_rows(3, &[vec![(1, 0.9)], vec![(0, 0.5), (2, 0.5)], vec![]]);
    /// assert_eq!(succ.probability(1, 2), 0.5);
    /// assert_eq!(succ.probability(2, 0), 0.0);
    /// assert_eq!(succ.probability(2, 2), 1.0);
    /// ```
    pub fn from_rows(n: usize, rows: &[Vec<(usize, f64)>]) -> Successors {
        let words = n.div_ceil(64);
        let total = rows.iter().take(n).map(Vec::len).sum();
        let mut succ = Successors {
            n,
            start: vec![0; n + 1],
            next: Vec::with_capacity(total),
            p: Vec::with_capacity(total),
            before: vec![0; n * words],
            words,
        };
        for s in 0..n {
            succ.start[s] = succ.next.len() as u32;
            for &(j, p) in rows.get(s).map_or(&[][..], Vec::as_slice) {
                if j < n && j != s && p > 0.0 {
                    succ.next.push(j as u16);
                    succ.p.push(p);
                    succ.before[j * words + s / 64] |= 1 << (s % 64);
                }
            }
        }
        succ.start[n] = succ.next.len() as u32;
        succ
    }

    /// The listed probability of `i -> j`: 1 for a stay, 0 when not listed.
    pub fn probability(&self, i: usize, j: usize) -> f64 {
        if i == j && i < self.n {
            return 1.0;
        }
        let range = self.range(i);
        match self.next[range.clone()].binary_search(&(j as u16)) {
            Ok(k) => self.p[range.start + k],
            Err(_) => 0.0,
        }
    }

    /// Sets the probability of a listed transition `i -> j` to `p` (> 0) in place;
    /// false (nothing changed) when it is not listed or `p` is not positive.
    ///
    /// ```
    /// use inhand_policies::Successors;
    /// let mut succ = Successors::from_rows(2, &[vec![(1, 0.9)], vec![]]);
    /// assert!(succ.set_listed(0, 1, 0.5));
    /// assert_eq!(succ.probability(0, 1), 0.5);
    /// assert!(!succ.set_listed(1, 0, 0.5));
    /// ```
    pub fn set_listed(&mut self, i: usize, j: usize, p: f64) -> bool {
        match self.position(i, j) {
            Some(k) if p > 0.0 => {
                self.p[k] = p;
                true
            }
            _ => false,
        }
    }

    /// Applies `changes` (from, to, p), ascending in (from, to), in one pass over the
    /// lists: a listed transition takes its new p, or leaves the lists when p is not
    /// positive; one not listed is inserted where it belongs when p is positive.
    /// Changes naming a stay or a state out of range are skipped. Returns, for each
    /// listed transition after it, where it came from, so a caller keeps an array in
    /// listing order in step ([`Listed`]).
    ///
    /// One pass, however many changes: a caller changing one grasp's row in every pose
    /// pays one copy of the lists, not one per insertion.
    ///
    /// ```
    /// use inhand_policies::{Listed, Successors};
    /// let mut succ = Successors::from_rows(3, &[vec![(2, 0.9)], vec![(0, 0.4)], vec![(0, 0.5)]]);
    /// let moved = succ.splice(&[(0, 1, 0.25), (1, 0, 0.0), (2, 0, 0.75)]);
    /// assert_eq!(succ.of_state(0).collect::<Vec<_>>(), [(1, 0.25), (2, 0.9)]);
    /// assert_eq!(succ.of_state(1).count(), 0);
    /// assert_eq!(succ.of_state(2).collect::<Vec<_>>(), [(0, 0.75)]);
    /// assert_eq!(succ.predecessors(1), [0b1]);
    /// assert_eq!(succ.predecessors(0), [0b100]);
    /// assert_eq!(moved, [Listed::Inserted(0), Listed::Kept(0), Listed::Kept(2)]);
    /// ```
    pub fn splice(&mut self, changes: &[(usize, usize, f64)]) -> Vec<Listed> {
        let n = self.n;
        let mut next = Vec::with_capacity(self.next.len() + changes.len());
        let mut p = Vec::with_capacity(self.next.len() + changes.len());
        let mut moved = Vec::with_capacity(self.next.len() + changes.len());
        let mut start = Vec::with_capacity(n + 1);
        let mut c = changes.iter().enumerate().peekable();
        for s in 0..n {
            start.push(next.len() as u32);
            // Changes out of order before this row: skipped.
            while c.peek().is_some_and(|&(_, ch)| ch.0 < s) {
                c.next();
            }
            if c.peek().is_none_or(|&(_, ch)| ch.0 > s) {
                // A row no change names: copied whole.
                let range = self.range(s);
                next.extend_from_slice(&self.next[range.clone()]);
                p.extend_from_slice(&self.p[range.clone()]);
                moved.extend(range.map(Listed::Kept));
                continue;
            }
            let mut old = self.range(s).peekable();
            loop {
                // Changes out of order, stays or out of range: skipped.
                while let Some(&(_, &(i, j, _))) = c.peek() {
                    if i < s || (i == s && (j == s || j >= n)) {
                        c.next();
                    } else {
                        break;
                    }
                }
                let change = c
                    .peek()
                    .filter(|(_, ch)| ch.0 == s)
                    .map(|&(k, ch)| (k, ch.1, ch.2));
                let listed = old.peek().map(|&k| (k, usize::from(self.next[k])));
                let take_listed = match (listed, change) {
                    (Some((_, j)), Some((_, t, _))) => j < t,
                    (listed, _) => listed.is_some(),
                };
                if take_listed && let Some((k, j)) = listed {
                    next.push(j as u16);
                    p.push(self.p[k]);
                    moved.push(Listed::Kept(k));
                    old.next();
                    continue;
                }
                let Some((index, t, q)) = change else { break };
                let same = listed.is_some_and(|(_, j)| j == t);
                if q > 0.0 {
                    next.push(t as u16);
                    p.push(q);
                    moved.push(match listed {
                        Some((k, _)) if same => Listed::Kept(k),
                        _ => Listed::Inserted(index),
                    });
                    self.before[t * self.words + s / 64] |= 1 << (s % 64);
                } else if same {
                    self.before[t * self.words + s / 64] &= !(1 << (s % 64));
                }
                if same {
                    old.next();
                }
                c.next();
            }
        }
        start.push(next.len() as u32);
        self.next = next;
        self.p = p;
        self.start = start;
        moved
    }

    /// Row `i`: its first index in listing order, its next states (ascending) and
    /// their probabilities, to change in place (keep them positive); empty out of
    /// range.
    pub fn row_mut(&mut self, i: usize) -> (usize, &[u16], &mut [f64]) {
        let range = self.range(i);
        (range.start, &self.next[range.clone()], &mut self.p[range])
    }

    /// Where `i -> j` is among all listed transitions (its index in listing order).
    pub fn position(&self, i: usize, j: usize) -> Option<usize> {
        let range = self.range(i);
        self.next[range.clone()]
            .binary_search(&(j as u16))
            .ok()
            .map(|k| range.start + k)
    }

    /// Transitions listed.
    pub fn transitions(&self) -> usize {
        self.next.len()
    }

    /// Number of states.
    pub fn states(&self) -> usize {
        self.n
    }

    /// (next state, p) out of `state`, ascending.
    pub fn of_state(&self, state: usize) -> impl Iterator<Item = (usize, f64)> + '_ {
        let range = self.range(state);
        self.next[range.clone()]
            .iter()
            .zip(&self.p[range])
            .map(|(&j, &p)| (usize::from(j), p))
    }

    /// The states with a listed transition into `state`, as a bit set of
    /// `n.div_ceil(64)` words (bit s of word s / 64); empty out of range.
    #[inline]
    pub fn predecessors(&self, state: usize) -> &[u64] {
        if state >= self.n {
            return &[];
        }
        &self.before[state * self.words..(state + 1) * self.words]
    }

    #[inline]
    fn range(&self, state: usize) -> std::ops::Range<usize> {
        if state >= self.n {
            return 0..0;
        }
        self.start[state] as usize..self.start[state + 1] as usize
    }
}

/// Where a listed transition came from after [`Successors::splice`].
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Listed {
    /// It was listed at this index before.
    Kept(usize),
    /// It was inserted by the change at this index.
    Inserted(usize),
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

/// Working memory for constrained queries, reserved once so queries do not allocate.
#[derive(Clone, Debug)]
pub struct Scratch {
    n: usize,
    table: ValueTable,
    succ: Successors,
    base: Mask,
    spur: Mask,
    /// Yen's candidates, each with the index of the grasp where it leaves its parent.
    candidates: Vec<(Plan, u8)>,
    /// The cells a lazy spur solve has evaluated.
    memo: spur::SpurMemo,
    /// Bit sets of the incremental solve: the query's sources, a spur's sources and
    /// three working sets, `words` u64s each.
    bits: Vec<u64>,
    words: usize,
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
            succ: Successors::with_capacity(n),
            base: Mask::new(n),
            spur: Mask::new(n),
            candidates: Vec::with_capacity(MAX_ALTERNATIVES * MAX_HORIZON + 1),
            memo: spur::SpurMemo::new((max_horizon + 1) * n),
            bits: vec![0; 5 * n.div_ceil(64)],
            words: n.div_ceil(64),
        }
    }

    /// The query's `solved` table, when it fits the query (same task and size,
    /// horizon at least the query's); `None` means solving from scratch.
    fn usable<'a>(&self, query: &Query<'a>) -> Option<Solved<'a>> {
        query.solved.filter(|s| {
            s.table.n == self.n
                && s.succ.states() == self.n
                && s.table.task() == query.to
                && s.table.horizon() >= query.horizon
        })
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

/// The unconstrained solve of a query's task, which a constrained query can repair
/// instead of solving from scratch (see [`ValueTable::solve_from`]).
#[derive(Clone, Copy, Debug)]
pub struct Solved<'a> {
    /// The task's table, solved without constraints over `succ`.
    pub table: &'a ValueTable,
    /// The model's successor lists, no constraint left out.
    pub succ: &'a Successors,
}

/// Marks in `sources` (cleared first) every state with a listed transition that
/// `excluded` or `avoided` forbids: the tail of each excluded transition and each
/// predecessor of an avoided state.
fn mark_sources(sources: &mut [u64], succ: &Successors, excluded: &[(u16, u16)], avoided: &[u16]) {
    sources.fill(0);
    for &(i, _) in excluded {
        let i = usize::from(i);
        if i < succ.states() {
            sources[i / 64] |= 1 << (i % 64);
        }
    }
    for &a in avoided {
        for (s, p) in sources.iter_mut().zip(succ.predecessors(usize::from(a))) {
            *s |= p;
        }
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
    /// The task's unconstrained solve, if the caller holds one: the constrained solve
    /// then recomputes only what the constraints change. The answers are the same.
    pub solved: Option<Solved<'a>>,
}
