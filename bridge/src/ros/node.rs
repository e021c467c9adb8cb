//! The bridge as a ROS 2 node, mapped onto Zenoh the way rmw_zenoh maps one (its
//! design document, `docs/design.md` in ros2/rmw_zenoh):
//! - services are queryables on `<domain>/<fully qualified name>/<DDS type name>/<RIHS01
//!   type hash>`, declared complete; a request's payload is CDR, and its attachment is
//!   the sequence number (i64 LE), the source timestamp (ns since the epoch, i64 LE),
//!   the GID length (one byte, 16) and the client's GID; a reply carries the same
//!   sequence number and GID with its own timestamp;
//! - topics are publications and subscriptions on the same form of key, with the same
//!   attachment (the publisher's GID);
//! - the node and every entity hold a liveliness token
//!   `@ros2_lv/<domain>/<session id>/<node id>/<entity id>/<kind>/<enclave>/<namespace>/
//!   <node>[/<name>/<type>/<hash>/<qos>]`, names mangled (`/` as `%`), so `ros2 node
//!   list` and `ros2 service list` see them.
//!
//! Served: `plan_grasp_sequence`, `rank_initial_grasps`, `classify_object`; the topic
//! `outcomes` (reported to the daemon's learner) and `model_updates` (published when
//! the daemon's generation changes), all in the node's namespace.

use super::messages::{self as m, DecodeError, decode, encode};
use super::types::{catalog, dds_name, type_hash};
use crate::daemon::{DaemonLink, LinkError};
use inhand_client::prelude::{
    ActionLibrary, ActionSequence, CallError, Candidate, Client, GraspId, MergeMethod, ObjectId, Outcome,
    Plan, PlanRequest, PosedRequest, RankRequest,
};
use inhand_policies::{ObjectCatalog, PoseCatalog, Taxonomy};
use std::time::{Duration, SystemTime};
use zenoh::Session;

/// The node's settings.
#[derive(Debug, Clone, PartialEq)]
pub struct RosConfig {
    /// Serve the ROS 2 interface.
    pub enabled: bool,
    /// `ROS_DOMAIN_ID`.
    pub domain_id: u32,
    /// The node's namespace, e.g. "/inhand" ("" or "/" for none).
    pub namespace: String,
    /// The node's name.
    pub node_name: String,
}

/// rmw_zenoh's compact QoS of a default service or topic (reliable, volatile, keep
/// last 10).
const QOS: &str = "::,10:,:,:,,";

/// One entity: its key expression, its liveliness token and its GID.
struct Entity {
    key: String,
    token: String,
    gid: [u8; 16],
}

fn mangle(name: &str) -> String {
    if name.is_empty() || name == "/" {
        "%".into()
    } else {
        name.replace('/', "%")
    }
}

fn now_ns() -> i64 {
    SystemTime::now()
        .duration_since(SystemTime::UNIX_EPOCH)
        .map_or(0, |d| d.as_nanos() as i64)
}

/// The attachment rmw_zenoh sends with every message, request and reply.
fn attachment(sequence: i64, gid: &[u8; 16]) -> Vec<u8> {
    let mut a = Vec::with_capacity(33);
    a.extend_from_slice(&sequence.to_le_bytes());
    a.extend_from_slice(&now_ns().to_le_bytes());
    a.push(16);
    a.extend_from_slice(gid);
    a
}

/// A request's sequence number and client GID, from its attachment.
fn parse_attachment(bytes: &[u8]) -> Option<(i64, [u8; 16])> {
    if bytes.len() != 33 || bytes[16] != 16 {
        return None;
    }
    let sequence = i64::from_le_bytes(bytes[..8].try_into().ok()?);
    Some((sequence, bytes[17..33].try_into().ok()?))
}

struct Graph {
    domain: u32,
    zid: String,
    namespace: String,
    node: String,
    next_entity: u32,
}

impl Graph {
    fn fqn(&self, name: &str) -> String {
        let ns = self.namespace.trim_end_matches('/');
        format!("{ns}/{name}")
    }

    fn node_token(&self) -> String {
        format!(
            "@ros2_lv/{}/{}/0/0/NN/%/{}/{}",
            self.domain,
            self.zid,
            mangle(&self.namespace),
            self.node
        )
    }

    fn entity(&mut self, kind: &str, name: &str, type_name: &str, hash: &str) -> Entity {
        self.next_entity += 1;
        let fqn = self.fqn(name);
        let dds = dds_name(type_name);
        let mut gid = [0u8; 16];
        let seed = format!("{}/{}", self.zid, self.next_entity);
        gid.copy_from_slice(
            &sha2::Digest::finalize(<sha2::Sha256 as sha2::Digest>::new_with_prefix(seed))[..16],
        );
        Entity {
            key: format!("{}/{}/{dds}/{hash}", self.domain, fqn.trim_start_matches('/')),
            token: format!(
                "@ros2_lv/{}/{}/0/{}/{kind}/%/{}/{}/{}/{dds}/{hash}/{QOS}",
                self.domain,
                self.zid,
                self.next_entity,
                mangle(&self.namespace),
                self.node,
                mangle(&fqn)
            ),
            gid,
        }
    }
}

/// Runs the node until `stop` fires.
pub async fn run(
    session: Session,
    config: RosConfig,
    daemon: DaemonLink,
    mut stop: tokio::sync::watch::Receiver<bool>,
) -> Result<(), zenoh::Error> {
    let types = catalog().map_err(|e| zenoh::Error::from(e.to_string()))?;
    let hash = |t: &str| type_hash(t, &types).unwrap_or_default();
    let mut graph = Graph {
        domain: config.domain_id,
        zid: session.zid().to_string(),
        namespace: config.namespace.clone(),
        node: config.node_name.clone(),
        next_entity: 0,
    };
    let mut tokens = vec![session.liveliness().declare_token(graph.node_token()).await?];
    let services = [
        (
            "plan_grasp_sequence",
            "inhand_msgs/srv/PlanGraspSequence",
            Service::Plan,
        ),
        (
            "rank_initial_grasps",
            "inhand_msgs/srv/RankInitialGrasps",
            Service::Rank,
        ),
        (
            "classify_object",
            "inhand_msgs/srv/ClassifyObject",
            Service::Classify,
        ),
    ];
    let mut queryables = Vec::new();
    for (name, type_name, service) in services {
        let entity = graph.entity("SS", name, type_name, &hash(type_name));
        tokens.push(session.liveliness().declare_token(&entity.token).await?);
        let queryable = session.declare_queryable(&entity.key).complete(true).await?;
        tracing::info!(
            service = graph.fqn(name),
            key = entity.key,
            "serving a ROS 2 service"
        );
        queryables.push((queryable, service));
    }
    let outcomes = graph.entity(
        "MS",
        "outcomes",
        "inhand_msgs/msg/Outcome",
        &hash("inhand_msgs/msg/Outcome"),
    );
    tokens.push(session.liveliness().declare_token(&outcomes.token).await?);
    let outcome_sub = session.declare_subscriber(&outcomes.key).await?;
    let updates = graph.entity(
        "MP",
        "model_updates",
        "inhand_msgs/msg/ModelUpdate",
        &hash("inhand_msgs/msg/ModelUpdate"),
    );
    tokens.push(session.liveliness().declare_token(&updates.token).await?);
    let publisher = session.declare_publisher(&updates.key).await?;
    let mut poll = tokio::time::interval(Duration::from_millis(100));
    let mut last: Option<(u64, Vec<f64>)> = None;
    let mut published: i64 = 0;
    let [plan_q, rank_q, classify_q] =
        <[_; 3]>::try_from(queryables).map_err(|_| zenoh::Error::from("three services"))?;
    loop {
        tokio::select! {
            _ = stop.changed() => break,
            q = plan_q.0.recv_async() => { let Ok(q) = q else { break }; tokio::spawn(answer(q, plan_q.1, daemon.clone())); }
            q = rank_q.0.recv_async() => { let Ok(q) = q else { break }; tokio::spawn(answer(q, rank_q.1, daemon.clone())); }
            q = classify_q.0.recv_async() => { let Ok(q) = q else { break }; tokio::spawn(answer(q, classify_q.1, daemon.clone())); }
            sample = outcome_sub.recv_async() => {
                let Ok(sample) = sample else { break };
                match decode::<m::Outcome>(&sample.payload().to_bytes()) {
                    Ok(o) => {
                        let what = format!("{} {}->{}", o.object, o.start, o.end);
                        match daemon.with(move |c| report(c, &o)).await {
                            Ok(Ok(generation)) => tracing::debug!(outcome = what, generation, "reported an outcome from ROS 2"),
                            Ok(Err(e)) => tracing::warn!(outcome = what, error = %e, "refused an outcome from ROS 2"),
                            Err(e) => tracing::warn!(outcome = what, error = %e, "refused an outcome from ROS 2"),
                        }
                    }
                    Err(e) => tracing::warn!(error = %e, "ignored a message on outcomes"),
                }
            }
            _ = poll.tick() => {
                // A new generation (the stats say so cheaply): read the model and say
                // which objects' probabilities changed.
                let seen = last.as_ref().map(|(g, _)| *g);
                let Ok(Ok(Some(model))) = daemon
                    .with(move |c| {
                        let generation = c.stats()?.generation;
                        if seen == Some(generation) {
                            return Ok(None);
                        }
                        c.model().map(|a| Some((a.generation, a.value)))
                    })
                    .await
                else {
                    continue;
                };
                let (generation, model) = model;
                let cells = 33 * 33;
                let changed: Vec<String> = match &last {
                    None => Vec::new(),
                    Some((_, before)) => model
                        .catalog
                        .objects
                        .iter()
                        .enumerate()
                        .filter(|(i, _)| before.get(i * cells..(i + 1) * cells) != model.p.get(i * cells..(i + 1) * cells))
                        .map(|(_, o)| o.name.clone())
                        .collect(),
                };
                let first = last.is_none();
                last = Some((generation, model.p.clone()));
                if first {
                    continue;
                }
                published += 1;
                let update = m::ModelUpdate {
                    generation,
                    model_fingerprint: format!("{:016x}", model.source.model_fingerprint),
                    changed_objects: changed,
                };
                publisher.put(encode(&update)).attachment(attachment(published, &updates.gid)).await?;
            }
        }
    }
    drop(tokens);
    Ok(())
}

#[derive(Debug, Clone, Copy)]
enum Service {
    Plan,
    Rank,
    Classify,
}

/// Answers one service request: decode, ask the daemon, reply with the request's
/// sequence number and client GID.
async fn answer(query: zenoh::query::Query, service: Service, daemon: DaemonLink) {
    let payload = query
        .payload()
        .map(|p| p.to_bytes().into_owned())
        .unwrap_or_default();
    let Some((sequence, gid)) = query.attachment().and_then(|a| parse_attachment(&a.to_bytes())) else {
        tracing::warn!(key = %query.key_expr(), "a service request without rmw_zenoh's attachment; not answered");
        return;
    };
    let reply = match service {
        Service::Plan => {
            respond(&daemon, &payload, plan, |error| m::PlanGraspSequenceResponse {
                error,
                ..Default::default()
            })
            .await
        }
        Service::Rank => {
            respond(&daemon, &payload, rank, |error| m::RankInitialGraspsResponse {
                error,
                ..Default::default()
            })
            .await
        }
        Service::Classify => {
            respond(&daemon, &payload, classify, |error| m::ClassifyObjectResponse {
                error,
                ..Default::default()
            })
            .await
        }
    };
    let key = query.key_expr().clone();
    if let Err(e) = query
        .reply(key, reply)
        .attachment(attachment(sequence, &gid))
        .await
    {
        tracing::debug!(error = %e, "could not reply to a ROS 2 request");
    }
}

/// Why a ROS 2 request or outcome was refused: its answer's (or the log's) `error`.
#[derive(Debug, thiserror::Error)]
pub(crate) enum Refused {
    /// The payload is not the message.
    #[error(transparent)]
    Payload(#[from] DecodeError),
    /// The daemon link could not answer.
    #[error(transparent)]
    Link(#[from] LinkError),
    /// The daemon refused, or a name its catalog does not have.
    #[error(transparent)]
    Call(#[from] CallError),
    /// A grasp id outside 1-33.
    #[error("{what} {position}: {error}")]
    Grasp {
        /// What the grasp is ("avoided grasp").
        what: &'static str,
        /// 1-based.
        position: usize,
        /// Why.
        error: inhand_policies::GraspIdError,
    },
    /// A pose class the object's set does not have.
    #[error("{what} '{text}': {error}")]
    Pose {
        /// Which field ("start").
        what: &'static str,
        /// As given.
        text: String,
        /// Why.
        error: inhand_policies::UnknownPose,
    },
    /// The daemon's pose classes are not the shipped ones the bridge names.
    #[error(
        "the daemon serves {served} pose classes for this object, the bridge knows {known} (policies/data/poses.toml): the daemon has a poses_file of its own"
    )]
    PoseClasses {
        /// The daemon's.
        served: usize,
        /// The bridge's.
        known: usize,
    },
    /// The two ends of the excluded transitions differ in length.
    #[error(
        "exclude_from has {from} entries and exclude_to {to}: give both ends of every excluded transition"
    )]
    Excluded {
        /// `exclude_from`'s entries.
        from: usize,
        /// `exclude_to`'s entries.
        to: usize,
    },
    /// Alternatives of the demonstrated policy.
    #[error("alternatives are the model's: ask with policy \"model\"")]
    DemonstratedAlternatives,
    /// An unknown policy.
    #[error("policy '{0}' is not model or demonstrated")]
    Policy(String),
    /// An unknown ranking method.
    #[error("method '{0}' is not quality-first, relevance-first or weighted")]
    Method(String),
    /// Actions the shipped library does not name.
    #[error("actions: {0}")]
    Actions(inhand_policies::ActionSequenceError),
    /// The same grasp at both ends without two poses.
    #[error("start and end are both grasp {0}: a rotation names start_pose and end_pose")]
    Stay(u8),
}

async fn respond<Q, R>(
    daemon: &DaemonLink,
    payload: &[u8],
    handler: fn(&mut Client, Q) -> Result<R, Refused>,
    failed: fn(String) -> R,
) -> Vec<u8>
where
    Q: for<'de> serde::Deserialize<'de> + Send + 'static,
    R: serde::Serialize + Send + 'static,
{
    let response = match decode::<Q>(payload) {
        Err(e) => failed(e.to_string()),
        Ok(request) => match daemon.with(move |c| handler(c, request)).await {
            Ok(Ok(r)) => r,
            Ok(Err(e)) => failed(e.to_string()),
            Err(e) => failed(e.to_string()),
        },
    };
    encode(&response)
}

fn object(c: &mut Client, name: &str, diameter_mm: f64, length_mm: f64) -> Result<ObjectId, Refused> {
    if name.is_empty() {
        // An unnamed cylinder plans as its class's first object (the one named as
        // the class).
        let class = c.classify(diameter_mm, length_mm)?.value.class;
        return Ok(c
            .catalog()?
            .first_of(class)
            .unwrap_or(ObjectId(u32::from(class.0))));
    }
    Ok(c.object(name)?)
}

fn grasp_id(value: u8, what: &'static str, index: usize) -> Result<GraspId, Refused> {
    GraspId::new(value).map_err(|error| Refused::Grasp {
        what,
        position: index + 1,
        error,
    })
}

fn step_actions(steps: &[ActionSequence]) -> Vec<m::StepActions> {
    let library = ActionLibrary::shipped();
    steps
        .iter()
        .map(|s| m::StepActions {
            actions: library.names(s).collect(),
        })
        .collect()
}

fn sequence(p: &Plan) -> m::GraspSequence {
    m::GraspSequence {
        grasps: p.grasps().map(|g| g.get()).collect(),
        probability: p.probability(),
        step_probabilities: p.step_probabilities().to_vec(),
        step_actions: step_actions(p.step_actions()),
        poses: Vec::new(),
    }
}

/// The shipped pose classes (what `GRASP@POSE` names), checked against the daemon's
/// count for the object when it answers.
fn pose_classes() -> &'static PoseCatalog {
    static POSES: std::sync::OnceLock<PoseCatalog> = std::sync::OnceLock::new();
    POSES.get_or_init(|| PoseCatalog::shipped(&ObjectCatalog::shipped(&Taxonomy::shipped())))
}

/// A grasp and the pose class after its `@`, if any: `"8@along+"`.
fn posed_grasp(
    c: &mut Client,
    text: &str,
    object: ObjectId,
    what: &'static str,
) -> Result<(GraspId, Option<usize>), Refused> {
    match text.split_once('@') {
        None => Ok((c.grasp(text)?, None)),
        Some((grasp, pose)) => {
            let grasp = c.grasp(grasp.trim())?;
            let pose = pose_classes()
                .of(object)
                .parse(pose.trim())
                .map_err(|error| Refused::Pose {
                    what,
                    text: text.to_string(),
                    error,
                })?;
            Ok((grasp, Some(pose)))
        }
    }
}

/// A plan over grasps and poses: the daemon's `posed-plan` (the model's sequence or
/// the demonstrated walk, `k` 0) or its `posed-alternatives` (the `k` best), pose
/// classes by name.
fn posed(
    c: &mut Client,
    request: &PosedRequest<'_>,
    demonstrated: bool,
    k: usize,
) -> Result<m::PlanGraspSequenceResponse, Refused> {
    let (routes, generation) = if k > 0 {
        let answer = c.posed_alternatives(request, k)?;
        (answer.value.routes().to_vec(), answer.generation)
    } else if demonstrated {
        let answer = c.plan_posed_demonstrated(request)?;
        (vec![answer.value], answer.generation)
    } else {
        let answer = c.plan_posed(request)?;
        (vec![answer.value], answer.generation)
    };
    let names = pose_classes().of(request.grasps.object).names();
    let sequences = routes
        .iter()
        .map(|route| {
            if route.pose_classes() != names.len() {
                return Err(Refused::PoseClasses {
                    served: route.pose_classes(),
                    known: names.len(),
                });
            }
            let states: Vec<_> = route.states().collect();
            Ok(m::GraspSequence {
                grasps: states.iter().map(|s| s.grasp.get()).collect(),
                probability: route.probability(),
                step_probabilities: route.step_probabilities().to_vec(),
                step_actions: step_actions(route.step_actions()),
                poses: states.iter().map(|s| names[s.pose].clone()).collect(),
            })
        })
        .collect::<Result<Vec<_>, Refused>>()?;
    Ok(m::PlanGraspSequenceResponse {
        sequences,
        generation,
        error: String::new(),
    })
}

fn plan(c: &mut Client, r: m::PlanGraspSequenceRequest) -> Result<m::PlanGraspSequenceResponse, Refused> {
    let object = object(c, &r.object, r.diameter_mm, r.length_mm)?;
    let (from, from_pose) = posed_grasp(c, &r.start, object, "start")?;
    let (to, to_pose) = posed_grasp(c, &r.task, object, "task")?;
    if r.exclude_from.len() != r.exclude_to.len() {
        return Err(Refused::Excluded {
            from: r.exclude_from.len(),
            to: r.exclude_to.len(),
        });
    }
    let excluded = r
        .exclude_from
        .iter()
        .zip(&r.exclude_to)
        .enumerate()
        .map(|(i, (&a, &b))| {
            Ok((
                grasp_id(a, "excluded transition", i)?,
                grasp_id(b, "excluded transition", i)?,
            ))
        })
        .collect::<Result<Vec<_>, Refused>>()?;
    let avoided = r
        .avoid
        .iter()
        .enumerate()
        .map(|(i, &g)| grasp_id(g, "avoided grasp", i))
        .collect::<Result<Vec<_>, Refused>>()?;
    let request = PlanRequest {
        excluded: &excluded,
        avoided: &avoided,
        horizon: (r.horizon > 0).then_some(usize::from(r.horizon)),
        ..PlanRequest::new(object, from, to)
    };
    if from_pose.is_some() || to_pose.is_some() {
        let posed_request = PosedRequest::new(request, from_pose, to_pose);
        return match (r.policy.as_str(), r.alternatives) {
            ("" | "model", k) => posed(c, &posed_request, false, usize::from(k)),
            ("demonstrated", 0) => posed(c, &posed_request, true, 0),
            ("demonstrated", _) => Err(Refused::DemonstratedAlternatives),
            (other, _) => Err(Refused::Policy(other.to_string())),
        };
    }
    let (sequences, generation) = match (r.policy.as_str(), r.alternatives) {
        ("" | "model", 0) => {
            let a = c.plan(&request)?;
            (vec![sequence(&a.value)], a.generation)
        }
        ("" | "model", k) => {
            let a = c.alternatives(&request, usize::from(k))?;
            (a.value.plans().iter().map(sequence).collect(), a.generation)
        }
        ("demonstrated", 0) => {
            let a = c.plan_demonstrated(&request)?;
            (vec![sequence(&a.value)], a.generation)
        }
        ("demonstrated", _) => return Err(Refused::DemonstratedAlternatives),
        (other, _) => return Err(Refused::Policy(other.to_string())),
    };
    Ok(m::PlanGraspSequenceResponse {
        sequences,
        generation,
        error: String::new(),
    })
}

fn rank(c: &mut Client, r: m::RankInitialGraspsRequest) -> Result<m::RankInitialGraspsResponse, Refused> {
    let object = object(c, &r.object, r.diameter_mm, r.length_mm)?;
    let task = c.grasp(&r.task)?;
    let candidates = r
        .candidates
        .iter()
        .enumerate()
        .map(|(i, k)| {
            Ok(Candidate {
                grasp: grasp_id(k.grasp, "candidate", i)?,
                quality: k.has_quality.then_some(k.quality),
                id: Some(k.id),
            })
        })
        .collect::<Result<Vec<_>, Refused>>()?;
    let p = |default: f64| if r.parameter < 0.0 { default } else { r.parameter };
    let method = match r.method.as_str() {
        "" | "quality-first" => MergeMethod::QualityFirst {
            threshold: p(inhand_policies::DEFAULT_QUALITY_THRESHOLD),
        },
        "relevance-first" => MergeMethod::RelevanceFirst {
            threshold: p(inhand_policies::DEFAULT_RELEVANCE_THRESHOLD),
        },
        "weighted" => MergeMethod::Weighted {
            quality_weight: p(inhand_policies::DEFAULT_QUALITY_WEIGHT),
        },
        other => return Err(Refused::Method(other.to_string())),
    };
    let answer = c.rank(&RankRequest {
        method,
        ..RankRequest::new(object, task, &candidates)
    })?;
    let ranked = answer
        .value
        .ranked()
        .iter()
        .zip(answer.value.plans())
        .map(|(e, plan)| m::RankedGrasp {
            candidate: m::GraspCandidate {
                grasp: e.candidate.grasp.get(),
                has_quality: e.candidate.quality.is_some(),
                quality: e.candidate.quality.unwrap_or(0.0),
                id: e.candidate.id.unwrap_or(0),
            },
            selected: e.selected,
            relevance: e.relevance,
            score: e.score,
            plan: sequence(plan),
        })
        .collect();
    Ok(m::RankInitialGraspsResponse {
        ranked,
        generation: answer.generation,
        error: String::new(),
    })
}

fn classify(c: &mut Client, r: m::ClassifyObjectRequest) -> Result<m::ClassifyObjectResponse, Refused> {
    let answer = c.classify(r.diameter_mm, r.length_mm)?;
    let catalog = c.catalog()?;
    let classes: Vec<String> = catalog.classes.iter().map(|o| o.slug.clone()).collect();
    let k = answer.value;
    let object = catalog
        .first_of(k.class)
        .and_then(|o| catalog.objects.get(o.index()))
        .map(|o| o.name.clone())
        .unwrap_or_default();
    Ok(m::ClassifyObjectResponse {
        object,
        object_class: classes.get(k.class.index()).cloned().unwrap_or_default(),
        posterior: k.posterior[..k.count].to_vec(),
        classes,
        generation: answer.generation,
        error: String::new(),
    })
}

fn report(c: &mut Client, o: &m::Outcome) -> Result<u64, Refused> {
    let object = c.object(&o.object)?;
    let outcome = Outcome {
        object,
        from: grasp_id(o.start, "start grasp", 0)?,
        to: grasp_id(o.end, "end grasp", 0)?,
        success: o.success,
    };
    let actions = if o.actions.is_empty() {
        None
    } else {
        let parsed = ActionLibrary::shipped()
            .parse_sequence(&o.actions.join(","))
            .map_err(Refused::Actions)?;
        Some(parsed)
    };
    let set = pose_classes().of(object);
    let pose = |name: &str, what: &'static str| -> Result<Option<usize>, Refused> {
        (!name.is_empty())
            .then(|| {
                set.parse(name).map_err(|error| Refused::Pose {
                    what,
                    text: name.to_string(),
                    error,
                })
            })
            .transpose()
    };
    let poses = match (pose(&o.start_pose, "start_pose")?, pose(&o.end_pose, "end_pose")?) {
        (None, None) => None,
        (Some(a), Some(b)) => Some((a, b)),
        // A grasp change keeps its pose class.
        (Some(a), None) | (None, Some(a)) if o.start != o.end => Some((a, a)),
        _ => return Err(Refused::Stay(o.start)),
    };
    match (poses, actions) {
        (Some((a, b)), actions) => c.report_posed(outcome, a, b, actions),
        (None, None) => c.report(outcome),
        (None, Some(actions)) => c.report_actions(outcome, actions),
    }
    .map(|a| a.generation)
    .map_err(Refused::from)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn keys_and_tokens_have_rmw_zenohs_form() {
        let mut g = Graph {
            domain: 2,
            zid: "aac3178e146ba6f1fc6e6a4085e77f21".into(),
            namespace: "/inhand".into(),
            node: "inhand_bridge".into(),
            next_entity: 0,
        };
        assert_eq!(
            g.node_token(),
            "@ros2_lv/2/aac3178e146ba6f1fc6e6a4085e77f21/0/0/NN/%/%inhand/inhand_bridge"
        );
        let e = g.entity(
            "SS",
            "plan_grasp_sequence",
            "inhand_msgs/srv/PlanGraspSequence",
            "RIHS01_x",
        );
        assert_eq!(
            e.key,
            "2/inhand/plan_grasp_sequence/inhand_msgs::srv::dds_::PlanGraspSequence_/RIHS01_x"
        );
        assert_eq!(
            e.token,
            "@ros2_lv/2/aac3178e146ba6f1fc6e6a4085e77f21/0/1/SS/%/%inhand/inhand_bridge/%inhand%plan_grasp_sequence/inhand_msgs::srv::dds_::PlanGraspSequence_/RIHS01_x/::,10:,:,:,,"
        );
        g.namespace = String::new();
        assert_eq!(
            g.entity("MS", "outcomes", "inhand_msgs/msg/Outcome", "h").key,
            "2/outcomes/inhand_msgs::msg::dds_::Outcome_/h"
        );
    }

    #[test]
    fn the_attachment_round_trips_and_bad_ones_are_refused() {
        let gid = [7u8; 16];
        let a = attachment(42, &gid);
        assert_eq!(a.len(), 33);
        assert_eq!(parse_attachment(&a), Some((42, gid)));
        assert_eq!(parse_attachment(&a[..32]), None);
        let mut b = a.clone();
        b[16] = 8;
        assert_eq!(parse_attachment(&b), None);
    }
}
