//! The worker thread: serves the queries that take milliseconds, on its own node and
//! thread, so no plan on the request thread waits behind them:
//! - `P/posed-alternatives`: Yen's k best over the augmented model (about 6 ms for 16
//!   at 792 states), from storage made at start (no allocation);
//! - `P/classify-cloud`: the cylinder fit of up to 65,536 points, read in place in
//!   shared memory (the fit allocates its working copy: this is not the request
//!   thread).
//!
//! It reads the same published generations as the request thread (`arc-swap`). It
//! sleeps on an event service of its own (`P/wake-worker`), which a client notifies
//! after sending it a request whatever the serving mode (a listener on the daemon's
//! wake service would be woken by every plan request, and clients of a spinning daemon
//! notify nobody); it looks anyway every [`POLL`] (a lost notification, shutdown), and
//! wakes the asking client when it has answered.

use crate::error::{DaemonError, transport};
use crate::generation::Generation;
use crate::handlers::{AlternativesWork, answer_classify_cloud, answer_posed_alternatives};
use crate::serve::Port;
use arc_swap::ArcSwap;
use iceoryx2::port::notifier::Notifier;
use inhand_schemas::services::{self, Ipc, ServiceSettings, Wake};
use inhand_schemas::{
    ClassifyCloudEndpoint, Endpoint, PosedAlternativesEndpoint, ResponseHeader, WireRequest as _,
    WireResponse as _, zeroed,
};
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::Duration;

/// How often the thread looks for requests without being notified.
pub(crate) const POLL: Duration = Duration::from_millis(10);

/// What the worker thread serves from.
pub(crate) struct WorkerService {
    /// The daemon's service prefix.
    pub(crate) prefix: String,
    /// Service settings.
    pub(crate) settings: ServiceSettings,
    /// The generations the request thread answers from too.
    pub(crate) shared: Arc<ArcSwap<Generation>>,
}

/// The worker's ports.
struct Ports {
    alternatives: Port<PosedAlternativesEndpoint>,
    cloud: Port<ClassifyCloudEndpoint>,
    notify_clients: Notifier<Ipc>,
    wake: iceoryx2::port::listener::Listener<Ipc>,
}

fn failed(what: &'static str) -> impl Fn(services::ServiceOpenError) -> DaemonError {
    move |e| DaemonError::Transport {
        what,
        detail: e.to_string(),
    }
}

impl WorkerService {
    fn open(&self, node: &iceoryx2::node::Node<Ipc>) -> Result<Ports, DaemonError> {
        fn server<E: Endpoint>(
            node: &iceoryx2::node::Node<Ipc>,
            prefix: &str,
            settings: ServiceSettings,
        ) -> Result<Port<E>, DaemonError> {
            services::open_or_create::<E>(node, prefix, settings)
                .map_err(failed(E::SUFFIX))?
                .server_builder()
                .create()
                .map_err(transport(E::SUFFIX))
        }
        Ok(Ports {
            alternatives: server::<PosedAlternativesEndpoint>(node, &self.prefix, self.settings)?,
            cloud: server::<ClassifyCloudEndpoint>(node, &self.prefix, self.settings)?,
            notify_clients: services::wake_service(node, &self.prefix, Wake::Client, self.settings)
                .map_err(failed("wake-client"))?
                .notifier_builder()
                .create()
                .map_err(transport("worker notifier"))?,
            wake: services::wake_service(node, &self.prefix, Wake::Worker, self.settings)
                .map_err(failed("wake-worker"))?
                .listener_builder()
                .create()
                .map_err(transport("worker listener"))?,
        })
    }

    /// Creates the services and the working memory and starts the thread; it stops
    /// when `stop` is set.
    pub(crate) fn spawn(self, stop: Arc<AtomicBool>) -> Result<std::thread::JoinHandle<()>, DaemonError> {
        let (ready_tx, ready_rx) = crossbeam_channel::bounded::<Result<(), DaemonError>>(1);
        let handle = std::thread::Builder::new()
            .name("inhand-worker".into())
            .spawn(move || {
                let opened = services::create_node(&format!("inhandd-{}-worker", std::process::id()))
                    .map_err(|e| DaemonError::Transport {
                        what: "worker node",
                        detail: e.to_string(),
                    })
                    .and_then(|node| Ok((self.open(&node)?, node)));
                let (ports, _node) = match opened {
                    Ok(opened) => opened,
                    Err(e) => {
                        let _ = ready_tx.send(Err(e));
                        return;
                    }
                };
                let mut work = AlternativesWork::for_models(&self.shared.load().posed);
                let _ = ready_tx.send(Ok(()));
                while !stop.load(Ordering::Relaxed) {
                    let shared = &self.shared;
                    let notifier = &ports.notify_clients;
                    // Counted with the request thread's handling: none expected.
                    let alternatives = answer_all::<PosedAlternativesEndpoint>(
                        &ports.alternatives,
                        shared,
                        notifier,
                        |r, g, out| {
                            let handling = crate::alloc::Handling::enter();
                            answer_posed_alternatives(r, g, &mut work, out);
                            drop(handling);
                        },
                    );
                    let clouds = answer_all::<ClassifyCloudEndpoint>(
                        &ports.cloud,
                        shared,
                        notifier,
                        answer_classify_cloud,
                    );
                    let answered: usize = alternatives + clouds;
                    if answered == 0 {
                        let _ = ports.wake.timed_wait(|_| {}, POLL);
                    }
                }
            })
            .map_err(transport("starting the worker thread"))?;
        match ready_rx.recv() {
            Ok(Ok(())) => Ok(handle),
            Ok(Err(e)) => Err(e),
            Err(_) => Err(DaemonError::Transport {
                what: "worker thread",
                detail: "ended before it served".into(),
            }),
        }
    }
}

/// Answers every waiting request of `port` with `answer` (the request read in place
/// in shared memory, the response zeroed in place, its header set), then wakes the
/// client; returns how many.
fn answer_all<E: Endpoint>(
    port: &Port<E>,
    shared: &ArcSwap<Generation>,
    notifier: &Notifier<Ipc>,
    mut answer: impl FnMut(&E::Request, &Generation, &mut E::Response),
) -> usize {
    let mut n = 0;
    while let Ok(Some(active)) = port.receive() {
        n += 1;
        let listener = *active.user_header();
        let generation = shared.load();
        let Ok(mut response) = active.loan_uninit() else {
            continue;
        };
        let request = active.payload();
        let out = zeroed(response.payload_mut());
        *out.header_mut() = ResponseHeader::ok(request.header().sequence, generation.number);
        answer(request, &generation, out);
        drop(generation);
        // SAFETY: `zeroed` initialised every byte and the handlers write plain values.
        let _ = unsafe { response.assume_init() }.send();
        crate::serve::notify(notifier, listener);
    }
    n
}
