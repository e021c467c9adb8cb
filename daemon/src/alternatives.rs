//! The alternatives thread: serves `P/posed-alternatives` (the k best sequences over
//! the augmented model) on its own node and thread. Yen's search over up to 792 states
//! takes milliseconds (about 6 ms for 16 alternatives at 792 states), so on the request
//! thread it would hold up every plan behind it; here it reads the same published
//! generations (`arc-swap`) and answers into shared memory from storage made at start.
//!
//! The thread sleeps on an event service of its own (`P/wake-alternatives`), which a
//! client notifies after sending it a request whatever the serving mode (a listener
//! on the daemon's wake service would be woken by every plan request, and clients of
//! a spinning daemon notify nobody); it looks anyway every [`POLL`] (a lost
//! notification, shutdown), and wakes the asking client when it has answered.

use crate::error::{DaemonError, transport};
use crate::generation::Generation;
use crate::handlers::{AlternativesWork, answer_posed_alternatives};
use arc_swap::ArcSwap;
use inhand_schemas::services::{self, ServiceSettings, Wake};
use inhand_schemas::{
    PosedAlternativesEndpoint, ResponseHeader, WireRequest as _, WireResponse as _, zeroed,
};
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::Duration;

/// How often the thread looks for requests without being notified.
pub(crate) const POLL: Duration = Duration::from_millis(10);

/// What the alternatives thread serves from.
pub(crate) struct AlternativesService {
    /// The daemon's service prefix.
    pub(crate) prefix: String,
    /// Service settings.
    pub(crate) settings: ServiceSettings,
    /// The generations the request thread answers from too.
    pub(crate) shared: Arc<ArcSwap<Generation>>,
}

impl AlternativesService {
    /// Creates the service and its working memory and starts the thread; it stops
    /// when `stop` is set.
    pub(crate) fn spawn(self, stop: Arc<AtomicBool>) -> Result<std::thread::JoinHandle<()>, DaemonError> {
        let (ready_tx, ready_rx) = crossbeam_channel::bounded::<Result<(), DaemonError>>(1);
        let handle = std::thread::Builder::new()
            .name("inhand-alternatives".into())
            .spawn(move || {
                let opened = services::create_node(&format!("inhandd-{}-alternatives", std::process::id()))
                    .map_err(|e| DaemonError::Transport {
                        what: "alternatives node",
                        detail: e.to_string(),
                    })
                    .and_then(|node| {
                        let port = services::open_or_create::<PosedAlternativesEndpoint>(
                            &node,
                            &self.prefix,
                            self.settings,
                        )
                        .map_err(|e| DaemonError::Transport {
                            what: "posed-alternatives",
                            detail: e.to_string(),
                        })?
                        .server_builder()
                        .create()
                        .map_err(transport("posed-alternatives"))?;
                        let notify_clients =
                            services::wake_service(&node, &self.prefix, Wake::Client, self.settings)
                                .map_err(|e| DaemonError::Transport {
                                    what: "wake-client",
                                    detail: e.to_string(),
                                })?
                                .notifier_builder()
                                .create()
                                .map_err(transport("alternatives notifier"))?;
                        let wake =
                            services::wake_service(&node, &self.prefix, Wake::Alternatives, self.settings)
                                .map_err(|e| DaemonError::Transport {
                                    what: "wake-alternatives",
                                    detail: e.to_string(),
                                })?
                                .listener_builder()
                                .create()
                                .map_err(transport("alternatives listener"))?;
                        Ok((node, port, notify_clients, wake))
                    });
                let (_node, port, notify_clients, wake) = match opened {
                    Ok(opened) => opened,
                    Err(e) => {
                        let _ = ready_tx.send(Err(e));
                        return;
                    }
                };
                let mut work = AlternativesWork::for_models(&self.shared.load().posed);
                let _ = ready_tx.send(Ok(()));
                while !stop.load(Ordering::Relaxed) {
                    let mut answered = false;
                    while let Ok(Some(active)) = port.receive() {
                        answered = true;
                        let request = *active.payload();
                        let listener = *active.user_header();
                        let generation = self.shared.load();
                        let Ok(mut response) = active.loan_uninit() else {
                            continue;
                        };
                        let out = zeroed(response.payload_mut());
                        *out.header_mut() = ResponseHeader::ok(request.header().sequence, generation.number);
                        // Counted with the request thread's handling: none expected.
                        let handling = crate::alloc::Handling::enter();
                        answer_posed_alternatives(&request, &generation, &mut work, out);
                        drop(handling);
                        drop(generation);
                        // SAFETY: `zeroed` initialised every byte and the handler writes
                        // plain values.
                        let _ = unsafe { response.assume_init() }.send();
                        crate::serve::notify(&notify_clients, listener);
                    }
                    if !answered {
                        let _ = wake.timed_wait(|_| {}, POLL);
                    }
                }
            })
            .map_err(transport("starting the alternatives thread"))?;
        match ready_rx.recv() {
            Ok(Ok(())) => Ok(handle),
            Ok(Err(e)) => Err(e),
            Err(_) => Err(DaemonError::Transport {
                what: "alternatives thread",
                detail: "ended before it served".into(),
            }),
        }
    }
}
