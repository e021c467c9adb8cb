//! What every call returns: the value and the model generation it was computed on
//! (the client's calls and the policy-table view alike).

/// Answers carry the model generation they were computed on.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Answer<T> {
    /// The model generation.
    pub generation: u64,
    /// The answer.
    pub value: T,
}
