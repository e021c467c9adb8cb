//! Where answers come from: this process (`--offline`) or the daemon.

use crate::args::PolicyChoice;
use crate::report::{ModelView, RankRow};
pub use inhand_cli::output::Failure;
use inhand_client::{CallError, ConnectError, PlanQuery};
use inhand_policies::{
    Candidate, Category, ExpertTable, GraspId, MergeMethod, ObjectId, Outcome, Plan, PlanRequest, Planner,
    RankedCandidate,
};
use inhand_schemas::{GRASPS, StatsResponse, category};

/// Flat (attempts, successes) arrays of the wire's transition layout as counts.
fn counts_of(attempts: &[u32], successes: &[u32], objects: usize) -> inhand_state::Counts {
    let size = inhand_policies::CatalogSize {
        grasps: GRASPS,
        objects,
    };
    let mut counts = inhand_state::Counts::default();
    for (cell, (&a, &s)) in attempts
        .iter()
        .zip(successes)
        .enumerate()
        .filter(|(_, (a, _))| **a > 0)
    {
        if let Some((object, from, to)) = size.transition_at(cell) {
            let tally = inhand_state::Tally {
                attempts: u64::from(a),
                successes: u64::from(s),
            };
            counts.add(inhand_state::Transition { object, from, to }, tally);
        }
    }
    counts
}

fn call_failure(e: CallError) -> Failure {
    let code = match e {
        CallError::Timeout | CallError::Unavailable => 3,
        CallError::Rejected { .. } => 2,
        _ => 1,
    };
    Failure {
        code,
        message: e.to_string(),
    }
}

/// Answers from this process or from `inhandd`.
pub enum Backend {
    /// In-process (with what a state directory holds, if one was given).
    Offline(Planner, Option<crate::report::Learned>),
    /// The daemon, with the shipped catalog for names.
    Daemon {
        /// The connection (boxed: it holds the daemon's stats).
        client: Box<inhand_client::Planner>,
        /// Taxonomy and objects (checked equal to the daemon's by fingerprint).
        local: Planner,
    },
}

impl Backend {
    /// Connects to the daemon at `prefix`, checking it serves the same grasps and objects.
    pub fn connect(prefix: &str, timeout: std::time::Duration) -> Result<Backend, Failure> {
        let options = inhand_client::ClientOptions {
            timeout,
            ..Default::default()
        };
        let client = inhand_client::Planner::connect_with(prefix, options).map_err(|e| Failure {
            code: match e {
                ConnectError::Incompatible { .. } => 1,
                _ => 3,
            },
            message: e.to_string(),
        })?;
        let local = Planner::shipped();
        if client.daemon().catalog_fingerprint != local.catalog_fingerprint() {
            return Err(Failure::other(format!(
                "the daemon at prefix '{prefix}' serves other grasp types or object classes than this inhand"
            )));
        }
        Ok(Backend::Daemon {
            client: Box::new(client),
            local,
        })
    }

    /// Taxonomy and objects, for names.
    pub fn local(&self) -> &Planner {
        match self {
            Backend::Offline(p, _) => p,
            Backend::Daemon { local, .. } => local,
        }
    }

    /// The plan, and the alternatives when asked.
    pub fn plan(
        &mut self,
        request: &PlanRequest<'_>,
        alternatives: Option<usize>,
        policy: PolicyChoice,
    ) -> Result<(Plan, Option<Vec<Plan>>), Failure> {
        if policy == PolicyChoice::Demonstrated {
            if alternatives.is_some() {
                return Err(Failure::input(
                    "--alternatives ranks the model's sequences; the demonstrated policy gives one walk (use --policy model)",
                ));
            }
            let plan = match self {
                Backend::Offline(planner, _) => planner
                    .plan_demonstrated(request, &mut planner.scratch())
                    .map_err(|e| Failure::input(e.to_string()))?,
                Backend::Daemon { client, .. } => {
                    client.plan_demonstrated(request).map_err(call_failure)?.value
                }
            };
            return Ok((plan, None));
        }
        match self {
            Backend::Offline(planner, _) => {
                let mut scratch = planner.scratch();
                match alternatives {
                    None => Ok((
                        planner
                            .plan(request, &mut scratch)
                            .map_err(|e| Failure::input(e.to_string()))?,
                        None,
                    )),
                    Some(k) => {
                        let mut out = vec![Plan::UNREACHABLE; k];
                        let found = planner
                            .alternatives(request, k, &mut scratch, &mut out)
                            .map_err(|e| Failure::input(e.to_string()))?;
                        out.truncate(found);
                        Ok((out.first().copied().unwrap_or(Plan::UNREACHABLE), Some(out)))
                    }
                }
            }
            Backend::Daemon { client, .. } => {
                let query: &PlanQuery<'_> = request;
                match alternatives {
                    None => Ok((client.plan(query).map_err(call_failure)?.value, None)),
                    Some(k) => {
                        let answer = client.alternatives(query, k).map_err(call_failure)?;
                        let plans = answer.value.plans().to_vec();
                        Ok((plans.first().copied().unwrap_or(Plan::UNREACHABLE), Some(plans)))
                    }
                }
            }
        }
    }

    /// The ranking, best first.
    pub fn rank(
        &mut self,
        object: ObjectId,
        task: GraspId,
        candidates: &[Candidate],
        method: MergeMethod,
    ) -> Result<Vec<RankRow>, Failure> {
        match self {
            Backend::Offline(planner, _) => {
                let mut ranked = vec![RankedCandidate::EMPTY; candidates.len()];
                let n = planner
                    .rank(
                        &inhand_policies::RankRequest {
                            object,
                            task,
                            candidates,
                            method,
                        },
                        &mut ranked,
                    )
                    .map_err(|e| Failure::input(e.to_string()))?;
                Ok(ranked[..n].iter().map(RankRow::from).collect())
            }
            Backend::Daemon { client, .. } => {
                let answer = client
                    .rank(object, task, candidates, method)
                    .map_err(call_failure)?;
                Ok(answer.value.iter().map(RankRow::from).collect())
            }
        }
    }

    /// The class and the posterior.
    pub fn classify(&mut self, diameter_mm: f64, length_mm: f64) -> Result<(ObjectId, Vec<f64>), Failure> {
        match self {
            Backend::Offline(planner, _) => {
                let c = planner
                    .objects()
                    .classify(diameter_mm, length_mm)
                    .map_err(|e| Failure::input(e.to_string()))?;
                Ok((c.class, c.posterior[..c.count].to_vec()))
            }
            Backend::Daemon { client, .. } => {
                let c = client
                    .classify(diameter_mm, length_mm)
                    .map_err(call_failure)?
                    .value;
                Ok((c.class, c.posterior[..c.count].to_vec()))
            }
        }
    }

    /// The model: the prior it started from and its current p.
    pub fn model(&mut self) -> Result<ModelView, Failure> {
        match self {
            Backend::Offline(planner, learned) => Ok(ModelView {
                learned: learned.clone(),
                ..ModelView::of(planner)
            }),
            Backend::Daemon { client, local } => {
                let m = client.model().map_err(call_failure)?.value;
                if m.catalog_fingerprint != local.catalog_fingerprint() || m.objects != local.objects().len()
                {
                    return Err(Failure::other(
                        "the daemon's model is for other grasp types or object classes",
                    ));
                }
                let mut table = ExpertTable::all_impossible(GRASPS);
                for a in GraspId::all() {
                    for b in GraspId::all().filter(|b| b < &a) {
                        let c = match m.prior[a.index() * GRASPS + b.index()] {
                            category::SIMPLE => Category::Simple,
                            category::COMPLEX => Category::Complex,
                            _ => Category::Impossible,
                        };
                        table.set(a, b, c);
                    }
                }
                let cells = GRASPS * GRASPS;
                let mut demonstrations = Vec::with_capacity(m.objects);
                let mut policy_prior_weight = inhand_policies::DEFAULT_POLICY_PRIOR_WEIGHT;
                for o in 0..m.objects {
                    let d = client
                        .demonstrations(ObjectId(o as u8))
                        .map_err(call_failure)?
                        .value;
                    policy_prior_weight = d.policy_prior_weight;
                    demonstrations.push(d.counts);
                }
                Ok(ModelView {
                    policy_prior_weight,
                    demonstrations,
                    horizon: m.horizon,
                    prior_weight: m.prior_weight,
                    table,
                    probabilities: inhand_policies::CategoryProbabilities {
                        simple: m.simple_p,
                        complex: m.complex_p,
                    },
                    p: m.p.chunks(cells).map(<[f64]>::to_vec).collect(),
                    observed: counts_of(&m.attempts, &m.successes, m.objects),
                    fingerprint: m.model_fingerprint,
                    learned: Some(crate::report::Learned {
                        origin: inhand_state::Origin(m.origin),
                        last_sequence: m.last_sequence,
                        own: counts_of(&m.own_attempts, &m.own_successes, m.objects),
                    }),
                })
            }
        }
    }

    /// Reports an outcome; returns the first generation that includes it.
    pub fn report(&mut self, outcome: Outcome) -> Result<u64, Failure> {
        match self {
            Backend::Offline(..) => Err(Failure::input(
                "report needs the daemon: an offline model is rebuilt from the prior on every run",
            )),
            Backend::Daemon { client, .. } => Ok(client.report(outcome).map_err(call_failure)?.generation),
        }
    }

    /// Reports a demonstration; returns the first generation that includes it.
    pub fn demonstrate(&mut self, object: ObjectId, sequence: &[GraspId]) -> Result<u64, Failure> {
        // Checked here first so a bad sequence is named in words, in either mode.
        self.local()
            .check_demonstration(object, sequence)
            .map_err(|e| Failure::input(format!("--sequence: {e}")))?;
        match self {
            Backend::Offline(..) => Err(Failure::input(
                "demonstrate needs the daemon: an offline model is rebuilt on every run and keeps nothing",
            )),
            Backend::Daemon { client, .. } => Ok(client
                .demonstrate(object, sequence)
                .map_err(call_failure)?
                .generation),
        }
    }

    /// The daemon's statistics and current generation.
    pub fn stats(&mut self) -> Result<(u64, StatsResponse), Failure> {
        match self {
            Backend::Offline(..) => Err(Failure::input("stats are the daemon's: run without --offline")),
            Backend::Daemon { client, .. } => {
                let answer = client.stats().map_err(call_failure)?;
                Ok((answer.generation, answer.value))
            }
        }
    }
}
