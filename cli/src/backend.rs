//! Where answers come from: this process (`--offline`, optionally over a state
//! directory) or the daemon. Both answer in the core's types and fail with the core's
//! errors, so every command prints the same thing either way.

use crate::model_view::{Learned, ModelView};
use crate::output::Failure;
use inhand_client::{CallError, Client, ClientOptions, ConnectError};
use inhand_policies::{
    Classification, ExpertTable, GraspId, HandProfile, Plan, PlanRequest, Planner, PlannerConfig,
    PoseCatalog, PosedModel, PosedPlan, PosedRequest, PosedState, RankRequest, RankedCandidate,
};
use inhand_schemas::{FleetPeer, ImportedOrigin, Policy, WireStatsResponse};
use std::path::Path;

/// A failure of a daemon call, with its exit code.
pub fn call_failure(e: CallError) -> Failure {
    match e {
        CallError::Timeout | CallError::Unavailable | CallError::NoBridge => {
            Failure::unreachable(e.to_string())
        }
        CallError::Refused(refusal) => Failure::refused(refusal),
        _ => Failure::other(e.to_string()),
    }
}

/// A failure of an outcome stream, with its exit code (3 when the daemon cannot be
/// used, a refusal in the planner's words).
pub fn stream_failure(e: inhand_client::StreamError) -> Failure {
    match e {
        inhand_client::StreamError::Call(call) => call_failure(call),
        inhand_client::StreamError::Refused { refusal, .. } => Failure::refused(refusal),
        other => Failure::other(other.to_string()),
    }
}

/// Answers from this process or from `inhandd`.
pub enum Backend {
    /// In-process (with what a state directory holds, if one was given).
    Offline {
        /// The planner.
        planner: Planner,
        /// The robot the state directory is of.
        learned: Option<Learned>,
        /// The hand planned for (its rotations make the pose transitions).
        hand: Box<HandProfile>,
    },
    /// The daemon, with the shipped catalog for names.
    Daemon {
        /// The connection (boxed: it holds the daemon's stats).
        client: Box<Client>,
        /// Taxonomy and objects (checked equal to the daemon's by fingerprint).
        local: Planner,
    },
}

impl Backend {
    /// A planner in this process: the shipped catalog as `hand` holds it (the Shadow
    /// hand: all of it) and `prior` (or the shipped prior), with what `state_dir`
    /// learned.
    pub fn offline(
        prior: Option<&Path>,
        hand: Option<&inhand_policies::HandProfile>,
        state_dir: Option<&Path>,
    ) -> Result<Backend, Failure> {
        let flag = |e: &dyn std::fmt::Display| match prior {
            Some(p) => Failure::input(format!("--prior {}: {e}", p.display())).about("prior"),
            None => Failure::input(e.to_string()),
        };
        let table = match prior {
            None => hand.map_or_else(ExpertTable::shipped, |hand| {
                hand.default_table(crate::args::taxonomy())
            }),
            Some(path) => {
                let text = std::fs::read_to_string(path).map_err(|e| flag(&e))?;
                ExpertTable::parse(&text).map_err(|e| flag(&e))?
            }
        };
        let objects = match hand {
            Some(hand) => crate::args::catalog().for_hand(hand),
            None => crate::args::catalog().clone(),
        };
        let mut planner = Planner::new(
            crate::args::taxonomy().clone(),
            objects,
            table,
            PlannerConfig::default(),
        )
        .map_err(|e| flag(&e))?;
        if let Some(hand) = hand {
            planner = planner.with_hand(hand);
        }
        let learned = match state_dir {
            Some(dir) => Some(load_state(dir, &mut planner)?),
            None => None,
        };
        let hand = Box::new(
            hand.cloned()
                .unwrap_or_else(|| HandProfile::default_hand(planner.taxonomy())),
        );
        Ok(Backend::Offline {
            planner,
            learned,
            hand,
        })
    }

    /// Connects to the daemon at `prefix`, checking it serves the same grasps and
    /// objects: as one of the shipped hands holds them, or as `hand` does (a daemon
    /// started with a profile file of its own).
    pub fn connect(
        prefix: &str,
        timeout: std::time::Duration,
        hand: Option<&HandProfile>,
    ) -> Result<Backend, Failure> {
        // A command makes one or two calls: open only their services, and poll for
        // the answers rather than open a listener.
        let options = ClientOptions {
            timeout,
            ports: inhand_client::PortOpening::OnFirstUse,
            wait: inhand_client::WaitMode::Poll,
            ..Default::default()
        };
        let client = Client::connect_with(prefix, options).map_err(|e| match e {
            ConnectError::InvalidPrefix { .. } => Failure::input(e.to_string()).about("service-prefix"),
            _ => Failure::unreachable(e.to_string()),
        })?;
        // The daemon's catalog is the shipped one as one of the shipped hands (or the
        // hand given) holds it.
        let served = client.daemon().catalog_fingerprint;
        // Fingerprints first (no planner built), shipped hands parsed one at a time
        // until one matches, then the one planner that matches.
        let mut candidates: Box<dyn Iterator<Item = HandProfile>> = match hand {
            Some(hand) => Box::new(std::iter::once(hand.clone())),
            None => Box::new(
                inhand_policies::SHIPPED_HANDS
                    .iter()
                    .filter_map(|(name, _)| HandProfile::shipped(name, crate::args::taxonomy()).ok()),
            ),
        };
        let local = candidates
            .find_map(|hand| {
                let objects = crate::args::catalog().for_hand(&hand);
                (Planner::catalog_fingerprint_of(crate::args::taxonomy(), &objects) == served)
                    .then_some((hand, objects))
            })
            .and_then(|(hand, objects)| {
                Planner::new(
                    crate::args::taxonomy().clone(),
                    objects,
                    hand.default_table(crate::args::taxonomy()),
                    PlannerConfig::default(),
                )
                .ok()
            })
            .ok_or_else(|| match hand {
                Some(hand) => Failure::unreachable(format!(
                    "the daemon at prefix '{prefix}' does not serve the grasps and object classes of hand '{}' \
                     (--hand): it was started with another hand",
                    hand.name()
                )),
                None => Failure::unreachable(format!(
                    "the daemon at prefix '{prefix}' serves other grasp types, object classes or a hand \
                     (a profile file of its own: give it with --hand FILE) than this inhand knows"
                )),
            })?;
        Ok(Backend::Daemon {
            client: Box::new(client),
            local,
        })
    }

    /// Whether it plans in this process.
    pub fn is_offline(&self) -> bool {
        matches!(self, Backend::Offline { .. })
    }

    /// The horizon plans take when none is asked: the local planner's, or the daemon's.
    pub fn horizon(&self) -> usize {
        match self {
            Backend::Offline { planner, .. } => planner.horizon(),
            Backend::Daemon { client, .. } => client.daemon().horizon as usize,
        }
    }

    /// A plan over grasps and poses (the augmented model) and the state it starts
    /// from: built and solved here offline (the object's model from the learned grasp
    /// model, for the hand of the catalog), or the daemon's `posed-plan` answer; the
    /// model's best sequence or, with `demonstrated`, the demonstrated policy's walk.
    pub fn plan_posed(
        &mut self,
        request: &PosedRequest<'_>,
        demonstrated: bool,
    ) -> Result<(PosedState, PosedPlan), Failure> {
        match self {
            Backend::Offline {
                planner,
                hand,
                learned,
            } => {
                let object = request.grasps.object;
                // The grasp part first, so its refusals read as a grasp plan's.
                request
                    .grasps
                    .check(planner.catalog_size(), 0)
                    .map_err(Failure::refused)?;
                let poses = PoseCatalog::shipped(planner.objects());
                let set = poses.of(object);
                request
                    .check(planner.catalog_size(), set.len())
                    .map_err(Failure::refused)?;
                let model = offline_posed_model(planner, learned.as_ref(), hand, &poses, object);
                let start = request.start(set.default_pose());
                let avoid = request.avoid();
                let task = model
                    .solve_avoiding(
                        request.grasps.to,
                        request.to_pose,
                        request.horizon_or(planner.horizon()),
                        &avoid,
                    )
                    .map_err(Failure::refused)?;
                let walk = match planner.demonstrations(object).filter(|_| demonstrated) {
                    Some(counts) => {
                        let weight = planner.config().policy_prior_weight;
                        task.walk_demonstrated(&model, start, &avoid, counts, weight)
                    }
                    None => task.walk(&model, start),
                };
                Ok((start, model.posed_plan(&walk)))
            }
            Backend::Daemon { client, local } => {
                let route = if demonstrated {
                    client.plan_posed_demonstrated(request)
                } else {
                    client.plan_posed(request)
                }
                .map_err(call_failure)?
                .value;
                let plan = posed_plan_of(&route, request, client.prefix(), local)?;
                let start = PosedState {
                    grasp: request.grasps.from,
                    pose: route.from_pose(),
                };
                Ok((start, plan))
            }
        }
    }

    /// The augmented model of `object` as this process has it (offline only: built
    /// from the local planner, the hand's rotations and a state directory's trials),
    /// with its pose classes. `what` and `flag` name the request for the daemon's
    /// refusal.
    pub fn offline_posed(
        &self,
        object: inhand_policies::ObjectId,
        what: &str,
        flag: &str,
    ) -> Result<PosedModel, Failure> {
        let Backend::Offline {
            planner,
            hand,
            learned,
        } = self
        else {
            return Err(Failure::input(format!(
                "{what} over an object's grasps and poses is computed in this process: add --offline \
                 (with --state-dir for what a robot learned)"
            ))
            .about(flag));
        };
        let poses = PoseCatalog::shipped(planner.objects());
        Ok(offline_posed_model(
            planner,
            learned.as_ref(),
            hand,
            &poses,
            object,
        ))
    }

    /// The k best distinct posed sequences, from this process or the daemon's
    /// alternatives service. The request passed [`Backend::plan_posed`] first.
    pub fn posed_alternatives(
        &mut self,
        request: &PosedRequest<'_>,
        k: usize,
    ) -> Result<Vec<PosedPlan>, Failure> {
        if let Backend::Daemon { client, local } = self {
            let found = client.posed_alternatives(request, k).map_err(call_failure)?.value;
            return found
                .routes()
                .iter()
                .map(|route| posed_plan_of(route, request, client.prefix(), local))
                .collect();
        }
        let model = self.offline_posed(request.grasps.object, "--alternatives", "alternatives")?;
        let horizon = self.local().horizon();
        model
            .alternatives(
                request.start(model.poses().default_pose()),
                request.grasps.to,
                request.to_pose,
                request.horizon_or(horizon),
                &request.avoid(),
                k,
            )
            .map_err(Failure::refused)
    }

    /// Posed candidates ranked for a posed task (`poses[i]` the pose of candidate `i`,
    /// `to_pose` the task's, `None` any), each with its plan: the relevance of a
    /// candidate is its posed plan's probability, from this process or one posed-plan
    /// call per distinct candidate state (the daemon keeps the task solved).
    pub fn rank_posed(
        &mut self,
        request: &RankRequest<'_>,
        poses: &[usize],
        to_pose: Option<usize>,
    ) -> Result<Vec<(RankedCandidate, PosedPlan)>, Failure> {
        request
            .check(self.local().catalog_size())
            .map_err(Failure::refused)?;
        let mut plans: Vec<PosedPlan> = Vec::with_capacity(poses.len());
        for (c, &pose) in request.candidates.iter().zip(poses) {
            let known = request
                .candidates
                .iter()
                .zip(poses)
                .take(plans.len())
                .position(|(d, &p)| d.grasp == c.grasp && p == pose);
            let plan = match known {
                Some(k) => plans[k].clone(),
                None => {
                    let asked = PosedRequest::new(
                        PlanRequest::new(request.object, c.grasp, request.task),
                        Some(pose),
                        to_pose,
                    );
                    self.plan_posed(&asked, false)?.1
                }
            };
            plans.push(plan);
        }
        let mut out = [RankedCandidate::EMPTY; inhand_policies::MAX_CANDIDATES];
        let n = inhand_policies::rank_posed(
            request.candidates,
            |i| poses[i],
            |i| plans[i].probability,
            request.method,
            &mut out,
        )
        .map_err(Failure::refused)?;
        Ok(out[..n].iter().map(|r| (*r, plans[r.index].clone())).collect())
    }

    /// Taxonomy and objects, for names.
    pub fn local(&self) -> &Planner {
        match self {
            Backend::Offline { planner, .. } => planner,
            Backend::Daemon { local, .. } => local,
        }
    }

    /// The plan, and the `alternatives` best sequences when asked.
    pub fn plan(
        &mut self,
        request: &PlanRequest<'_>,
        alternatives: Option<usize>,
        policy: Policy,
    ) -> Result<(Plan, Option<Vec<Plan>>), Failure> {
        if policy == Policy::Demonstrated && alternatives.is_some() {
            return Err(Failure::input(
                "--alternatives ranks the model's sequences; the demonstrated policy gives one walk (use --policy model)",
            )
            .about("alternatives"));
        }
        match self {
            Backend::Offline { planner, .. } => {
                let mut scratch = planner.scratch();
                match (alternatives, policy) {
                    (None, Policy::Model) => Ok((
                        planner.plan(request, &mut scratch).map_err(Failure::refused)?,
                        None,
                    )),
                    (None, Policy::Demonstrated) => Ok((
                        planner
                            .plan_demonstrated(request, &mut scratch)
                            .map_err(Failure::refused)?,
                        None,
                    )),
                    (Some(k), _) => {
                        let mut out = vec![Plan::UNREACHABLE; k];
                        let found = planner
                            .alternatives(request, k, &mut scratch, &mut out)
                            .map_err(Failure::refused)?;
                        out.truncate(found);
                        Ok((out.first().copied().unwrap_or(Plan::UNREACHABLE), Some(out)))
                    }
                }
            }
            Backend::Daemon { client, .. } => match (alternatives, policy) {
                (None, Policy::Model) => Ok((client.plan(request).map_err(call_failure)?.value, None)),
                (None, Policy::Demonstrated) => Ok((
                    client.plan_demonstrated(request).map_err(call_failure)?.value,
                    None,
                )),
                (Some(k), _) => {
                    let answer = client.alternatives(request, k).map_err(call_failure)?;
                    Ok((answer.value.best(), Some(answer.value.plans().to_vec())))
                }
            },
        }
    }

    /// The ranking, best first, each candidate with its sequence to the task.
    pub fn rank(&mut self, request: &RankRequest<'_>) -> Result<Vec<(RankedCandidate, Plan)>, Failure> {
        match self {
            Backend::Offline { planner, .. } => {
                let mut ranked = vec![RankedCandidate::EMPTY; request.candidates.len()];
                let n = planner.rank(request, &mut ranked).map_err(Failure::refused)?;
                ranked.truncate(n);
                Ok(ranked
                    .into_iter()
                    .map(|r| (r, planner.ranked_plan(request, &r)))
                    .collect())
            }
            Backend::Daemon { client, .. } => {
                let ranking = client.rank(request).map_err(call_failure)?.value;
                Ok(ranking
                    .ranked()
                    .iter()
                    .copied()
                    .zip(ranking.plans().iter().copied())
                    .collect())
            }
        }
    }

    /// The class and the posterior.
    pub fn classify(&mut self, diameter_mm: f64, length_mm: f64) -> Result<Classification, Failure> {
        match self {
            Backend::Offline { planner, .. } => planner
                .objects()
                .classify(diameter_mm, length_mm)
                .map_err(Failure::refused),
            Backend::Daemon { client, .. } => Ok(client
                .classify(diameter_mm, length_mm)
                .map_err(call_failure)?
                .value),
        }
    }

    /// The cylinder fit of a point cloud (mm) and the class of its dimensions: in
    /// this process, or by the daemon's classify-cloud service (the points written
    /// into shared memory).
    pub fn classify_cloud(
        &mut self,
        points: &[[f32; 3]],
    ) -> Result<(inhand_policies::CylinderFit, Classification), Failure> {
        match self {
            Backend::Offline { planner, .. } => {
                inhand_cloud::classify_cloud(planner.objects(), points, &inhand_cloud::FitOptions::default())
                    .map_err(Failure::refused)
            }
            Backend::Daemon { client, .. } => {
                let answer = client.classify_cloud(points).map_err(call_failure)?.value;
                Ok((answer.fit, answer.classification))
            }
        }
    }

    /// The model: the prior it started from, its current p and its counts.
    pub fn model(&mut self) -> Result<ModelView, Failure> {
        match self {
            Backend::Offline { planner, learned, .. } => Ok(ModelView {
                learned: learned.clone(),
                ..ModelView::of(planner)
            }),
            Backend::Daemon { client, local } => {
                let m = client.model().map_err(call_failure)?.value;
                if m.source.catalog_fingerprint != local.catalog_fingerprint()
                    || m.size().objects != local.objects().object_count()
                {
                    return Err(Failure::other(
                        "the daemon's model is for other grasp types or object classes",
                    ));
                }
                let mut demonstrations = Vec::with_capacity(m.size().objects);
                let mut policy_prior_weight = inhand_policies::DEFAULT_POLICY_PRIOR_WEIGHT;
                for object in m.catalog.objects.iter().map(|o| o.id) {
                    let d = client.demonstrations(object).map_err(call_failure)?.value;
                    policy_prior_weight = d.policy_prior_weight;
                    demonstrations.push(d.counts);
                }
                Ok(ModelView::of_export(&m, demonstrations, policy_prior_weight))
            }
        }
    }

    /// Reports an outcome; returns the first generation that includes it.
    pub fn report(&mut self, reported: inhand_schemas::ReportedOutcome) -> Result<u64, Failure> {
        match self {
            Backend::Offline { .. } => Err(Failure::input(
                "report needs the daemon: an offline model is rebuilt from the prior on every run",
            )),
            Backend::Daemon { client, .. } => Ok(match reported {
                inhand_schemas::ReportedOutcome {
                    outcome,
                    actions,
                    poses: Some((from_pose, to_pose)),
                } => client.report_posed(outcome, from_pose, to_pose, actions),
                inhand_schemas::ReportedOutcome {
                    outcome,
                    actions: None,
                    ..
                } => client.report(outcome),
                inhand_schemas::ReportedOutcome {
                    outcome,
                    actions: Some(actions),
                    ..
                } => client.report_actions(outcome, actions),
            }
            .map_err(call_failure)?
            .generation),
        }
    }

    /// Reports a demonstration; returns the first generation that includes it.
    pub fn demonstrate(
        &mut self,
        object: inhand_policies::ObjectId,
        sequence: &[GraspId],
    ) -> Result<u64, Failure> {
        // Checked here first so a bad sequence is named in words, in either mode.
        self.local()
            .check_demonstration(object, sequence)
            .map_err(|e| Failure::input(format!("--sequence: {e}")).about("sequence"))?;
        match self {
            Backend::Offline { .. } => Err(Failure::input(
                "demonstrate needs the daemon: an offline model is rebuilt on every run and keeps nothing",
            )),
            Backend::Daemon { client, .. } => Ok(client
                .demonstrate(object, sequence)
                .map_err(call_failure)?
                .generation),
        }
    }

    /// The daemon's statistics and current generation.
    pub fn stats(&mut self) -> Result<(u64, WireStatsResponse), Failure> {
        let client = self.daemon("stats are the daemon's")?;
        let answer = client.stats().map_err(call_failure)?;
        Ok((answer.generation, answer.value))
    }

    /// The other robots whose counts the daemon holds.
    pub fn imports(&mut self) -> Result<Vec<ImportedOrigin>, Failure> {
        let client = self.daemon("imports are the daemon's")?;
        Ok(client.imports().map_err(call_failure)?.value.origins().to_vec())
    }

    /// The fleet as the bridge beside the daemon sees it.
    pub fn fleet(&mut self) -> Result<Vec<FleetPeer>, Failure> {
        let client = self.daemon("the fleet is what the bridge beside the daemon sees")?;
        Ok(client.fleet().map_err(call_failure)?.value)
    }

    /// The daemon connection, for what only the daemon knows (`why`: what says so).
    fn daemon(&mut self, why: &str) -> Result<&mut Client, Failure> {
        match self {
            Backend::Offline { .. } => Err(Failure::input(format!("{why}: run without --offline"))),
            Backend::Daemon { client, .. } => Ok(client),
        }
    }
}

/// Reads a state directory (read-only, not while a daemon owns it) into `planner`.
fn load_state(dir: &Path, planner: &mut Planner) -> Result<Learned, Failure> {
    let at = |e: &dyn std::fmt::Display| Failure::state(format!("--state-dir {}: {e}", dir.display()));
    let (dir, origin) = inhand_state::StateDir::open_read_only(dir).map_err(|e| at(&e))?;
    let (ledger, _) = inhand_state::recover(
        &dir,
        planner.catalog_fingerprint(),
        inhand_state::RecoverMode::ReadOnly,
    )
    .map_err(|e| at(&e))?;
    inhand_state::replay_objects(&ledger.objects, planner, inhand_schemas::MAX_OBJECTS)
        .map_err(|e| at(&e))?;
    planner
        .add_observed_sequences(&ledger.observed_by_sequence())
        .map_err(|(i, e)| at(&format!("entry {i}: {e}")))?;
    planner
        .add_demonstrated(&ledger.demonstrations.demonstrated())
        .map_err(|(i, e)| at(&format!("demonstration entry {i}: {e}")))?;
    let all_rotations = ledger.rotations();
    Ok(Learned {
        origin,
        last_sequence: ledger.last_seq,
        own: std::sync::Arc::unwrap_or_clone(ledger.own),
        all_rotations,
        rotations: ledger.own_rotations,
        sequences: ledger.own_sequences,
    })
}

/// The augmented model of `object` from the offline planner, with the rotation trials
/// a state directory holds (those whose pose classes the shipped file names).
fn offline_posed_model(
    planner: &Planner,
    learned: Option<&Learned>,
    hand: &HandProfile,
    poses: &PoseCatalog,
    object: inhand_policies::ObjectId,
) -> PosedModel {
    let mut model = PosedModel::build(planner, object, poses.of(object), hand);
    if let Some(learned) = learned {
        for (o, rotation, tally) in learned.all_rotations.resolve(poses).0 {
            if o == object {
                // Checked when logged, against these pose classes.
                let _ = model.add_rotation_trials(rotation, tally.attempts, tally.successes);
            }
        }
    }
    model
}

/// A posed sequence the daemon at `prefix` sent, as this process prints it; refused
/// when the daemon numbers the object's pose classes otherwise than this inhand (a
/// `poses_file` of its own), since the names printed would not be its.
fn posed_plan_of(
    route: &inhand_client::prelude::PosedRoute,
    request: &PosedRequest<'_>,
    prefix: &str,
    local: &Planner,
) -> Result<PosedPlan, Failure> {
    let known = PoseCatalog::shipped(local.objects())
        .of(request.grasps.object)
        .len();
    if route.pose_classes() != known {
        return Err(Failure::unreachable(format!(
            "the daemon at prefix '{prefix}' serves {} pose classes for this object, this inhand knows {known} \
             (policies/data/poses.toml): the daemon has a poses_file of its own",
            route.pose_classes()
        )));
    }
    Ok(PosedPlan {
        step_p: route.step_probabilities().to_vec(),
        actions: route.step_actions().to_vec(),
        probability: route.probability(),
        states: route.states().collect(),
    })
}
