//! `inhandd`: the shared-memory planner daemon. Empty until the daemon issue.
