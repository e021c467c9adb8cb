//! The messages between the threads that take events and the learner: a validated
//! event (a robot outcome, a human demonstration) with the ticket its request waits
//! under, the learner's acknowledgement, and another robot's counts with where the
//! learner's verdict goes. Types only: the request thread, the maintenance thread
//! and the learner all use them and none of the others.

use crossbeam_channel::Sender;
use inhand_policies::{Demonstration, RotationOutcome};
use inhand_schemas::{Rejection, ReportedOutcome};
use inhand_state::Export;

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
    /// The last event of its request: the learner acknowledges the ticket with this
    /// one (the events of a request reach it in order, so the ones before it are
    /// logged and folded by then, in this batch or an earlier one).
    pub last: bool,
    /// Its acknowledgement may go before the generation it names is published (an
    /// outcome stream's: see `learner.max_unpublished_ms`).
    pub publish_later: bool,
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

/// An import for the learner, and where its verdict goes.
pub struct ImportJob {
    /// The counts, as `--import` takes them.
    pub export: Export,
    /// The learner answers here.
    pub reply: Sender<ImportVerdict>,
}

/// What the learner did with an import.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ImportVerdict {
    /// Logged and folded: the first generation with it, the transitions that grew.
    Added {
        /// First generation that includes it.
        generation: u64,
        /// Transitions whose counts grew.
        transitions: u32,
        /// The last sequence of that origin now imported.
        last: u64,
    },
    /// That export (or a newer one) was already in: nothing added.
    Already {
        /// The current generation.
        generation: u64,
        /// The last sequence of that origin imported.
        last: u64,
    },
    /// Refused, with the field at fault.
    Refused {
        /// The current generation.
        generation: u64,
        /// Why.
        rejection: Rejection,
    },
}
