//! JSON documents printed by `inhand --json`: one function per command, so the field
//! names of the contract live in one place.

use inhand_policies::{GraspId, KeyGraspScore, ObjectId, Plan, Planner, RankedCandidate};
use serde_json::{Map, Value, json};

fn ids(planner: &Planner, plan: &Plan) -> Vec<u8> {
    planner.grasps(plan).iter().map(|g| g.0).collect()
}

/// `{"sequence": [...], "probability": p}` of one alternative.
pub fn alternative(planner: &Planner, plan: &Plan) -> Value {
    json!({"sequence": ids(planner, plan), "probability": plan.probability()})
}

/// The `plan` document.
pub fn plan(
    planner: &Planner,
    object: ObjectId,
    from: GraspId,
    to: GraspId,
    plan: &Plan,
    alternatives: Option<&[Plan]>,
) -> Value {
    let sequence = ids(planner, plan);
    let steps: Vec<Value> = sequence
        .windows(2)
        .zip(plan.step_probabilities())
        .map(|(w, p)| json!({"from": w[0], "to": w[1], "p": p}))
        .collect();
    let mut doc = json!({
        "object": planner.objects().class(object).map(|c| c.slug.as_str()).unwrap_or(""),
        "from": from.0,
        "to": to.0,
        "probability": plan.probability(),
        "sequence": sequence,
        "steps": steps,
    });
    if let Some(alternatives) = alternatives {
        doc["alternatives"] = alternatives.iter().map(|a| alternative(planner, a)).collect();
    }
    doc
}

/// The `rank` document.
pub fn rank(
    planner: &Planner,
    object: ObjectId,
    task: GraspId,
    method: &str,
    ranked: &[RankedCandidate],
) -> Value {
    let entries: Vec<Value> = ranked
        .iter()
        .map(|r| {
            let mut entry = json!({
                "grasp": r.candidate.grasp.0,
                "quality": r.candidate.quality,
                "relevance": r.relevance,
                "sequence": ids(planner, &r.plan),
                "selected": r.selected,
                "score": r.score,
            });
            if let Some(id) = r.candidate.id {
                entry["id"] = json!(id);
            }
            entry
        })
        .collect();
    json!({
        "object": planner.objects().class(object).map(|c| c.slug.as_str()).unwrap_or(""),
        "task": task.0,
        "method": method,
        "ranked": entries,
    })
}

/// The `classify` document.
pub fn classify(planner: &Planner, class: ObjectId, posterior: &[f64]) -> Value {
    let mut map = Map::new();
    for (c, p) in planner.objects().classes().iter().zip(posterior) {
        map.insert(c.slug.clone(), json!(p));
    }
    json!({
        "class": planner.objects().class(class).map(|c| c.slug.as_str()).unwrap_or(""),
        "posterior": map,
    })
}

/// How the key-grasp frequency is computed, printed with the figures.
pub const FREQUENCY_METHOD: &str = "exact stationary distribution of the random walk choosing the next \
grasp in proportion to p (the seed sampled 10,000 steps); for a symmetric prior it is proportional to linkability";

/// The `key-grasps` document.
pub fn key_grasps(planner: &Planner, ranking: &[KeyGraspScore]) -> Value {
    let entries: Vec<Value> = ranking
        .iter()
        .map(|s| {
            let g = GraspId::from_index(s.state);
            json!({
                "grasp": g.0,
                "name": planner.taxonomy().grasp(g).map(|g| g.name.as_str()).unwrap_or(""),
                "linkability": s.linkability,
                "frequency": s.frequency,
                "score": s.score,
            })
        })
        .collect();
    json!({"ranking": entries, "frequency_method": FREQUENCY_METHOD})
}

/// The `export-model` document: row i / column j = p(grasp i+1 -> grasp j+1), diagonal 1.
pub fn export_model(planner: &Planner) -> Value {
    let n = planner.taxonomy().len();
    let grasps: Vec<Value> = planner
        .taxonomy()
        .grasps()
        .iter()
        .map(|g| json!({"id": g.id.0, "name": g.name}))
        .collect();
    let objects: Vec<Value> = planner
        .objects()
        .classes()
        .iter()
        .map(|c| json!({"name": c.slug, "members": c.members}))
        .collect();
    let mut p = Map::new();
    for (m, class) in planner.objects().classes().iter().enumerate() {
        let matrix = planner.model().matrix(ObjectId(m as u8)).unwrap_or(&[]);
        let rows: Vec<Value> = matrix.chunks(n).map(|row| json!(row)).collect();
        p.insert(class.slug.clone(), Value::Array(rows));
    }
    json!({"horizon": planner.horizon(), "grasps": grasps, "objects": objects, "p": p})
}
