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
//! keeps its duty cycle at most 1 in [`DUTY`] over time, allowing bursts of up to
//! [`BURST`] of publishing (a token bucket of publish time). Generations that come
//! at most every few hundred microseconds are each published at once; under a
//! sustained stream a controller sees the newest generation at most about `DUTY`
//! publishes' time (0.4-1 ms here) late.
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
use inhand_schemas::{PoliciesLayout, PoliciesStamp, TablesImage, WirePoliciesHeader, sample};
use std::sync::Arc;
use std::time::{Duration, Instant};

/// The publisher port of `P/policies`.
type TablesPublisher = Publisher<Ipc, [u64], WirePoliciesHeader>;

/// How often the thread lets a newly connected subscriber have the current sample.
pub const CONNECT_POLL: Duration = Duration::from_millis(5);

/// The thread publishes at most one `DUTY`th of the time (see the module doc).
pub const DUTY: u32 = 10;

/// The publish time the thread may spend at once before the duty cycle holds it off.
pub const BURST: Duration = Duration::from_millis(1);

/// A token bucket of publish time: it fills at one [`DUTY`]th of the time passed,
/// up to [`BURST`], and each publish spends what it took. Publishing waits while it
/// is empty.
#[derive(Debug, Clone, Copy)]
struct DutyCycle {
    /// Publish time allowed, ns (negative: owed).
    credit_ns: i64,
    filled_at: Instant,
}

impl DutyCycle {
    fn new(now: Instant) -> DutyCycle {
        DutyCycle {
            credit_ns: BURST.as_nanos() as i64,
            filled_at: now,
        }
    }

    /// How long to wait before the next publish (zero: publish now).
    fn wait(&mut self, now: Instant) -> Duration {
        let passed = now.saturating_duration_since(self.filled_at).as_nanos() as i64;
        self.credit_ns = (self.credit_ns + passed / i64::from(DUTY)).min(BURST.as_nanos() as i64);
        self.filled_at = now;
        if self.credit_ns > 0 {
            Duration::ZERO
        } else {
            Duration::from_nanos((1 - self.credit_ns) as u64 * u64::from(DUTY))
        }
    }

    /// A publish took `took` (at most [`CONNECT_POLL`] counted: a publish the
    /// scheduler stretched is no measure of the work).
    fn spend(&mut self, took: Duration) {
        self.credit_ns -= took.min(CONNECT_POLL).as_nanos() as i64;
    }
}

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
                    Ok(ports) => {
                        let mut encoder = Encoder {
                            image: TablesImage::new(self.layout),
                            encoded: None,
                            published: None,
                            failures: RepeatLimiter::new(Duration::from_secs(10)),
                        };
                        self.publish_newest(&ports, &mut encoder);
                        let _ = ready_tx.send(Ok(()));
                        self.run(&ports, &wake_rx, &mut encoder);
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

    fn open(&self) -> Result<Ports, DaemonError> {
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
        Ok(Ports {
            publisher,
            _node: node,
        })
    }

    fn run(&self, ports: &Ports, wake: &Receiver<()>, encoder: &mut Encoder) {
        let mut duty = DutyCycle::new(Instant::now());
        loop {
            let holdoff = duty.wait(Instant::now());
            let timeout = if holdoff.is_zero() {
                CONNECT_POLL
            } else {
                holdoff.min(CONNECT_POLL)
            };
            match wake.recv_timeout(timeout) {
                Ok(()) | Err(RecvTimeoutError::Timeout) => {}
                Err(RecvTimeoutError::Disconnected) => return,
            }
            let _ = ports.publisher.update_connections();
            let began = Instant::now();
            if duty.wait(began).is_zero() && self.publish_newest(ports, encoder) {
                duty.spend(began.elapsed());
            }
        }
    }

    /// Publishes the newest generation if it is not the last one published; returns
    /// whether it tried.
    fn publish_newest(&self, ports: &Ports, encoder: &mut Encoder) -> bool {
        let generation = self.shared.load_full();
        if encoder.published == Some(generation.number) {
            return false;
        }
        match self.publish(&ports.publisher, encoder, &generation) {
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
    ) -> Result<(), PublishError> {
        let since = encoder.encoded.as_ref().map(|encoded| &encoded.planner);
        if encoder.image.update(&generation.planner, since).is_none() {
            return Err(PublishError::Layout);
        }
        // The image is this generation's now, whether or not the send below works.
        encoder.encoded = Some(Arc::clone(generation));
        let stamp = PoliciesStamp {
            generation: generation.number,
            fingerprint: generation.fingerprint(),
            catalog_fingerprint: self.catalog_fingerprint,
            published_unix_ns: generation.made_unix_ns,
        };
        if encoder.image.words().len() != self.layout.words() {
            return Err(PublishError::Layout);
        }
        let header = encoder.image.header(stamp);
        let image = &encoder.image;
        sample::publish_slice(publisher, self.layout.words(), header, |words| {
            image.write_to(words);
        })
        .map_err(PublishError::Sample)
    }
}

/// Why a generation's tables were not published.
#[derive(Debug, Clone, Copy, PartialEq, Eq, thiserror::Error)]
enum PublishError {
    /// The planner or the image does not have the sizes of the layout the service
    /// was made with.
    #[error("the planner does not have the layout's sizes")]
    Layout,
    /// iceoryx2 gave no sample or did not take it.
    #[error("{0}")]
    Sample(#[from] sample::SampleError),
}

/// The thread's ports, dropped in this order.
struct Ports {
    publisher: TablesPublisher,
    _node: Node<Ipc>,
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

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_duty_cycle_allows_a_burst_then_one_tenth_of_the_time() {
        let start = Instant::now();
        let mut duty = DutyCycle::new(start);
        let publish = Duration::from_micros(100);
        // A burst of about BURST / publish back-to-back publishes goes at once (the
        // bucket fills a little meanwhile).
        let mut now = start;
        let mut burst = 0;
        while duty.wait(now).is_zero() && burst < 100 {
            duty.spend(publish);
            now += publish;
            burst += 1;
        }
        assert!((10..=12).contains(&burst), "{burst}");
        // Then it waits at most DUTY times what it owes, and over a long stream
        // publishes one DUTYth of the time.
        let wait = duty.wait(now);
        assert!(wait > Duration::ZERO && wait <= publish * DUTY, "{wait:?}");
        let (mut busy, began) = (Duration::ZERO, now);
        for _ in 0..1_000 {
            now += duty.wait(now);
            assert_eq!(duty.wait(now), Duration::ZERO);
            duty.spend(publish);
            busy += publish;
            now += publish;
        }
        let share = busy.as_secs_f64() / (now - began).as_secs_f64();
        assert!(share <= 1.0 / f64::from(DUTY) * 1.02, "{share}");
        assert!(share >= 1.0 / f64::from(DUTY) * 0.9, "{share}");
        // Publishes a millisecond apart never wait.
        let mut duty = DutyCycle::new(start);
        for k in 1..100u32 {
            assert_eq!(
                duty.wait(start + Duration::from_millis(u64::from(k))),
                Duration::ZERO
            );
            duty.spend(publish);
        }
        // A stretched publish counts as CONNECT_POLL at most.
        let mut duty = DutyCycle::new(start);
        duty.spend(Duration::from_secs(1));
        assert!(duty.wait(start) <= (CONNECT_POLL - BURST) * DUTY + Duration::from_micros(1));
    }
}
