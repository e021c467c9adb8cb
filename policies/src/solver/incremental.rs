//! The constrained solve as a repair of the unconstrained one: a replan's exclusions
//! and avoided grasps change only the cells whose best chain they touch, so only
//! those are recomputed, level by level, and every other cell is the solved table's.

use super::backward_induction::{Level, best_cell};
use super::{Mask, Successors, ValueTable};

impl ValueTable {
    /// Solves `base`'s task under `mask` with `horizon` transitions, recomputing only
    /// what the constraints can change, into this table: exactly the values, lengths,
    /// choices and walks of [`ValueTable::solve_sparse`] under the same mask.
    ///
    /// Why it is exact: level k's cell of a state is a function of its own cell and
    /// its successors' cells at level k - 1 and of its list. A state whose list the
    /// mask does not touch (not in `sources`) and none of whose inputs differ from
    /// `base`'s at level k - 1 gets `base`'s cell. The others are recomputed by the
    /// same [`best_cell`] over the same list, the mask checked on the way; those that
    /// come out different are the next level's changed set.
    ///
    /// # Arguments
    /// * `base` - the unconstrained solve of the task, horizon at least `horizon`.
    /// * `succ` - the lists `base` was solved over (no mask left out of them).
    /// * `mask` - the constraints.
    /// * `sources` - bit set (`n.div_ceil(64)` words) of every state with a listed
    ///   transition the mask forbids: the tail of an excluded transition, and every
    ///   predecessor of an avoided state.
    /// * `work` - three bit sets of the same size.
    ///
    /// Returns false (and leaves the table unusable) when sizes do not fit.
    ///
    /// # Real-time
    /// No allocation or locking: per level one copy of `base`'s level and one
    /// [`best_cell`] per changed state or state next to a change.
    ///
    /// ```
    /// use inhand_policies::{Mask, ProbMatrix, Successors, ValueTable};
    /// // 0 -> 1 -> 2 (0.9 * 0.9) beats 0 -> 2 (0.5) until 1 -> 2 is excluded.
    /// let p = [1.0, 0.9, 0.5,  0.0, 1.0, 0.9,  0.0, 0.0, 1.0];
    /// let succ = Successors::of(ProbMatrix::new(3, &p).unwrap());
    /// let mut base = ValueTable::with_capacity(3, 9);
    /// assert!(base.solve_sparse(&succ, 2, 9, None));
    /// let mut mask = Mask::new(3);
    /// mask.block_edge(1, 2);
    /// let (sources, mut work) = ([0b010u64], [0u64; 3]);
    /// let mut table = ValueTable::with_capacity(3, 9);
    /// assert!(table.solve_from(&base, &succ, &mask, &sources, 9, &mut work));
    /// assert_eq!(table.value(0, 9), 0.5);
    /// assert_eq!(base.value(0, 9), 0.81);
    /// ```
    pub fn solve_from(
        &mut self,
        base: &ValueTable,
        succ: &Successors,
        mask: &Mask,
        sources: &[u64],
        horizon: usize,
        work: &mut [u64],
    ) -> bool {
        let n = self.n;
        let words = n.div_ceil(64);
        if base.n != n
            || succ.states() != n
            || horizon > base.horizon
            || (horizon + 1) * n > self.value.len()
            || sources.len() != words
            || work.len() < 3 * words
        {
            return false;
        }
        let task = base.task;
        let (dirty, rest) = work.split_at_mut(words);
        let (fresh, rest) = rest.split_at_mut(words);
        let recompute = &mut rest[..words];
        dirty.fill(0);
        self.horizon = horizon;
        self.levels = horizon;
        self.task = task;
        self.value[..n].copy_from_slice(&base.value[..n]);
        self.len[..n].copy_from_slice(&base.len[..n]);
        self.next[..n].copy_from_slice(&base.next[..n]);
        for k in 1..=horizon {
            // What level k must recompute: the mask's sources, the states that
            // changed at k - 1 (their own cell is the stay option) and their
            // predecessors (they read them).
            recompute.copy_from_slice(sources);
            for w in 0..words {
                recompute[w] |= dirty[w];
                let mut bits = dirty[w];
                while bits != 0 {
                    let d = w * 64 + bits.trailing_zeros() as usize;
                    bits &= bits - 1;
                    for (r, p) in recompute.iter_mut().zip(succ.predecessors(d)) {
                        *r |= p;
                    }
                }
            }
            let b = base.level(k) * n;
            let (value_before, value_after) = self.value.split_at_mut(k * n);
            let (len_before, len_after) = self.len.split_at_mut(k * n);
            let (next_before, next_after) = self.next.split_at_mut(k * n);
            let (value_here, len_here, next_here) =
                (&mut value_after[..n], &mut len_after[..n], &mut next_after[..n]);
            value_here.copy_from_slice(&base.value[b..b + n]);
            len_here.copy_from_slice(&base.len[b..b + n]);
            next_here.copy_from_slice(&base.next[b..b + n]);
            let prev = Level {
                value: &value_before[(k - 1) * n..],
                len: &len_before[(k - 1) * n..],
                next: &next_before[(k - 1) * n..],
            };
            fresh.fill(0);
            let mut moved = false;
            for (w, &word) in recompute.iter().enumerate() {
                let mut bits = word;
                while bits != 0 {
                    let s = w * 64 + bits.trailing_zeros() as usize;
                    bits &= bits - 1;
                    if s == task || s >= n {
                        continue;
                    }
                    // Only the sources' lists hold forbidden transitions.
                    let mask = (sources[w] & (1 << (s % 64)) != 0).then_some(mask);
                    let cell = best_cell(&prev, s, succ.of_state(s), mask);
                    let stored = (value_here[s], len_here[s], next_here[s]);
                    if cell.0.to_bits() != stored.0.to_bits() || (cell.1, cell.2) != (stored.1, stored.2) {
                        fresh[w] |= 1 << (s % 64);
                    }
                    moved |= cell != prev.cell(s);
                    (value_here[s], len_here[s], next_here[s]) = cell;
                }
            }
            dirty.copy_from_slice(fresh);
            // Past `base`'s fixed point the cells not recomputed equal their level
            // below (they are `base`'s, unchanged since k - 1); if the recomputed ones
            // do too, this level is the constrained solve's fixed point.
            if k > base.levels && !moved {
                self.levels = k - 1;
                break;
            }
        }
        true
    }
}
