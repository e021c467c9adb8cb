//! `inhand report`: an executed transition, for the daemon's learner.

use super::object_name;
use super::posed::pose_of;
use crate::args::{PosedGrasp, ReportArgs, parse_actions, parse_object, parse_posed_grasp};
use crate::backend::Backend;
use crate::output::Failure;
use inhand_policies::{ActionLibrary, ActionSequence, FoldError, GraspId, ObjectId, Outcome, PoseCatalog};
use inhand_schemas::ReportedOutcome;
use serde::{Deserialize, Serialize};
use std::fmt;

/// The acknowledgement, echoing what was reported.
#[derive(Debug, Clone, PartialEq, Eq, Serialize)]
pub struct Reported {
    accepted: bool,
    generation: u64,
    object: String,
    from: GraspId,
    to: GraspId,
    success: bool,
    actions: Option<Vec<String>>,
    /// The pose classes before and after, when named.
    from_pose: Option<String>,
    to_pose: Option<String>,
}

impl fmt::Display for Reported {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        writeln!(f, "accepted: folded into model generation {}", self.generation)
    }
}

/// One report, from the flags or a batch line.
#[derive(Debug, Clone)]
pub struct Report {
    object: ObjectId,
    from: PosedGrasp,
    to: PosedGrasp,
    success: bool,
    actions: Option<ActionSequence>,
}

/// `inhand report --object O --from A[@POSE] --to B[@POSE] (--success|--failure)
/// [--actions A,B]`.
pub fn run(args: &ReportArgs, backend: &mut Backend) -> Result<Reported, Failure> {
    // clap requires these unless --batch, which main sends to `batch`.
    let (Some(object), Some(from), Some(to)) = (args.object, args.from.clone(), args.to.clone()) else {
        return Err(Failure::input(
            "--object, --from and --to are required (or --batch)",
        ));
    };
    let report = Report {
        object,
        from,
        to,
        success: args.success,
        actions: args.actions,
    };
    submit(&report, backend)
}

/// One JSON line of `inhand report --batch`.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct BatchReport {
    object: String,
    from: GraspField,
    to: GraspField,
    success: bool,
    #[serde(default)]
    actions: Option<ActionsField>,
}

/// A grasp as a number (8) or a string ("8", "prismatic-2-finger", "14@along+").
#[derive(Debug, Deserialize)]
#[serde(untagged)]
enum GraspField {
    Id(u64),
    Text(String),
}

/// Actions as "a,b" or ["a", "b"].
#[derive(Debug, Deserialize)]
#[serde(untagged)]
enum ActionsField {
    Joined(String),
    List(Vec<String>),
}

fn batch_report(line: &str) -> Result<Report, Failure> {
    let request: BatchReport =
        serde_json::from_str(line).map_err(|e| Failure::input(format!("bad report: {e}")))?;
    let object =
        parse_object(&request.object).map_err(|e| Failure::input(format!("object: {e}")).about("object"))?;
    let grasp = |field: &GraspField, name: &str| {
        let text = match field {
            GraspField::Id(id) => id.to_string(),
            GraspField::Text(t) => t.clone(),
        };
        parse_posed_grasp(&text).map_err(|e| Failure::input(format!("{name}: {e}")).about(name))
    };
    let actions = request
        .actions
        .map(|a| {
            let joined = match a {
                ActionsField::Joined(s) => s,
                ActionsField::List(v) => v.join(","),
            };
            parse_actions(&joined).map_err(|e| Failure::input(format!("actions: {e}")).about("actions"))
        })
        .transpose()?;
    Ok(Report {
        object,
        from: grasp(&request.from, "from")?,
        to: grasp(&request.to, "to")?,
        success: request.success,
        actions,
    })
}

/// `inhand report --batch`: one JSON report per stdin line, one JSON answer per line
/// (the `--json` document of `inhand report`, or the refusal's), in order. Exit 3 if
/// the daemon could not be used for some line, else 0.
///
/// Through the daemon the lines go out on an outcome stream (`P/outcome-stream`):
/// batches of up to 64 while more input is already read, so a file of a million
/// trials costs a sync per batch, not per line; when the input pauses (a person
/// typing, a pipe waiting), what was read is sent and answered at once.
pub fn batch(backend: &mut Backend) -> Result<u8, Failure> {
    use std::io::{BufRead, Write};
    // Our own buffer, so a pause in the input (nothing buffered) can be seen.
    let mut input = std::io::BufReader::with_capacity(1 << 16, std::io::stdin());
    let mut out = std::io::stdout().lock();
    let mut write = |document: serde_json::Value| {
        writeln!(out, "{document}")
            .and_then(|_| out.flush())
            .map_err(|e| Failure::other(format!("writing output: {e}")))
    };
    let Backend::Daemon { client, local } = backend else {
        // Offline: each line is refused in words (report needs the daemon).
        let mut code = 0;
        for line in input.lines() {
            let line = line.map_err(|e| Failure::other(format!("reading stdin: {e}")))?;
            if line.trim().is_empty() {
                continue;
            }
            let document = match batch_report(&line).and_then(|r| submit(&r, backend)) {
                Ok(answer) => crate::output::document(&answer)?,
                Err(failure) => {
                    code = code.max(u8::from(failure.code == 3) * 3);
                    failure.document()
                }
            };
            write(document)?;
        }
        return Ok(code);
    };
    let mut stream = client
        .outcome_stream(inhand_client::StreamOptions::default())
        .map_err(|e| Failure::other(e.to_string()))?;
    // Answers in input order: a refusal at once, an outcome once its batch is acked.
    let mut waiting: std::collections::VecDeque<(Option<u64>, Result<Reported, serde_json::Value>)> =
        Default::default();
    let mut acks: std::collections::VecDeque<(u64, u64)> = Default::default();
    let mut line = String::new();
    loop {
        line.clear();
        let read = input
            .read_line(&mut line)
            .map_err(|e| Failure::other(format!("reading stdin: {e}")))?;
        if read > 0 && !line.trim().is_empty() {
            match batch_report(line.trim_end()).and_then(|r| check(&r, local)) {
                Ok((reported, answer)) => {
                    let seq = stream.send(reported).map_err(crate::backend::stream_failure)?;
                    waiting.push_back((Some(seq), Ok(answer)));
                }
                Err(failure) => waiting.push_back((None, Err(failure.document()))),
            }
        }
        // The input paused or ended: send what was read and wait for its answers.
        if read == 0 || input.buffer().is_empty() {
            stream.flush().map_err(crate::backend::stream_failure)?;
        } else {
            stream.poll().map_err(crate::backend::stream_failure)?;
        }
        while let Some(ack) = stream.take_ack() {
            acks.push_back(ack);
        }
        while let Some((seq, _)) = waiting.front() {
            let generation = match seq {
                None => 0,
                Some(seq) => {
                    while acks.front().is_some_and(|&(through, _)| through < *seq) {
                        acks.pop_front();
                    }
                    match acks.front() {
                        Some(&(_, generation)) => generation,
                        None => break,
                    }
                }
            };
            let Some((_, answer)) = waiting.pop_front() else {
                break;
            };
            let document = match answer {
                Ok(mut reported) => {
                    reported.generation = generation;
                    crate::output::document(&reported)?
                }
                Err(document) => document,
            };
            write(document)?;
        }
        if read == 0 {
            return Ok(0);
        }
    }
}

/// Checks one report in words and hands it to the backend.
fn submit(args: &Report, backend: &mut Backend) -> Result<Reported, Failure> {
    let (reported, mut answer) = check(args, backend.local())?;
    answer.generation = backend.report(reported)?;
    Ok(answer)
}

/// Checks one report in words, as the daemon would judge it: the outcome to send and
/// its answer (generation 0 until it is acknowledged).
fn check(args: &Report, local: &inhand_policies::Planner) -> Result<(ReportedOutcome, Reported), Failure> {
    let outcome = Outcome {
        object: args.object,
        from: args.from.grasp,
        to: args.to.grasp,
        success: args.success,
    };
    let poses = PoseCatalog::shipped(local.objects());
    let set = poses.of(args.object);
    let named = (pose_of(set, &args.from, "from")?, pose_of(set, &args.to, "to")?);
    let rotation = outcome.from == outcome.to;
    // A grasp change keeps its pose class: one named end names both.
    let pair = match named {
        (None, None) => None,
        (Some(a), Some(b)) => Some((a, b)),
        (Some(a), None) | (None, Some(a)) if !rotation => Some((a, a)),
        _ => return Err(Failure::refused(FoldError::RotationPoses(outcome.from))),
    };
    let reported = ReportedOutcome {
        outcome,
        actions: args.actions,
        poses: pair,
    };
    // Checked here first so a stay, a grasp the class cannot hold or a bad pair of
    // poses is named in words, in either mode (the daemon refuses them as well).
    reported.check(local.catalog_size()).map_err(Failure::refused)?;
    if rotation && pair.is_some() {
        let class = local.objects().class_of(outcome.object);
        if class.is_some_and(|c| !c.is_compatible(outcome.from)) {
            return Err(Failure::refused(FoldError::FromNotHeld {
                object: outcome.object,
                grasp: outcome.from,
            }));
        }
    } else {
        local.check_outcome(outcome).map_err(Failure::refused)?;
        if let Some(actions) = &args.actions {
            local
                .find_candidate(outcome, actions)
                .map_err(|e| Failure::input(format!("--actions: {e}")).about("actions"))?;
        }
    }
    let library = ActionLibrary::shipped();
    let name = |k: usize| set.names()[k].clone();
    let answer = Reported {
        accepted: true,
        generation: 0,
        actions: args.actions.map(|s| library.names(&s).collect()),
        object: object_name(args.object),
        from: outcome.from,
        to: outcome.to,
        success: args.success,
        from_pose: pair.map(|(a, _)| name(a)),
        to_pose: pair.map(|(_, b)| name(b)),
    };
    Ok((reported, answer))
}
