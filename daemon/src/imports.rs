//! The import thread: serves `P/import` (another robot's counts, merged while the
//! daemon runs) on its own node and thread, so a 272 KiB request is never read on the
//! request thread. It checks each request's structure, hands the counts to the
//! learner (which logs them durably before it answers, and de-duplicates by origin
//! and sequence exactly as `--import` does) and answers with the learner's verdict.
//!
//! Imports are rare (a bridge sends one per peer robot per interval), so the thread
//! polls every few milliseconds instead of waiting on an event.

use crate::error::{DaemonError, transport};
use crossbeam_channel::{Receiver, Sender};
use inhand_policies::CatalogSize;
use inhand_schemas::services::{self, Ipc, ServiceSettings};
use inhand_schemas::{
    ImportEndpoint, Rejection, ResponseHeader, WireImportRequest, WireImportResponse, WireResponse as _,
    status, zeroed,
};
use inhand_state::{Counts, Export, Origin, Tally, Transition};
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::Duration;

/// How often the import thread looks for requests.
const POLL: Duration = Duration::from_millis(2);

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

/// What the import thread needs to judge requests.
pub struct ImportService {
    /// The daemon's service prefix.
    pub prefix: String,
    /// Service settings (the import endpoint takes few clients).
    pub settings: ServiceSettings,
    /// This robot's origin: refused as a source.
    pub own_origin: Origin,
    /// The catalog the counts must index.
    pub catalog_fingerprint: u64,
    /// Its size.
    pub size: CatalogSize,
}

impl ImportService {
    /// Creates the service (so a bridge can open it once the daemon serves) and starts
    /// the thread; it stops when `stop` is set, dropping its sender of `jobs`.
    pub fn spawn(
        self,
        jobs: Sender<ImportJob>,
        stop: Arc<AtomicBool>,
    ) -> Result<std::thread::JoinHandle<()>, DaemonError> {
        let (ready_tx, ready_rx) = crossbeam_channel::bounded::<Result<(), DaemonError>>(1);
        let handle = std::thread::Builder::new()
            .name("inhand-import".into())
            .spawn(move || {
                let opened = services::create_node(&format!("inhandd-{}-import", std::process::id()))
                    .map_err(|e| DaemonError::Transport {
                        what: "import node",
                        detail: e.to_string(),
                    })
                    .and_then(|node| {
                        let port =
                            services::open_or_create::<ImportEndpoint>(&node, &self.prefix, self.settings)
                                .map_err(|e| DaemonError::Transport {
                                    what: "import",
                                    detail: e.to_string(),
                                })?
                                .server_builder()
                                .create()
                                .map_err(transport("import"))?;
                        Ok((node, port))
                    });
                match opened {
                    Ok((_node, port)) => {
                        let _ = ready_tx.send(Ok(()));
                        let (reply_tx, reply_rx) = crossbeam_channel::bounded(1);
                        while !stop.load(Ordering::Relaxed) {
                            while let Ok(Some(active)) = port.receive() {
                                self.answer(active, &jobs, &reply_tx, &reply_rx);
                            }
                            std::thread::sleep(POLL);
                        }
                    }
                    Err(e) => {
                        let _ = ready_tx.send(Err(e));
                    }
                }
            })
            .map_err(transport("starting the import thread"))?;
        match ready_rx.recv() {
            Ok(Ok(())) => Ok(handle),
            Ok(Err(e)) => Err(e),
            Err(_) => Err(DaemonError::Transport {
                what: "import thread",
                detail: "ended before it served".into(),
            }),
        }
    }

    fn answer(
        &self,
        active: iceoryx2::active_request::ActiveRequest<Ipc, WireImportRequest, u128, WireImportResponse, ()>,
        jobs: &Sender<ImportJob>,
        reply_tx: &Sender<ImportVerdict>,
        reply_rx: &Receiver<ImportVerdict>,
    ) {
        let request: &WireImportRequest = active.payload();
        let sequence = request.header.sequence;
        let verdict = match inhand_schemas::endpoint::import::decode(
            request,
            self.own_origin.0,
            self.catalog_fingerprint,
            self.size,
        ) {
            Err(rejection) => ImportVerdict::Refused {
                generation: 0,
                rejection,
            },
            Ok(decoded) => {
                let mut counts = Counts::default();
                for c in decoded.cells() {
                    counts.add(
                        Transition {
                            object: c.object,
                            from: c.from,
                            to: c.to,
                        },
                        Tally {
                            attempts: c.attempts,
                            successes: c.successes,
                        },
                    );
                }
                let export = Export {
                    origin: Origin(decoded.origin),
                    first: decoded.first,
                    last: decoded.last,
                    counts,
                    // The wire carries transition totals only.
                    detail: Default::default(),
                };
                let job = ImportJob {
                    export,
                    reply: reply_tx.clone(),
                };
                // The learner takes jobs between batches; it ends only after this
                // thread stopped, so a sent job is always answered.
                match jobs.send(job) {
                    Ok(()) => reply_rx.recv().unwrap_or(ImportVerdict::Refused {
                        generation: 0,
                        rejection: Rejection::status(status::SHUTTING_DOWN),
                    }),
                    Err(_) => ImportVerdict::Refused {
                        generation: 0,
                        rejection: Rejection::status(status::SHUTTING_DOWN),
                    },
                }
            }
        };
        let Ok(mut response) = active.loan_uninit() else {
            return;
        };
        let out = zeroed(response.payload_mut());
        match verdict {
            ImportVerdict::Added {
                generation,
                transitions,
                last,
            } => {
                *out.header_mut() = ResponseHeader::ok(sequence, generation);
                out.added = 1;
                out.transitions = transitions;
                out.imported_last = last;
            }
            ImportVerdict::Already { generation, last } => {
                *out.header_mut() = ResponseHeader::ok(sequence, generation);
                out.imported_last = last;
            }
            ImportVerdict::Refused {
                generation,
                rejection,
            } => {
                *out.header_mut() = ResponseHeader::ok(sequence, generation);
                rejection.write(out.header_mut());
            }
        }
        // SAFETY: `zeroed` initialised every byte; the fields written are plain values.
        let _ = unsafe { response.assume_init() }.send();
    }
}
