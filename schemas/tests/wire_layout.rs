//! One source for the wire layout: every payload's iceoryx2 type name, size,
//! alignment and fields (type, offset, size), read from the Rust types themselves
//! (`size_of`, `align_of`, `offset_of!`, `ZeroCopySend::type_name`), rendered as the
//! table in `PROTOCOL.md` and as `schemas/layout.json` for other languages' tests
//! (the Python package compares its ctypes structures with it). Either file drifting
//! from the types fails here; `INHAND_BLESS_LAYOUT=1 cargo test -p inhand-schemas
//! --test wire_layout` rewrites both.
//!
//! The field lists below are written by hand, but they cannot fall behind: each
//! type's fields must tile it exactly (no gap, no overlap, sizes summing to the
//! type's), so a field added to a struct and not here fails the test.

use iceoryx2::prelude::ZeroCopySend;
use inhand_schemas::*;
use std::mem::{align_of, offset_of, size_of};
use std::path::Path;

struct Field {
    name: &'static str,
    rust_type: String,
    offset: usize,
    size: usize,
}

struct Layout {
    type_name: &'static str,
    rust: &'static str,
    size: usize,
    align: usize,
    fields: Vec<Field>,
}

/// `a::b::C` to `C`, inside array types too.
fn short(path: &str) -> String {
    let mut out = String::new();
    let mut word = String::new();
    let mut chars = path.chars().peekable();
    while let Some(c) = chars.next() {
        if c == ':' && chars.peek() == Some(&':') {
            chars.next();
            word.clear();
        } else if c.is_alphanumeric() || c == '_' {
            word.push(c);
        } else {
            out.push_str(&word);
            word.clear();
            out.push(c);
        }
    }
    out + &word
}

fn field_type<T, F>(_: fn(&T) -> &F) -> (String, usize) {
    (short(std::any::type_name::<F>()), size_of::<F>())
}

macro_rules! layout {
    ($t:ty { $($f:ident),* $(,)? }) => {{
        let fields = vec![$({
            let (rust_type, size) = field_type(|s: &$t| &s.$f);
            Field { name: stringify!($f), rust_type, offset: offset_of!($t, $f), size }
        }),*];
        // SAFETY: type_name only returns the name the derive wrote.
        let type_name = unsafe { <$t as ZeroCopySend>::type_name() };
        Layout { type_name, rust: stringify!($t), size: size_of::<$t>(), align: align_of::<$t>(), fields }
    }};
}

fn layouts() -> Vec<Layout> {
    vec![
        layout!(RequestHeader {
            version,
            _reserved,
            sequence
        }),
        layout!(ResponseHeader {
            sequence,
            generation,
            status,
            bad_field,
            bad_index,
            _reserved
        }),
        layout!(WirePlanRequest {
            header,
            object,
            from,
            to,
            horizon,
            alternatives,
            excluded_count,
            avoided_count,
            policy,
            excluded,
            avoided
        }),
        layout!(WirePlan {
            probability,
            grasp_count,
            _reserved,
            grasps,
            _reserved2,
            step_p,
            actions
        }),
        layout!(WirePlanResponse {
            header,
            plan_count,
            _reserved,
            plans
        }),
        layout!(WirePosedPlanRequest {
            header,
            object,
            from,
            from_pose,
            to,
            to_pose,
            horizon,
            excluded_count,
            avoided_count,
            avoided_state_count,
            policy,
            excluded,
            avoided,
            avoided_states
        }),
        layout!(WirePosedPlan {
            probability,
            state_count,
            _reserved,
            grasps,
            poses,
            step_p,
            actions
        }),
        layout!(WirePosedPlanResponse {
            header,
            pose_classes,
            from_pose,
            plan
        }),
        layout!(WireClassifyCloudRequest {
            header,
            point_count,
            _reserved,
            points
        }),
        layout!(WireClassifyCloudResponse {
            header,
            class,
            class_count,
            method,
            _reserved,
            diameter_mm,
            length_mm,
            axis,
            centre_mm,
            rms_mm,
            inlier_fraction,
            arc_degrees,
            posterior
        }),
        layout!(WirePosedAlternativesRequest {
            query,
            alternatives,
            _reserved
        }),
        layout!(WirePosedAlternativesResponse {
            header,
            pose_classes,
            from_pose,
            plan_count,
            _reserved,
            plans
        }),
        layout!(WireRankRequest {
            header,
            object,
            task,
            method,
            candidate_count,
            parameter,
            candidates
        }),
        layout!(WireCandidate {
            grasp,
            has_quality,
            quality,
            id,
            has_id,
            _reserved
        }),
        layout!(WireRankResponse {
            header,
            count,
            _reserved,
            ranked
        }),
        layout!(WireRanked {
            candidate,
            request_index,
            selected,
            relevance,
            score,
            plan
        }),
        layout!(WireClassifyRequest {
            header,
            diameter_mm,
            length_mm
        }),
        layout!(WireClassifyResponse {
            header,
            class,
            class_count,
            posterior
        }),
        layout!(WireOutcomeRequest {
            header,
            object,
            from,
            to,
            success,
            actions,
            from_pose,
            to_pose
        }),
        layout!(WireOutcomeResponse {
            header,
            queue_depth,
            _reserved
        }),
        layout!(WireDemonstrationRequest {
            header,
            object,
            grasp_count,
            grasps,
            _reserved
        }),
        layout!(WireDemonstrationResponse {
            header,
            queue_depth,
            transitions
        }),
        layout!(WireDemonstrationsRequest {
            header,
            object,
            _reserved
        }),
        layout!(WireDemonstrationsResponse {
            header,
            object,
            grasp_count,
            policy_prior_weight,
            transitions,
            counts,
            _reserved
        }),
        layout!(WireInfoRequest { header }),
        layout!(WireStatsResponse {
            header,
            uptime_ns,
            pid,
            serving_mode,
            kind_count,
            _reserved,
            requests,
            latency,
            events_folded,
            last_sequence,
            queue_depth,
            queue_capacity,
            model_fingerprint,
            catalog_fingerprint,
            horizon,
            object_count,
            prior_weight,
            hot_path_allocations,
            transport_allocations
        }),
        layout!(WirePercentiles {
            p50_ns,
            p90_ns,
            p99_ns,
            p999_ns,
            max_ns
        }),
        layout!(WireModelResponse {
            header,
            object_count,
            grasp_count,
            horizon,
            _reserved,
            prior_weight,
            catalog_fingerprint,
            model_fingerprint,
            simple_p,
            complex_p,
            prior,
            _reserved2,
            p,
            attempts,
            successes,
            own_attempts,
            own_successes,
            origin_hi,
            origin_lo,
            last_sequence,
            member_count,
            _reserved3,
            member_class,
            grasp_slugs,
            grasp_names,
            object_slugs,
            members
        }),
        layout!(WireImportRequest {
            header,
            origin_hi,
            origin_lo,
            first,
            last,
            catalog_fingerprint,
            object_count,
            grasp_count,
            attempts,
            successes
        }),
        layout!(WireImportResponse {
            header,
            added,
            transitions,
            imported_last
        }),
        layout!(WireImportedOrigin {
            origin_hi,
            origin_lo,
            last,
            imported_unix_ns,
            attempts,
            transitions,
            _reserved
        }),
        layout!(WireImportsResponse {
            header,
            count,
            total,
            origins
        }),
        layout!(WireFleetPeer {
            origin_hi,
            origin_lo,
            published_last,
            seen_unix_ns,
            present,
            own,
            name
        }),
        layout!(WireFleetResponse {
            header,
            count,
            total,
            peers
        }),
        layout!(WirePoliciesHeader {
            version,
            grasps,
            objects,
            horizon,
            generation,
            fingerprint,
            catalog_fingerprint,
            published_unix_ns,
            words,
            probabilities_at,
            values_at,
            next_at,
            actions_at
        }),
        layout!(WireModelUpdate {
            version,
            objects,
            generation,
            previous_generation,
            model_fingerprint,
            changed,
            events,
            events_folded,
            imports,
            published_unix_ns
        }),
    ]
}

/// A field's type as another language reads it: the iceoryx2 type name of a nested
/// payload, `[T; N]` for arrays.
fn wire_type(rust_type: &str, names: &[(&str, &str)]) -> String {
    let mut out = String::new();
    let mut word = String::new();
    let flush = |word: &mut String, out: &mut String| {
        let named = names
            .iter()
            .find(|(rust, _)| rust == word)
            .map_or(word.as_str(), |(_, n)| n);
        out.push_str(named);
        word.clear();
    };
    for c in rust_type.chars() {
        if c.is_alphanumeric() || c == '_' {
            word.push(c);
        } else {
            flush(&mut word, &mut out);
            out.push(c);
        }
    }
    flush(&mut word, &mut out);
    out
}

fn markdown(layouts: &[Layout]) -> String {
    let names: Vec<(&str, &str)> = layouts.iter().map(|l| (l.rust, l.type_name)).collect();
    let mut out = String::from(
        "Every payload, as the Rust types lay it out (generated by `schemas/tests/wire_layout.rs`, which fails when\n\
         this table or `schemas/layout.json` drifts from the types). A peer's structure must report the same\n\
         iceoryx2 type name and have the same size and alignment, or opening the service fails with\n\
         `IncompatibleRequestOrResponseType`. Offsets and sizes are in bytes; `[T; N]` is an array of N.\n\
         The request user header is `u128` (16 bytes, alignment 16): the client's `P/wake-client` listener\n\
         id, or 0.\n",
    );
    for l in layouts {
        out.push_str(&format!(
            "\n`{}` (Rust `{}`): {} bytes, alignment {}\n\n| field | type | offset | size |\n|---|---|---|---|\n",
            l.type_name, l.rust, l.size, l.align
        ));
        for f in &l.fields {
            out.push_str(&format!(
                "| `{}` | `{}` | {} | {} |\n",
                f.name,
                wire_type(&f.rust_type, &names),
                f.offset,
                f.size
            ));
        }
    }
    out
}

fn json(layouts: &[Layout]) -> String {
    let names: Vec<(&str, &str)> = layouts.iter().map(|l| (l.rust, l.type_name)).collect();
    let types: Vec<serde_json::Value> = layouts
        .iter()
        .map(|l| {
            serde_json::json!({
                "type_name": l.type_name,
                "rust": l.rust,
                "size": l.size,
                "align": l.align,
                "fields": l.fields.iter().map(|f| serde_json::json!({
                    "name": f.name,
                    "type": wire_type(&f.rust_type, &names),
                    "offset": f.offset,
                    "size": f.size,
                })).collect::<Vec<_>>(),
            })
        })
        .collect();
    let endpoints: Vec<serde_json::Value> = inhand_schemas::endpoint::all()
        .iter()
        .map(|e| {
            serde_json::json!({
                "field": e.field,
                "service": e.suffix,
                "runs": e.runs.slug(),
                "wake": e.runs.wake().map(|w| w.suffix()),
                "request": e.request,
                "response": e.response,
                "kind": e.kind.0,
                "kinds": std::iter::once(e.kind).chain(e.other_kinds.iter().copied())
                    .map(|(code, name)| serde_json::json!({"code": code, "name": name}))
                    .collect::<Vec<_>>(),
                "active_requests": e.active_requests,
                "max_clients": e.max_clients,
            })
        })
        .collect();
    let kinds: Vec<serde_json::Value> = kind::all()
        .map(|(code, name)| serde_json::json!({"code": code, "name": name}))
        .collect();
    let doc = serde_json::json!({
        "schema_version": SCHEMA_VERSION,
        "user_header": {"type_name": "u128", "size": size_of::<u128>(), "align": align_of::<u128>()},
        "max_kinds": MAX_KINDS,
        "kinds": kinds,
        "endpoints": endpoints,
        "types": types,
    });
    serde_json::to_string_pretty(&doc).unwrap() + "\n"
}

#[test]
fn every_type_is_tiled_by_its_listed_fields() {
    for l in layouts() {
        let mut at = 0;
        for f in &l.fields {
            assert_eq!(
                f.offset, at,
                "{}: {} starts at {}, expected {at} (a field missing from the list?)",
                l.rust, f.name, f.offset
            );
            at += f.size;
        }
        assert_eq!(
            at, l.size,
            "{}: the listed fields cover {at} of {} bytes: a field is missing from the list",
            l.rust, l.size
        );
    }
}

const BEGIN: &str = "<!-- layout: generated by schemas/tests/wire_layout.rs -->\n";
const END: &str = "<!-- layout: end -->\n";
const SERVICES_BEGIN: &str =
    "<!-- services: generated by schemas/tests/wire_layout.rs from the endpoint list -->\n";
const SERVICES_END: &str = "<!-- services: end -->\n";

/// PROTOCOL.md's table of services, one row per endpoint of the list.
fn services_table() -> String {
    let mut out = String::from(
        "| service | served by | request | response | in flight per client | clients | counted as |\n|---|---|---|---|---|---|---|\n",
    );
    for e in inhand_schemas::endpoint::all() {
        let active = if e.active_follows_setting {
            format!("`serving.max_active_requests` ({})", e.active_requests)
        } else {
            e.active_requests.to_string()
        };
        let clients = if e.clients_follow_setting {
            format!("`serving.max_clients` ({})", e.max_clients)
        } else {
            format!("at most {}", e.max_clients)
        };
        let kinds: Vec<String> = std::iter::once(e.kind)
            .chain(e.other_kinds.iter().copied())
            .map(|(code, name)| format!("`{name}` ({code})"))
            .collect();
        out.push_str(&format!(
            "| `P/{}` | {} | `{}` | `{}` | {active} | {clients} | {} |\n",
            e.suffix,
            e.runs.describe(),
            e.request,
            e.response,
            kinds.join(", ")
        ));
    }
    out
}

/// `text` with the part between `begin` and `end` replaced by `body`, or `None` when
/// it has no such part.
fn replace_between(text: &str, begin: &str, end: &str, body: &str) -> Option<String> {
    let a = text.find(begin)?;
    let b = text.find(end)?;
    Some(format!("{}{begin}{body}{}", &text[..a], &text[b..]))
}

/// The part of `text` between `begin` and `end`.
fn between<'t>(text: &'t str, begin: &str, end: &str) -> Option<&'t str> {
    let a = text.find(begin)?;
    let b = text.find(end)?;
    text.get(a + begin.len()..b)
}

#[test]
fn protocol_md_and_layout_json_match_the_types() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let layouts = layouts();
    let table = markdown(&layouts);
    let services = services_table();
    let json = json(&layouts);
    let protocol_path = root.join("PROTOCOL.md");
    let protocol = std::fs::read_to_string(&protocol_path).unwrap();
    let (Some(current), Some(current_services)) = (
        between(&protocol, BEGIN, END),
        between(&protocol, SERVICES_BEGIN, SERVICES_END),
    ) else {
        panic!(
            "PROTOCOL.md has no generated layout section ({BEGIN:?} ... {END:?}) or services section ({SERVICES_BEGIN:?} ... {SERVICES_END:?})"
        );
    };
    let json_path = root.join("layout.json");
    let current_json = std::fs::read_to_string(&json_path).unwrap_or_default();
    if std::env::var_os("INHAND_BLESS_LAYOUT").is_some() {
        let updated = replace_between(&protocol, BEGIN, END, &table)
            .and_then(|p| replace_between(&p, SERVICES_BEGIN, SERVICES_END, &services))
            .unwrap();
        std::fs::write(&protocol_path, updated).unwrap();
        std::fs::write(&json_path, &json).unwrap();
        return;
    }
    let bless =
        "run `INHAND_BLESS_LAYOUT=1 cargo test -p inhand-schemas --test wire_layout` and review the diff";
    assert!(
        current == table,
        "PROTOCOL.md's layout table differs from the Rust types: {bless}"
    );
    assert!(
        current_services == services,
        "PROTOCOL.md's services table differs from the endpoint list: {bless}"
    );
    assert!(
        current_json == json,
        "schemas/layout.json differs from the Rust types: {bless}"
    );
}
