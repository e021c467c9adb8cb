//! `inhand plan`: the most likely grasp sequence (with constraints, alternatives, or
//! the demonstrated policy), one query or a batch of JSON lines.

use super::{arrows, grasp_ids, grasp_label, object_name};
use crate::args::{PlanArgs, PolicyChoice, parse_grasp, parse_object};
use crate::backend::Backend;
use crate::output::Failure;
use inhand_policies::{ActionLibrary, GraspId, MAX_ALTERNATIVES, MAX_HORIZON, ObjectId, Plan, PlanRequest};
use serde::{Deserialize, Serialize};
use std::fmt;
use std::io::{BufRead, Write};

/// A plan and, when asked, its alternatives.
#[derive(Debug, Clone, PartialEq)]
pub struct PlanAnswer {
    object: ObjectId,
    from: GraspId,
    to: GraspId,
    plan: Plan,
    alternatives: Option<Vec<Plan>>,
    policy: PolicyChoice,
    /// The horizon the plan was looked for within (for "unreachable within N").
    horizon: usize,
}

#[derive(Serialize)]
struct Step {
    from: u8,
    to: u8,
    p: f64,
    /// The action sequence to execute (empty where the hand offers none).
    actions: Vec<String>,
}

#[derive(Serialize)]
struct Alternative {
    sequence: Vec<u8>,
    probability: f64,
}

#[derive(Serialize)]
struct PlanDocument<'a> {
    object: String,
    from: GraspId,
    to: GraspId,
    probability: f64,
    sequence: Vec<u8>,
    steps: Vec<Step>,
    alternatives: Option<Vec<Alternative>>,
    policy: &'a str,
}

impl Serialize for PlanAnswer {
    fn serialize<S: serde::Serializer>(&self, serializer: S) -> Result<S::Ok, S::Error> {
        let sequence = grasp_ids(&self.plan);
        let library = ActionLibrary::shipped();
        let steps = sequence
            .windows(2)
            .zip(self.plan.steps())
            .map(|(w, step)| Step {
                from: w[0],
                to: w[1],
                p: step.probability(),
                actions: library.names(step.actions()).collect(),
            })
            .collect();
        PlanDocument {
            object: object_name(self.object),
            from: self.from,
            to: self.to,
            probability: self.plan.probability(),
            sequence,
            steps,
            alternatives: self.alternatives.as_ref().map(|plans| {
                plans
                    .iter()
                    .map(|p| Alternative {
                        sequence: grasp_ids(p),
                        probability: p.probability(),
                    })
                    .collect()
            }),
            policy: self.policy.name(),
        }
        .serialize(serializer)
    }
}

impl fmt::Display for PlanAnswer {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        writeln!(
            f,
            "{}: {} -> {}",
            object_name(self.object),
            grasp_label(self.from),
            grasp_label(self.to)
        )?;
        if self.plan.is_unreachable() {
            return writeln!(
                f,
                "unreachable: no sequence with success probability above 0 within {} transitions",
                self.horizon
            );
        }
        let n = self.plan.transitions();
        writeln!(
            f,
            "success probability {:.4} in {n} transition{}",
            self.plan.probability(),
            if n == 1 { "" } else { "s" }
        )?;
        let grasps: Vec<GraspId> = self.plan.grasps().collect();
        let library = ActionLibrary::shipped();
        for (k, (w, step)) in grasps.windows(2).zip(self.plan.steps()).enumerate() {
            let actions = library.describe(step.actions());
            writeln!(
                f,
                "  {}. {:<26} -> {:<26} p = {:.3}  {}",
                k + 1,
                grasp_label(w[0]),
                grasp_label(w[1]),
                step.probability(),
                if actions.is_empty() {
                    "(no action sequence)"
                } else {
                    &actions
                }
            )?;
        }
        if let Some(alternatives) = &self.alternatives {
            writeln!(f, "alternatives:")?;
            for (k, a) in alternatives.iter().enumerate() {
                writeln!(f, "  {}. {:.4}  {}", k + 1, a.probability(), arrows(a))?;
            }
        }
        if self.policy == PolicyChoice::Demonstrated {
            writeln!(
                f,
                "(the demonstrated policy's walk; probabilities from the model)"
            )?;
        }
        Ok(())
    }
}

/// Plans one query.
fn answer(
    backend: &mut Backend,
    request: &PlanRequest<'_>,
    alternatives: Option<usize>,
    policy: PolicyChoice,
) -> Result<PlanAnswer, Failure> {
    let (plan, alternatives) = backend.plan(request, alternatives, policy.into())?;
    Ok(PlanAnswer {
        object: request.object,
        from: request.from,
        to: request.to,
        plan,
        alternatives,
        policy,
        horizon: request.horizon.unwrap_or(backend.local().horizon()),
    })
}

/// What `inhand plan` answers: a plan over grasps, or over posed states.
#[derive(Debug, Clone, PartialEq)]
pub enum PlanOutput {
    /// Grasps only.
    Plan(Box<PlanAnswer>),
    /// Some `GRASP@POSE`.
    Posed(super::posed::PosedAnswer),
}

impl Serialize for PlanOutput {
    fn serialize<S: serde::Serializer>(&self, serializer: S) -> Result<S::Ok, S::Error> {
        match self {
            PlanOutput::Plan(p) => p.serialize(serializer),
            PlanOutput::Posed(p) => p.serialize(serializer),
        }
    }
}

impl fmt::Display for PlanOutput {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            PlanOutput::Plan(p) => p.fmt(f),
            PlanOutput::Posed(p) => p.fmt(f),
        }
    }
}

/// `inhand plan --object O --from G[@POSE] --to G[@POSE] ...`.
pub fn run(args: &PlanArgs, backend: &mut Backend) -> Result<PlanOutput, Failure> {
    let missing = |flag: &str| Failure::input(format!("--{flag} is required")).about(flag);
    let object = args.object.ok_or_else(|| missing("object"))?;
    let from = args.from.clone().ok_or_else(|| missing("from"))?;
    let to = args.to.clone().ok_or_else(|| missing("to"))?;
    if from.pose.is_some() || to.pose.is_some() {
        return super::posed::run(args, object, &from, &to, backend).map(PlanOutput::Posed);
    }
    let request = PlanRequest {
        object,
        from: from.grasp,
        to: to.grasp,
        excluded: &args.exclude,
        avoided: &args.avoid,
        horizon: args.horizon.map(usize::from),
    };
    answer(backend, &request, args.alternatives.map(usize::from), args.policy)
        .map(|a| PlanOutput::Plan(Box::new(a)))
}

/// A grasp in a batch request: an id or a name.
#[derive(Deserialize)]
#[serde(untagged)]
enum GraspRef {
    Id(i64),
    Name(String),
}

impl GraspRef {
    fn resolve(&self, field: &str) -> Result<GraspId, Failure> {
        match self {
            GraspRef::Id(n) => parse_grasp(&n.to_string()),
            GraspRef::Name(s) => parse_grasp(s),
        }
        .map_err(|e| Failure::input(format!("{field}: {e}")).about(field))
    }
}

/// One line of `plan --batch`.
#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct BatchRequest {
    object: String,
    from: GraspRef,
    to: GraspRef,
    #[serde(default)]
    exclude: Vec<(GraspRef, GraspRef)>,
    #[serde(default)]
    avoid: Vec<GraspRef>,
    alternatives: Option<i64>,
    horizon: Option<i64>,
    #[serde(default)]
    policy: Option<String>,
}

/// One batch line's answer.
fn batch_line(backend: &mut Backend, line: &str) -> Result<PlanAnswer, Failure> {
    let request: BatchRequest =
        serde_json::from_str(line).map_err(|e| Failure::input(format!("bad request: {e}")))?;
    let object =
        parse_object(&request.object).map_err(|e| Failure::input(format!("object: {e}")).about("object"))?;
    let from = request.from.resolve("from")?;
    let to = request.to.resolve("to")?;
    let excluded = request
        .exclude
        .iter()
        .map(|(a, b)| Ok((a.resolve("exclude")?, b.resolve("exclude")?)))
        .collect::<Result<Vec<_>, Failure>>()?;
    let avoided = request
        .avoid
        .iter()
        .map(|g| g.resolve("avoid"))
        .collect::<Result<Vec<_>, Failure>>()?;
    let horizon = request
        .horizon
        .map(|h| {
            usize::try_from(h)
                .ok()
                .filter(|h| (1..=MAX_HORIZON).contains(h))
                .ok_or_else(|| {
                    Failure::input(format!("horizon: {h} is not in 1-{MAX_HORIZON}")).about("horizon")
                })
        })
        .transpose()?;
    let alternatives = request
        .alternatives
        .map(|k| {
            usize::try_from(k)
                .ok()
                .filter(|k| (1..=MAX_ALTERNATIVES).contains(k))
                .ok_or_else(|| {
                    Failure::input(format!("alternatives: {k} is not in 1-{MAX_ALTERNATIVES}"))
                        .about("alternatives")
                })
        })
        .transpose()?;
    let policy = match request.policy.as_deref() {
        None | Some("model") => PolicyChoice::Model,
        Some("demonstrated") => PolicyChoice::Demonstrated,
        Some(other) => {
            return Err(
                Failure::input(format!("policy: '{other}' is not model or demonstrated")).about("policy"),
            );
        }
    };
    let request = PlanRequest {
        object,
        from,
        to,
        excluded: &excluded,
        avoided: &avoided,
        horizon,
    };
    answer(backend, &request, alternatives, policy)
}

/// `inhand plan --batch`: one JSON request per stdin line, one JSON answer per stdout
/// line in the same order; a bad line answers its error document and the rest still
/// run. Returns 3 at the end if the daemon could not be reached for some line.
pub fn batch(backend: &mut Backend) -> Result<u8, Failure> {
    let stdin = std::io::stdin();
    let mut out = std::io::stdout().lock();
    let mut code = 0;
    for line in stdin.lock().lines() {
        let line = line.map_err(|e| Failure::other(format!("reading stdin: {e}")))?;
        let document = match batch_line(backend, &line) {
            Ok(answer) => crate::output::document(&answer)?,
            Err(failure) => {
                if failure.code == 3 {
                    code = 3;
                }
                failure.document()
            }
        };
        writeln!(out, "{document}").map_err(|e| Failure::other(format!("writing output: {e}")))?;
    }
    Ok(code)
}
