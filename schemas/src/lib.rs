//! # inhand-schemas: the wire contract between `inhandd` and its clients
//!
//! Why it is shaped this way:
//! - **Plain data only.** Every payload is `#[repr(C)]` with integers and floats and
//!   explicit `_reserved` padding: shared memory is written by other processes (a
//!   Python client among them), which can put any bytes anywhere, so there are no Rust
//!   `enum`s, `bool`s, `char`s or references, and every field is validated on receipt
//!   by [`decode`] (daemon side) and [`encode`]'s response readers (client side).
//! - **Stable names.** Each type carries a versioned `#[type_name("inhand.X.v1")]` so a
//!   client in another language can open the same services; [`SCHEMA_VERSION`] travels
//!   in every request and a daemon refuses other versions with
//!   [`status::UNSUPPORTED_VERSION`].
//! - **Fixed capacities** ([`MAX_EXCLUDED`], [`MAX_CANDIDATES`], ...) as constants;
//!   a count beyond one is answered with [`status::CAPACITY_EXCEEDED`] naming the field,
//!   never truncated.
//! - **One place opens services**: [`services`] holds every service's name and
//!   settings, used by daemon and client alike.

pub mod decode;
pub mod encode;
pub mod services;
mod wire;

pub use services::{
    ClassifyEndpoint, DemonstrationEndpoint, DemonstrationsEndpoint, Endpoint, ModelEndpoint,
    OutcomeEndpoint, PlanEndpoint, RankEndpoint, StatsEndpoint,
};
pub use wire::*;
