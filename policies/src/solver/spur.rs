//! A spur's best path by lazy evaluation: only the cells its walk needs.
//!
//! Yen's spur search needs one walk, from the spur node, under the spur's mask. The
//! repair ([`ValueTable::solve_from`]) recomputes every cell the mask can change, and
//! a spur blocks the root's grasps, which lie on the best chains of much of the
//! table. This evaluates cells on demand instead, from the spur node down, each by
//! [`best_of`] over the same successor list in the same order as the plain solve, so
//! each evaluated cell is bit for bit the plain solve's; a candidate is not evaluated
//! when the task's unconstrained table bounds it far below the best so far (a mask
//! only removes moves, so a constrained value is at most the unconstrained one, up to
//! the tie rule's slack, allowed for with a wide margin): only candidates the plain
//! solve skips too, as far below the best. Memoised per spur by a stamp per cell.

use super::backward_induction::best_of;
use super::{Mask, NONE, Solved, ValueTable};

/// How far above the unconstrained value a constrained one may be: ties pick a
/// shorter chain whose value may be lower by the tie tolerance (1e-12 relative) per
/// candidate and level, so the unconstrained table can sit that much below; 1e-6
/// covers any horizon and row length by orders of magnitude.
const SLACK: f64 = 1.0 + 1e-6;

/// Which cells of a [`ValueTable`] the current spur has evaluated.
#[derive(Clone, Debug)]
pub(super) struct SpurMemo {
    stamps: Vec<u32>,
    current: u32,
    /// Cells the current spur may still evaluate before it gives up.
    left: usize,
}

impl SpurMemo {
    /// For tables of `cells` cells (allocates; set-up only).
    pub(super) fn new(cells: usize) -> SpurMemo {
        SpurMemo {
            stamps: vec![0; cells],
            current: 0,
            left: 0,
        }
    }

    /// Forgets every evaluated cell (one increment; a clear when the stamp wraps) and
    /// allows `budget` evaluations.
    fn start(&mut self, budget: usize) {
        self.left = budget;
        self.current = self.current.wrapping_add(1);
        if self.current == 0 {
            self.stamps.fill(0);
            self.current = 1;
        }
    }
}

/// What a lazy spur solve reads: the task's solved table and lists, and the mask.
struct Inputs<'a> {
    solved: Solved<'a>,
    mask: &'a Mask,
    task: usize,
}

impl ValueTable {
    /// Evaluates, under `mask` and over `solved`'s lists, the cells the walk from
    /// `from` with `horizon` steps reads, so that [`ValueTable::walk`] from `from`
    /// afterwards gives the plan a full constrained solve
    /// (`solve_sparse(solved.succ, task, horizon, Some(mask))`) would. Other cells
    /// are left as they were: only that walk may be read. Returns false, the table
    /// then unusable, when the table or the memo is too small, or when the walk needs
    /// more than a third of the table (many exact ties defeat the bound, and a repair
    /// of the whole table is then cheaper than evaluating cell by cell).
    ///
    /// # Real-time
    /// No allocation or locking: at most a third of the cells, once each, usually a
    /// few chains.
    pub(super) fn solve_spur(
        &mut self,
        solved: Solved<'_>,
        mask: &Mask,
        from: usize,
        horizon: usize,
        memo: &mut SpurMemo,
    ) -> bool {
        let n = self.n;
        let task = solved.table.task();
        if task >= n || from >= n || (horizon + 1) * n > self.value.len().min(memo.stamps.len()) {
            return false;
        }
        self.horizon = horizon;
        self.levels = horizon;
        self.task = task;
        memo.start((horizon + 1) * n / 3);
        let inputs = Inputs { solved, mask, task };
        self.lazy_cell(&inputs, memo, from, horizon);
        memo.left > 0
    }

    /// The cell of `s` with `k` steps left, evaluated once per spur.
    fn lazy_cell(&mut self, inputs: &Inputs<'_>, memo: &mut SpurMemo, s: usize, k: usize) -> (f64, u8, u16) {
        let at = k * self.n + s;
        if memo.stamps[at] == memo.current {
            return (self.value[at], self.len[at], self.next[at]);
        }
        if memo.left == 0 {
            return (0.0, 0, NONE); // given up: the caller discards the table
        }
        memo.left -= 1;
        let cell = if s == inputs.task {
            (1.0, 0, NONE)
        } else if k == 0 {
            (0.0, 0, NONE)
        } else {
            let stay = self.lazy_cell(inputs, memo, s, k - 1);
            // The unconstrained values one level below (the solved table's horizon is
            // at least this spur's).
            let bound = inputs.solved.table.level_values(k - 1);
            best_of(
                stay,
                s,
                inputs.solved.succ.of_state(s),
                Some(inputs.mask),
                |j, p, threshold| {
                    if p * bound[j] * SLACK < threshold {
                        return None;
                    }
                    let (v, l, _) = self.lazy_cell(inputs, memo, j, k - 1);
                    Some((v, l))
                },
            )
        };
        (self.value[at], self.len[at], self.next[at]) = cell;
        memo.stamps[at] = memo.current;
        cell
    }
}
