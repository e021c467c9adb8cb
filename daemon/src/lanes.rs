//! The worker and maintenance threads: each serves its group of the contract's
//! endpoint list (the worker's searches, the maintenance thread's long or rare jobs)
//! on a node and thread of its own, reading the same published generations as the
//! request thread (`arc-swap`), so no plan waits behind them and no search waits
//! behind an export, a cloud fit or an import.
//!
//! Each sleeps on an event service of its own (`P/wake-worker`,
//! `P/wake-maintenance`), which a client notifies after sending it a request whatever
//! the serving mode (a listener on the request thread's service would be woken by
//! every plan, and clients of a spinning daemon notify nobody); it looks anyway every
//! [`POLL`] (a lost notification, shutdown), and wakes the asking client when it has
//! answered. The worker also finishes what the request thread hands it
//! ([`crate::handoff`]) and wakes the request thread with the result; the
//! maintenance thread logs the request thread's summary line, and runs at nice
//! [`MAINTENANCE_NICE`], so its long jobs take the CPU only when the request thread
//! and the controllers leave it.

use crate::alloc::HotPath;
use crate::answer::{LaneSetup, LaterSpace, Reply, Waiting as _, Work};
use crate::error::{DaemonError, transport};
use crate::generation::Generation;
use crate::handoff::Handon;
use crate::ports::{self, Active, Port, notify, open_listener, open_notifier, open_server};
use crate::request::Summary;
use crate::stats::{LaneCounters, LaneStats};
use arc_swap::ArcSwap;
use iceoryx2::node::Node;
use iceoryx2::port::listener::Listener;
use iceoryx2::port::notifier::Notifier;
use inhand_schemas::services::{self, Ipc, ServiceSettings, Wake};
use inhand_schemas::{Endpoint, WireRequest as _, WireResponse as _};
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::{Duration, Instant};

/// How often a lane looks for requests without being notified.
pub(crate) const POLL: Duration = Duration::from_millis(10);

/// How long a stopping lane waits for what its requests wait for (an import's
/// verdict from the learner, which runs until the lanes have stopped).
const STOP_PATIENCE: Duration = Duration::from_secs(5);

/// A request a lane holds until what it waits for comes.
struct Held<E: Work> {
    active: Active<E>,
    waiting: E::Waiting,
    listener: u128,
    started: Instant,
}

/// What a lane's endpoints answer with, beside their own memory.
pub(crate) struct LaneIo<'a> {
    shared: &'a ArcSwap<Generation>,
    notify_clients: &'a Notifier<Ipc>,
    stats: &'a mut LaneStats,
}

/// Answers what is ready among `held`, then every waiting request of `port`.
fn serve_endpoint<E: Work>(
    port: &Port<E>,
    space: &mut E::Space,
    held: &mut Vec<Held<E>>,
    io: &mut LaneIo<'_>,
) -> usize {
    let mut n = 0;
    let mut i = 0;
    while i < held.len() {
        if !held[i].waiting.ready() {
            i += 1;
            continue;
        }
        let Held {
            active,
            waiting,
            listener,
            started,
        } = held.swap_remove(i);
        let sequence = active.payload().header().sequence;
        let status = ports::answer::<E>(&active, sequence, 0, |out| {
            let generation = waiting.write(out);
            out.header_mut().generation = generation;
        });
        io.stats
            .record(E::KIND, status, started.elapsed().as_nanos() as u64);
        notify(io.notify_clients, listener);
        n += 1;
    }
    while let Some(active) = ports::receive::<E>(port) {
        n += 1;
        let started = Instant::now();
        let listener = *active.user_header();
        let generation = io.shared.load();
        let sequence = active.payload().header().sequence;
        let mut reply = None;
        let (sent, status) = ports::answer_if::<E>(&active, sequence, generation.number, |out| {
            let _hot = E::NO_ALLOCATION.then(HotPath::enter);
            let answered = E::work(active.payload(), &generation, space, out);
            let sent = matches!(answered, Reply::Answered(_));
            reply = Some(answered);
            sent
        });
        drop(generation);
        match reply {
            Some(Reply::Answered(kind)) if sent => {
                io.stats.record(kind, status, started.elapsed().as_nanos() as u64);
                notify(io.notify_clients, listener);
            }
            Some(Reply::Later(waiting)) => held.push(Held {
                active,
                waiting,
                listener,
                started,
            }),
            _ => {}
        }
    }
    n
}

macro_rules! lanes {
    (request { $($r:ident $R:ident $rt:ty),* $(,)? }
     events { $($e:ident $E:ident $et:ty),* $(,)? }
     worker { $($w:ident $W:ident $wt:ty),* $(,)? }
     maintenance { $($m:ident $M:ident $mt:ty),* $(,)? }
     bridge { $($b:ident $B:ident $bt:ty),* $(,)? }) => {
        lanes!(@lane WorkerEndpoints, $($w $wt),*);
        lanes!(@lane MaintenanceEndpoints, $($m $mt),*);
    };
    (@lane $Lane:ident, $($f:ident $t:ty),*) => {
        /// A lane's ports, its handlers' memory and the requests it holds.
        pub(crate) struct $Lane {
            ports: ($(Port<$t>,)*),
            spaces: ($(<$t as Work>::Space,)*),
            held: ($(Vec<Held<$t>>,)*),
        }

        impl Endpoints for $Lane {
            fn open(node: &Node<Ipc>, prefix: &str, settings: ServiceSettings, setup: &LaneSetup) -> Result<Self, DaemonError> {
                Ok($Lane {
                    ports: ($(open_server::<$t>(node, prefix, settings)?,)*),
                    spaces: ($(<$t as Work>::space(setup),)*),
                    held: ($(Vec::<Held<$t>>::with_capacity(<$t as Endpoint>::max_clients(settings)),)*),
                })
            }

            fn serve(&mut self, io: &mut LaneIo<'_>) -> usize {
                let ($($f,)*) = &self.ports;
                let mut n = 0;
                lanes!(@each self io n [0 1 2 3 4 5 6 7] $($f $t),*);
                n
            }

            fn holding(&self) -> usize {
                let mut held = 0;
                lanes!(@count self held [0 1 2 3 4 5 6 7] $($f),*);
                held
            }
        }
    };
    (@each $self:ident $io:ident $n:ident [$i:tt $($rest:tt)*] $f:ident $t:ty $(, $fs:ident $ts:ty)*) => {
        $n += serve_endpoint::<$t>($f, &mut $self.spaces.$i, &mut $self.held.$i, $io);
        lanes!(@each $self $io $n [$($rest)*] $($fs $ts),*);
    };
    (@each $self:ident $io:ident $n:ident [$($rest:tt)*]) => {};
    (@count $self:ident $held:ident [$i:tt $($rest:tt)*] $f:ident $(, $fs:ident)*) => {
        $held += $self.held.$i.len();
        lanes!(@count $self $held [$($rest)*] $($fs),*);
    };
    (@count $self:ident $held:ident [$($rest:tt)*]) => {};
}
inhand_schemas::for_each_endpoint!(lanes);

/// A lane's endpoints, generated from its group of the endpoint list.
pub(crate) trait Endpoints: Sized {
    /// Opens every endpoint's server and makes its handler's memory.
    fn open(
        node: &Node<Ipc>,
        prefix: &str,
        settings: ServiceSettings,
        setup: &LaneSetup,
    ) -> Result<Self, DaemonError>;
    /// One pass over every endpoint; returns what it answered or took.
    fn serve(&mut self, io: &mut LaneIo<'_>) -> usize;
    /// Requests held, waiting for something.
    fn holding(&self) -> usize;
}

/// What a lane thread serves from and for.
pub(crate) struct Lane {
    /// Its thread's and node's name (`inhand-worker`).
    pub(crate) name: &'static str,
    /// The event service clients wake it on.
    pub(crate) wake: Wake,
    /// The daemon's prefix and service settings.
    pub(crate) prefix: String,
    pub(crate) settings: ServiceSettings,
    /// What its handlers build their memory from.
    pub(crate) setup: LaneSetup,
    /// Its counters, read by the stats answer.
    pub(crate) counters: Arc<LaneCounters>,
    /// The worker: the request thread's hand-offs, and room to finish them.
    pub(crate) handon: Option<(Handon, usize)>,
    /// The maintenance thread: the summary line to log, and how often.
    pub(crate) summary: Option<(Arc<Summary>, Duration)>,
    /// Its nice value: the maintenance thread's jobs yield the CPU to the request
    /// thread and the controllers ([`MAINTENANCE_NICE`]); the worker's searches are a
    /// controller's and keep 0.
    pub(crate) nice: i32,
}

/// The maintenance thread's nice value. Measured (BENCHMARKS.md, "The request thread
/// only answers"), plans over `shm-spin` on 2 vCPUs while exports, 20,000-point fits
/// and imports ran back to back: p99.9 4.06 ms at nice 0 (99x the quiet run's), 217 us
/// at nice 10 (1.7x), 125 us at 19, with 110, 37 and 4 fits done meanwhile.
pub(crate) const MAINTENANCE_NICE: i32 = 10;

/// A lane's iceoryx2 ports besides its endpoints'.
struct Wakes {
    listener: Listener<Ipc>,
    notify_clients: Notifier<Ipc>,
    /// Wakes the request thread when a hand-off is done.
    notify_request_thread: Notifier<Ipc>,
}

impl Lane {
    /// Starts the thread serving endpoints `L`, once its services exist; it stops when
    /// `stop` is set, after answering what it holds.
    pub(crate) fn spawn<L: Endpoints + 'static>(
        self,
        stop: Arc<AtomicBool>,
    ) -> Result<std::thread::JoinHandle<()>, DaemonError> {
        let (ready_tx, ready_rx) = crossbeam_channel::bounded::<Result<(), DaemonError>>(1);
        let name = self.name;
        let handle = std::thread::Builder::new()
            .name(name.into())
            .spawn(move || {
                if self.nice != 0 {
                    // On Linux a nice value is the calling thread's (its tid, 0 here).
                    // SAFETY: setpriority takes plain integers.
                    if unsafe { libc::setpriority(libc::PRIO_PROCESS, 0, self.nice) } != 0 {
                        tracing::debug!(
                            nice = self.nice,
                            thread = name,
                            "could not lower the thread's priority"
                        );
                    }
                }
                let opened = services::create_node(&format!("inhandd-{}-{}", std::process::id(), name))
                    .map_err(|e| DaemonError::Transport {
                        what: "lane node",
                        detail: e.to_string(),
                    })
                    .and_then(|node| {
                        let endpoints = L::open(&node, &self.prefix, self.settings, &self.setup)?;
                        let wakes = Wakes {
                            listener: open_listener(&node, &self.prefix, self.wake, self.settings)?,
                            notify_clients: open_notifier(&node, &self.prefix, Wake::Client, self.settings)?,
                            notify_request_thread: open_notifier(
                                &node,
                                &self.prefix,
                                Wake::Server,
                                self.settings,
                            )?,
                        };
                        Ok((node, endpoints, wakes))
                    });
                match opened {
                    Ok((_node, endpoints, wakes)) => {
                        let _ = ready_tx.send(Ok(()));
                        self.run(endpoints, &wakes, &stop);
                    }
                    Err(e) => {
                        let _ = ready_tx.send(Err(e));
                    }
                }
            })
            .map_err(transport("starting a lane thread"))?;
        match ready_rx.recv() {
            Ok(Ok(())) => Ok(handle),
            Ok(Err(e)) => Err(e),
            Err(_) => Err(DaemonError::Transport {
                what: "lane thread",
                detail: format!("{name} ended before it served"),
            }),
        }
    }

    /// The loop: every endpoint, the hand-offs, the summary; asleep when idle.
    fn run<L: Endpoints>(self, mut endpoints: L, wakes: &Wakes, stop: &AtomicBool) {
        let mut stats = LaneStats::new(self.counters.clone());
        let mut later = self.handon.as_ref().map(|(_, states)| LaterSpace::new(*states));
        let mut last_summary = Instant::now();
        let mut stopping_since = None;
        loop {
            if stop.load(Ordering::Relaxed) {
                let since = *stopping_since.get_or_insert_with(Instant::now);
                if endpoints.holding() == 0 || since.elapsed() > STOP_PATIENCE {
                    break;
                }
            }
            let mut io = LaneIo {
                shared: &self.setup.shared,
                notify_clients: &wakes.notify_clients,
                stats: &mut stats,
            };
            let mut done = endpoints.serve(&mut io);
            if let (Some((handon, _)), Some(space)) = (&self.handon, later.as_mut()) {
                while let Ok(job) = handon.jobs.try_recv() {
                    // The channel holds as many as the request thread can hand on.
                    let _ = handon.done.try_send(job.finish(space));
                    let _ = wakes.notify_request_thread.notify();
                    done += 1;
                }
            }
            if let Some((summary, every)) = &self.summary
                && last_summary.elapsed() >= *every
            {
                last_summary = Instant::now();
                log_summary(summary, &self.setup.shared);
            }
            if done == 0 {
                let wait = if endpoints.holding() > 0 {
                    Duration::from_micros(200)
                } else {
                    POLL
                };
                let _ = wakes.listener.timed_wait(|_| {}, wait);
            }
        }
    }
}

fn log_summary(summary: &Summary, shared: &ArcSwap<Generation>) {
    tracing::info!(
        generation = shared.load().number,
        requests = summary.requests.load(Ordering::Relaxed),
        errors = summary.errors.load(Ordering::Relaxed),
        events_folded = summary.events_folded.load(Ordering::Relaxed),
        queue_depth = summary.queue_depth.load(Ordering::Relaxed),
        plan_p50_ns = summary.plan_p50_ns.load(Ordering::Relaxed),
        plan_p99_ns = summary.plan_p99_ns.load(Ordering::Relaxed),
        "summary"
    );
}
