//! Outcome streams: outcomes sent as fast as trials happen, many in flight, each
//! acknowledged by a watermark ([`OutcomeStream::acked_through`]) once the daemon has
//! logged and folded it (`P/outcome-stream`).
//!
//! A closed-loop client ([`Client::report`]) waits a log write (and, with `fsync`, a
//! sync) per outcome, so eight of them carry at most eight outcomes per sync. A stream
//! sends batches of up to [`MAX_STREAM_BATCH`] and keeps up to
//! [`StreamOptions::window`] of them in flight, so one sync carries thousands. The
//! window is bounded: [`OutcomeStream::send`] waits for room (up to the client's
//! timeout), [`OutcomeStream::try_send`] says [`StreamError::WindowFull`] instead;
//! nothing is dropped. A batch the daemon's queue cannot take is sent again.

use crate::client::{Pending, answer_of, send_on};
use crate::{CallError, Client, Reach};
use iceoryx2::service::port_factory::PortFactory as _;
use inhand_schemas::{
    MAX_STREAM_BATCH, OutcomeStreamEndpoint, Refusal, ReportedOutcome, StreamBatch, WireResponse as _,
};
use std::collections::VecDeque;
use std::time::{Duration, Instant};

/// How a stream batches and how many batches it keeps in flight.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct StreamOptions {
    /// Outcomes per request, 1..=[`MAX_STREAM_BATCH`] (default 64). A batch is sent
    /// when full or on [`OutcomeStream::flush`].
    pub batch: usize,
    /// Batches in flight at once, at least 1 and at most the daemon's
    /// `serving.max_active_requests` (default 4, the daemon's default).
    pub window: usize,
}

impl Default for StreamOptions {
    fn default() -> Self {
        StreamOptions {
            batch: MAX_STREAM_BATCH,
            window: 4,
        }
    }
}

/// Why a stream could not take or deliver outcomes.
#[derive(Debug, thiserror::Error)]
pub enum StreamError {
    /// Every batch of the window waits for its acknowledgement ([`OutcomeStream::try_send`]).
    #[error(
        "the stream's window is full: {in_flight} batches ({outcomes} outcomes) wait for their acknowledgement; call poll() or flush(), or use send(), which waits"
    )]
    WindowFull {
        /// Batches in flight.
        in_flight: usize,
        /// Outcomes in them.
        outcomes: u64,
    },
    /// The stream's options are out of range.
    #[error("stream option {name} = {value} is outside {range}")]
    Options {
        /// The option.
        name: &'static str,
        /// Its value.
        value: usize,
        /// What it may be.
        range: &'static str,
    },
    /// More batches in flight than the daemon lets a client have.
    #[error(
        "stream window {window} is more than the {limit} requests in flight the daemon allows a client: use a window of at most {limit}, or raise serving.max_active_requests in the daemon's configuration"
    )]
    WindowOverLimit {
        /// The window asked for.
        window: usize,
        /// The daemon's `serving.max_active_requests`.
        limit: usize,
    },
    /// The daemon refused an outcome: nothing of its batch was taken.
    #[error(
        "outcome {seq} of the stream was refused: {refusal}; nothing of its batch ({first} to {last}) was taken"
    )]
    Refused {
        /// Its stream sequence.
        seq: u64,
        /// The batch's first stream sequence.
        first: u64,
        /// The batch's last.
        last: u64,
        /// Why, in the planner's words.
        refusal: Refusal,
    },
    /// The daemon could not log a batch (disk full?): it was not taken.
    #[error(
        "the daemon could not store outcomes {first} to {last} of the stream (disk full?); they were not taken"
    )]
    Storage {
        /// The batch's first stream sequence.
        first: u64,
        /// Its last.
        last: u64,
    },
    /// The call failed (the daemon stopped, did not answer in time, ...).
    #[error(transparent)]
    Call(#[from] CallError),
}

/// A batch sent and not yet acknowledged.
struct InFlight {
    pending: Pending<OutcomeStreamEndpoint>,
    sequence: u64,
    first: u64,
    outcomes: Vec<ReportedOutcome>,
    sent: Instant,
}

/// A client's stream of outcomes ([`Client::outcome_stream`]).
///
/// ```no_run
/// use inhand_client::{Client, StreamOptions};
/// use inhand_policies::{ObjectId, Outcome, grasp_id};
/// let mut client = Client::connect("inhand")?;
/// let mut stream = client.outcome_stream(StreamOptions::default())?;
/// for k in 0..10_000u32 {
///     let outcome = Outcome { object: ObjectId(2), from: grasp_id!(8), to: grasp_id!(6), success: k % 3 != 0 };
///     stream.send(outcome)?;
/// }
/// let acked = stream.flush()?;
/// assert_eq!(acked, 10_000);
/// # Ok::<(), Box<dyn std::error::Error>>(())
/// ```
pub struct OutcomeStream<'c> {
    client: &'c mut Client,
    options: StreamOptions,
    next: u64,
    buffer: Vec<ReportedOutcome>,
    in_flight: VecDeque<InFlight>,
    acked_through: u64,
    /// (watermark, generation) of each batch acknowledged, until taken.
    acks: VecDeque<(u64, u64)>,
    /// The highest generation an acknowledgement named.
    newest: u64,
}

impl std::fmt::Debug for OutcomeStream<'_> {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("OutcomeStream")
            .field("options", &self.options)
            .field("sent", &(self.next - 1))
            .field("acked_through", &self.acked_through)
            .finish()
    }
}

impl Client {
    /// A stream of outcomes on this client, numbered from 1.
    pub fn outcome_stream(&mut self, options: StreamOptions) -> Result<OutcomeStream<'_>, StreamError> {
        if !(1..=MAX_STREAM_BATCH).contains(&options.batch) {
            return Err(StreamError::Options {
                name: "batch",
                value: options.batch,
                range: "1..=64",
            });
        }
        if !(1..=1024).contains(&options.window) {
            return Err(StreamError::Options {
                name: "window",
                value: options.window,
                range: "1..=1024 (and at most the daemon's serving.max_active_requests)",
            });
        }
        // The daemon's limit of requests in flight per client: a window past it
        // would have its sends refused by the transport.
        if let Ok(service) =
            inhand_schemas::services::open::<OutcomeStreamEndpoint>(&self.node, &self.prefix, 1)
        {
            let limit = service.static_config().max_active_requests_per_client();
            if options.window > limit {
                return Err(StreamError::WindowOverLimit {
                    window: options.window,
                    limit,
                });
            }
        }
        Ok(OutcomeStream {
            client: self,
            options,
            next: 1,
            buffer: Vec::with_capacity(options.batch),
            in_flight: VecDeque::with_capacity(options.window),
            acked_through: 0,
            acks: VecDeque::new(),
            newest: 0,
        })
    }
}

impl OutcomeStream<'_> {
    /// Queues an outcome and returns its stream sequence; a full batch is sent, first
    /// waiting (up to the client's timeout) for room in the window.
    pub fn send(&mut self, outcome: impl Into<ReportedOutcome>) -> Result<u64, StreamError> {
        self.queue(outcome.into(), true)
    }

    /// [`OutcomeStream::send`] that never waits: [`StreamError::WindowFull`] when a
    /// full batch finds no room (the outcome stays queued; send or flush later).
    pub fn try_send(&mut self, outcome: impl Into<ReportedOutcome>) -> Result<u64, StreamError> {
        self.queue(outcome.into(), false)
    }

    /// Sends what is queued and waits until every outcome sent is acknowledged and
    /// the generation that includes them serves plans; returns the watermark.
    ///
    /// A stream's acknowledgement means logged and counted: under a backlog the daemon
    /// publishes the generation it names a little later (`learner.max_unpublished_ms`).
    /// After `flush`, every plan includes what the stream sent.
    pub fn flush(&mut self) -> Result<u64, StreamError> {
        if !self.buffer.is_empty() {
            self.ship(true)?;
        }
        let deadline = Instant::now() + self.client.options.timeout;
        while !self.in_flight.is_empty() {
            if !self.poll_answers()? {
                self.wait_a_little(deadline)?;
            }
        }
        self.client.wait_for_generation(self.newest)?;
        Ok(self.acked_through)
    }

    /// Reads the answers that came, without waiting; returns the watermark.
    pub fn poll(&mut self) -> Result<u64, StreamError> {
        self.poll_answers()?;
        Ok(self.acked_through)
    }

    /// The highest stream sequence such that it and every one before it is logged and
    /// folded (0 before the first acknowledgement).
    pub fn acked_through(&self) -> u64 {
        self.acked_through
    }

    /// The oldest acknowledgement not taken yet: (watermark, the first generation that
    /// includes every outcome up to it), one per batch, in order.
    pub fn take_ack(&mut self) -> Option<(u64, u64)> {
        self.acks.pop_front()
    }

    /// Outcomes sent or queued and not yet acknowledged.
    pub fn unacknowledged(&self) -> u64 {
        self.next - 1 - self.acked_through
    }

    fn queue(&mut self, reported: ReportedOutcome, wait: bool) -> Result<u64, StreamError> {
        let seq = self.next;
        if let Err(error) = reported.check(self.client.size()) {
            return Err(StreamError::Refused {
                seq,
                first: seq,
                last: seq,
                refusal: error.into(),
            });
        }
        if self.buffer.len() == self.options.batch {
            // A full batch left by a try_send that found no room.
            self.ship(wait)?;
        }
        self.buffer.push(reported);
        self.next += 1;
        if self.buffer.len() == self.options.batch {
            match self.ship(wait) {
                Err(StreamError::WindowFull { .. }) if !wait => {}
                other => other?,
            }
        }
        Ok(seq)
    }

    /// Sends the queued outcomes as one batch once the window has room.
    fn ship(&mut self, wait: bool) -> Result<(), StreamError> {
        let deadline = Instant::now() + self.client.options.timeout;
        while self.in_flight.len() >= self.options.window {
            if self.poll_answers()? {
                continue;
            }
            if !wait {
                return Err(StreamError::WindowFull {
                    in_flight: self.in_flight.len(),
                    outcomes: self.in_flight.iter().map(|b| b.outcomes.len() as u64).sum(),
                });
            }
            self.wait_a_little(deadline)?;
        }
        let outcomes = std::mem::replace(&mut self.buffer, Vec::with_capacity(self.options.batch));
        let first = self.next - outcomes.len() as u64;
        let sent = self.send_batch(first, outcomes)?;
        self.in_flight.push_back(sent);
        Ok(())
    }

    fn send_batch(&mut self, first: u64, outcomes: Vec<ReportedOutcome>) -> Result<InFlight, StreamError> {
        self.client.sequence += 1;
        let sequence = self.client.sequence;
        let spin_only = self.client.spin_only;
        self.client.ports()?;
        if let Some(ports) = self.client.ports.as_mut() {
            OutcomeStreamEndpoint::open_on_first_use(ports, &self.client.node, &self.client.prefix)
                .map_err(|_| CallError::Unavailable)?;
        }
        let ports = self.client.ports()?;
        let port = OutcomeStreamEndpoint::port(ports).ok_or(CallError::Unavailable)?;
        let args = StreamBatch {
            first,
            outcomes: &outcomes,
        };
        let pending = send_on::<OutcomeStreamEndpoint>(ports, port, spin_only, &args, sequence)?;
        Ok(InFlight {
            pending,
            sequence,
            first,
            outcomes,
            sent: Instant::now(),
        })
    }

    /// Reads every answer that came; true if any did. The daemon answers one client's
    /// batches in order, so the watermark is the last batch answered.
    fn poll_answers(&mut self) -> Result<bool, StreamError> {
        let size = self.client.size();
        let mut any = false;
        let mut k = 0;
        while k < self.in_flight.len() {
            let batch = &self.in_flight[k];
            // Connection first, then the answer: a server that answered and let go
            // of the request has its answer delivered already.
            let connected = batch.pending.is_connected();
            let answer = loop {
                match batch.pending.receive() {
                    Err(_) => return Err(CallError::Transport("cannot receive").into()),
                    Ok(None) => break None,
                    Ok(Some(response)) if response.payload().header().sequence != batch.sequence => continue,
                    Ok(Some(response)) => {
                        let args = StreamBatch {
                            first: batch.first,
                            outcomes: &batch.outcomes,
                        };
                        let index = response.payload().header().bad_index;
                        break Some((
                            answer_of::<OutcomeStreamEndpoint>(&args, response.payload(), size),
                            index,
                        ));
                    }
                }
            };
            let Some((answer, index)) = answer else {
                if !connected {
                    return Err(CallError::Unavailable.into());
                }
                if batch.sent.elapsed() > self.client.options.timeout {
                    return Err(CallError::Timeout.into());
                }
                k += 1;
                continue;
            };
            any = true;
            let Some(batch) = self.in_flight.remove(k) else {
                break;
            };
            let last = batch.first + batch.outcomes.len() as u64 - 1;
            match answer {
                Ok(answer) => {
                    self.acked_through = self.acked_through.max(answer.value);
                    self.acks.push_back((answer.value, answer.generation));
                    self.newest = self.newest.max(answer.generation);
                }
                Err(CallError::Busy) => {
                    // The learner's queue was full: the same batch again, in its place.
                    let again = self.send_batch(batch.first, batch.outcomes)?;
                    self.in_flight.insert(k, again);
                    k += 1;
                }
                Err(CallError::Storage) => {
                    return Err(StreamError::Storage {
                        first: batch.first,
                        last,
                    });
                }
                Err(CallError::Refused(refusal)) => {
                    return Err(StreamError::Refused {
                        seq: batch.first + u64::from(index),
                        first: batch.first,
                        last,
                        refusal,
                    });
                }
                Err(other) => return Err(other.into()),
            }
        }
        Ok(any)
    }

    fn wait_a_little(&mut self, deadline: Instant) -> Result<(), StreamError> {
        if Instant::now() >= deadline {
            return Err(CallError::Timeout.into());
        }
        match self.client.ports.as_ref().and_then(|p| p.wake_me.as_ref()) {
            Some(listener) if !self.client.spin_only => {
                let _ = listener.timed_wait(|_| {}, Duration::from_millis(1));
            }
            _ => std::thread::sleep(Duration::from_micros(50)),
        }
        Ok(())
    }
}
