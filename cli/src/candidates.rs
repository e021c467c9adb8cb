//! `inhand rank --candidates FILE|-`: the candidates a grasp-synthesis step wrote,
//! as JSON or CSV, each judged by the rules `--candidate` applies.
//!
//! JSON: an array (or `{"candidates": [...]}`) whose items are objects
//! `{"grasp": 8 | "8@along+" | "prismatic-2-finger", "quality": 0.7, "id": 3}`
//! (`quality` and `id` optional or null) or strings in `--candidate`'s form
//! (`"9:0.7:3"`). CSV: one candidate per line, `grasp,quality,id` (the last two may be
//! empty or missing), an optional header line starting with `grasp`, `#` comments.

use crate::values::{PosedCandidate, ValueError, parse_posed_candidate, parse_posed_grasp, parse_quality};
use inhand_policies::Candidate;

/// Why a candidates file was refused.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum CandidatesError {
    /// Nothing to read.
    #[error("no candidates (the input is empty)")]
    Empty,
    /// Not JSON.
    #[error("JSON: {0}")]
    Json(String),
    /// A JSON object without a `candidates` array.
    #[error("JSON: an object must hold a \"candidates\" array")]
    NoArray,
    /// JSON that is neither an array nor an object.
    #[error("JSON: expected an array of candidates")]
    NotArray,
    /// A JSON candidate (1-based).
    #[error("candidate {index}: {fault}")]
    Candidate {
        /// Its position.
        index: usize,
        /// What is wrong with it.
        fault: CandidateFault,
    },
    /// A CSV line (1-based).
    #[error("line {line}: {fault}")]
    Line {
        /// Its number.
        line: usize,
        /// What is wrong with it.
        fault: CandidateFault,
    },
    /// CSV with no candidate line.
    #[error("no candidates (only a header, comments or blank lines)")]
    HeaderOnly,
}

/// What is wrong with one candidate of a file.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum CandidateFault {
    /// A value `--candidate` would refuse.
    #[error(transparent)]
    Value(#[from] ValueError),
    /// A JSON item that is neither an object nor a string.
    #[error("expected an object or a string, got {0}")]
    Shape(String),
    /// A key other than grasp, quality and id.
    #[error("unknown key \"{0}\" (expected grasp, quality, id)")]
    Key(String),
    /// A grasp that is neither a number nor a string.
    #[error("grasp {0} is not a grasp id or name")]
    Grasp(String),
    /// No grasp.
    #[error("no \"grasp\"")]
    NoGrasp,
    /// A quality that is not a number.
    #[error("quality {0} is not a number in [0, 1]")]
    QualityType(String),
    /// An id that is not a whole number.
    #[error("id {0} is not a whole number")]
    Id(String),
    /// More than three fields on a CSV line.
    #[error("'{0}' has more than grasp,quality,id")]
    Fields(String),
}

/// Reads candidates from `text` (JSON when it starts with `[` or `{`, else CSV).
/// Errors name the candidate (JSON, 1-based) or line (CSV) and what is wrong.
///
/// ```
/// use inhand_cli::candidates::parse;
/// let json = parse(r#"[{"grasp": 9, "quality": 0.7, "id": 1}, {"grasp": "6"}, "1:0.95"]"#).unwrap();
/// assert_eq!(json.len(), 3);
/// assert_eq!(json[0].candidate.quality, Some(0.7));
/// let csv = parse("grasp,quality,id\n9,0.7,1\n6,,\n").unwrap();
/// assert_eq!(csv[1].candidate.quality, None);
/// assert!(parse("9,1.5\n").unwrap_err().to_string().contains("line 1"));
/// ```
pub fn parse(text: &str) -> Result<Vec<PosedCandidate>, CandidatesError> {
    match text.trim_start().chars().next() {
        Some('[' | '{') => parse_json(text),
        Some(_) => parse_csv(text),
        None => Err(CandidatesError::Empty),
    }
}

fn parse_json(text: &str) -> Result<Vec<PosedCandidate>, CandidatesError> {
    let value: serde_json::Value =
        serde_json::from_str(text).map_err(|e| CandidatesError::Json(e.to_string()))?;
    let items = match &value {
        serde_json::Value::Array(items) => items,
        serde_json::Value::Object(map) => match map.get("candidates") {
            Some(serde_json::Value::Array(items)) => items,
            _ => return Err(CandidatesError::NoArray),
        },
        _ => return Err(CandidatesError::NotArray),
    };
    items
        .iter()
        .enumerate()
        .map(|(i, item)| {
            json_candidate(item).map_err(|fault| CandidatesError::Candidate { index: i + 1, fault })
        })
        .collect()
}

fn json_candidate(item: &serde_json::Value) -> Result<PosedCandidate, CandidateFault> {
    use serde_json::Value;
    let map = match item {
        Value::String(s) => return Ok(parse_posed_candidate(s)?),
        Value::Object(map) => map,
        other => return Err(CandidateFault::Shape(other.to_string())),
    };
    if let Some(key) = map
        .keys()
        .find(|k| !matches!(k.as_str(), "grasp" | "quality" | "id"))
    {
        return Err(CandidateFault::Key(key.clone()));
    }
    let grasp = match map.get("grasp") {
        Some(Value::String(s)) => parse_posed_grasp(s)?,
        Some(Value::Number(n)) => parse_posed_grasp(&n.to_string())?,
        Some(other) => return Err(CandidateFault::Grasp(other.to_string())),
        None => return Err(CandidateFault::NoGrasp),
    };
    let quality = match map.get("quality") {
        None | Some(Value::Null) => None,
        Some(Value::Number(n)) => Some(parse_quality(&n.to_string())?),
        Some(other) => return Err(CandidateFault::QualityType(other.to_string())),
    };
    let id = match map.get("id") {
        None | Some(Value::Null) => None,
        Some(Value::Number(n)) => Some(n.as_u64().ok_or_else(|| CandidateFault::Id(n.to_string()))?),
        Some(other) => return Err(CandidateFault::Id(other.to_string())),
    };
    Ok(PosedCandidate {
        candidate: Candidate {
            grasp: grasp.grasp,
            quality,
            id,
        },
        pose: grasp.pose,
    })
}

fn parse_csv(text: &str) -> Result<Vec<PosedCandidate>, CandidatesError> {
    let mut out = Vec::new();
    for (n, line) in text.lines().enumerate() {
        let line = line.trim();
        if line.is_empty() || line.starts_with('#') {
            continue;
        }
        let fields: Vec<&str> = line.split(',').map(str::trim).collect();
        if out.is_empty() && fields[0].eq_ignore_ascii_case("grasp") {
            continue; // the header
        }
        let at = |fault: CandidateFault| CandidatesError::Line { line: n + 1, fault };
        if fields.len() > 3 {
            return Err(at(CandidateFault::Fields(line.to_string())));
        }
        let grasp = parse_posed_grasp(fields[0]).map_err(|e| at(e.into()))?;
        let quality = match fields.get(1) {
            None | Some(&"") => None,
            Some(q) => Some(parse_quality(q).map_err(|e| at(e.into()))?),
        };
        let id = match fields.get(2) {
            None | Some(&"") => None,
            Some(id) => Some(
                id.parse::<u64>()
                    .map_err(|_| at(ValueError::Id(id.to_string()).into()))?,
            ),
        };
        out.push(PosedCandidate {
            candidate: Candidate {
                grasp: grasp.grasp,
                quality,
                id,
            },
            pose: grasp.pose,
        });
    }
    if out.is_empty() {
        return Err(CandidatesError::HeaderOnly);
    }
    Ok(out)
}
