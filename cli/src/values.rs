//! The values flags take, parsed and validated (ranges written so NaN fails), each
//! refusal a [`ValueError`] naming the value and what it must be: what `args.rs`'s
//! flags and the batch and candidate files are read with.

use inhand_policies::{
    ActionSequenceError, Candidate, GraspId, ObjectCatalog, ObjectId, Taxonomy, UnknownGrasp, UnknownObject,
};
use std::sync::OnceLock;

/// Why a flag's value was refused.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum ValueError {
    /// Not a number of seconds in range.
    #[error("expected seconds in (0, 1e9], got '{0}'")]
    Seconds(String),
    /// Not a pool strength: a number above 0, at most 10000.
    #[error(
        "'{0}' is not a pool strength: a number above 0, at most 10000 (trials the class's evidence weighs like)"
    )]
    Strength(String),
    /// Not a number in the range a share or a spread takes.
    #[error("'{text}' is not a number from 0 to {max}")]
    Fraction {
        /// What was given.
        text: String,
        /// The largest it may be.
        max: f64,
    },
    /// Not a sequence of the shipped library's actions.
    #[error(transparent)]
    Actions(#[from] ActionSequenceError),
    /// Not a grasp id or name.
    #[error(transparent)]
    Grasp(#[from] UnknownGrasp),
    /// Not an object class or member.
    #[error(transparent)]
    Object(#[from] UnknownObject),
    /// `@` with no pose class name after it.
    #[error("'{0}': a pose class name follows '@', e.g. 8@across+")]
    NoPoseAfterAt(String),
    /// A grasp of a demonstrated sequence.
    #[error("grasp {index} of the sequence: {error}")]
    SequenceGrasp {
        /// 1-based.
        index: usize,
        /// Why it was refused.
        error: UnknownGrasp,
    },
    /// A demonstration of one grasp.
    #[error("a demonstration has at least two grasps (one transition), e.g. 8,6,22,2,15")]
    SequenceTooShort,
    /// A demonstration longer than a plan.
    #[error("{0} grasps; a demonstration has at most {max}", max = inhand_policies::MAX_PLAN_LEN)]
    SequenceTooLong(usize),
    /// Not FROM-TO of grasp ids.
    #[error("'{0}' is not a transition FROM-TO of grasp ids, such as 6-22")]
    Transition(String),
    /// FROM and TO the same grasp.
    #[error("'{0}' goes from a grasp to itself; staying is not a transition")]
    Stay(String),
    /// Not a number in [0, 1].
    #[error("'{0}' is not a number in [0, 1]")]
    Unit(String),
    /// Not a length in range.
    #[error("'{0}' is not a length in (0, 10000] mm")]
    Length(String),
    /// A candidate's quality.
    #[error("quality '{0}' is not a number in [0, 1]")]
    Quality(String),
    /// A candidate's id.
    #[error("id '{0}' is not a whole number")]
    Id(String),
    /// More than GRASP:QUALITY:ID.
    #[error("'{0}' has more than GRASP:QUALITY:ID")]
    CandidateParts(String),
}

/// The shipped taxonomy (what names are resolved against).
pub fn taxonomy() -> &'static Taxonomy {
    static TAXONOMY: OnceLock<Taxonomy> = OnceLock::new();
    TAXONOMY.get_or_init(Taxonomy::shipped)
}

/// The shipped object classes.
pub fn catalog() -> &'static ObjectCatalog {
    static CATALOG: OnceLock<ObjectCatalog> = OnceLock::new();
    CATALOG.get_or_init(|| ObjectCatalog::shipped(taxonomy()))
}

/// Parses a positive, finite duration in seconds (so NaN fails).
pub fn parse_seconds(text: &str) -> Result<f64, ValueError> {
    match text.parse::<f64>() {
        Ok(s) if s > 0.0 && s <= 1e9 => Ok(s),
        _ => Err(ValueError::Seconds(text.to_string())),
    }
}

/// `--strength`: a number in (0, 10000] (NaN refused).
pub fn parse_strength(text: &str) -> Result<f64, ValueError> {
    match text.parse::<f64>() {
        Ok(v) if v > 0.0 && v <= 10_000.0 => Ok(v),
        _ => Err(ValueError::Strength(text.to_string())),
    }
}

/// A number in 0..=`max` (NaN refused): a share (`--broken`, `--explore`) or a spread.
pub fn parse_fraction(text: &str, max: f64) -> Result<f64, ValueError> {
    match text.parse::<f64>() {
        Ok(v) if (0.0..=max).contains(&v) => Ok(v),
        _ => Err(ValueError::Fraction {
            text: text.to_string(),
            max,
        }),
    }
}

/// Parses `--actions`: names of the shipped action library.
pub fn parse_actions(text: &str) -> Result<inhand_policies::ActionSequence, ValueError> {
    Ok(inhand_policies::ActionLibrary::shipped().parse_sequence(text)?)
}

/// A grasp: its id or its name.
pub fn parse_grasp(text: &str) -> Result<GraspId, ValueError> {
    Ok(taxonomy().parse_grasp(text)?)
}

/// A grasp and, after `@`, a pose class name (checked against the object's classes
/// once the object is known).
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct PosedGrasp {
    /// The grasp.
    pub grasp: GraspId,
    /// The pose class as written, if any.
    pub pose: Option<String>,
}

/// Parses `GRASP[@POSE]`.
pub fn parse_posed_grasp(text: &str) -> Result<PosedGrasp, ValueError> {
    match text.split_once('@') {
        None => Ok(PosedGrasp {
            grasp: parse_grasp(text)?,
            pose: None,
        }),
        Some((grasp, pose)) if !pose.trim().is_empty() => Ok(PosedGrasp {
            grasp: parse_grasp(grasp)?,
            pose: Some(pose.trim().to_string()),
        }),
        Some(_) => Err(ValueError::NoPoseAfterAt(text.to_string())),
    }
}

/// A rank candidate, perhaps in a pose.
#[derive(Clone, Debug, PartialEq)]
pub struct PosedCandidate {
    /// The candidate.
    pub candidate: Candidate,
    /// The pose class as written, if any.
    pub pose: Option<String>,
}

/// Parses `GRASP[@POSE][:QUALITY[:ID]]`.
pub fn parse_posed_candidate(text: &str) -> Result<PosedCandidate, ValueError> {
    let (head, rest) = match text.split_once(':') {
        Some((h, r)) => (h, Some(r)),
        None => (text, None),
    };
    let posed = parse_posed_grasp(head)?;
    let plain = match rest {
        Some(r) => format!("{}:{r}", posed.grasp.get()),
        None => posed.grasp.get().to_string(),
    };
    Ok(PosedCandidate {
        candidate: parse_candidate(&plain)?,
        pose: posed.pose,
    })
}

/// A grasp sequence given on the command line.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Sequence(pub Vec<GraspId>);

/// A demonstrated sequence: grasps separated by commas.
pub fn parse_sequence(text: &str) -> Result<Sequence, ValueError> {
    let grasps = text
        .split(',')
        .enumerate()
        .map(|(i, g)| {
            taxonomy()
                .parse_grasp(g.trim())
                .map_err(|error| ValueError::SequenceGrasp { index: i + 1, error })
        })
        .collect::<Result<Vec<_>, ValueError>>()?;
    if grasps.len() < 2 {
        return Err(ValueError::SequenceTooShort);
    }
    if grasps.len() > inhand_policies::MAX_PLAN_LEN {
        return Err(ValueError::SequenceTooLong(grasps.len()));
    }
    Ok(Sequence(grasps))
}

/// An object: a class or a member object.
pub fn parse_object(text: &str) -> Result<ObjectId, ValueError> {
    Ok(catalog().resolve(text)?)
}

/// A transition FROM-TO of grasp ids.
pub fn parse_transition(text: &str) -> Result<(GraspId, GraspId), ValueError> {
    let (a, b) = text
        .split_once('-')
        .filter(|(a, b)| {
            !a.is_empty() && !b.is_empty() && a.trim().parse::<u8>().is_ok() && b.trim().parse::<u8>().is_ok()
        })
        .ok_or_else(|| ValueError::Transition(text.to_string()))?;
    let (a, b) = (parse_grasp(a)?, parse_grasp(b)?);
    if a == b {
        return Err(ValueError::Stay(text.to_string()));
    }
    Ok((a, b))
}

/// A number in [0, 1] (NaN refused).
pub fn parse_unit(text: &str) -> Result<f64, ValueError> {
    match text.trim().parse::<f64>() {
        Ok(v) if (0.0..=1.0).contains(&v) => Ok(v),
        _ => Err(ValueError::Unit(text.to_string())),
    }
}

/// A length in (0, 10000] mm (NaN refused).
pub fn parse_length(text: &str) -> Result<f64, ValueError> {
    match text.trim().parse::<f64>() {
        Ok(v) if v > 0.0 && v <= 10_000.0 => Ok(v),
        _ => Err(ValueError::Length(text.to_string())),
    }
}

/// A candidate's quality: a number in [0, 1].
pub fn parse_quality(text: &str) -> Result<f64, ValueError> {
    parse_unit(text).map_err(|_| ValueError::Quality(text.to_string()))
}

/// A candidate GRASP[:QUALITY[:ID]].
pub fn parse_candidate(text: &str) -> Result<Candidate, ValueError> {
    let mut parts = text.split(':');
    let grasp = parse_grasp(parts.next().unwrap_or(""))?;
    let quality = parts.next().map(parse_quality).transpose()?;
    let id = parts
        .next()
        .map(|id| {
            id.trim()
                .parse::<u64>()
                .map_err(|_| ValueError::Id(id.to_string()))
        })
        .transpose()?;
    if parts.next().is_some() {
        return Err(ValueError::CandidateParts(text.to_string()));
    }
    Ok(Candidate { grasp, quality, id })
}
