//! Watching the model change: a subscriber of `P/model-updates`, one sample per new
//! generation (or several coalesced), checked before it is handed out.

use crate::error::{CallError, ConnectError};
use iceoryx2::port::subscriber::Subscriber;
use inhand_schemas::WireModelUpdate;
use inhand_schemas::services::{self, Ipc, ServiceOpenError};
use std::time::{Duration, Instant};

/// A subscription to the daemon's model updates ([`crate::Client::subscribe_updates`]).
///
/// ```no_run
/// use std::time::Duration;
/// let updates = inhand_client::ModelUpdates::subscribe("inhand")?;
/// while let Some(update) = updates.next(Duration::from_secs(60))? {
///     let changed: Vec<usize> = update.changed_objects().collect();
///     println!("generation {}: objects {changed:?} changed", update.generation);
/// }
/// # Ok::<(), Box<dyn std::error::Error>>(())
/// ```
pub struct ModelUpdates {
    // Declared first, dropped first: the port before its node.
    subscriber: Subscriber<Ipc, WireModelUpdate, ()>,
    _node: iceoryx2::node::Node<Ipc>,
}

impl std::fmt::Debug for ModelUpdates {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("ModelUpdates").finish_non_exhaustive()
    }
}

impl ModelUpdates {
    /// Subscribes to the updates of the daemon serving `prefix`. The latest update
    /// published before (if any) comes first.
    pub fn subscribe(prefix: &str) -> Result<ModelUpdates, ConnectError> {
        let opened = |e: ServiceOpenError| {
            let missing = ConnectError::NoDaemon {
                prefix: prefix.into(),
            };
            crate::error::subscription_failed(
                prefix,
                e,
                missing,
                "the model updates' payload type or settings differ",
            )
        };
        let node = services::create_node("inhand-model-updates")?;
        let subscriber = services::open_model_updates(&node, prefix)
            .map_err(opened)?
            .subscriber_builder()
            .create()
            .map_err(|_| ConnectError::Transport("no subscriber port for the model updates (all in use?)"))?;
        Ok(ModelUpdates {
            subscriber,
            _node: node,
        })
    }

    /// The next update, waiting at most `timeout` (`None`: none came). Updates are
    /// looked for every 10 ms: a watcher's pace, not a controller's.
    pub fn next(&self, timeout: Duration) -> Result<Option<WireModelUpdate>, CallError> {
        let deadline = Instant::now() + timeout;
        loop {
            if let Some(update) = self.try_next()? {
                return Ok(Some(update));
            }
            let now = Instant::now();
            if now >= deadline {
                return Ok(None);
            }
            std::thread::sleep((deadline - now).min(Duration::from_millis(10)));
        }
    }

    /// The next update if one is waiting, without waiting.
    pub fn try_next(&self) -> Result<Option<WireModelUpdate>, CallError> {
        match self.subscriber.receive() {
            Ok(Some(sample)) => {
                let update = *sample.payload();
                update.check()?;
                Ok(Some(update))
            }
            Ok(None) => Ok(None),
            Err(_) => Err(CallError::Transport("receiving a model update failed")),
        }
    }
}
