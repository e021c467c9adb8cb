//! The wire contract between `inhandd` and its clients. Empty until the daemon issue: the
//! planning core comes first so the payloads can mirror its typed queries and errors.
