//! Benchmarks of inhand. Empty until the benchmark issue.
