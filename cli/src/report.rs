//! JSON documents printed by `inhand --json`: one function per command, so the field
//! names of the contract live in one place. The same functions serve offline and
//! daemon answers.

use inhand_policies::{
    Candidate, CategoryProbabilities, DemonstrationCounts, ExpertTable, GraspId, KeyGraspScore,
    ObjectCatalog, ObjectId, Observed, Plan, Planner, PlannerConfig, Taxonomy,
};
use inhand_schemas::{StatsResponse, kind, status};
use serde_json::{Map, Value, json};

/// A plan's grasp ids.
pub fn grasp_ids(plan: &Plan) -> Vec<u8> {
    plan.states()
        .iter()
        .map(|&s| GraspId::from_index(usize::from(s)).0)
        .collect()
}

/// `{"sequence": [...], "probability": p}` of one alternative.
pub fn alternative(plan: &Plan) -> Value {
    json!({"sequence": grasp_ids(plan), "probability": plan.probability()})
}

fn slug(objects: &ObjectCatalog, object: ObjectId) -> &str {
    objects.class(object).map(|c| c.slug.as_str()).unwrap_or("")
}

/// The `plan` document.
pub fn plan(
    objects: &ObjectCatalog,
    object: ObjectId,
    from: GraspId,
    to: GraspId,
    plan: &Plan,
    alternatives: Option<&[Plan]>,
) -> Value {
    let sequence = grasp_ids(plan);
    let steps: Vec<Value> = sequence
        .windows(2)
        .zip(plan.step_probabilities())
        .map(|(w, p)| json!({"from": w[0], "to": w[1], "p": p}))
        .collect();
    let mut doc = json!({
        "object": slug(objects, object),
        "from": from.0,
        "to": to.0,
        "probability": plan.probability(),
        "sequence": sequence,
        "steps": steps,
    });
    if let Some(alternatives) = alternatives {
        doc["alternatives"] = alternatives.iter().map(alternative).collect();
    }
    doc
}

/// One ranked candidate, from either backend.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RankRow {
    /// The candidate as given.
    pub candidate: Candidate,
    /// Task relevance.
    pub relevance: f64,
    /// Passed the threshold.
    pub selected: bool,
    /// The merged score.
    pub score: f64,
    /// The sequence to the task grasp.
    pub plan: Plan,
}

impl From<&inhand_policies::RankedCandidate> for RankRow {
    fn from(r: &inhand_policies::RankedCandidate) -> RankRow {
        RankRow {
            candidate: r.candidate,
            relevance: r.relevance,
            selected: r.selected,
            score: r.score,
            plan: r.plan,
        }
    }
}

impl From<&inhand_client::Ranked> for RankRow {
    fn from(r: &inhand_client::Ranked) -> RankRow {
        RankRow {
            candidate: r.candidate,
            relevance: r.relevance,
            selected: r.selected,
            score: r.score,
            plan: r.plan,
        }
    }
}

/// The `rank` document.
pub fn rank(
    objects: &ObjectCatalog,
    object: ObjectId,
    task: GraspId,
    method: &str,
    ranked: &[RankRow],
) -> Value {
    let entries: Vec<Value> = ranked
        .iter()
        .map(|r| {
            let mut entry = json!({
                "grasp": r.candidate.grasp.0,
                "quality": r.candidate.quality,
                "relevance": r.relevance,
                "sequence": grasp_ids(&r.plan),
                "selected": r.selected,
                "score": r.score,
            });
            if let Some(id) = r.candidate.id {
                entry["id"] = json!(id);
            }
            entry
        })
        .collect();
    json!({"object": slug(objects, object), "task": task.0, "method": method, "ranked": entries})
}

/// The `classify` document.
pub fn classify(objects: &ObjectCatalog, class: ObjectId, posterior: &[f64]) -> Value {
    let mut map = Map::new();
    for (c, p) in objects.classes().iter().zip(posterior) {
        map.insert(c.slug.clone(), json!(p));
    }
    json!({"class": slug(objects, class), "posterior": map})
}

/// How the key-grasp frequency is computed, printed with the figures.
pub const FREQUENCY_METHOD: &str = "exact stationary distribution of the random walk choosing the next \
grasp in proportion to p (the seed sampled 10,000 steps); for a symmetric prior it is proportional to linkability";

/// The `key-grasps` document.
pub fn key_grasps(taxonomy: &Taxonomy, ranking: &[KeyGraspScore]) -> Value {
    let entries: Vec<Value> = ranking
        .iter()
        .map(|s| {
            let g = GraspId::from_index(s.state);
            json!({
                "grasp": g.0,
                "name": taxonomy.grasp(g).map(|g| g.name.as_str()).unwrap_or(""),
                "linkability": s.linkability,
                "frequency": s.frequency,
                "score": s.score,
            })
        })
        .collect();
    json!({"ranking": entries, "frequency_method": FREQUENCY_METHOD})
}

/// A model as either backend has it: the prior it started from and its current p.
#[derive(Debug, Clone, PartialEq)]
pub struct ModelView {
    /// The default horizon.
    pub horizon: usize,
    /// ha.
    pub prior_weight: f64,
    /// The expert table.
    pub table: ExpertTable,
    /// p of the table's categories.
    pub probabilities: CategoryProbabilities,
    /// Per object, row-major n x n.
    pub p: Vec<Vec<f64>>,
    /// Per object, observed (attempts, successes), row-major n x n.
    pub observed: Vec<Vec<(u64, u64)>>,
    /// The model's fingerprint.
    pub fingerprint: u64,
    /// Where the counts come from, when the model has a state directory behind it.
    pub learned: Option<Learned>,
    /// h of eq. 4.23: the weight of the policy demonstrations update.
    pub policy_prior_weight: f64,
    /// Per object, the demonstrated choices.
    pub demonstrations: Vec<DemonstrationCounts>,
}

/// A robot's identity and its own counts, for portable exports.
#[derive(Debug, Clone, PartialEq)]
pub struct Learned {
    /// The robot's origin id.
    pub origin: u128,
    /// The last sequence number of its log.
    pub last_sequence: u64,
    /// Its own counts per object, row-major n x n (attempts, successes).
    pub own: Vec<Vec<(u64, u64)>>,
}

impl ModelView {
    /// The model of an in-process planner.
    pub fn of(planner: &inhand_policies::Planner) -> ModelView {
        let n = planner.taxonomy().len();
        let model = planner.model();
        let objects = planner.objects().len();
        ModelView {
            horizon: planner.horizon(),
            prior_weight: model.prior_weight(),
            table: planner.prior_table().clone(),
            probabilities: planner.config().probabilities,
            p: (0..objects)
                .map(|m| model.matrix(ObjectId(m as u8)).unwrap_or(&[]).to_vec())
                .collect(),
            observed: (0..objects)
                .map(|m| {
                    (0..n * n)
                        .map(|k| {
                            model.observed(
                                ObjectId(m as u8),
                                GraspId::from_index(k / n),
                                GraspId::from_index(k % n),
                            )
                        })
                        .collect()
                })
                .collect(),
            fingerprint: model.fingerprint(),
            learned: None,
            policy_prior_weight: planner.config().policy_prior_weight,
            demonstrations: (0..objects)
                .map(|m| {
                    planner
                        .demonstrations(ObjectId(m as u8))
                        .cloned()
                        .unwrap_or_else(|| DemonstrationCounts::new(n))
                })
                .collect(),
        }
    }

    /// A planner with this model: the prior, every observed count and every
    /// demonstration (for posteriors, entropies and walks computed client-side).
    pub fn planner(&self, taxonomy: &Taxonomy, objects: &ObjectCatalog) -> Result<Planner, String> {
        let mut planner = Planner::new(
            taxonomy.clone(),
            objects.clone(),
            self.table.clone(),
            PlannerConfig {
                horizon: self.horizon,
                prior_weight: self.prior_weight,
                probabilities: self.probabilities,
                policy_prior_weight: self.policy_prior_weight,
            },
        )
        .map_err(|e| e.to_string())?;
        let n = taxonomy.len();
        let mut observed = Vec::new();
        let mut demonstrated = Vec::new();
        for (m, (cells, demos)) in self.observed.iter().zip(&self.demonstrations).enumerate() {
            let object = ObjectId(m as u8);
            observed.extend(
                cells
                    .iter()
                    .enumerate()
                    .filter(|(_, (a, _))| *a > 0)
                    .map(|(k, &(a, s))| Observed {
                        object,
                        from: GraspId::from_index(k / n),
                        to: GraspId::from_index(k % n),
                        attempts: a,
                        successes: s,
                    }),
            );
            demonstrated.extend(demos.counted(object));
        }
        planner
            .add_observed(&observed)
            .map_err(|(i, e)| format!("observed entry {i}: {e}"))?;
        planner
            .add_demonstrated(&demonstrated)
            .map_err(|(i, e)| format!("demonstration entry {i}: {e}"))?;
        Ok(planner)
    }

    /// The object-independent prior as a row-major matrix (diagonal 1).
    pub fn prior_matrix(&self) -> Vec<f64> {
        let n = self.table.len();
        (0..n * n)
            .map(|k| {
                if k / n == k % n {
                    1.0
                } else {
                    self.probabilities.of(self
                        .table
                        .get(GraspId::from_index(k / n), GraspId::from_index(k % n)))
                }
            })
            .collect()
    }
}

/// The `export-model` document: row i / column j = p(grasp i+1 -> grasp j+1), diagonal 1.
pub fn export_model(taxonomy: &Taxonomy, objects: &ObjectCatalog, model: &ModelView) -> Value {
    let n = taxonomy.len();
    let grasps: Vec<Value> = taxonomy
        .grasps()
        .iter()
        .map(|g| json!({"id": g.id.0, "name": g.name}))
        .collect();
    let classes: Vec<Value> = objects
        .classes()
        .iter()
        .map(|c| json!({"name": c.slug, "members": c.members}))
        .collect();
    let mut p = Map::new();
    for (class, matrix) in objects.classes().iter().zip(&model.p) {
        let rows: Vec<Value> = matrix.chunks(n).map(|row| json!(row)).collect();
        p.insert(class.slug.clone(), Value::Array(rows));
    }
    let mut doc = json!({"horizon": model.horizon, "grasps": grasps, "objects": classes, "p": p,
                         "prior_weight": model.prior_weight});
    let mut observed = Map::new();
    if let Some(learned) = &model.learned {
        for (class, counts) in objects.classes().iter().zip(&learned.own) {
            let entries: Vec<Value> = counts
                .iter()
                .enumerate()
                .filter(|(_, (a, _))| *a > 0)
                .map(|(k, (a, s))| json!({"from": k / n + 1, "to": k % n + 1, "attempts": a, "successes": s}))
                .collect();
            if !entries.is_empty() {
                observed.insert(class.slug.clone(), Value::Array(entries));
            }
        }
        doc["origin"] = json!(format!("{:032x}", learned.origin));
        doc["sequence"] = json!({"first": 1, "last": learned.last_sequence});
    }
    doc["observed"] = Value::Object(observed);
    // Human demonstrations, as choice counts (not read by `inhandd --import`, which
    // merges other robots' trials).
    let mut demonstrations = Map::new();
    for (class, counts) in objects.classes().iter().zip(&model.demonstrations) {
        let entries: Vec<Value> = counts
            .entries()
            .map(|(state, task, action, count)| {
                json!({"state": state + 1, "task": task + 1, "action": action + 1, "count": count})
            })
            .collect();
        if !entries.is_empty() {
            demonstrations.insert(class.slug.clone(), Value::Array(entries));
        }
    }
    doc["demonstrations"] = Value::Object(demonstrations);
    doc["policy_prior_weight"] = json!(model.policy_prior_weight);
    doc
}

/// The `stats` document.
pub fn stats(generation: u64, s: &StatsResponse) -> Value {
    let mut requests = Map::new();
    let mut latency = Map::new();
    for k in 0..kind::COUNT {
        let mut by_status = Map::new();
        for (code, count) in s.requests[k].iter().enumerate() {
            by_status.insert(status::name(code as u32).to_string(), json!(count));
        }
        requests.insert(kind::name(k as u32).to_string(), Value::Object(by_status));
        let l = s.latency[k];
        let us = |ns: u64| ns as f64 / 1000.0;
        latency.insert(
            kind::name(k as u32).to_string(),
            json!({"p50_us": us(l.p50_ns), "p90_us": us(l.p90_ns), "p99_us": us(l.p99_ns),
                   "p999_us": us(l.p999_ns), "max_us": us(l.max_ns)}),
        );
    }
    let mode = match s.serving_mode {
        inhand_schemas::serving_mode::SPIN => "spin",
        inhand_schemas::serving_mode::EVENT => "event",
        _ => "adaptive",
    };
    json!({
        "generation": generation,
        "uptime_s": s.uptime_ns as f64 / 1e9,
        "pid": s.pid,
        "serving_mode": mode,
        "requests": requests,
        "latency": latency,
        "events_folded": s.events_folded,
        "last_sequence": s.last_sequence,
        "queue_depth": s.queue_depth,
        "queue_capacity": s.queue_capacity,
        "model_fingerprint": format!("{:016x}", s.model_fingerprint),
        "horizon": s.horizon,
        "objects": s.object_count,
        "prior_weight": s.prior_weight,
        "hot_path_allocations": s.hot_path_allocations,
        "transport_allocations": s.transport_allocations,
    })
}
