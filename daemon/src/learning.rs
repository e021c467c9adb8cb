//! Starting the learning side: the learner thread over the restored log and ledger,
//! and the publisher thread it hands committed batches to, sharing one
//! [`Publishing`](crate::publisher::Publishing) desk. In a module of its own so the
//! bootstrap only sequences the daemon's start.

use crate::config::DaemonConfig;
use crate::error::{DaemonError, transport};
use crate::events::{Ack, Event, ImportJob};
use crate::generation::Generation;
use crate::learner::Learner;
use arc_swap::ArcSwap;
use inhand_schemas::services::{self, Wake};
use inhand_state::StateDir;
use std::sync::Arc;
use std::sync::atomic::AtomicU64;

/// The learner over the restored log and ledger, and the publisher it hands its
/// batches to.
pub(crate) fn parts(
    config: &DaemonConfig,
    state: &StateDir,
    shared: &Arc<ArcSwap<Generation>>,
    (log, ledger, unsnapshotted): (inhand_state::LogWriter, inhand_state::Ledger, u64),
    catalog_fingerprint: u64,
    (tables, updates): (
        Option<crossbeam_channel::Sender<()>>,
        crate::updates::UpdateSender,
    ),
    (folded, last_seq): (&Arc<AtomicU64>, &Arc<AtomicU64>),
) -> (Learner, crate::publisher::Publisher) {
    let publisher = crate::publisher::Publisher {
        shared: shared.clone(),
        folded: folded.clone(),
        time: Arc::default(),
        max_unpublished: config.max_unpublished,
        tables,
        updates: Some(updates),
    };
    let learner = Learner {
        shared: shared.clone(),
        time: Arc::default(),
        max_batch: config.max_batch,
        max_unpublished: config.max_unpublished,
        log,
        ledger,
        state_dir: state.path().to_path_buf(),
        catalog_fingerprint,
        snapshot_every: config.snapshot_every,
        unsnapshotted,
        last_seq: last_seq.clone(),
        origin: state.origin,
        imported_at: Default::default(),
        sync_data: std::fs::File::sync_data,
    };
    (learner, publisher)
}

/// Committed batches the learner may hand the publisher ahead of its publishes.
const WORK_CAPACITY: usize = 1024;

/// Starts the publisher thread and the learner thread, which joins the publisher
/// when it ends; both wake the request thread through the same event service clients
/// use.
pub(crate) fn spawn(
    (learner, publisher): (Learner, crate::publisher::Publisher),
    events: crossbeam_channel::Receiver<Event>,
    imports: crossbeam_channel::Receiver<ImportJob>,
    acks: crossbeam_channel::Sender<Ack>,
    prefix: String,
    settings: services::ServiceSettings,
) -> Result<std::thread::JoinHandle<()>, DaemonError> {
    // Each thread wakes the request thread with a notifier of its own (iceoryx2 ports
    // stay on the thread that made them).
    let waker = move |name: &'static str| {
        let notifier = services::create_node(name).ok().and_then(|node| {
            let notifier = services::wake_service(&node, &prefix, Wake::Server, settings)
                .ok()?
                .notifier_builder()
                .create()
                .ok()?;
            Some((node, notifier))
        });
        move || {
            if let Some((_, n)) = &notifier {
                let _ = n.notify();
            }
        }
    };
    // The publisher takes everything queued into each publish, so the queue holds
    // at most what the learner commits during one re-solve; full, it holds the
    // learner back (never the request thread, whose queue then fills and says busy).
    let (work_tx, work_rx) = crossbeam_channel::bounded(WORK_CAPACITY);
    let publishing = Arc::new(crate::publisher::Publishing::new(
        publisher,
        work_rx,
        acks.clone(),
    ));
    let publisher_waker = waker.clone();
    let desk = publishing.clone();
    let publisher = std::thread::Builder::new()
        .name("inhand-publisher".into())
        .spawn(move || desk.run(publisher_waker("inhandd-publisher")))
        .map_err(transport("starting the publisher thread"))?;
    std::thread::Builder::new()
        .name("inhand-learner".into())
        .spawn(move || {
            learner.run(
                events,
                imports,
                acks,
                work_tx,
                &publishing,
                waker("inhandd-learner"),
            );
            // Its end dropped the publisher's work sender: what is left is published,
            // and every answer sent, before the learner counts as ended.
            let _ = publisher.join();
        })
        .map_err(transport("starting the learner thread"))
}
