//! The plan as a walk along stored choices: from the start, with k transitions left,
//! take the stored next state of level k, until the task or the horizon. One
//! function for every reader of solved tables, so the daemon's own tables
//! ([`ValueTable::walk`](super::ValueTable::walk)) and a copy of them read elsewhere
//! (the policy tables a daemon publishes in shared memory) give the same plan, bit for
//! bit.

use super::{MAX_HORIZON, NONE};
use crate::plan::Plan;

/// Where a walk reads its choices: the stored tables of one (object, task).
pub trait Choices {
    /// Why a read failed (tables written by another process may be bad;
    /// [`std::convert::Infallible`] for tables this process solved).
    type Error;
    /// V*(state) with `steps` transitions left.
    fn value(&self, state: usize, steps: usize) -> Result<f64, Self::Error>;
    /// The stored next state of `state` with `steps` transitions left (`u16::MAX`:
    /// none).
    fn next(&self, state: usize, steps: usize) -> Result<u16, Self::Error>;
    /// The success probability of the transition `from -> to`.
    fn probability(&self, from: usize, to: usize) -> Result<f64, Self::Error>;
}

/// The optimal plan from `from` to `task` within `horizon` transitions, walked along
/// `choices`: unreachable when V*(from) is 0, a choice is missing, or the walk does not
/// end at the task; otherwise the states visited with each step's probability, the
/// plan's probability multiplied first to last. `from` and `task` must be states of
/// the tables (the caller checks them); a horizon above [`MAX_HORIZON`] is clamped.
///
/// # Real-time
/// No allocation or locking: at most `horizon` steps, writing into a `Copy` plan.
///
/// ```
/// use inhand_policies::{Choices, walk_choices};
/// /// Two states: 0 -> 1 with probability 0.5; the task is 1.
/// struct Two;
/// impl Choices for Two {
///     type Error = std::convert::Infallible;
///     fn value(&self, state: usize, _: usize) -> Result<f64, Self::Error> { Ok([0.5, 1.0][state]) }
///     fn next(&self, state: usize, _: usize) -> Result<u16, Self::Error> { Ok([1, u16::MAX][state]) }
///     fn probability(&self, _: usize, _: usize) -> Result<f64, Self::Error> { Ok(0.5) }
/// }
/// let plan = walk_choices(&Two, 0, 1, 3).unwrap();
/// assert_eq!((plan.states(), plan.probability()), (&[0, 1][..], 0.5));
/// ```
pub fn walk_choices<C: Choices>(
    choices: &C,
    from: usize,
    task: usize,
    horizon: usize,
) -> Result<Plan, C::Error> {
    let horizon = horizon.min(MAX_HORIZON);
    if choices.value(from, horizon)? <= 0.0 {
        return Ok(Plan::UNREACHABLE);
    }
    let mut plan = Plan::UNREACHABLE;
    plan.probability = 1.0;
    plan.states[0] = from as u16;
    plan.len = 1;
    let (mut s, mut k) = (from, horizon);
    while s != task && k > 0 {
        let next = choices.next(s, k)?;
        if next == NONE {
            return Ok(Plan::UNREACHABLE);
        }
        let p = choices.probability(s, usize::from(next))?;
        plan.step_p[usize::from(plan.len) - 1] = p;
        plan.probability *= p;
        plan.states[usize::from(plan.len)] = next;
        plan.len += 1;
        s = usize::from(next);
        k -= 1;
    }
    Ok(if s == task { plan } else { Plan::UNREACHABLE })
}
