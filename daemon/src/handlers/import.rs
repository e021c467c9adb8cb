//! `P/import`: another robot's counts, merged while the daemon runs. The maintenance
//! thread checks each request's structure and hands the counts to the learner (which
//! logs them durably before it answers, and de-duplicates by origin and sequence
//! exactly as `--import` does); the request waits there, without holding the thread,
//! and is answered with the learner's verdict.

use crate::answer::{LaneSetup, Reply, Waiting, Work};
use crate::events::{ImportJob, ImportVerdict};
use crate::generation::Generation;
use crossbeam_channel::{Receiver, Sender, TryRecvError, TrySendError};
use inhand_policies::CatalogSize;
use inhand_schemas::{Endpoint, ImportEndpoint, Rejection, WireImportResponse, status};
use inhand_state::{Counts, Export, Origin, Tally, Transition};

/// What imports are judged against, and where they go.
#[derive(Debug, Clone)]
pub struct ImportSpace {
    jobs: Sender<ImportJob>,
    own_origin: Origin,
    catalog_fingerprint: u64,
    size: CatalogSize,
}

/// An import handed to the learner, waiting for its verdict.
pub(crate) struct Verdict {
    reply: Receiver<ImportVerdict>,
    verdict: Option<ImportVerdict>,
}

impl Waiting<ImportEndpoint> for Verdict {
    fn ready(&mut self) -> bool {
        if self.verdict.is_none() {
            self.verdict = match self.reply.try_recv() {
                Ok(verdict) => Some(verdict),
                Err(TryRecvError::Empty) => None,
                // The learner ended without a verdict: it stopped.
                Err(TryRecvError::Disconnected) => Some(refused(Rejection::status(status::SHUTTING_DOWN))),
            };
        }
        self.verdict.is_some()
    }

    fn write(self, out: &mut WireImportResponse) -> u64 {
        let verdict = self
            .verdict
            .unwrap_or_else(|| refused(Rejection::status(status::SHUTTING_DOWN)));
        write_verdict(verdict, out)
    }
}

fn refused(rejection: Rejection) -> ImportVerdict {
    ImportVerdict::Refused {
        generation: 0,
        rejection,
    }
}

/// Writes the learner's verdict; returns the generation it names.
fn write_verdict(verdict: ImportVerdict, out: &mut WireImportResponse) -> u64 {
    match verdict {
        ImportVerdict::Added {
            generation,
            transitions,
            last,
        } => {
            out.added = 1;
            out.transitions = transitions;
            out.imported_last = last;
            generation
        }
        ImportVerdict::Already { generation, last } => {
            out.imported_last = last;
            generation
        }
        ImportVerdict::Refused {
            generation,
            rejection,
        } => {
            rejection.write(&mut out.header);
            generation
        }
    }
}

impl Work for ImportEndpoint {
    type Space = ImportSpace;
    type Waiting = Verdict;

    fn space(setup: &LaneSetup) -> ImportSpace {
        ImportSpace {
            jobs: setup.imports.clone(),
            own_origin: setup.own_origin,
            catalog_fingerprint: setup.catalog_fingerprint,
            size: setup.size,
        }
    }

    fn work(
        request: &Self::Request,
        _: &Generation,
        space: &mut ImportSpace,
        out: &mut Self::Response,
    ) -> Reply<Verdict> {
        let decoded = match inhand_schemas::endpoint::import::decode(
            request,
            space.own_origin.0,
            space.catalog_fingerprint,
            space.size,
        ) {
            Ok(decoded) => decoded,
            Err(rejection) => {
                out.header.generation = 0;
                rejection.write(&mut out.header);
                return Reply::Answered(Self::KIND);
            }
        };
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
        let (reply, verdict) = crossbeam_channel::bounded(1);
        // The learner takes jobs between batches; it ends only after this thread
        // stopped, so a sent job is always answered.
        let sent = space.jobs.try_send(ImportJob { export, reply });
        let busy = match sent {
            Ok(()) => {
                return Reply::Later(Verdict {
                    reply: verdict,
                    verdict: None,
                });
            }
            Err(TrySendError::Full(_)) => status::BUSY_RETRY,
            Err(TrySendError::Disconnected(_)) => status::SHUTTING_DOWN,
        };
        out.header.generation = 0;
        Rejection::status(busy).write(&mut out.header);
        Reply::Answered(Self::KIND)
    }
}
