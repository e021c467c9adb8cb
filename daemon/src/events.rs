//! Events (robot outcomes and human demonstrations) between the request thread and the
//! learner: the validated event sent with a ticket, the learner's acknowledgement, and
//! the table of requests waiting for theirs.
//!
//! Nothing is dropped silently: a full queue or a full table answers "busy, retry" at
//! once; an accepted event is answered only when the learner acknowledged it, with the
//! first generation that includes it (or "storage failed" when it could not be logged).

use crate::serve::Active;
use crossbeam_channel::{Receiver, Sender, TrySendError};
use inhand_policies::{Demonstration, RotationOutcome};
use inhand_schemas::ReportedOutcome;
use inhand_schemas::{Endpoint, Rejection, status};
use std::time::Instant;

/// What an event teaches.
#[derive(Debug, Clone, Copy)]
pub enum EventKind {
    /// A trial of the robot: folded into the transition model (eq. 4.19).
    Outcome(ReportedOutcome),
    /// A human demonstration: counted into the demonstrated policy (eq. 4.23).
    Demonstration(Demonstration),
    /// A trial of an in-hand rotation: folded into its object's augmented model.
    Rotation(RotationOutcome),
}

/// One accepted event: the ticket the request thread answers it by.
#[derive(Debug, Clone, Copy)]
pub struct Event {
    /// Matches the request thread's pending entry.
    pub ticket: u64,
    /// The validated event.
    pub kind: EventKind,
}

/// The learner's verdict on an event.
#[derive(Debug, Clone, Copy)]
pub struct Ack {
    /// The event's ticket.
    pub ticket: u64,
    /// The first generation that includes it (or the current one, if not taken).
    pub generation: u64,
    /// OK, or STORAGE_FAILED when it could not be logged (and was not folded).
    pub status: u32,
}

/// An event request waiting for its acknowledgement.
pub(crate) struct Pending {
    ticket: u64,
    pub(crate) request: PendingRequest,
    pub(crate) listener: u128,
    pub(crate) started: Instant,
}

/// Implements the pending-request table's enum over the event endpoints of
/// [`inhand_schemas::for_each_endpoint!`].
macro_rules! pending_requests {
    (queries { $($q:ident $Q:ident $qt:ty),* $(,)? } events { $($e:ident $E:ident $et:ty),* $(,)? }) => {
        /// An event request of any event endpoint, waiting for the learner's ack.
        pub(crate) enum PendingRequest {
            $(
                #[doc = concat!("A request of `", stringify!($e), "`.")]
                $E(Active<$et>),
            )*
        }

        impl PendingRequest {
            /// Answers it with the learner's verdict; returns the kind to count it as.
            pub(crate) fn respond(self, generation: u64, queue_depth: u32, verdict: Rejection) -> u32 {
                match self {
                    $(PendingRequest::$E(active) => {
                        crate::serve::respond_event::<$et>(active, generation, queue_depth, verdict);
                        <$et as Endpoint>::KIND
                    })*
                }
            }
        }

        $(impl IntoPending for $et {
            fn pending(active: Active<$et>) -> PendingRequest {
                PendingRequest::$E(active)
            }
        })*
    };
}
inhand_schemas::for_each_endpoint!(pending_requests);

/// Event endpoints whose requests can wait in the table.
pub(crate) trait IntoPending: Endpoint + Sized {
    /// Wraps an active request of this endpoint.
    fn pending(active: Active<Self>) -> PendingRequest;
}

/// What became of an event request offered to the learner.
pub(crate) enum Offered<E: Endpoint> {
    /// Queued: it waits in the table for its acknowledgement.
    Queued,
    /// Not taken: answer it at once with this verdict.
    Refused(Active<E>, Rejection),
}

/// The request thread's side of the learner: the event sender, the ack receiver and
/// the requests waiting for acks.
pub(crate) struct EventQueue {
    /// `None` once the daemon stopped taking events (dropping it ends the learner).
    sender: Option<Sender<Event>>,
    acks: Receiver<Ack>,
    pending: Vec<Pending>,
    next_ticket: u64,
}

impl EventQueue {
    /// A queue over the learner's channels; `pending_capacity` requests may wait.
    pub(crate) fn new(sender: Sender<Event>, acks: Receiver<Ack>, pending_capacity: usize) -> EventQueue {
        EventQueue {
            sender: Some(sender),
            acks,
            pending: Vec::with_capacity(pending_capacity),
            next_ticket: 1,
        }
    }

    /// Events waiting in the learner's queue.
    pub(crate) fn depth(&self) -> u32 {
        self.sender.as_ref().map_or(0, |s| s.len() as u32)
    }

    /// Hands a valid event to the learner; then the request waits in the table.
    /// Otherwise it comes back with the verdict to answer at once: busy when the queue
    /// or the table is full, shutting down when the daemon stopped taking events.
    ///
    /// # Real-time
    /// No allocation: the channel and the table are bounded and made at set-up.
    pub(crate) fn offer<E: IntoPending>(
        &mut self,
        kind: EventKind,
        active: Active<E>,
        listener: u128,
        started: Instant,
    ) -> Offered<E> {
        let Some(sender) = &self.sender else {
            return Offered::Refused(active, Rejection::status(status::SHUTTING_DOWN));
        };
        if self.pending.len() == self.pending.capacity() {
            return Offered::Refused(active, Rejection::status(status::BUSY_RETRY));
        }
        let ticket = self.next_ticket;
        match sender.try_send(Event { ticket, kind }) {
            Ok(()) => {
                self.next_ticket += 1;
                self.pending.push(Pending {
                    ticket,
                    request: E::pending(active),
                    listener,
                    started,
                });
                Offered::Queued
            }
            Err(TrySendError::Full(_)) => Offered::Refused(active, Rejection::status(status::BUSY_RETRY)),
            Err(TrySendError::Disconnected(_)) => {
                Offered::Refused(active, Rejection::status(status::SHUTTING_DOWN))
            }
        }
    }

    /// The next acknowledgement already sent by the learner, with its pending request.
    pub(crate) fn next_ack(&mut self) -> Option<(Ack, Pending)> {
        while let Ok(ack) = self.acks.try_recv() {
            if let Some(pending) = self.take(ack.ticket) {
                return Some((ack, pending));
            }
        }
        None
    }

    fn take(&mut self, ticket: u64) -> Option<Pending> {
        let i = self.pending.iter().position(|p| p.ticket == ticket)?;
        Some(self.pending.swap_remove(i))
    }

    /// Stops taking events: the learner folds what it has and then ends.
    pub(crate) fn close(&mut self) {
        drop(self.sender.take());
    }

    /// After [`EventQueue::close`]: each acknowledgement as the learner sends it, until
    /// it has ended; `None` then. Logs the requests it never acknowledged.
    pub(crate) fn drain_one(&mut self) -> Option<Option<(Ack, Pending)>> {
        match self.acks.recv_timeout(std::time::Duration::from_millis(20)) {
            Ok(ack) => Some(self.take(ack.ticket).map(|p| (ack, p))),
            Err(crossbeam_channel::RecvTimeoutError::Timeout) => Some(None),
            Err(crossbeam_channel::RecvTimeoutError::Disconnected) => {
                if !self.pending.is_empty() {
                    tracing::error!(
                        pending = self.pending.len(),
                        "the learner ended before acknowledging"
                    );
                }
                None
            }
        }
    }
}
