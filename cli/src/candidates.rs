//! `inhand rank --candidates FILE|-`: the candidates a grasp-synthesis step wrote,
//! as JSON or CSV, each judged by the rules `--candidate` applies.
//!
//! JSON: an array (or `{"candidates": [...]}`) whose items are objects
//! `{"grasp": 8 | "8@along+" | "prismatic-2-finger", "quality": 0.7, "id": 3}`
//! (`quality` and `id` optional or null) or strings in `--candidate`'s form
//! (`"9:0.7:3"`). CSV: one candidate per line, `grasp,quality,id` (the last two may be
//! empty or missing), an optional header line starting with `grasp`, `#` comments.

use crate::args::{PosedCandidate, parse_posed_candidate, parse_posed_grasp, parse_unit};
use inhand_policies::Candidate;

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
/// assert!(parse("9,1.5\n").unwrap_err().contains("line 1"));
/// ```
pub fn parse(text: &str) -> Result<Vec<PosedCandidate>, String> {
    match text.trim_start().chars().next() {
        Some('[' | '{') => parse_json(text),
        Some(_) => parse_csv(text),
        None => Err("no candidates (the input is empty)".into()),
    }
}

fn parse_json(text: &str) -> Result<Vec<PosedCandidate>, String> {
    let value: serde_json::Value = serde_json::from_str(text).map_err(|e| format!("JSON: {e}"))?;
    let items = match &value {
        serde_json::Value::Array(items) => items,
        serde_json::Value::Object(map) => match map.get("candidates") {
            Some(serde_json::Value::Array(items)) => items,
            _ => return Err("JSON: an object must hold a \"candidates\" array".into()),
        },
        _ => return Err("JSON: expected an array of candidates".into()),
    };
    items
        .iter()
        .enumerate()
        .map(|(i, item)| json_candidate(item).map_err(|e| format!("candidate {}: {e}", i + 1)))
        .collect()
}

fn json_candidate(item: &serde_json::Value) -> Result<PosedCandidate, String> {
    use serde_json::Value;
    let map = match item {
        Value::String(s) => return parse_posed_candidate(s),
        Value::Object(map) => map,
        other => return Err(format!("expected an object or a string, got {other}")),
    };
    if let Some(key) = map
        .keys()
        .find(|k| !matches!(k.as_str(), "grasp" | "quality" | "id"))
    {
        return Err(format!("unknown key \"{key}\" (expected grasp, quality, id)"));
    }
    let grasp = match map.get("grasp") {
        Some(Value::String(s)) => parse_posed_grasp(s)?,
        Some(Value::Number(n)) => parse_posed_grasp(&n.to_string())?,
        Some(other) => return Err(format!("grasp {other} is not a grasp id or name")),
        None => return Err("no \"grasp\"".into()),
    };
    let quality = match map.get("quality") {
        None | Some(Value::Null) => None,
        Some(Value::Number(n)) => Some(parse_unit(&n.to_string()).map_err(|e| format!("quality {e}"))?),
        Some(other) => return Err(format!("quality {other} is not a number in [0, 1]")),
    };
    let id = match map.get("id") {
        None | Some(Value::Null) => None,
        Some(Value::Number(n)) => Some(
            n.as_u64()
                .ok_or_else(|| format!("id {n} is not a whole number"))?,
        ),
        Some(other) => return Err(format!("id {other} is not a whole number")),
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

fn parse_csv(text: &str) -> Result<Vec<PosedCandidate>, String> {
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
        let at = |e: String| format!("line {}: {e}", n + 1);
        if fields.len() > 3 {
            return Err(at(format!("'{line}' has more than grasp,quality,id")));
        }
        let grasp = parse_posed_grasp(fields[0]).map_err(at)?;
        let quality = match fields.get(1) {
            None | Some(&"") => None,
            Some(q) => Some(parse_unit(q).map_err(|e| at(format!("quality {e}")))?),
        };
        let id = match fields.get(2) {
            None | Some(&"") => None,
            Some(id) => Some(
                id.parse::<u64>()
                    .map_err(|_| at(format!("id '{id}' is not a whole number")))?,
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
        return Err("no candidates (only a header, comments or blank lines)".into());
    }
    Ok(out)
}
