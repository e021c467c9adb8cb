//! What the request thread hands the worker and gets back: per request-thread
//! endpoint (from the contract's endpoint list) its [`Answer::Later`] and what the
//! worker makes of it, each with the ticket of the request waiting for it. Both
//! channels are bounded and made at set-up, so handing on allocates nothing; the
//! worker never blocks on them (it sleeps on its iceoryx2 listener), so sending
//! takes no lock either.

use crate::answer::{Answer, Later, LaterSpace};
use crossbeam_channel::{Receiver, Sender};

macro_rules! handoff {
    (request { $($r:ident $R:ident $rt:ty),* $(,)? }
     events { $($e:ident $E:ident $et:ty),* $(,)? }
     worker { $($w:ident $W:ident $wt:ty),* $(,)? }
     maintenance { $($m:ident $M:ident $mt:ty),* $(,)? }
     bridge { $($b:ident $B:ident $bt:ty),* $(,)? }) => {
        /// A request-thread query handed to the worker, with its ticket.
        // Variants of endpoints that never hand on are never made; the large ones are
        // carried by value on purpose (boxing them would allocate on the request thread).
        #[allow(dead_code, clippy::large_enum_variant)]
        pub(crate) enum Job {
            $(
                #[doc = concat!("A `", stringify!($r), "` request.")]
                $R(u64, <$rt as Answer>::Later),
            )*
        }

        /// What the worker made of a [`Job`], with its ticket.
        #[allow(dead_code, clippy::large_enum_variant)]
        pub(crate) enum Done {
            $(
                #[doc = concat!("A `", stringify!($r), "` answer.")]
                $R(u64, <<$rt as Answer>::Later as Later<$rt>>::Done),
            )*
        }

        impl Job {
            /// The worker's part.
            #[allow(unreachable_code)] // the arms of endpoints that never hand on
            pub(crate) fn finish(self, space: &mut LaterSpace) -> Done {
                match self {
                    $(Job::$R(ticket, later) => Done::$R(ticket, <<$rt as Answer>::Later as Later<$rt>>::finish(later, space)),)*
                }
            }
        }
    };
}
inhand_schemas::for_each_endpoint!(handoff);

/// The request thread's ends: jobs out, answers back.
pub(crate) struct Handoff {
    pub(crate) jobs: Sender<Job>,
    pub(crate) done: Receiver<Done>,
}

/// The worker's ends.
pub(crate) struct Handon {
    pub(crate) jobs: Receiver<Job>,
    pub(crate) done: Sender<Done>,
}

/// Both ends, for `capacity` requests in flight (at most the request thread's pending
/// table, so the worker's sends never block).
pub(crate) fn channels(capacity: usize) -> (Handoff, Handon) {
    let (jobs_tx, jobs_rx) = crossbeam_channel::bounded(capacity);
    let (done_tx, done_rx) = crossbeam_channel::bounded(capacity);
    (
        Handoff {
            jobs: jobs_tx,
            done: done_rx,
        },
        Handon {
            jobs: jobs_rx,
            done: done_tx,
        },
    )
}
