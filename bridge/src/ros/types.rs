//! The ROS 2 interface definitions of `ros/inhand_msgs` (embedded, the one source),
//! parsed into REP 2011 type descriptions, and their RIHS01 type hashes as
//! `rosidl_generator_type_description` computes them: SHA-256 of the JSON of the type
//! description and every type it references (sorted by name), default values left
//! out, with Python's `json.dumps` separators.

use sha2::{Digest, Sha256};
use std::collections::BTreeMap;

/// The package's interface files, by type name.
pub const INTERFACES: [(&str, &str); 9] = [
    (
        "inhand_msgs/msg/StepActions",
        include_str!("../../../ros/inhand_msgs/msg/StepActions.msg"),
    ),
    (
        "inhand_msgs/msg/GraspSequence",
        include_str!("../../../ros/inhand_msgs/msg/GraspSequence.msg"),
    ),
    (
        "inhand_msgs/msg/GraspCandidate",
        include_str!("../../../ros/inhand_msgs/msg/GraspCandidate.msg"),
    ),
    (
        "inhand_msgs/msg/RankedGrasp",
        include_str!("../../../ros/inhand_msgs/msg/RankedGrasp.msg"),
    ),
    (
        "inhand_msgs/msg/Outcome",
        include_str!("../../../ros/inhand_msgs/msg/Outcome.msg"),
    ),
    (
        "inhand_msgs/msg/ModelUpdate",
        include_str!("../../../ros/inhand_msgs/msg/ModelUpdate.msg"),
    ),
    (
        "inhand_msgs/srv/PlanGraspSequence",
        include_str!("../../../ros/inhand_msgs/srv/PlanGraspSequence.srv"),
    ),
    (
        "inhand_msgs/srv/RankInitialGrasps",
        include_str!("../../../ros/inhand_msgs/srv/RankInitialGrasps.srv"),
    ),
    (
        "inhand_msgs/srv/ClassifyObject",
        include_str!("../../../ros/inhand_msgs/srv/ClassifyObject.srv"),
    ),
];

/// What every service's event message refers to (`service_msgs`, `builtin_interfaces`).
const BUILTINS: [(&str, &str); 2] = [
    ("builtin_interfaces/msg/Time", "int32 sec\nuint32 nanosec\n"),
    (
        "service_msgs/msg/ServiceEventInfo",
        "uint8 event_type\nbuiltin_interfaces/Time stamp\nchar[16] client_gid\nint64 sequence_number\n",
    ),
];

/// A field's type as a type description carries it.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct FieldType {
    /// `type_description_interfaces/FieldType` id.
    pub type_id: u8,
    /// Fixed array size (0 otherwise).
    pub capacity: u64,
    /// Bounded string size (0 otherwise).
    pub string_capacity: u64,
    /// `pkg/msg/Name` of a nested type ("" otherwise).
    pub nested_type_name: String,
}

/// A field.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Field {
    /// Its name.
    pub name: String,
    /// Its type.
    pub field_type: FieldType,
}

/// One type's description: its name and fields.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Individual {
    /// `pkg/msg/Name` or `pkg/srv/Name`.
    pub type_name: String,
    /// Its fields, in order.
    pub fields: Vec<Field>,
}

/// Why an interface file could not be read.
#[derive(Debug, thiserror::Error, PartialEq, Eq)]
#[error("{type_name} line {line}: {message}")]
pub struct ParseError {
    type_name: String,
    line: usize,
    message: String,
}

/// The id of a basic type (REP 2011's FieldType, `.msg` aliases resolved as rosidl
/// does: `char` is `uint8`, `byte` is `octet`).
fn basic_id(name: &str) -> Option<u8> {
    Some(match name {
        "int8" => 2,
        "uint8" | "char" => 3,
        "int16" => 4,
        "uint16" => 5,
        "int32" => 6,
        "uint32" => 7,
        "int64" => 8,
        "uint64" => 9,
        "float32" => 10,
        "float64" => 11,
        "bool" => 15,
        "byte" => 16,
        "string" => 17,
        "wstring" => 18,
        _ => return None,
    })
}

/// Parses one `.msg` body (the fields of one type; constants are not part of a
/// type description). `package` resolves unqualified nested types.
fn parse_fields(
    type_name: &str,
    package: &str,
    text: &str,
    first_line: usize,
) -> Result<Vec<Field>, ParseError> {
    let mut fields = Vec::new();
    for (i, raw) in text.lines().enumerate() {
        let line = raw.split('#').next().unwrap_or("").trim();
        if line.is_empty() {
            continue;
        }
        let error = |message: String| ParseError {
            type_name: type_name.to_string(),
            line: first_line + i,
            message,
        };
        let mut words = line.split_whitespace();
        let (Some(ty), Some(name)) = (words.next(), words.next()) else {
            return Err(error(format!("expected `type name`, found {line:?}")));
        };
        if name.contains('=') || words.next().is_some_and(|w| w.starts_with('=')) {
            continue; // a constant
        }
        let (base, suffix) = match ty.find('[') {
            Some(at) => (&ty[..at], Some(&ty[at..])),
            None => (ty, None),
        };
        let (mut id, nested) = match basic_id(base) {
            Some(id) => (id, String::new()),
            None => {
                let (pkg, msg) = base.split_once('/').unwrap_or((package, base));
                if msg.is_empty() || !msg.chars().next().is_some_and(|c| c.is_ascii_uppercase()) {
                    return Err(error(format!("unknown type {base:?}")));
                }
                (1, format!("{pkg}/msg/{msg}"))
            }
        };
        let mut capacity = 0;
        match suffix {
            None => {}
            Some("[]") => id += 144,
            Some(s) if s.starts_with("[<=") && s.ends_with(']') => {
                // Bounded sequences carry their bound as the capacity, as arrays do.
                capacity = s[3..s.len() - 1]
                    .parse()
                    .map_err(|_| error(format!("bad sequence bound in {ty:?}")))?;
                id += 96;
            }
            Some(s) if s.ends_with(']') => {
                capacity = s[1..s.len() - 1]
                    .parse()
                    .map_err(|_| error(format!("bad array size in {ty:?}")))?;
                id += 48;
            }
            Some(_) => return Err(error(format!("bad array type {ty:?}"))),
        }
        fields.push(Field {
            name: name.to_string(),
            field_type: FieldType {
                type_id: id,
                capacity,
                string_capacity: 0,
                nested_type_name: nested,
            },
        });
    }
    Ok(fields)
}

fn nested(name: &str, type_name: &str, id: u8, capacity: u64) -> Field {
    Field {
        name: name.into(),
        field_type: FieldType {
            type_id: id,
            capacity,
            string_capacity: 0,
            nested_type_name: type_name.into(),
        },
    }
}

/// Every type a `.msg` or `.srv` defines (a service: itself, its request, response and
/// event messages), into `out`.
pub fn add_interface(
    type_name: &str,
    text: &str,
    out: &mut BTreeMap<String, Individual>,
) -> Result<(), ParseError> {
    let package = type_name.split('/').next().unwrap_or("");
    if !type_name.contains("/srv/") {
        let fields = parse_fields(type_name, package, text, 1)?;
        out.insert(
            type_name.into(),
            Individual {
                type_name: type_name.into(),
                fields,
            },
        );
        return Ok(());
    }
    let (request, response) = match text.find("\n---") {
        Some(at) => (&text[..at], &text[at + 4..]),
        None => {
            return Err(ParseError {
                type_name: type_name.into(),
                line: 1,
                message: "a service needs `---` between request and response".into(),
            });
        }
    };
    let request_lines = request.lines().count() + 1;
    let [req, resp, event] = ["Request", "Response", "Event"].map(|part| format!("{type_name}_{part}"));
    out.insert(
        req.clone(),
        Individual {
            type_name: req.clone(),
            fields: parse_fields(&req, package, request, 1)?,
        },
    );
    out.insert(
        resp.clone(),
        Individual {
            type_name: resp.clone(),
            fields: parse_fields(&resp, package, response, request_lines)?,
        },
    );
    // As rosidl generates it: the event info, then at most one request and response.
    out.insert(
        event.clone(),
        Individual {
            type_name: event.clone(),
            fields: vec![
                nested("info", "service_msgs/msg/ServiceEventInfo", 1, 0),
                nested("request", &req, 97, 1),
                nested("response", &resp, 97, 1),
            ],
        },
    );
    out.insert(
        type_name.into(),
        Individual {
            type_name: type_name.into(),
            fields: vec![
                nested("request_message", &req, 1, 0),
                nested("response_message", &resp, 1, 0),
                nested("event_message", &event, 1, 0),
            ],
        },
    );
    Ok(())
}

/// Every type of the package and what its services refer to.
pub fn catalog() -> Result<BTreeMap<String, Individual>, ParseError> {
    let mut all = BTreeMap::new();
    for (name, text) in BUILTINS.iter().chain(&INTERFACES) {
        add_interface(name, text, &mut all)?;
    }
    Ok(all)
}

fn json_string(s: &str) -> String {
    serde_json::to_string(s).unwrap_or_default()
}

fn individual_json(t: &Individual) -> String {
    let fields: Vec<String> = t
        .fields
        .iter()
        .map(|f| {
            let ft = &f.field_type;
            format!(
                "{{\"name\": {}, \"type\": {{\"type_id\": {}, \"capacity\": {}, \"string_capacity\": {}, \"nested_type_name\": {}}}}}",
                json_string(&f.name),
                ft.type_id,
                ft.capacity,
                ft.string_capacity,
                json_string(&ft.nested_type_name)
            )
        })
        .collect();
    format!(
        "{{\"type_name\": {}, \"fields\": [{}]}}",
        json_string(&t.type_name),
        fields.join(", ")
    )
}

/// The RIHS01 hash of `type_name` over the types in `all`.
pub fn type_hash(type_name: &str, all: &BTreeMap<String, Individual>) -> Option<String> {
    let top = all.get(type_name)?;
    let mut referenced = std::collections::BTreeSet::new();
    let mut queue: Vec<&str> = top
        .fields
        .iter()
        .map(|f| f.field_type.nested_type_name.as_str())
        .collect();
    while let Some(name) = queue.pop() {
        if name.is_empty() || !referenced.insert(name.to_string()) {
            continue;
        }
        queue.extend(
            all.get(name)?
                .fields
                .iter()
                .map(|f| f.field_type.nested_type_name.as_str()),
        );
    }
    let references: Vec<String> = referenced
        .iter()
        .map(|n| all.get(n).map(individual_json))
        .collect::<Option<_>>()?;
    let json = format!(
        "{{\"type_description\": {}, \"referenced_type_descriptions\": [{}]}}",
        individual_json(top),
        references.join(", ")
    );
    let digest = Sha256::digest(json.as_bytes());
    Some(format!(
        "RIHS01_{}",
        digest.iter().map(|b| format!("{b:02x}")).collect::<String>()
    ))
}

/// The DDS type name rmw_zenoh puts in key expressions: `pkg::srv::dds_::Name_`.
pub fn dds_name(type_name: &str) -> String {
    let mut parts: Vec<&str> = type_name.split('/').collect();
    let name = parts.pop().unwrap_or("");
    format!("{}::dds_::{name}_", parts.join("::"))
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Known hashes, from ROS 2 itself (rmw_zenoh's design document and generated
    /// code): the same algorithm must give them.
    #[test]
    fn the_hashes_of_known_ros_types_come_out_as_ros_computes_them() {
        let mut all = BTreeMap::new();
        for (name, text) in BUILTINS {
            add_interface(name, text, &mut all).unwrap();
        }
        add_interface("std_msgs/msg/String", "string data\n", &mut all).unwrap();
        add_interface(
            "example_interfaces/srv/AddTwoInts",
            "int64 a\nint64 b\n---\nint64 sum\n",
            &mut all,
        )
        .unwrap();
        assert_eq!(
            type_hash("builtin_interfaces/msg/Time", &all).unwrap(),
            "RIHS01_b106235e25a4c5ed35098aa0a61a3ee9c9b18d197f398b0e4206cea9acf9c197"
        );
        assert_eq!(
            type_hash("std_msgs/msg/String", &all).unwrap(),
            "RIHS01_df668c740482bbd48fb39d76a70dfd4bd59db1288021743503259e948f6b1a18"
        );
        assert_eq!(
            type_hash("example_interfaces/srv/AddTwoInts", &all).unwrap(),
            "RIHS01_e118de6bf5eeb66a2491b5bda11202e7b68f198d6f67922cf30364858239c81a"
        );
        assert_eq!(
            dds_name("example_interfaces/srv/AddTwoInts"),
            "example_interfaces::srv::dds_::AddTwoInts_"
        );
    }

    #[test]
    fn the_package_parses_and_every_type_has_a_hash() {
        let all = catalog().unwrap();
        for (name, _) in INTERFACES {
            assert!(type_hash(name, &all).unwrap().starts_with("RIHS01_"), "{name}");
        }
        let plan = &all["inhand_msgs/srv/PlanGraspSequence_Response"];
        assert_eq!(plan.fields[0].field_type.type_id, 145);
        assert_eq!(
            plan.fields[0].field_type.nested_type_name,
            "inhand_msgs/msg/GraspSequence"
        );
    }

    #[test]
    fn bad_interface_files_name_the_line() {
        let mut all = BTreeMap::new();
        let e = add_interface("p/msg/M", "int32 a\nquux b\n", &mut all).unwrap_err();
        assert_eq!(e.to_string(), "p/msg/M line 2: unknown type \"quux\"");
        let e = add_interface("p/srv/S", "int32 a\n", &mut all).unwrap_err();
        assert!(e.to_string().contains("---"));
    }
}
