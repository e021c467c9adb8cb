//! JSON documents printed by `inhand --json`: one function per command, so the field
//! names of the contract live in one place. The same functions serve offline and
//! daemon answers.

use indexmap::IndexMap;
use inhand_policies::{
    Candidate, CategoryProbabilities, DemonstrationCounts, ExpertTable, GraspId, KeyGraspScore,
    ObjectCatalog, ObjectId, Plan, Planner, PlannerConfig, Taxonomy,
};
use inhand_schemas::{StatsResponse, kind, status};
use inhand_state::{ChoiceEntry, GraspName, ModelDocument, ObjectName, ObservedEntry, SequenceRange};
use serde_json::{Map, Value, json};

/// A plan's grasp ids.
pub fn grasp_ids(plan: &Plan) -> Vec<u8> {
    plan.grasps().map(GraspId::get).collect()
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
        "from": from.get(),
        "to": to.get(),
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
                "grasp": r.candidate.grasp.get(),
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
    json!({"object": slug(objects, object), "task": task.get(), "method": method, "ranked": entries})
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
        .filter_map(|s| {
            let g = GraspId::from_index(s.state)?;
            Some(json!({
                "grasp": g.get(),
                "name": taxonomy.grasp(g).map(|g| g.name.as_str()).unwrap_or(""),
                "linkability": s.linkability,
                "frequency": s.frequency,
                "score": s.score,
            }))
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
    /// Every observed count (own and imported).
    pub observed: inhand_state::Counts,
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
    pub origin: inhand_state::Origin,
    /// The last sequence number of its log.
    pub last_sequence: u64,
    /// Its own trial counts.
    pub own: inhand_state::Counts,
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
            observed: observed_counts(planner),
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
        let mut demonstrated = Vec::new();
        for (m, demos) in self.demonstrations.iter().enumerate() {
            demonstrated.extend(demos.counted(ObjectId(m as u8)));
        }
        planner
            .add_observed(&self.observed.observed())
            .map_err(|(i, e)| format!("observed entry {i}: {e}"))?;
        planner
            .add_demonstrated(&demonstrated)
            .map_err(|(i, e)| format!("demonstration entry {i}: {e}"))?;
        Ok(planner)
    }

    /// The object-independent prior as a row-major matrix (diagonal 1).
    pub fn prior_matrix(&self) -> Vec<f64> {
        let n = self.table.len();
        let grasps: Vec<GraspId> = GraspId::all().take(n).collect();
        let mut p = vec![0.0; n * n];
        for &a in &grasps {
            for &b in &grasps {
                p[a.index() * n + b.index()] = if a == b {
                    1.0
                } else {
                    self.probabilities.of(self.table.get(a, b))
                };
            }
        }
        p
    }
}

/// Every count a planner's model holds, own and imported.
fn observed_counts(planner: &Planner) -> inhand_state::Counts {
    let mut counts = inhand_state::Counts::default();
    let model = planner.model();
    for object in (0..planner.objects().len()).map(|m| ObjectId(m as u8)) {
        for from in planner.taxonomy().grasps().iter().map(|g| g.id) {
            for to in planner.taxonomy().grasps().iter().map(|g| g.id) {
                let (attempts, successes) = model.observed(object, from, to);
                if attempts > 0 {
                    let transition = inhand_state::Transition { object, from, to };
                    counts.add(transition, inhand_state::Tally { attempts, successes });
                }
            }
        }
    }
    counts
}

/// The `export-model` document: row i / column j = p(grasp i+1 -> grasp j+1), diagonal 1.
pub fn export_model(taxonomy: &Taxonomy, objects: &ObjectCatalog, model: &ModelView) -> ModelDocument {
    let n = taxonomy.len();
    let slug = |object: ObjectId| objects.class(object).map(|c| c.slug.clone()).unwrap_or_default();
    let mut observed: IndexMap<String, Vec<ObservedEntry>> = IndexMap::new();
    if let Some(learned) = &model.learned {
        for (t, tally) in learned.own.iter().filter(|(_, c)| c.attempts > 0) {
            observed.entry(slug(t.object)).or_default().push(ObservedEntry {
                from: u64::from(t.from.get()),
                to: u64::from(t.to.get()),
                attempts: tally.attempts,
                successes: tally.successes,
            });
        }
        // Class order, as the classes are listed.
        observed.sort_by_cached_key(|class, _| objects.classes().iter().position(|c| &c.slug == class));
    }
    let mut demonstrations: IndexMap<String, Vec<ChoiceEntry>> = IndexMap::new();
    for (class, counts) in objects.classes().iter().zip(&model.demonstrations) {
        let entries: Vec<ChoiceEntry> = counts
            .entries()
            .map(|(state, task, action, count)| ChoiceEntry {
                state: state as u64 + 1,
                task: task as u64 + 1,
                action: action as u64 + 1,
                count,
            })
            .collect();
        if !entries.is_empty() {
            demonstrations.insert(class.slug.clone(), entries);
        }
    }
    ModelDocument {
        horizon: model.horizon,
        grasps: taxonomy
            .grasps()
            .iter()
            .map(|g| GraspName {
                id: u64::from(g.id.get()),
                name: g.name.clone(),
            })
            .collect(),
        objects: objects
            .classes()
            .iter()
            .map(|c| ObjectName {
                name: c.slug.clone(),
                members: c.members.clone(),
            })
            .collect(),
        p: objects
            .classes()
            .iter()
            .zip(&model.p)
            .map(|(class, matrix)| {
                (
                    class.slug.clone(),
                    matrix.chunks(n).map(<[f64]>::to_vec).collect(),
                )
            })
            .collect(),
        prior_weight: model.prior_weight,
        origin: model.learned.as_ref().map(|l| l.origin.to_string()),
        sequence: model.learned.as_ref().map(|l| SequenceRange {
            first: 1,
            last: l.last_sequence,
        }),
        observed,
        demonstrations,
        policy_prior_weight: model.policy_prior_weight,
    }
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
