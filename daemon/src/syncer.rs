//! The sync thread: `fdatasync`s the learner's written batch while the learner folds
//! it, so a batch's cycle costs the longer of the two instead of their sum. The
//! learner still acknowledges only after both (an event is acknowledged only when
//! logged and folded); a failed sync makes it refuse the batch and reset its planner
//! to the published one.
//!
//! One batch at a time: [`Syncer::start`], then [`Syncer::finish`]. Dropping the
//! syncer ends the thread.

use crossbeam_channel::{Receiver, Sender};
use std::fs::File;
use std::sync::Arc;

/// How a batch is made durable: [`File::sync_data`], or a fault in tests.
pub type SyncData = fn(&File) -> std::io::Result<()>;

/// The thread that syncs written batches.
pub(crate) struct Syncer {
    start: Option<Sender<Arc<File>>>,
    done: Receiver<std::io::Result<()>>,
    thread: Option<std::thread::JoinHandle<()>>,
}

impl Syncer {
    /// Starts the thread (`inhand-sync`).
    pub(crate) fn spawn(sync_data: SyncData) -> std::io::Result<Syncer> {
        let (start, files) = crossbeam_channel::bounded::<Arc<File>>(1);
        let (results, done) = crossbeam_channel::bounded(1);
        let thread = std::thread::Builder::new()
            .name("inhand-sync".into())
            .spawn(move || {
                for file in files {
                    if results.send(sync_data(&file)).is_err() {
                        break;
                    }
                }
            })?;
        Ok(Syncer {
            start: Some(start),
            done,
            thread: Some(thread),
        })
    }

    /// Starts syncing `file` (the log segment a batch was just written to).
    pub(crate) fn start(&self, file: Arc<File>) {
        // A thread that is gone is reported by `finish`.
        if let Some(start) = &self.start {
            let _ = start.send(file);
        }
    }

    /// Waits for the sync [`Syncer::start`] began.
    pub(crate) fn finish(&self) -> std::io::Result<()> {
        self.done
            .recv()
            .unwrap_or_else(|_| Err(std::io::Error::other("the sync thread stopped")))
    }
}

impl Drop for Syncer {
    fn drop(&mut self) {
        drop(self.start.take());
        if let Some(thread) = self.thread.take() {
            let _ = thread.join();
        }
    }
}
