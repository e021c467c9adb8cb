//! The typed, blocking client of `inhandd`.

use crate::answer::Answer;
use crate::error::{CallError, ConnectError};
use crate::options::{ClientOptions, WaitMode};
use crate::ports::{Ports, Reach};
use iceoryx2::node::Node;
use inhand_policies::{
    ActionSequence, CatalogSize, Classification, GraspId, ObjectId, Outcome, Plan, PlanRequest, PosedRequest,
    RankRequest,
};
use inhand_schemas::services::{self, Ipc};
use inhand_schemas::{
    Alternatives, Catalog, ClassifyCloudEndpoint, ClassifyEndpoint, CloudClassification, Cylinder,
    DemonstrationCall, DemonstrationEndpoint, Demonstrations, DemonstrationsEndpoint, FleetEndpoint,
    FleetPeer, GRASPS, ImportEndpoint, Imports, ImportsEndpoint, ModelEndpoint, ModelExport, OutcomeEndpoint,
    OutcomeStreamEndpoint, PlanCall, PlanEndpoint, Policy, PosedAlternatives, PosedAlternativesCall,
    PosedAlternativesEndpoint, PosedCall, PosedPlanEndpoint, PosedRoute, RankEndpoint, Ranking, Rejection,
    ReportedOutcome, RequestHeader, StatsEndpoint, StreamBatch, WireImportRequest, WireImportResponse,
    WireRequest as _, WireResponse as _, WireStatsResponse, sample, serving_mode, status,
};
use std::time::{Duration, Instant};

/// A connection to `inhandd`: typed, blocking calls with timeouts, sequence-number
/// matching, and reconnection after the daemon restarts. Answers are fixed-size `Copy`
/// values, so a controller's loop does not allocate (the model export and the name
/// catalog excepted).
///
/// ```no_run
/// use inhand_client::prelude::*;
/// let mut client = Client::connect("inhand")?;
/// let tube = client.object("test tube")?;
/// let (from, to) = (client.grasp("prismatic-2-finger")?, client.grasp("fixed-hook")?);
/// let answer = client.plan(&PlanRequest::new(tube, from, to))?;
/// println!("generation {}: {:?}", answer.generation, answer.value);
/// # Ok::<(), Box<dyn std::error::Error>>(())
/// ```
pub struct Client {
    pub(crate) prefix: String,
    pub(crate) node: Node<Ipc>,
    pub(crate) ports: Option<Ports>,
    pub(crate) options: ClientOptions,
    pub(crate) spin_only: bool,
    pub(crate) sequence: u64,
    daemon: WireStatsResponse,
    catalog: Option<Catalog>,
}

impl std::fmt::Debug for Client {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Client")
            .field("prefix", &self.prefix)
            .field("options", &self.options)
            .finish()
    }
}

impl Client {
    /// Connects to the daemon serving `prefix` with default options.
    pub fn connect(prefix: &str) -> Result<Client, ConnectError> {
        Client::connect_with(prefix, ClientOptions::default())
    }

    /// Connects with explicit options. One stats call checks the daemon answers (and,
    /// in [`WaitMode::Auto`], learns its serving mode).
    pub fn connect_with(prefix: &str, options: ClientOptions) -> Result<Client, ConnectError> {
        let node = services::create_node("inhand-client").map_err(ConnectError::Node)?;
        let ports = Ports::open(&node, prefix, options)?;
        let mut client = Client {
            prefix: prefix.to_string(),
            node,
            ports: Some(ports),
            options,
            spin_only: options.wait == WaitMode::Spin,
            sequence: 0,
            daemon: WireStatsResponse::default(),
            catalog: None,
        };
        match client.stats() {
            Ok(stats) => {
                client.daemon = stats.value;
                if options.wait == WaitMode::Auto {
                    client.spin_only = stats.value.serving_mode == serving_mode::SPIN;
                }
            }
            Err(CallError::Timeout | CallError::Unavailable) => {
                return Err(ConnectError::NoDaemon {
                    prefix: prefix.to_string(),
                });
            }
            Err(_) => return Err(ConnectError::Transport("the daemon's stats could not be read")),
        }
        Ok(client)
    }

    /// A view of the daemon's policy tables ([`crate::Policies`]), for plans without
    /// a round trip; waits at most this client's timeout for the current tables.
    pub fn policies(&self) -> Result<crate::Policies, ConnectError> {
        crate::Policies::subscribe_with(&self.prefix, self.options.timeout)
    }

    /// Subscribes to the daemon's model updates: one [`inhand_schemas::WireModelUpdate`]
    /// per new generation (which objects changed, events folded, the fingerprint).
    pub fn subscribe_updates(&self) -> Result<crate::ModelUpdates, ConnectError> {
        crate::ModelUpdates::subscribe(&self.prefix)
    }

    /// The daemon's statistics as read at connect: its pid, serving mode, horizon,
    /// object count and catalog fingerprint.
    pub fn daemon(&self) -> &WireStatsResponse {
        &self.daemon
    }

    /// The prefix this client talks to.
    pub fn prefix(&self) -> &str {
        &self.prefix
    }

    /// Changes the per-call timeout.
    pub fn set_timeout(&mut self, timeout: Duration) {
        self.options.timeout = timeout;
    }

    /// The daemon's catalog size, what its refusals are judged against.
    pub(crate) fn size(&self) -> CatalogSize {
        CatalogSize {
            grasps: GRASPS,
            objects: self.daemon.object_count as usize,
        }
    }

    pub(crate) fn ports(&mut self) -> Result<&Ports, CallError> {
        if self.ports.is_none() {
            // The daemon went away: open the services again (a restarted daemon
            // re-creates them), reclaiming what a dead one left behind; its catalog
            // is read again when a name is next resolved.
            let _ = self.node.try_cleanup_dead_nodes();
            self.ports = Some(
                Ports::open(&self.node, &self.prefix, self.options).map_err(|_| CallError::Unavailable)?,
            );
            self.catalog = None;
        }
        self.ports.as_ref().ok_or(CallError::Unavailable)
    }

    /// One request/response exchange with endpoint `E`: what every typed call below
    /// does, and what calls an endpoint that has no typed call yet.
    ///
    /// A refusal comes back as [`CallError::Refused`] in the planner's words: the
    /// planner's check is run again on `args` against the daemon's catalog size.
    pub fn call<E: Reach>(&mut self, args: E::Args<'_>) -> Result<Answer<E::Output>, CallError> {
        E::precheck(&args, self.size()).map_err(CallError::Refused)?;
        self.sequence += 1;
        let sequence = self.sequence;
        // A worker's or maintenance thread's answer takes milliseconds: sleep for it.
        let spin_only = self.spin_only && !E::SLOW;
        let options = self.options;
        let size = self.size();
        let result = (|| {
            self.ports()?;
            if let Some(ports) = self.ports.as_mut() {
                E::open_on_first_use(ports, &self.node, &self.prefix).map_err(opening_failed)?;
            }
            let ports = self.ports()?;
            let client = E::port(ports).ok_or(CallError::Unavailable)?;
            let pending = send_on::<E>(ports, client, spin_only, &args, sequence)?;
            let started = Instant::now();
            let mut disconnected = false;
            loop {
                while let Some(response) = pending
                    .receive()
                    .map_err(|_| CallError::Transport("cannot receive"))?
                {
                    let payload = response.payload();
                    if payload.header().sequence != sequence {
                        continue; // a late answer to an earlier, timed-out call
                    }
                    return answer_of::<E>(&args, payload, size);
                }
                let waited = started.elapsed();
                if waited >= options.timeout {
                    return Err(CallError::Timeout);
                }
                if disconnected {
                    return Err(CallError::Unavailable);
                }
                // The server drops its side right after answering: look for the
                // answer once more before calling the daemon gone.
                disconnected = !pending.is_connected();
                if disconnected {
                    continue;
                }
                // Event answers wait for the log, a worker's for its search: spinning
                // for them only takes the CPU the learner or the worker needs.
                let spin_for = if E::AFTER_THE_LOG || E::SLOW {
                    Duration::ZERO
                } else {
                    options.spin_before_sleep
                };
                let left = options.timeout - waited;
                // A bridge wakes nobody: look again within a millisecond.
                let nap = if E::SLOW {
                    Duration::from_millis(1)
                } else {
                    Duration::from_millis(10)
                };
                if spin_only || waited < spin_for {
                    std::hint::spin_loop();
                } else if let Some(listener) = &ports.wake_me {
                    let _ = listener.timed_wait(|_| {}, left.min(nap));
                } else {
                    std::thread::sleep(left.min(Duration::from_micros(100)));
                }
            }
        })();
        if matches!(result, Err(CallError::Timeout | CallError::Unavailable)) {
            // Rebuild the ports on the next call: the daemon may have restarted.
            self.ports = None;
        }
        result
    }

    /// The most likely grasp sequence (replanning when the request has constraints).
    ///
    /// # Real-time
    /// No allocation: a `Copy` plan comes back.
    pub fn plan(&mut self, request: &PlanRequest<'_>) -> Result<Answer<Plan>, CallError> {
        self.plan_with(request, 0, Policy::Model)
    }

    /// The greedy walk of the policy learned from human demonstrations (eq. 4.23),
    /// with the model's probabilities along it; constraints skip excluded transitions
    /// and avoided grasps.
    pub fn plan_demonstrated(&mut self, request: &PlanRequest<'_>) -> Result<Answer<Plan>, CallError> {
        self.plan_with(request, 0, Policy::Demonstrated)
    }

    fn plan_with(
        &mut self,
        request: &PlanRequest<'_>,
        k: usize,
        policy: Policy,
    ) -> Result<Answer<Plan>, CallError> {
        let answer = self.call::<PlanEndpoint>(PlanCall {
            request: *request,
            alternatives: k,
            policy,
        })?;
        Ok(Answer {
            generation: answer.generation,
            value: answer.value.best(),
        })
    }

    /// The `k` best distinct sequences (1..=16), best first.
    pub fn alternatives(
        &mut self,
        request: &PlanRequest<'_>,
        k: usize,
    ) -> Result<Answer<Alternatives>, CallError> {
        self.call::<PlanEndpoint>(PlanCall {
            request: *request,
            alternatives: k,
            policy: Policy::Model,
        })
    }

    /// The most likely sequence over grasps and hand-object poses (the augmented model,
    /// issue 17): from the request's grasp in its pose (or the object class's default
    /// pose) to its task grasp in a pose (or any). The daemon solves a task on its first
    /// query (under 1 ms at 792 states) and keeps it; later queries are lookups.
    ///
    /// # Real-time
    /// No allocation on this side: the answer is `Copy`.
    pub fn plan_posed(&mut self, request: &PosedRequest<'_>) -> Result<Answer<PosedRoute>, CallError> {
        self.call::<PosedPlanEndpoint>(PosedCall {
            request: *request,
            policy: Policy::Model,
        })
    }

    /// The demonstrated policy's walk over grasps and poses (eq. 4.23 on the
    /// augmented model: q0 from the model's solved task, the grasp demonstrations
    /// counted in every pose), for the same request as [`Client::plan_posed`]; its
    /// probability is the model's for the sequence walked.
    pub fn plan_posed_demonstrated(
        &mut self,
        request: &PosedRequest<'_>,
    ) -> Result<Answer<PosedRoute>, CallError> {
        self.call::<PosedPlanEndpoint>(PosedCall {
            request: *request,
            policy: Policy::Demonstrated,
        })
    }

    /// The `k` best distinct sequences (1..=16) over grasps and hand-object poses, best
    /// first (two sequences are distinct when their states differ, so one grasp
    /// sequence may come back in two poses). The daemon searches them on a thread of
    /// its own, off the request thread: milliseconds at 792 states (about 6 ms for
    /// 16).
    ///
    /// # Real-time
    /// No allocation on this side (the answer is `Copy`), but not for a control loop:
    /// the search takes milliseconds.
    pub fn posed_alternatives(
        &mut self,
        request: &PosedRequest<'_>,
        k: usize,
    ) -> Result<Answer<PosedAlternatives>, CallError> {
        self.call::<PosedAlternativesEndpoint>(PosedAlternativesCall {
            request: *request,
            alternatives: k,
        })
    }

    /// The cylinder fit and object class of a segmented point cloud (x y z in mm, at
    /// most 65,536 points; more are refused here, never truncated): the points are
    /// written straight into the loaned shared-memory request and fitted by the
    /// daemon's worker thread (milliseconds for tens of thousands of points), so
    /// plans never wait for it. A point that is not finite is refused naming its index.
    ///
    /// # Real-time
    /// No allocation on this side (one copy of the points into shared memory), but not
    /// for a control loop: the fit takes milliseconds.
    pub fn classify_cloud(&mut self, points: &[[f32; 3]]) -> Result<Answer<CloudClassification>, CallError> {
        self.call::<ClassifyCloudEndpoint>(points)
    }

    /// Ranks candidate initial grasps (at most 64) for reaching the request's task.
    pub fn rank(&mut self, request: &RankRequest<'_>) -> Result<Answer<Ranking>, CallError> {
        self.call::<RankEndpoint>(*request)
    }

    /// Classifies a cylinder (diameter and length in mm).
    pub fn classify(
        &mut self,
        diameter_mm: f64,
        length_mm: f64,
    ) -> Result<Answer<Classification>, CallError> {
        self.call::<ClassifyEndpoint>(Cylinder {
            diameter_mm,
            length_mm,
        })
    }

    /// Reports up to [`MAX_STREAM_BATCH`](inhand_schemas::MAX_STREAM_BATCH) outcomes in
    /// one request, numbered `first`, `first + 1`, ... (`P/outcome-stream`), and waits
    /// until all are logged and the generation that includes them serves plans (a
    /// stream's answer may come before that publish: see
    /// [`OutcomeStream::flush`](crate::OutcomeStream::flush)): the answer's value is the
    /// last one's number. All are taken or, if one is bad, none
    /// ([`CallError::Refused`] names it, its place in the batch as the rejection's
    /// index). [`Client::outcome_stream`] keeps several batches in flight instead of
    /// waiting for each.
    pub fn report_batch(
        &mut self,
        first: u64,
        outcomes: &[ReportedOutcome],
    ) -> Result<Answer<u64>, CallError> {
        let answer = self.call::<OutcomeStreamEndpoint>(StreamBatch { first, outcomes })?;
        self.wait_for_generation(answer.generation)?;
        Ok(answer)
    }

    /// Waits (up to the timeout) until the daemon serves generation `number` or a later
    /// one.
    pub(crate) fn wait_for_generation(&mut self, number: u64) -> Result<(), CallError> {
        let deadline = Instant::now() + self.options.timeout;
        while self.stats()?.generation < number {
            if Instant::now() >= deadline {
                return Err(CallError::Timeout);
            }
            std::thread::sleep(Duration::from_micros(100));
        }
        Ok(())
    }

    /// Reports an executed transition. Answered once the learner folded it: the
    /// answer's generation is the first that includes it. A busy learner is retried
    /// until the timeout.
    pub fn report(&mut self, outcome: Outcome) -> Result<Answer<()>, CallError> {
        self.retry_busy(|client| client.call::<OutcomeEndpoint>(outcome.into()))
    }

    /// Reports an executed transition and the action sequence the executor ran (one
    /// of the candidates the daemon's hand offers for it; [`Client::report`] counts
    /// for the one the plan named). The model learns each sequence's success; a
    /// transition is worth its best sequence, and plans name that one
    /// ([`inhand_policies::Plan::steps`]).
    ///
    /// ```no_run
    /// use inhand_client::prelude::*;
    /// let mut client = Client::connect("inhand")?;
    /// let pen = client.object("pen")?;
    /// let library = ActionLibrary::shipped();
    /// let fingers = library.parse_sequence("finger-gait-ring,finger-gait-little")?;
    /// let trial = Outcome { object: pen, from: grasp_id!(8), to: grasp_id!(6), success: true };
    /// client.report_actions(trial, fingers)?;
    /// # Ok::<(), Box<dyn std::error::Error>>(())
    /// ```
    pub fn report_actions(
        &mut self,
        outcome: Outcome,
        actions: ActionSequence,
    ) -> Result<Answer<()>, CallError> {
        let reported = ReportedOutcome {
            outcome,
            actions: Some(actions),
            poses: None,
        };
        self.retry_busy(|client| client.call::<OutcomeEndpoint>(reported))
    }

    /// Reports an executed transition of the augmented model, naming the pose
    /// classes before and after (0-based, as [`PosedRoute::states`] gives them). With
    /// `outcome.from == outcome.to` it is a rotation (the grasp kept, the object turned
    /// into pose class `to_pose`): the daemon learns its success for that object,
    /// grasp and pair of poses (eq. 4.19) and posed plans follow. A grasp change keeps
    /// its pose class (`from_pose == to_pose`) and counts as [`Client::report`] does.
    /// `actions`, when given, are the ones executed (for a rotation, the ones its plan
    /// step named).
    ///
    /// ```no_run
    /// use inhand_client::prelude::*;
    /// let mut client = Client::connect("inhand")?;
    /// let pen = client.object("pen")?;
    /// // The tripod grasp (14) failed to turn the pen from pose class 3 to 1.
    /// let trial = Outcome { object: pen, from: grasp_id!(14), to: grasp_id!(14), success: false };
    /// client.report_posed(trial, 2, 0, None)?;
    /// # Ok::<(), Box<dyn std::error::Error>>(())
    /// ```
    pub fn report_posed(
        &mut self,
        outcome: Outcome,
        from_pose: usize,
        to_pose: usize,
        actions: Option<ActionSequence>,
    ) -> Result<Answer<()>, CallError> {
        let reported = ReportedOutcome {
            outcome,
            actions,
            poses: Some((from_pose, to_pose)),
        };
        self.retry_busy(|client| client.call::<OutcomeEndpoint>(reported))
    }

    /// Reports a human demonstration: the grasps a person went through with `object`,
    /// first to last (the last is the task grasp; 2 to 33 grasps, none repeating the
    /// one before it). Answered once the learner counted it, with the transitions
    /// counted; the answer's generation is the first whose demonstrated policy
    /// includes it. A busy learner is retried until the timeout.
    ///
    /// ```no_run
    /// use inhand_client::prelude::*;
    /// let mut client = Client::connect("inhand")?;
    /// let pen = client.object("pen")?;
    /// let shown = [grasp_id!(8), grasp_id!(6), grasp_id!(22), grasp_id!(5), grasp_id!(15)];
    /// client.demonstrate(pen, &shown)?;
    /// let walk = client.plan_demonstrated(&PlanRequest::new(pen, shown[0], shown[4]))?;
    /// println!("{:?}", walk.value);
    /// # Ok::<(), Box<dyn std::error::Error>>(())
    /// ```
    pub fn demonstrate(
        &mut self,
        object: ObjectId,
        sequence: &[GraspId],
    ) -> Result<Answer<usize>, CallError> {
        self.retry_busy(|client| client.call::<DemonstrationEndpoint>(DemonstrationCall { object, sequence }))
    }

    /// One object's demonstrated choices, and the prior weight of the policy they
    /// update.
    pub fn demonstrations(&mut self, object: ObjectId) -> Result<Answer<Demonstrations>, CallError> {
        self.call::<DemonstrationsEndpoint>(object)
    }

    /// Calls `call` again while the learner is busy, backing off, until the timeout.
    fn retry_busy<T>(
        &mut self,
        mut call: impl FnMut(&mut Client) -> Result<Answer<T>, CallError>,
    ) -> Result<Answer<T>, CallError> {
        let started = Instant::now();
        let mut backoff = Duration::from_micros(100);
        loop {
            match call(self) {
                Err(CallError::Busy) if started.elapsed() + backoff < self.options.timeout => {
                    std::thread::sleep(backoff);
                    backoff = (backoff * 2).min(Duration::from_millis(20));
                }
                other => return other,
            }
        }
    }

    /// The daemon's statistics.
    pub fn stats(&mut self) -> Result<Answer<WireStatsResponse>, CallError> {
        self.call::<StatsEndpoint>(())
    }

    /// The other robots whose counts the daemon holds: the last sequence number
    /// imported from each, and when (during this run of the daemon).
    pub fn imports(&mut self) -> Result<Answer<Imports>, CallError> {
        self.call::<ImportsEndpoint>(())
    }

    /// Merges another robot's counts into the daemon's model while it runs: logged
    /// durably before the answer, and nothing added for an export already in (the
    /// same origin with a `last` not beyond the one imported). The request is large:
    /// build it in a `Box` (`bytemuck::Zeroable::zeroed`). A busy learner is retried.
    pub fn import(&mut self, request: &WireImportRequest) -> Result<Answer<WireImportResponse>, CallError> {
        self.retry_busy(|c| c.call::<ImportEndpoint>(request))
    }

    /// The robots the fleet bridge beside the daemon sees (this one first). Fails with
    /// [`CallError::NoBridge`] when no `inhand-bridge` serves the prefix.
    pub fn fleet(&mut self) -> Result<Answer<Vec<FleetPeer>>, CallError> {
        self.call::<FleetEndpoint>(()).map_err(|e| match e {
            CallError::Unavailable => CallError::NoBridge,
            other => other,
        })
    }

    /// The daemon's learned model, with its catalog of names.
    pub fn model(&mut self) -> Result<Answer<ModelExport>, CallError> {
        let answer = self.call::<ModelEndpoint>(())?;
        self.catalog = Some(answer.value.catalog.clone());
        Ok(answer)
    }

    /// The daemon's grasp and object names (read from its model once, and again after
    /// it restarted).
    pub fn catalog(&mut self) -> Result<&Catalog, CallError> {
        if self.catalog.is_none() {
            self.model()?;
        }
        self.catalog
            .as_ref()
            .ok_or(CallError::Transport("the daemon's catalog could not be read"))
    }

    /// The object class a name means to the daemon: a class (`"bottle"`) or a member
    /// object (`"can"`, `"test tube"`), resolved by the offline planner's rules.
    pub fn object(&mut self, name: &str) -> Result<ObjectId, CallError> {
        Ok(self.catalog()?.object(name)?)
    }

    /// The grasp a name means to the daemon: an id (`"24"`) or a name (`"tip-pinch"`,
    /// `"Tip Pinch"`).
    pub fn grasp(&mut self, name: &str) -> Result<GraspId, CallError> {
        Ok(self.catalog()?.grasp(name)?)
    }
}

/// A port the call needed could not be opened.
fn opening_failed(e: ConnectError) -> CallError {
    match e {
        ConnectError::Incompatible { .. } => {
            CallError::Transport("this call's service has other payload types (another inhand version?)")
        }
        ConnectError::PermissionDenied { .. } => {
            CallError::Transport("permission denied opening this call's service")
        }
        ConnectError::Transport(what) => CallError::Transport(what),
        _ => CallError::Unavailable,
    }
}

/// Sends `args` to endpoint `E` as request `sequence` and wakes the thread that
/// serves it: the first half of a call, and what a stream does per batch.
pub(crate) fn send_on<E: Reach>(
    ports: &Ports,
    client: &crate::Port<E>,
    spin_only: bool,
    args: &E::Args<'_>,
    sequence: u64,
) -> Result<Pending<E>, CallError> {
    let listener = match (&ports.wake_me, spin_only) {
        (Some(listener), false) => listener.id().value(),
        _ => 0,
    };
    let pending = sample::send_request(client, listener, |payload| {
        E::fill(args, payload);
        *payload.header_mut() = RequestHeader::new(sequence);
    })
    .map_err(|e| match e {
        sample::SampleError::Loan => CallError::Transport("cannot loan a request"),
        sample::SampleError::Send => CallError::Transport("cannot send the request"),
    })?;
    if pending.number_of_server_connections() == 0 {
        return Err(CallError::Unavailable);
    }
    if !E::wake_server(ports) && !spin_only {
        let _ = ports.wake_daemon.notify();
    }
    Ok(pending)
}

/// A request of endpoint `E` waiting for its answer.
pub(crate) type Pending<E> = iceoryx2::pending_response::PendingResponse<
    Ipc,
    <E as inhand_schemas::Endpoint>::Request,
    u128,
    <E as inhand_schemas::Endpoint>::Response,
    (),
>;

/// What an answer of endpoint `E` to `args` says: its value, or the refusal in the
/// planner's words.
pub(crate) fn answer_of<E: Reach>(
    args: &E::Args<'_>,
    payload: &E::Response,
    size: CatalogSize,
) -> Result<Answer<E::Output>, CallError> {
    let header = payload.header();
    match header.status {
        status::OK => Ok(Answer {
            generation: header.generation,
            value: E::read(args, payload)?,
        }),
        status::BUSY_RETRY => Err(CallError::Busy),
        status::SHUTTING_DOWN => Err(CallError::ShuttingDown),
        status::STORAGE_FAILED => Err(CallError::Storage),
        _ => Err(CallError::Refused(E::refusal(args, Rejection::of(header), size))),
    }
}
