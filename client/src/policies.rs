//! Plans without a round trip: a view of the daemon's policy tables in shared memory
//! (`P/policies`, see [`inhand_schemas::policies`]).

use crate::answer::Answer;
use crate::error::{CallError, ConnectError};
use crate::options::DEFAULT_TIMEOUT;
use iceoryx2::node::Node;
use iceoryx2::port::subscriber::Subscriber;
use iceoryx2::sample::Sample;
use inhand_policies::{GraspId, ObjectId, Plan};
use inhand_schemas::services::{self, Ipc, ServiceOpenError};
use inhand_schemas::{PlanLookupError, PoliciesLayout, PolicyTables, Refusal, WirePoliciesHeader};
use std::time::{Duration, Instant};

type TablesSample = Sample<Ipc, [u64], WirePoliciesHeader>;

/// How often [`Policies::plan`] looks for newer tables, at most. The daemon takes
/// tens of microseconds to publish a generation, so this adds little to when a view
/// first uses one.
pub const REFRESH_EVERY: Duration = Duration::from_micros(10);

/// A view of the policy tables the daemon publishes: [`Policies::plan`] walks them
/// in place, with no request, no copy and no allocation, and answers what the
/// daemon's plan service answers for the same generation (a plan without
/// exclusions, avoided grasps or alternatives, at the daemon's horizon, following
/// the model's policy). Everything else (constraints, alternatives, other horizons,
/// the demonstrated policy, ranking) goes to [`crate::Client`].
///
/// The view holds one sample, the tables of one generation: the daemon never writes
/// a sample it has sent, so what the view reads cannot change under it.
/// [`Policies::plan`] first takes a newer generation if one was published: it reads
/// the clock, and looks at the subscriber's queue when [`REFRESH_EVERY`] has passed
/// since it last did (a look costs about 60 ns, the clock about 20). So a plan is
/// never answered from tables older than the newest delivered more than
/// `REFRESH_EVERY` before. [`Policies::refresh`] looks every time;
/// [`Policies::plan_held`] reads the held tables only.
///
/// Memory: the view maps the daemon's sample pool (its size is in the README,
/// "Plans in shared memory"); what it reads of it is resident, at most one sample
/// (1.10 MB for 9 objects at horizon 9) plus the next while it takes it.
///
/// ```no_run
/// use inhand_client::prelude::*;
/// let mut client = Client::connect("inhand")?;
/// let mut view = client.policies()?;
/// let can = client.object("can")?;
/// let plan = view.plan(can, client.grasp("9")?, client.grasp("8")?)?;
/// println!("generation {}: {:?}", plan.generation, plan.value);
/// # Ok::<(), Box<dyn std::error::Error>>(())
/// ```
pub struct Policies {
    prefix: String,
    // When `plan` last looked at the subscriber's queue.
    looked_at: Instant,
    subscriber: Subscriber<Ipc, [u64], WirePoliciesHeader>,
    sample: TablesSample,
    layout: PoliciesLayout,
    // Declared last: dropped after the ports made from it.
    _node: Node<Ipc>,
}

impl std::fmt::Debug for Policies {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Policies")
            .field("prefix", &self.prefix)
            .field("generation", &self.generation())
            .finish()
    }
}

impl Policies {
    /// Subscribes to the tables of the daemon serving `prefix` and waits for the
    /// current ones, at most [`DEFAULT_TIMEOUT`].
    pub fn subscribe(prefix: &str) -> Result<Policies, ConnectError> {
        Policies::subscribe_with(prefix, DEFAULT_TIMEOUT)
    }

    /// [`Policies::subscribe`], waiting at most `timeout` for the current tables.
    pub fn subscribe_with(prefix: &str, timeout: Duration) -> Result<Policies, ConnectError> {
        let opened = |e: ServiceOpenError| {
            let missing = ConnectError::NoTables {
                prefix: prefix.into(),
            };
            crate::error::subscription_failed(
                prefix,
                e,
                missing,
                "the policy tables' payload types or settings differ",
            )
        };
        let node = services::create_node("inhand-policies-view")?;
        let subscriber = services::open_policies(&node, prefix)
            .map_err(opened)?
            .subscriber_builder()
            .buffer_size(1)
            .create()
            .map_err(|_| ConnectError::Transport("no subscriber port for the policy tables (all in use?)"))?;
        // The publisher hands a new subscriber the current sample within a few ms.
        let deadline = Instant::now() + timeout;
        let sample = loop {
            match subscriber.receive() {
                Ok(Some(sample)) => break sample,
                Ok(None) if Instant::now() < deadline => std::thread::sleep(Duration::from_micros(200)),
                Ok(None) => {
                    return Err(ConnectError::NoTables {
                        prefix: prefix.into(),
                    });
                }
                Err(_) => return Err(ConnectError::Transport("receiving the policy tables failed")),
            }
        };
        let layout = PoliciesLayout::of(sample.user_header(), sample.payload().len()).map_err(|e| {
            ConnectError::Incompatible {
                prefix: prefix.into(),
                what: e.0,
            }
        })?;
        Ok(Policies {
            prefix: prefix.into(),
            looked_at: Instant::now(),
            subscriber,
            sample,
            layout,
            _node: node,
        })
    }

    /// Takes the newest published tables, if newer than the held ones: returns
    /// whether it did. A sample whose header or size is wrong is refused and the held
    /// one kept.
    ///
    /// # Real-time
    /// No allocation or lock of ours: a look at the subscriber's queue, and once per
    /// new sample a check of its header.
    pub fn refresh(&mut self) -> Result<bool, CallError> {
        let mut taken = false;
        loop {
            match self.subscriber.receive() {
                Ok(Some(sample)) => {
                    let layout = PoliciesLayout::of(sample.user_header(), sample.payload().len())?;
                    // Replacing the held sample releases it to the daemon.
                    (self.sample, self.layout) = (sample, layout);
                    taken = true;
                }
                Ok(None) => return Ok(taken),
                Err(_) => return Err(CallError::Transport("receiving the policy tables failed")),
            }
        }
    }

    /// The daemon's plan from `from` to `to` for `object`, read from the newest
    /// tables ([`Policies::refresh`] first). Ids outside the daemon's catalog are
    /// refused with the planner's error, as the plan service refuses them.
    ///
    /// # Real-time
    /// No allocation, no request, no copy of the tables: a clock read, at most every
    /// [`REFRESH_EVERY`] a look at the queue, and at most `horizon` steps over the
    /// sample.
    #[inline]
    pub fn plan(&mut self, object: ObjectId, from: GraspId, to: GraspId) -> Result<Answer<Plan>, CallError> {
        let now = Instant::now();
        if now.saturating_duration_since(self.looked_at) >= REFRESH_EVERY {
            self.looked_at = now;
            self.refresh()?;
        }
        self.plan_held(object, from, to)
    }

    /// [`Policies::plan`] on the held tables, without looking for newer ones.
    ///
    /// # Real-time
    /// No allocation: at most `horizon` steps over the sample.
    #[inline]
    pub fn plan_held(&self, object: ObjectId, from: GraspId, to: GraspId) -> Result<Answer<Plan>, CallError> {
        let tables = self.tables();
        match tables.plan(object, from, to) {
            Ok(plan) => Ok(Answer {
                generation: tables.generation(),
                value: plan,
            }),
            Err(PlanLookupError::Refused(e)) => Err(CallError::Refused(Refusal::Plan(e))),
            Err(PlanLookupError::Malformed(e)) => Err(CallError::Protocol(e)),
        }
    }

    /// The held tables: values, next grasps and probabilities, read in place.
    #[inline]
    pub fn tables(&self) -> PolicyTables<'_> {
        PolicyTables::checked(self.layout, self.sample.user_header(), self.sample.payload())
    }

    /// The generation of the held tables.
    #[inline]
    pub fn generation(&self) -> u64 {
        self.sample.user_header().generation
    }

    /// The header of the held tables (generation, fingerprints, sizes, when the
    /// daemon made the generation).
    pub fn header(&self) -> &WirePoliciesHeader {
        self.sample.user_header()
    }

    /// The prefix of the daemon whose tables these are.
    pub fn prefix(&self) -> &str {
        &self.prefix
    }
}
