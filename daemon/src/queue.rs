//! The request thread's side of the learner: the bounded channel events go to it on
//! and the channel its acknowledgements come back on.
//!
//! Nothing is dropped silently: a full queue answers "busy, retry" at once; an
//! accepted event is answered only when the learner acknowledged it, with the first
//! generation that includes it (or "storage failed" when it could not be logged).

use crate::events::{Ack, Event, EventKind};
use crossbeam_channel::{Receiver, RecvTimeoutError, Sender, TrySendError};
use inhand_schemas::status;
use std::time::Duration;

/// The event sender and the ack receiver.
pub(crate) struct EventQueue {
    /// `None` once the daemon stopped taking events (dropping it ends the learner).
    sender: Option<Sender<Event>>,
    acks: Receiver<Ack>,
}

impl EventQueue {
    /// A queue over the learner's channels.
    pub(crate) fn new(sender: Sender<Event>, acks: Receiver<Ack>) -> EventQueue {
        EventQueue {
            sender: Some(sender),
            acks,
        }
    }

    /// Events waiting in the learner's queue.
    pub(crate) fn depth(&self) -> u32 {
        self.sender.as_ref().map_or(0, |s| s.len() as u32)
    }

    /// Hands a valid event to the learner, or says why not: busy when the queue is
    /// full, shutting down once the daemon stopped taking events.
    ///
    /// # Real-time
    /// No allocation: the channel is bounded and made at set-up.
    pub(crate) fn offer(&self, ticket: u64, kinds: &[EventKind], publish_later: bool) -> Result<(), u32> {
        let sender = self.sender.as_ref().ok_or(status::SHUTTING_DOWN)?;
        // All of a request's events or none: the request thread is the only sender,
        // so room seen here is room the sends below find.
        let room = sender
            .capacity()
            .unwrap_or(usize::MAX)
            .saturating_sub(sender.len());
        if room < kinds.len() {
            return Err(status::BUSY_RETRY);
        }
        for (k, &kind) in kinds.iter().enumerate() {
            let last = k + 1 == kinds.len();
            sender
                .try_send(Event {
                    ticket,
                    kind,
                    last,
                    publish_later,
                })
                .map_err(|e| match e {
                    TrySendError::Full(_) => status::BUSY_RETRY,
                    TrySendError::Disconnected(_) => status::SHUTTING_DOWN,
                })?;
        }
        Ok(())
    }

    /// The next acknowledgement the learner sent, if any.
    pub(crate) fn next_ack(&self) -> Option<Ack> {
        self.acks.try_recv().ok()
    }

    /// Stops taking events: the learner folds what it has and then ends.
    pub(crate) fn close(&mut self) {
        drop(self.sender.take());
    }

    /// After [`EventQueue::close`]: the next acknowledgement within 20 ms
    /// (`Ok(None)`: none yet), or `Err` once the learner has ended.
    pub(crate) fn drain_one(&self) -> Result<Option<Ack>, ()> {
        match self.acks.recv_timeout(Duration::from_millis(20)) {
            Ok(ack) => Ok(Some(ack)),
            Err(RecvTimeoutError::Timeout) => Ok(None),
            Err(RecvTimeoutError::Disconnected) => Err(()),
        }
    }
}
