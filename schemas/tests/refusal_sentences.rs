//! The sentences a Rust client gives for each refusal, written to
//! `schemas/refusals.json` so another language's client can be held to the same words.
//!
//! Each case is a request in the Python client's terms (raw ids, floats as text so
//! NaN and infinities survive JSON), the rejection the daemon answers for it, and the
//! sentence `Call::refusal` rebuilds from the two. The Python package's tests replay
//! every case offline and against a real daemon. The file also carries the code
//! tables (status and field names) and the limits a client checks before sending.
//! Regenerate with `INHAND_BLESS_LAYOUT=1 cargo test -p inhand-schemas --test refusal_sentences`.

use std::path::Path;

use inhand_policies::{
    Candidate, CatalogSize, ClassId, FoldError, GraspId, HandProfile, MAX_ALTERNATIVES, MAX_AVOIDED,
    MAX_CANDIDATES, MAX_EXCLUDED, MAX_HORIZON, MergeMethod, ObjectId, Outcome, PlanRequest, Planner,
    PoseCatalog, PosedModels, RankRequest,
};
use inhand_schemas::{
    Call, ClassifyEndpoint, Cylinder, DemonstrationCall, DemonstrationEndpoint, MAX_PLAN_GRASPS,
    OutcomeEndpoint, PlanCall, PlanEndpoint, Policy, RankEndpoint, Rejection, ReportedOutcome, field, status,
};
use serde_json::{Value, json};

fn g(id: u8) -> GraspId {
    GraspId::new(id).unwrap()
}

fn f(x: f64) -> Value {
    json!(format!("{x:?}"))
}

fn rejection(r: Rejection) -> Value {
    json!({"status": r.status, "field": r.field, "index": r.index})
}

struct Cases {
    size: CatalogSize,
    cases: Vec<Value>,
}

impl Cases {
    fn push<E: Call>(&mut self, endpoint: &str, sent: Value, args: &E::Args<'_>, r: Rejection) {
        let sentence = E::refusal(args, r, self.size).to_string();
        self.cases.push(json!({
            "endpoint": endpoint, "sent": sent, "rejection": rejection(r), "sentence": sentence,
        }));
    }

    fn plan(&mut self, request: PlanRequest<'_>, alternatives: usize, r: Option<Rejection>) {
        let call = PlanCall {
            request,
            alternatives,
            policy: Policy::Model,
        };
        let r = r.unwrap_or_else(|| request.check(self.size, alternatives).unwrap_err().into());
        let sent = json!({
            "object": request.object.0,
            "from": request.from.get(),
            "to": request.to.get(),
            "excluded": request.excluded.iter().map(|(a, b)| [a.get(), b.get()]).collect::<Vec<_>>(),
            "avoided": request.avoided.iter().map(|a| a.get()).collect::<Vec<_>>(),
            "horizon": request.horizon.unwrap_or(0),
            "alternatives": alternatives,
        });
        self.push::<PlanEndpoint>("plan", sent, &call, r);
    }

    fn rank(&mut self, object: u32, task: u8, candidates: &[Candidate], method: MergeMethod) {
        let request = RankRequest {
            object: ObjectId(object),
            task: g(task),
            candidates,
            method,
        };
        let r = request.check(self.size).unwrap_err().into();
        let (name, parameter) = match method {
            MergeMethod::QualityFirst { threshold } => ("quality-first", threshold),
            MergeMethod::RelevanceFirst { threshold } => ("relevance-first", threshold),
            MergeMethod::Weighted { quality_weight } => ("weighted", quality_weight),
        };
        let sent = json!({
            "object": object, "task": task, "method": name, "parameter": f(parameter),
            "candidates": candidates.iter().map(|c| json!([c.grasp.get(), c.quality.map(f), c.id])).collect::<Vec<_>>(),
        });
        self.push::<RankEndpoint>("rank", sent, &request, r);
    }

    fn classify(&mut self, diameter_mm: f64, length_mm: f64) {
        let args = Cylinder {
            diameter_mm,
            length_mm,
        };
        let r = inhand_policies::check_cylinder(diameter_mm, length_mm)
            .unwrap_err()
            .into();
        self.push::<ClassifyEndpoint>(
            "classify",
            json!({"diameter": f(diameter_mm), "length": f(length_mm)}),
            &args,
            r,
        );
    }

    fn outcome(&mut self, planner: &Planner, object: u32, from: u8, to: u8, success: bool) {
        let o = Outcome {
            object: ObjectId(object),
            from: g(from),
            to: g(to),
            success,
        };
        // As the daemon judges: the planner's check, which knows what a class can hold.
        let r = planner.check_outcome(o).unwrap_err().into();
        let sent = json!({"object": object, "from": from, "to": to, "success": success});
        self.push::<OutcomeEndpoint>("outcome", sent, &o.into(), r);
    }

    /// An outcome naming pose classes (numbered from 1), refused as the daemon judges
    /// it: the client-side check, then the object's pose classes.
    fn posed_outcome(&mut self, planner: &Planner, object: u32, (from, to): (u8, u8), (a, b): (u16, u16)) {
        let o = Outcome {
            object: ObjectId(object),
            from: g(from),
            to: g(to),
            success: false,
        };
        let reported = ReportedOutcome {
            outcome: o,
            actions: None,
            poses: Some((usize::from(a) - 1, usize::from(b) - 1)),
        };
        let posed = PosedModels::build(
            planner,
            PoseCatalog::shipped(planner.objects()),
            HandProfile::default_hand(planner.taxonomy()),
        );
        let poses = posed.poses().of(o.object).len();
        let judged = match reported.rotation() {
            Some(rotation) => posed.check_rotation(&rotation),
            None => reported
                .check(self.size)
                .and_then(|()| planner.check_outcome(o))
                .and_then(|()| match usize::from(a) - 1 {
                    k if k >= poses => Err(FoldError::FromPose(k)),
                    _ => Ok(()),
                }),
        };
        let r = judged.unwrap_err().into();
        let sent =
            json!({"object": object, "from": from, "to": to, "success": false, "from_pose": a, "to_pose": b});
        self.push::<OutcomeEndpoint>("outcome", sent, &reported, r);
    }

    fn demonstration(&mut self, object: u32, grasps: &[u8], r: Option<Rejection>) {
        let sequence: Vec<GraspId> = grasps.iter().map(|&id| g(id)).collect();
        let call = DemonstrationCall {
            object: ObjectId(object),
            sequence: &sequence,
        };
        let r = r.unwrap_or_else(|| {
            inhand_policies::Demonstration::new(call.object, &sequence)
                .and_then(|d| d.check(self.size))
                .unwrap_err()
                .into()
        });
        self.push::<DemonstrationEndpoint>(
            "demonstration",
            json!({"object": object, "grasps": grasps}),
            &call,
            r,
        );
    }
}

/// A grasp of the taxonomy that `object`'s class cannot be held in.
fn not_held(planner: &Planner, object: u32) -> u8 {
    let class = &planner.objects().class_of(ObjectId(object)).unwrap();
    GraspId::all().find(|&id| !class.is_compatible(id)).unwrap().get()
}

fn cases() -> Vec<Value> {
    let planner = Planner::shipped();
    let size = planner.catalog_size();
    let mut c = Cases {
        size,
        cases: Vec::new(),
    };
    let new = |object: u32, from: u8, to: u8| PlanRequest::new(ObjectId(object), g(from), g(to));

    // Plan: each check in the order the planner looks.
    c.plan(new(19, 8, 15), 0, None);
    c.plan(new(200, 8, 15), 0, None);
    // 0 on the wire is "the planner's horizon", so only too long a horizon is refused.
    c.plan(
        PlanRequest {
            horizon: Some(MAX_HORIZON + 1),
            ..new(2, 8, 15)
        },
        0,
        None,
    );
    c.plan(new(2, 8, 15), MAX_ALTERNATIVES + 1, None);
    let many: Vec<(GraspId, GraspId)> = (0..=MAX_EXCLUDED)
        .map(|i| (g(1 + i as u8), g(2 + i as u8)))
        .collect();
    c.plan(
        PlanRequest {
            excluded: &many,
            ..new(2, 8, 15)
        },
        0,
        None,
    );
    let many: Vec<GraspId> = (0..=MAX_AVOIDED).map(|i| g(1 + i as u8)).collect();
    c.plan(
        PlanRequest {
            avoided: &many,
            ..new(2, 8, 15)
        },
        0,
        None,
    );
    let stay = [(g(6), g(22)), (g(4), g(4))];
    c.plan(
        PlanRequest {
            excluded: &stay,
            ..new(2, 8, 15)
        },
        0,
        None,
    );
    let task = [g(3), g(15)];
    c.plan(
        PlanRequest {
            avoided: &task,
            ..new(2, 8, 15)
        },
        2,
        None,
    );
    // About the contract, not the query: the bare rejection's words.
    c.plan(new(2, 8, 15), 0, Some(Rejection::invalid(field::VERSION, 0)));
    c.plan(
        new(2, 8, 15),
        0,
        Some(Rejection {
            status: status::UNSUPPORTED_VERSION,
            field: field::VERSION,
            index: 0,
        }),
    );
    c.plan(new(2, 8, 15), 0, Some(Rejection::invalid(field::RESERVED, 3)));

    // Rank.
    let cand = |grasp: u8, quality: Option<f64>, id: Option<u64>| Candidate {
        grasp: g(grasp),
        quality,
        id,
    };
    let qf = |threshold| MergeMethod::QualityFirst { threshold };
    let two = [cand(8, Some(0.5), Some(7)), cand(3, None, None)];
    c.rank(19, 15, &two, qf(0.5));
    c.rank(3, 15, &[], qf(0.5));
    let many: Vec<Candidate> = (0..=MAX_CANDIDATES)
        .map(|i| cand(1 + (i % 33) as u8, None, None))
        .collect();
    c.rank(3, 15, &many, qf(0.5));
    for q in [1.5, -0.25, f64::NAN, f64::INFINITY, 1e20, -1e-7] {
        c.rank(
            3,
            15,
            &[cand(8, Some(0.5), None), cand(3, Some(q), Some(11))],
            qf(0.5),
        );
    }
    c.rank(3, 15, &two, qf(2.0));
    c.rank(3, 15, &two, MergeMethod::RelevanceFirst { threshold: f64::NAN });
    c.rank(3, 15, &two, MergeMethod::Weighted { quality_weight: -1.0 });

    // Classify.
    for (d, l) in [
        (0.0, 100.0),
        (-5.0, 100.0),
        (f64::NAN, 100.0),
        (63.0, f64::INFINITY),
        (63.0, 10_000.5),
        (63.0, -0.0),
    ] {
        c.classify(d, l);
    }

    // Outcome: the catalog's checks, then what the class can hold.
    c.outcome(&planner, 19, 8, 15, true);
    c.outcome(&planner, 2, 6, 6, false);
    let (pen, orange) = (2u32, 6u32);
    c.outcome(&planner, orange, not_held(&planner, orange), 15, false);
    let held = planner
        .objects()
        .class_of(ObjectId(pen))
        .unwrap()
        .compatible_grasps()[0]
        .get();
    c.outcome(&planner, pen, held, not_held(&planner, pen), true);
    // With pose classes (the pen has 6; its tripod grasp, 14, turns it): a rotation to
    // the same class or outside them, in a grasp it cannot be held in; a grasp change
    // between two classes or in one it does not have.
    c.posed_outcome(&planner, pen, (14, 14), (1, 1));
    c.posed_outcome(&planner, pen, (14, 14), (1, 7));
    c.posed_outcome(&planner, pen, (14, 14), (9, 2));
    let unheld = not_held(&planner, pen);
    c.posed_outcome(&planner, pen, (unheld, unheld), (1, 2));
    c.posed_outcome(&planner, pen, (8, 6), (1, 2));
    c.posed_outcome(&planner, pen, (8, 6), (7, 7));

    // Demonstration.
    c.demonstration(19, &[8, 6, 15], None);
    c.demonstration(2, &[8], None);
    c.demonstration(2, &[8, 6, 6, 15], None);
    c.demonstration(2, &[8, 15, 6, 15], None);
    let bad = not_held(&planner, orange);
    let first = planner
        .objects()
        .class_of(ObjectId(orange))
        .unwrap()
        .compatible_grasps()[0]
        .get();
    c.demonstration(
        orange,
        &[first, bad, 15],
        Some(Rejection::invalid(field::GRASPS, 1)),
    );
    let long: Vec<u8> = (0..=MAX_PLAN_GRASPS).map(|i| 1 + (i % 33) as u8).collect();
    c.demonstration(2, &long, None);
    c.cases
}

/// Grasps and objects given as text: the id they resolve to, or the sentence refusing
/// them (the shipped catalog, as a daemon on its defaults serves it).
fn names() -> Vec<Value> {
    let planner = Planner::shipped();
    let grasps = [
        "8",
        " 9 ",
        "Tip Pinch",
        "tip-pinch",
        "PRISMATIC_2_FINGER",
        "0",
        "34",
        "40",
        "tip/pinch",
        "banana",
        "",
    ];
    let objects = [
        "pen",
        "Test Tube",
        "rubik's cube",
        "CAN",
        "12",
        "pen;",
        "spoon",
        "",
    ];
    let grasp = |t: &str| match planner.taxonomy().parse_grasp(t) {
        Ok(id) => json!({"kind": "grasp", "text": t, "id": id.get()}),
        Err(e) => json!({"kind": "grasp", "text": t, "sentence": e.to_string()}),
    };
    let object = |t: &str| match planner.objects().resolve(t) {
        Ok(id) => json!({"kind": "object", "text": t, "id": id.0}),
        Err(e) => json!({"kind": "object", "text": t, "sentence": e.to_string()}),
    };
    grasps
        .iter()
        .map(|t| grasp(t))
        .chain(objects.iter().map(|t| object(t)))
        .collect()
}

fn document() -> String {
    let codes = |count: usize, name: fn(u32) -> &'static str| -> Vec<&'static str> {
        (0..count as u32).map(name).collect()
    };
    let doc = json!({
        "status_names": codes(status::COUNT, status::name),
        "field_names": codes(field::COUNT, field::name),
        "limits": {
            "grasp_id_max": GraspId::MAX,
            "max_horizon": MAX_HORIZON,
            "max_alternatives": MAX_ALTERNATIVES,
            "max_excluded": MAX_EXCLUDED,
            "max_avoided": MAX_AVOIDED,
            "max_candidates": MAX_CANDIDATES,
            "max_plan_grasps": MAX_PLAN_GRASPS,
        },
        "cases": cases(),
        "names": names(),
        "action_names": inhand_policies::ActionLibrary::shipped()
            .actions()
            .iter()
            .map(|a| a.name.clone())
            .collect::<Vec<_>>(),
        "pose_classes": pose_classes(),
    });
    serde_json::to_string_pretty(&doc).unwrap() + "\n"
}

/// Per object class slug, its shipped pose classes in order (number k + 1 on the wire).
fn pose_classes() -> Value {
    let planner = Planner::shipped();
    let poses = PoseCatalog::shipped(planner.objects());
    let mut out = serde_json::Map::new();
    for (i, class) in planner.objects().classes().iter().enumerate() {
        out.insert(
            class.slug.clone(),
            json!(poses.of_class(ClassId(i as u8)).names()),
        );
    }
    Value::Object(out)
}

#[test]
fn refusals_json_matches_the_rust_client() {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("refusals.json");
    let doc = document();
    if std::env::var_os("INHAND_BLESS_LAYOUT").is_some() {
        std::fs::write(&path, &doc).unwrap();
        return;
    }
    let current = std::fs::read_to_string(&path).unwrap_or_default();
    assert!(
        current == doc,
        "schemas/refusals.json differs from the Rust client's sentences: run \
         `INHAND_BLESS_LAYOUT=1 cargo test -p inhand-schemas --test refusal_sentences` and review the diff"
    );
}

#[test]
fn every_case_is_a_refusal_in_the_cores_words_or_about_the_contract() {
    // A case whose sentence is the bare rejection must be one the core cannot give.
    let contract = "the daemon refused the request";
    let cases = cases();
    let core = cases
        .iter()
        .filter(|c| !c["sentence"].as_str().unwrap().starts_with(contract))
        .count();
    assert!(
        core >= cases.len() - 3,
        "only {core} of {} cases in the core's words",
        cases.len()
    );
}
