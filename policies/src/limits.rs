//! The planning horizon's limits and when two probabilities tie: what a plan and the
//! solver both need, below both (the solver re-exports them).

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

/// True when `a` and `b` are equal up to [`TIE_TOLERANCE`] (relative).
pub fn probability_tie(a: f64, b: f64) -> bool {
    (a - b).abs() <= TIE_TOLERANCE * a.abs().max(b.abs())
}
