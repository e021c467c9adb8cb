//! The answers, one file per endpoint, named by its field in the contract's endpoint
//! list (which declares these modules, so a listed endpoint without a handler file
//! does not build), free of the transport: each endpoint's request decoded, judged by
//! the planner and written into its response. The daemon's threads call them on
//! requests in shared memory; the benchmark's Unix-socket baseline calls
//! [`answer_plan`], [`answer_rank`] and [`answer_classify`] on requests read from a
//! socket, so both measure the same work.

macro_rules! declare_handlers {
    (request { $($r:ident $R:ident $rt:ty),* $(,)? }
     events { $($e:ident $E:ident $et:ty),* $(,)? }
     worker { $($w:ident $W:ident $wt:ty),* $(,)? }
     maintenance { $($m:ident $M:ident $mt:ty),* $(,)? }
     bridge { $($b:ident $B:ident $bt:ty),* $(,)? }) => {
        $(pub mod $r;)*
        $(pub mod $e;)*
        $(pub mod $w;)*
        $(pub mod $m;)*
    };
}
inhand_schemas::for_each_endpoint!(declare_handlers);

pub use crate::answer::Workspace;
pub use classify::answer_classify;
pub use plan::answer_plan;
pub use rank::answer_rank;
