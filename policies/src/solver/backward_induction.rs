//! Backward induction (section 4.1): the optimal value of every state at every number
//! of remaining steps for one task, and the optimal plan as a walk over the stored
//! choices.

use super::walk::{Choices, walk_choices};
use super::{CellChange, MAX_HORIZON, Mask, NONE, ProbMatrix, Successors, probability_tie};

/// How far below the best a candidate's value must be (relative) to be neither better
/// nor a tie ([`probability_tie`]'s tolerance is 1e-12) without a closer look.
const FAR_BELOW: f64 = 1e-9;
use crate::plan::Plan;

/// The optimal values of every state at every number of remaining steps, for one task.
#[derive(Clone, Debug)]
pub struct ValueTable {
    pub(super) n: usize,
    pub(super) horizon: usize,
    /// Levels actually stored: once a level equals the one before, every later level
    /// would too (same inputs), so the induction stops and lookups clamp to it.
    pub(super) levels: usize,
    pub(super) task: usize,
    pub(super) value: Vec<f64>,
    pub(super) len: Vec<u8>,
    pub(super) next: Vec<u16>,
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

    /// Uses the storage for `n` states and up to `horizon` steps, if it holds them
    /// (false, and nothing changed, if not): one table serves models of several sizes.
    ///
    /// # Real-time
    /// No allocation.
    pub(crate) fn resize(&mut self, n: usize, horizon: usize) -> bool {
        if (horizon + 1) * n > self.value.len() || n > usize::from(NONE) {
            return false;
        }
        self.n = n;
        true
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
        if matrix.states() != n {
            return false;
        }
        self.induct(task, horizon, mask, |s| {
            (0..n).map(move |j| (j, matrix.get(s, j)))
        })
    }

    /// [`ValueTable::solve`] over the successor lists of `succ` (built from the same
    /// matrix, any constraints already left out), checking `mask` only on those:
    /// the same values, lengths and choices, in O(horizon * (n + transitions)).
    /// Returns false (and leaves the table unusable) when sizes do not fit.
    ///
    /// # Real-time
    /// No allocation or locking, over storage reserved at creation.
    ///
    /// ```
    /// use inhand_policies::{ProbMatrix, Successors, ValueTable};
    /// let p = [1.0, 0.5, 0.0, 1.0];
    /// let matrix = ProbMatrix::new(2, &p).unwrap();
    /// let (mut dense, mut sparse) = (ValueTable::with_capacity(2, 3), ValueTable::with_capacity(2, 3));
    /// assert!(dense.solve(matrix, 1, 3, None));
    /// assert!(sparse.solve_sparse(&Successors::of(matrix), 1, 3, None));
    /// assert_eq!(sparse.value(0, 3), dense.value(0, 3));
    /// ```
    pub fn solve_sparse(
        &mut self,
        succ: &Successors,
        task: usize,
        horizon: usize,
        mask: Option<&Mask>,
    ) -> bool {
        if succ.states() != self.n {
            return false;
        }
        self.induct(task, horizon, mask, |s| succ.of_state(s))
    }

    /// [`ValueTable::solve_sparse`] over rows `row(s)` given by the caller: (next state,
    /// p) pairs with p > 0, no stay, in ascending order of the next state (the order
    /// ties break in). For models whose rows are computed, such as the augmented
    /// model's extra goal state.
    ///
    /// # Real-time
    /// No allocation or locking, over storage reserved at creation.
    pub(crate) fn solve_rows<I: Iterator<Item = (usize, f64)>>(
        &mut self,
        task: usize,
        horizon: usize,
        row: impl Fn(usize) -> I,
    ) -> bool {
        self.induct(task, horizon, None, row)
    }

    /// The induction both solves share: level 0 is the task alone, each level k the
    /// best of staying and every candidate `(j, p)` of `row(s)` over level k - 1
    /// ([`best_cell`]), stopping at the first level equal to the one before.
    fn induct<I: Iterator<Item = (usize, f64)>>(
        &mut self,
        task: usize,
        horizon: usize,
        mask: Option<&Mask>,
        row: impl Fn(usize) -> I,
    ) -> bool {
        let n = self.n;
        if task >= n || (horizon + 1) * n > self.value.len() {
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
            let (value_before, value_after) = self.value.split_at_mut(k * n);
            let (len_before, len_after) = self.len.split_at_mut(k * n);
            let (next_before, next_after) = self.next.split_at_mut(k * n);
            let prev = Level {
                value: &value_before[(k - 1) * n..],
                len: &len_before[(k - 1) * n..],
                next: &next_before[(k - 1) * n..],
            };
            let mut changed = false;
            for s in 0..n {
                let cell = if s == task {
                    prev.cell(s)
                } else {
                    best_cell(&prev, s, row(s), mask)
                };
                changed |= cell != prev.cell(s);
                (value_after[s], len_after[s], next_after[s]) = cell;
            }
            if !changed {
                // A fixed point: level k equals level k - 1, and so would all later ones.
                self.levels = k - 1;
                break;
            }
        }
        true
    }

    /// Whether solving again with `succ` (the same matrix except in the cells
    /// `changed`, [`Successors::changed_cells`]) would give exactly this table. By
    /// induction over the levels: if every changed row's cell recomputed from the
    /// stored level below equals the stored cell, at every level up to one past the
    /// fixed point, no other cell can differ either (only those rows read the changed
    /// probabilities), so the induction would produce the same values, lengths,
    /// choices and fixed point.
    ///
    /// A level's cell is not recomputed when no changed candidate of its row can be
    /// the best so far in [`best_cell`]'s scan, before or after the change: each is
    /// worth far less (by much more than the tie tolerance) than the stay option, or
    /// than the stored best when that is an unchanged candidate listed before it (see
    /// `outclassed`). Then both scans take the same steps. Most of a table's levels
    /// are decided so, without a pass over the row.
    ///
    /// # Real-time
    /// No allocation: O(levels x the changed cells), and a pass over a row's
    /// successors only at the levels where a changed candidate can compete.
    ///
    /// ```
    /// use inhand_policies::{CellChange, ProbMatrix, Successors, ValueTable};
    /// // To task 2: 0 -> 1 -> 2 is 0.81; 0 -> 2 direct is 0.5.
    /// let mut p = [1.0, 0.9, 0.5,  0.0, 1.0, 0.9,  0.0, 0.0, 1.0];
    /// let mut succ = Successors::of(ProbMatrix::new(3, &p).unwrap());
    /// let mut table = ValueTable::with_capacity(3, 9);
    /// assert!(table.solve_sparse(&succ, 2, 9, None));
    /// let mut changed = Vec::new();
    /// p[3] = 0.3; // 1 -> 0: never worth it from 1, whose step to 2 is 0.9
    /// succ.changed_cells(ProbMatrix::new(3, &p).unwrap(), &[1], &mut changed);
    /// assert!(succ.update_rows(ProbMatrix::new(3, &p).unwrap(), &[1]));
    /// assert!(table.unchanged_by(&succ, &changed));
    /// changed.clear();
    /// p[2] = 0.6; // 0 -> 2 with one step left is now worth 0.6
    /// succ.changed_cells(ProbMatrix::new(3, &p).unwrap(), &[0], &mut changed);
    /// assert!(succ.update_rows(ProbMatrix::new(3, &p).unwrap(), &[0]));
    /// assert!(!table.unchanged_by(&succ, &changed));
    /// ```
    pub fn unchanged_by(&self, succ: &Successors, changed: &[CellChange]) -> bool {
        let n = self.n;
        if succ.states() != n {
            return false;
        }
        // Each of at most n - 1 replacements may lower the best by TIE_TOLERANCE
        // (1e-12, relative); FAR_BELOW leaves a margin of 1e-9 - n x 1e-12.
        let shortcut = n <= 512;
        let last = (self.levels + 1).min(self.horizon);
        for row in changed.chunk_by(|a, b| a.from == b.from) {
            let s = row[0].from;
            if s >= n || s == self.task {
                continue;
            }
            for k in 1..=last {
                let (prev, here) = ((k - 1).min(self.levels) * n, k.min(self.levels) * n);
                let below = Level {
                    value: &self.value[prev..prev + n],
                    len: &self.len[prev..prev + n],
                    next: &self.next[prev..prev + n],
                };
                let stored = (self.value[here + s], self.len[here + s], self.next[here + s]);
                if shortcut && outclassed(&below, s, stored, row) {
                    continue;
                }
                let cell = best_cell(&below, s, succ.of_state(s), None);
                if cell.0.to_bits() != stored.0.to_bits() || (cell.1, cell.2) != (stored.1, stored.2) {
                    return false;
                }
            }
        }
        true
    }

    /// The stored level for `steps` transitions left.
    #[inline]
    pub(super) fn level(&self, steps: usize) -> usize {
        steps.min(self.levels)
    }

    /// Every state's value with `steps` transitions left (`steps` at most the horizon).
    #[inline]
    pub(super) fn level_values(&self, steps: usize) -> &[f64] {
        let at = self.level(steps) * self.n;
        &self.value[at..at + self.n]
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
    /// choices ([`walk_choices`]), its probability multiplied along the sequence in
    /// order.
    ///
    /// # Real-time
    /// No allocation or locking: at most `horizon` steps, writing into a `Copy` plan.
    pub fn walk(&self, matrix: ProbMatrix<'_>, from: usize) -> Plan {
        if from >= self.n || self.task >= self.n {
            return Plan::UNREACHABLE;
        }
        match walk_choices(&Walked { table: self, matrix }, from, self.task, self.horizon) {
            Ok(plan) => plan,
            Err(never) => match never {},
        }
    }

    /// Every state's V* with `steps` transitions left, indexed by state (a level
    /// past the fixed point is the fixed point's: see [`ValueTable::levels`]).
    ///
    /// ```
    /// use inhand_policies::{ProbMatrix, ValueTable};
    /// let p = [1.0, 0.5, 0.0, 1.0];
    /// let mut table = ValueTable::with_capacity(2, 3);
    /// table.solve(ProbMatrix::new(2, &p).unwrap(), 1, 3, None);
    /// assert_eq!(table.values_at(0), &[0.0, 1.0]);
    /// assert_eq!(table.values_at(3), &[0.5, 1.0]);
    /// ```
    pub fn values_at(&self, steps: usize) -> &[f64] {
        self.level_values(steps.min(self.horizon))
    }

    /// Every state's stored next state with `steps` transitions left, indexed by
    /// state: `u16::MAX` where there is none (the task, or no way to it).
    ///
    /// ```
    /// use inhand_policies::{ProbMatrix, ValueTable};
    /// let p = [1.0, 0.5, 0.0, 1.0];
    /// let mut table = ValueTable::with_capacity(2, 3);
    /// table.solve(ProbMatrix::new(2, &p).unwrap(), 1, 3, None);
    /// assert_eq!(table.choices_at(3), &[1, u16::MAX]);
    /// ```
    pub fn choices_at(&self, steps: usize) -> &[u16] {
        let at = self.level(steps.min(self.horizon)) * self.n;
        &self.next[at..at + self.n]
    }

    /// Levels stored: the induction stopped at the first level equal to the one
    /// before, so every level from this one to the horizon is the same.
    pub fn levels(&self) -> usize {
        self.levels
    }
}

/// A solved table and the matrix it was solved over, as a walk reads them.
struct Walked<'a> {
    table: &'a ValueTable,
    matrix: ProbMatrix<'a>,
}

impl Choices for Walked<'_> {
    type Error = std::convert::Infallible;
    #[inline]
    fn value(&self, state: usize, steps: usize) -> Result<f64, Self::Error> {
        Ok(self.table.value(state, steps))
    }
    #[inline]
    fn next(&self, state: usize, steps: usize) -> Result<u16, Self::Error> {
        Ok(self.table.next[self.table.level(steps) * self.table.n + state])
    }
    #[inline]
    fn probability(&self, from: usize, to: usize) -> Result<f64, Self::Error> {
        Ok(self.matrix.get(from, to))
    }
}

/// One level of a table: value, plan length and next state per state.
pub(super) struct Level<'a> {
    pub(super) value: &'a [f64],
    pub(super) len: &'a [u8],
    pub(super) next: &'a [u16],
}

impl Level<'_> {
    #[inline]
    pub(super) fn cell(&self, s: usize) -> (f64, u8, u16) {
        (self.value[s], self.len[s], self.next[s])
    }
}

/// Whether no changed candidate of row `s` can be the best so far in [`best_cell`]'s
/// scan at this level, before or after the change, so that the scan takes the same
/// steps and `stored` (the old scan's result) stands. The scan starts at the stay
/// option and each replacement lowers the best by at most the tie tolerance, so a
/// candidate far below the stay's value replaces nothing. When the stored best is a
/// listed candidate other than a changed one (not the stay), it was the best at every
/// later position of the old scan (the lists ascend by target, and a best is only
/// ever the candidate being scanned), so a changed candidate after it need only be far
/// below it, at its new probability (its old one replaced nothing).
fn outclassed(below: &Level<'_>, s: usize, stored: (f64, u8, u16), row: &[CellChange]) -> bool {
    let stay = below.cell(s);
    let same_as_stay = stored.0.to_bits() == stay.0.to_bits() && (stored.1, stored.2) == (stay.1, stay.2);
    let best_at = (!same_as_stay
        && stored.2 != NONE
        && usize::from(stored.2) != s
        && !row.iter().any(|c| c.to == usize::from(stored.2)))
    .then_some(usize::from(stored.2));
    row.iter().all(|c| {
        let after_c = below.value.get(c.to).copied().unwrap_or(0.0);
        if after_c <= 0.0 {
            return true;
        }
        match best_at {
            Some(at) if c.to > at => c.after * after_c < stored.0 * (1.0 - FAR_BELOW),
            _ => c.before.max(c.after) * after_c < stay.0 * (1.0 - FAR_BELOW),
        }
    })
}

/// The cell of state `s` one level above `prev`: staying (the level below), or the
/// candidate `(j, p)` of highest p * V(j), ties (see [`probability_tie`]) to the
/// shorter chain, then the lower j, in the order given. Candidates that are `s`
/// itself, have p <= 0, lead to a state of value 0 or that `mask` forbids are skipped.
///
/// # Real-time
/// No allocation: one pass over the candidates.
#[inline(always)]
pub(super) fn best_cell(
    prev: &Level<'_>,
    s: usize,
    candidates: impl Iterator<Item = (usize, f64)>,
    mask: Option<&Mask>,
) -> (f64, u8, u16) {
    let (mut best_v, mut best_l, mut best_n) = prev.cell(s);
    for (j, p) in candidates {
        if j == s || p <= 0.0 {
            continue;
        }
        let after_j = prev.value[j];
        if after_j <= 0.0 || mask.is_some_and(|m| !m.allows(s, j)) {
            continue;
        }
        let v = p * after_j;
        // Far below the best (by much more than the tie tolerance): neither better
        // nor a tie. The common case, decided by one comparison.
        if v < best_v * (1.0 - FAR_BELOW) {
            continue;
        }
        let l = prev.len[j] + 1;
        if better(v, l, j, (best_v, best_l, best_n)) {
            (best_v, best_l, best_n) = (v, l, j as u16);
        }
    }
    (best_v, best_l, best_n)
}

/// Whether candidate `j`, of value `v` and plan length `l`, replaces `best`: a higher
/// value, or on a tie (see [`probability_tie`]) the shorter chain, then the lower j.
#[inline(always)]
fn better(v: f64, l: u8, j: usize, (best_v, best_l, best_n): (f64, u8, u16)) -> bool {
    if probability_tie(v, best_v) {
        l < best_l || (l == best_l && (j as u16) < best_n)
    } else {
        v > best_v
    }
}

/// [`best_cell`]'s rule from `stay` (the cell of `s` one level below), with each
/// candidate's (value, plan length) one level below from `below(j, p, threshold)`,
/// asked only for candidates the mask allows (a separate loop: the closure costs the
/// induction's hot loop about 6%). `below` may answer `None` when it knows
/// `p * V(j) < threshold` (then the candidate is far below the best and skipped, as
/// it would be with its value): the lazy spur solve bounds a candidate instead of
/// solving it.
#[inline(always)]
pub(super) fn best_of(
    stay: (f64, u8, u16),
    s: usize,
    candidates: impl Iterator<Item = (usize, f64)>,
    mask: Option<&Mask>,
    mut below: impl FnMut(usize, f64, f64) -> Option<(f64, u8)>,
) -> (f64, u8, u16) {
    let (mut best_v, mut best_l, mut best_n) = stay;
    for (j, p) in candidates {
        if j == s || p <= 0.0 || mask.is_some_and(|m| !m.allows(s, j)) {
            continue;
        }
        // Far below the best (by much more than the tie tolerance): neither better
        // nor a tie. The common case, decided by one comparison.
        let threshold = best_v * (1.0 - FAR_BELOW);
        let Some((after_j, len_j)) = below(j, p, threshold) else {
            continue;
        };
        if after_j <= 0.0 {
            continue;
        }
        let v = p * after_j;
        if v < threshold {
            continue;
        }
        let l = len_j + 1;
        if better(v, l, j, (best_v, best_l, best_n)) {
            (best_v, best_l, best_n) = (v, l, j as u16);
        }
    }
    (best_v, best_l, best_n)
}
