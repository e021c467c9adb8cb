//! A rotation's prior and the trials learned of it: what an augmented model keeps
//! (`model`) and learning a rotation updates (`rotations`), below both.

/// A rotation's prior and its trials.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) struct RotationTrials {
    /// p_init: the category of its shortest turn sequence (0: none offered).
    pub(crate) prior: f64,
    /// Attempts.
    pub(crate) attempts: u64,
    /// Successes.
    pub(crate) successes: u64,
}
