//! The bridge's link to its daemon: one thread owns the client library's `Client`
//! (iceoryx2 ports are not for async tasks) and answers requests sent to it, so the
//! Zenoh side never blocks on shared memory. It connects lazily and again after a
//! daemon restart.

use inhand_client::prelude::{
    CallError, Client, ConnectError, ModelExport, WireImportRequest, WireImportResponse,
};
use inhand_client::{ClientOptions, WaitMode};
use inhand_schemas::WireStatsResponse;
use std::sync::mpsc;
use std::time::Duration;
use tokio::sync::oneshot;

/// Why the link could not answer.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum LinkError {
    /// No daemon could be connected to.
    #[error("no daemon at prefix '{prefix}': {error}")]
    NoDaemon {
        /// The prefix.
        prefix: String,
        /// Why not.
        error: ConnectError,
    },
    /// The daemon refused or did not answer.
    #[error(transparent)]
    Call(#[from] CallError),
    /// The link's thread ended.
    #[error("the daemon link stopped")]
    Stopped,
}

/// Work run on the daemon thread with the client, or with why there is none.
type Job = Box<dyn FnOnce(Result<&mut Client, LinkError>) + Send>;

/// What the link can ask.
enum Ask {
    Stats(oneshot::Sender<Result<WireStatsResponse, LinkError>>),
    Model(oneshot::Sender<Result<Box<ModelExport>, LinkError>>),
    Import(
        Box<WireImportRequest>,
        oneshot::Sender<Result<(u64, WireImportResponse), LinkError>>,
    ),
    /// Runs on the daemon thread with the client (a ROS 2 service call); `Err` when
    /// there is no daemon.
    With(Job),
}

/// A handle to the daemon thread; cheap to clone. Dropping every handle ends it.
#[derive(Clone)]
pub struct DaemonLink {
    asks: mpsc::Sender<Ask>,
}

impl DaemonLink {
    /// Starts the thread for the daemon at `prefix`.
    pub fn start(prefix: String) -> std::io::Result<DaemonLink> {
        let (asks, inbox) = mpsc::channel::<Ask>();
        std::thread::Builder::new()
            .name("bridge-daemon".into())
            .spawn(move || serve(&prefix, &inbox))?;
        Ok(DaemonLink { asks })
    }

    async fn ask<T>(
        &self,
        make: impl FnOnce(oneshot::Sender<Result<T, LinkError>>) -> Ask,
    ) -> Result<T, LinkError> {
        let (tx, rx) = oneshot::channel();
        self.asks.send(make(tx)).map_err(|_| LinkError::Stopped)?;
        rx.await.map_err(|_| LinkError::Stopped)?
    }

    /// The daemon's statistics.
    pub async fn stats(&self) -> Result<WireStatsResponse, LinkError> {
        self.ask(Ask::Stats).await
    }

    /// The daemon's model (with this robot's own counts and origin).
    pub async fn model(&self) -> Result<Box<ModelExport>, LinkError> {
        self.ask(Ask::Model).await
    }

    /// Runs `f` with the client on the daemon thread and returns what it returns.
    pub async fn with<T: Send + 'static>(
        &self,
        f: impl FnOnce(&mut Client) -> T + Send + 'static,
    ) -> Result<T, LinkError> {
        let (tx, rx) = oneshot::channel();
        let job = move |client: Result<&mut Client, LinkError>| {
            let _ = tx.send(client.map(f));
        };
        self.asks
            .send(Ask::With(Box::new(job)))
            .map_err(|_| LinkError::Stopped)?;
        rx.await.map_err(|_| LinkError::Stopped)?
    }

    /// Merges another robot's counts; the generation and the daemon's answer.
    pub async fn import(
        &self,
        request: Box<WireImportRequest>,
    ) -> Result<(u64, WireImportResponse), LinkError> {
        self.ask(|tx| Ask::Import(request, tx)).await
    }
}

/// The thread: connects when asked and not connected, drops the client when the
/// daemon went away (the next ask connects again).
fn serve(prefix: &str, inbox: &mpsc::Receiver<Ask>) {
    let options = ClientOptions {
        timeout: Duration::from_secs(5),
        wait: WaitMode::Auto,
        ..ClientOptions::default()
    };
    let mut client: Option<Client> = None;
    while let Ok(ask) = inbox.recv() {
        if client.is_none() {
            match Client::connect_with(prefix, options) {
                Ok(c) => {
                    tracing::info!(prefix, "connected to the daemon");
                    client = Some(c);
                }
                Err(error) => {
                    answer_err(
                        ask,
                        LinkError::NoDaemon {
                            prefix: prefix.to_string(),
                            error,
                        },
                    );
                    continue;
                }
            }
        }
        let Some(c) = client.as_mut() else { continue };
        let gone = |e: &CallError| {
            matches!(
                e,
                CallError::Unavailable | CallError::Timeout | CallError::ShuttingDown
            )
        };
        let lost = match ask {
            Ask::Stats(tx) => {
                let r = c.stats().map(|a| a.value);
                let lost = r.as_ref().is_err_and(gone);
                let _ = tx.send(r.map_err(LinkError::from));
                lost
            }
            Ask::Model(tx) => {
                let r = c.model().map(|a| Box::new(a.value));
                let lost = r.as_ref().is_err_and(gone);
                let _ = tx.send(r.map_err(LinkError::from));
                lost
            }
            Ask::Import(request, tx) => {
                let r = c.import(&request).map(|a| (a.generation, a.value));
                let lost = r.as_ref().is_err_and(gone);
                let _ = tx.send(r.map_err(LinkError::from));
                lost
            }
            Ask::With(job) => {
                job(Ok(&mut *c));
                // The client reconnects by itself after a daemon restart.
                false
            }
        };
        if lost {
            tracing::warn!(prefix, "the daemon went away; reconnecting on the next request");
            client = None;
        }
    }
}

fn answer_err(ask: Ask, why: LinkError) {
    match ask {
        Ask::Stats(tx) => drop(tx.send(Err(why))),
        Ask::Model(tx) => drop(tx.send(Err(why))),
        Ask::Import(_, tx) => drop(tx.send(Err(why))),
        Ask::With(job) => job(Err(why)),
    }
}
