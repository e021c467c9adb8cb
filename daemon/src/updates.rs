//! Announcing new generations on `P/model-updates`, from a thread of its own.
//!
//! The learner hands each published generation over a bounded channel and never
//! waits: when the channel is full it keeps the change and adds it to the next one.
//! This thread takes whatever is queued, merges it into one announcement (the newest
//! generation, every object that changed since the last announcement), computes the
//! model fingerprint (about 50 us, shared with the stats service through the
//! generation's cache) and publishes it. It ends when the learner drops its sender.

use crate::error::{DaemonError, transport};
use crate::generation::Generation;
use crossbeam_channel::{Receiver, RecvTimeoutError, Sender, TrySendError};
use iceoryx2::port::update_connections::UpdateConnections;
use inhand_schemas::services::{self, ServiceSettings};
use inhand_schemas::{SCHEMA_VERSION, WireModelUpdate};
use std::sync::Arc;
use std::time::Duration;

/// What one or more generations changed.
#[derive(Debug, Clone)]
pub(crate) struct ModelChange {
    /// The newest generation.
    pub(crate) generation: Arc<Generation>,
    /// Bit i: object class i changed.
    pub(crate) changed: u64,
    /// Events folded into these generations.
    pub(crate) events: u64,
    /// Imports merged into these generations.
    pub(crate) imports: u64,
    /// Events folded since start, as of `generation`.
    pub(crate) events_folded: u64,
}

impl ModelChange {
    fn merge(&mut self, later: ModelChange) {
        self.generation = later.generation;
        self.changed |= later.changed;
        self.events += later.events;
        self.imports += later.imports;
        self.events_folded = later.events_folded;
    }
}

/// The learner's side: sends a change, or keeps it for the next when the thread is
/// behind.
#[derive(Debug)]
pub(crate) struct UpdateSender {
    tx: Sender<ModelChange>,
    held: Option<ModelChange>,
}

impl UpdateSender {
    /// Hands `change` to the announcing thread without waiting.
    pub(crate) fn send(&mut self, change: ModelChange) {
        let change = match self.held.take() {
            Some(mut held) => {
                held.merge(change);
                held
            }
            None => change,
        };
        match self.tx.try_send(change) {
            Ok(()) | Err(TrySendError::Disconnected(_)) => {}
            Err(TrySendError::Full(change)) => self.held = Some(change),
        }
    }
}

/// Starts the announcing thread on `P/model-updates` once its publisher is open.
pub(crate) fn spawn(
    prefix: String,
    settings: ServiceSettings,
    first: u64,
) -> Result<(std::thread::JoinHandle<()>, UpdateSender), DaemonError> {
    let (tx, rx) = crossbeam_channel::bounded::<ModelChange>(64);
    let (ready_tx, ready_rx) = crossbeam_channel::bounded::<Result<(), DaemonError>>(1);
    let handle = std::thread::Builder::new()
        .name("inhand-updates".into())
        .spawn(move || {
            let failed = |what: &'static str| move |detail: String| DaemonError::Transport { what, detail };
            let opened = services::create_node(&format!("inhandd-{}-updates", std::process::id()))
                .map_err(|e| failed("model-updates node")(e.to_string()))
                .and_then(|node| {
                    let publisher = services::model_updates_service(&node, &prefix, settings)
                        .map_err(|e| failed("model-updates")(e.to_string()))?
                        .publisher_builder()
                        .create()
                        .map_err(|e| failed("model-updates publisher")(format!("{e:?}")))?;
                    Ok((node, publisher))
                });
            match opened {
                Ok((_node, publisher)) => {
                    let _ = ready_tx.send(Ok(()));
                    announce(
                        &rx,
                        first,
                        |update| {
                            if let Err(e) = publisher.send_copy(update) {
                                tracing::warn!(error = ?e, "cannot publish a model update");
                            }
                        },
                        // A new subscriber gets the history when the publisher next
                        // looks at its connections.
                        || {
                            let _ = publisher.update_connections();
                        },
                    );
                }
                Err(e) => {
                    let _ = ready_tx.send(Err(e));
                }
            }
        })
        .map_err(transport("starting the model-updates thread"))?;
    match ready_rx.recv() {
        Ok(Ok(())) => Ok((handle, UpdateSender { tx, held: None })),
        Ok(Err(e)) => {
            let _ = handle.join();
            Err(e)
        }
        Err(_) => Err(DaemonError::Transport {
            what: "model updates",
            detail: "the model-updates thread ended while starting".into(),
        }),
    }
}

/// How often new subscribers are connected (and handed the latest announcement)
/// while nothing changes.
const CONNECT_POLL: Duration = Duration::from_millis(20);

/// Announces what `rx` brings, merging what is queued, until its sender is dropped;
/// `connect` runs every [`CONNECT_POLL`] meanwhile. `previous` is the generation the
/// daemon started on (announced as the first update's `previous_generation`).
fn announce(
    rx: &Receiver<ModelChange>,
    mut previous: u64,
    mut publish: impl FnMut(WireModelUpdate),
    mut connect: impl FnMut(),
) {
    loop {
        let mut change = match rx.recv_timeout(CONNECT_POLL) {
            Ok(change) => change,
            Err(RecvTimeoutError::Timeout) => {
                connect();
                continue;
            }
            Err(RecvTimeoutError::Disconnected) => return,
        };
        while let Ok(later) = rx.try_recv() {
            change.merge(later);
        }
        let generation = &change.generation;
        if generation.number <= previous {
            continue;
        }
        let update = WireModelUpdate {
            version: SCHEMA_VERSION,
            objects: generation.planner.objects().object_count() as u32,
            generation: generation.number,
            previous_generation: previous,
            model_fingerprint: generation.fingerprint(),
            changed: change.changed,
            events: change.events,
            events_folded: change.events_folded,
            imports: change.imports,
            published_unix_ns: std::time::SystemTime::now()
                .duration_since(std::time::UNIX_EPOCH)
                .map_or(0, |d| d.as_nanos() as u64),
        };
        previous = generation.number;
        publish(update);
    }
}
