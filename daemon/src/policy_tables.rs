//! The policy-table publisher thread (`inhand-tables`): every generation's tables as
//! one sample on `P/policies`, for clients' in-place views
//! ([`inhand_schemas::policies`]).
//!
//! Why a thread of its own: a sample is about 1 MB (9 objects at horizon 9). The
//! thread keeps an image of the last published tables and re-encodes only the
//! (object, task) tables a new generation does not share with it, then copies the
//! image into the loaned sample; even so that copy is as long as the learner's fold
//! of a batch, so the learner only wakes this thread after each swap (a `try_send`
//! on a channel of one) and goes on.
//! The thread publishes the newest generation when it wakes; generations swapped
//! while it was writing are skipped. On a machine of few cores that alone would let
//! it take a core's time from the learner under a stream of outcomes, so it also
//! keeps its duty cycle at most 1 in [`DUTY`]: after a publish that took `t` it
//! publishes again no sooner than `DUTY * t` after that publish began. An outcome
//! after a quiet spell is published at once; under load a controller sees the
//! newest generation at most about `DUTY` publishes' time (0.4-0.8 ms here) late.
//! It also lets iceoryx2 deliver the current sample to
//! subscribers that connected since (iceoryx2 hands a late subscriber its history
//! only when the publisher updates its connections), at most [`CONNECT_POLL`] late.
//! Dropping the last sender (the learner's, when it ends) ends the thread.

use crate::error::{DaemonError, transport};
use crate::generation::Generation;
use crate::log_limit::RepeatLimiter;
use arc_swap::ArcSwap;
use crossbeam_channel::{Receiver, RecvTimeoutError, Sender};
use iceoryx2::port::publisher::Publisher;
use iceoryx2::port::update_connections::UpdateConnections;
use iceoryx2::prelude::*;
use inhand_schemas::services::{self, Ipc, ServiceSettings};
use inhand_schemas::{PoliciesLayout, PoliciesStamp, TablesImage, WirePoliciesHeader};
use std::sync::Arc;
use std::time::{Duration, Instant};

/// The publisher port of `P/policies`.
type TablesPublisher = Publisher<Ipc, [u64], WirePoliciesHeader>;

/// How often the thread lets a newly connected subscriber have the current sample.
pub const CONNECT_POLL: Duration = Duration::from_millis(5);

/// The thread publishes at most one `DUTY`th of the time (see the module doc).
pub const DUTY: u32 = 10;

/// What the publisher thread needs.
pub struct TablePublisher {
    /// The daemon's prefix.
    pub prefix: String,
    /// The daemon's service limits (a subscriber per client).
    pub settings: ServiceSettings,
    /// The published generations.
    pub shared: Arc<ArcSwap<Generation>>,
    /// The sample's layout (the catalog and horizon never change while running).
    pub layout: PoliciesLayout,
    /// The catalog's fingerprint, written into every sample.
    pub catalog_fingerprint: u64,
}

impl TablePublisher {
    /// Opens `P/policies`, publishes the current generation and starts the thread.
    /// Returns it and the sender that wakes it (one pending wake is enough: the
    /// thread publishes the newest generation, whatever woke it).
    pub fn spawn(self) -> Result<(std::thread::JoinHandle<()>, Sender<()>), DaemonError> {
        let (wake_tx, wake_rx) = crossbeam_channel::bounded::<()>(1);
        let (ready_tx, ready_rx) = crossbeam_channel::bounded::<Result<(), DaemonError>>(1);
        let handle = std::thread::Builder::new()
            .name("inhand-tables".into())
            .spawn(move || {
                let opened = self.open();
                match opened {
                    Ok((_node, publisher)) => {
                        let mut encoder = Encoder {
                            image: TablesImage::new(self.layout),
                            encoded: None,
                            published: None,
                            failures: RepeatLimiter::new(Duration::from_secs(10)),
                        };
                        self.publish_newest(&publisher, &mut encoder);
                        let _ = ready_tx.send(Ok(()));
                        self.run(&publisher, &wake_rx, &mut encoder);
                    }
                    Err(e) => {
                        let _ = ready_tx.send(Err(e));
                    }
                }
            })
            .map_err(transport("starting the policy-table thread"))?;
        match ready_rx.recv() {
            Ok(Ok(())) => Ok((handle, wake_tx)),
            Ok(Err(e)) => {
                let _ = handle.join();
                Err(e)
            }
            Err(_) => Err(DaemonError::Transport {
                what: "policy tables",
                detail: "the policy-table thread ended while starting".into(),
            }),
        }
    }

    fn open(&self) -> Result<(Node<Ipc>, TablesPublisher), DaemonError> {
        let failed = |what: &'static str| move |detail: String| DaemonError::Transport { what, detail };
        let node = services::create_node(&format!("inhandd-{}-tables", std::process::id()))
            .map_err(|e| failed("policy-table node")(e.to_string()))?;
        let publisher = services::policies_service(&node, &self.prefix, self.settings)
            .map_err(|e| failed("policies")(e.to_string()))?
            .publisher_builder()
            .initial_max_slice_len(self.layout.words())
            .max_loaned_samples(1)
            .create()
            .map_err(|e| failed("policies publisher")(format!("{e:?}")))?;
        Ok((node, publisher))
    }

    fn run(&self, publisher: &TablesPublisher, wake: &Receiver<()>, encoder: &mut Encoder) {
        // No publish before this (the duty cycle): a wake before it waits for it.
        let mut not_before = Instant::now();
        loop {
            let holdoff = not_before.saturating_duration_since(Instant::now());
            let timeout = if holdoff.is_zero() {
                CONNECT_POLL
            } else {
                holdoff.min(CONNECT_POLL)
            };
            match wake.recv_timeout(timeout) {
                Ok(()) | Err(RecvTimeoutError::Timeout) => {}
                Err(RecvTimeoutError::Disconnected) => return,
            }
            let _ = publisher.update_connections();
            let began = Instant::now();
            if began >= not_before && self.publish_newest(publisher, encoder) {
                // At most CONNECT_POLL: a publish the scheduler stretched is no measure.
                not_before = began + (began.elapsed() * DUTY).min(CONNECT_POLL);
            }
        }
    }

    /// Publishes the newest generation if it is not the last one published; returns
    /// whether it tried.
    fn publish_newest(&self, publisher: &TablesPublisher, encoder: &mut Encoder) -> bool {
        let generation = self.shared.load_full();
        if encoder.published == Some(generation.number) {
            return false;
        }
        match self.publish(publisher, encoder, &generation) {
            Ok(()) => encoder.published = Some(generation.number),
            Err(error) => {
                if let Some(repeats) = encoder.failures.allow() {
                    tracing::warn!(%error, generation = generation.number, repeats, "could not publish the policy tables");
                }
            }
        }
        true
    }

    fn publish(
        &self,
        publisher: &TablesPublisher,
        encoder: &mut Encoder,
        generation: &Arc<Generation>,
    ) -> Result<(), String> {
        let since = encoder.encoded.as_ref().map(|encoded| &encoded.planner);
        if encoder.image.update(&generation.planner, since).is_none() {
            return Err("the planner does not have the layout's sizes".into());
        }
        // The image is this generation's now, whether or not the send below works.
        encoder.encoded = Some(Arc::clone(generation));
        let mut sample = publisher
            .loan_slice_uninit(self.layout.words())
            .map_err(|e| format!("loan: {e:?}"))?;
        let stamp = PoliciesStamp {
            generation: generation.number,
            fingerprint: generation.fingerprint(),
            catalog_fingerprint: self.catalog_fingerprint,
            published_unix_ns: generation.made_unix_ns,
        };
        *sample.user_header_mut() = encoder.image.header(stamp);
        if !encoder.image.write_to(sample.payload_mut()) {
            return Err("the sample does not have the layout's size".into());
        }
        // SAFETY: write_to wrote every word of the payload (it returned true).
        let sample = unsafe { sample.assume_init() };
        sample.send().map(|_| ()).map_err(|e| format!("send: {e:?}"))
    }
}

/// The thread's own state: the image and the generation it encodes, held so that a
/// table the next generation shares with it is known unchanged (the same allocation,
/// [`inhand_policies::PolicySet::shares_table`]), and the generation last sent.
struct Encoder {
    image: TablesImage,
    encoded: Option<Arc<Generation>>,
    published: Option<u64>,
    failures: RepeatLimiter,
}
