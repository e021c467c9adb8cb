//! The `inhand_msgs` types as CDR payloads: serde structs, field for field as the
//! interface files (a test holds their field names and order to the files), encoded
//! little-endian after the 4-byte encapsulation header ROS 2 puts first.

use serde::{Deserialize, Serialize};

/// `inhand_msgs/msg/StepActions`.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct StepActions {
    pub actions: Vec<String>,
}

/// `inhand_msgs/msg/GraspSequence`.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct GraspSequence {
    pub grasps: Vec<u8>,
    pub probability: f64,
    pub step_probabilities: Vec<f64>,
    pub step_actions: Vec<StepActions>,
    pub poses: Vec<String>,
}

/// `inhand_msgs/msg/GraspCandidate`.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct GraspCandidate {
    pub grasp: u8,
    pub has_quality: bool,
    pub quality: f64,
    pub id: u64,
}

/// `inhand_msgs/msg/RankedGrasp`.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct RankedGrasp {
    pub candidate: GraspCandidate,
    pub selected: bool,
    pub relevance: f64,
    pub score: f64,
    pub plan: GraspSequence,
}

/// `inhand_msgs/msg/Outcome`.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct Outcome {
    pub object: String,
    pub start: u8,
    pub end: u8,
    pub success: bool,
    pub actions: Vec<String>,
    pub start_pose: String,
    pub end_pose: String,
}

/// `inhand_msgs/msg/ModelUpdate`.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct ModelUpdate {
    pub generation: u64,
    pub model_fingerprint: String,
    pub changed_objects: Vec<String>,
}

/// `inhand_msgs/srv/PlanGraspSequence_Request`.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct PlanGraspSequenceRequest {
    pub object: String,
    pub diameter_mm: f64,
    pub length_mm: f64,
    pub start: String,
    pub task: String,
    pub exclude_from: Vec<u8>,
    pub exclude_to: Vec<u8>,
    pub avoid: Vec<u8>,
    pub alternatives: u8,
    pub horizon: u8,
    pub policy: String,
}

/// `inhand_msgs/srv/PlanGraspSequence_Response`.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct PlanGraspSequenceResponse {
    pub sequences: Vec<GraspSequence>,
    pub generation: u64,
    pub error: String,
}

/// `inhand_msgs/srv/RankInitialGrasps_Request`.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct RankInitialGraspsRequest {
    pub object: String,
    pub diameter_mm: f64,
    pub length_mm: f64,
    pub task: String,
    pub candidates: Vec<GraspCandidate>,
    pub method: String,
    pub parameter: f64,
}

/// `inhand_msgs/srv/RankInitialGrasps_Response`.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct RankInitialGraspsResponse {
    pub ranked: Vec<RankedGrasp>,
    pub generation: u64,
    pub error: String,
}

/// `inhand_msgs/srv/ClassifyObject_Request`.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct ClassifyObjectRequest {
    pub diameter_mm: f64,
    pub length_mm: f64,
}

/// `inhand_msgs/srv/ClassifyObject_Response`.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct ClassifyObjectResponse {
    pub object: String,
    pub object_class: String,
    pub posterior: Vec<f64>,
    pub classes: Vec<String>,
    pub generation: u64,
    pub error: String,
}

/// The encapsulation header of little-endian plain CDR.
const CDR_LE: [u8; 4] = [0x00, 0x01, 0x00, 0x00];

/// A payload as ROS 2 puts it on the wire.
pub fn encode<T: Serialize>(value: &T) -> Vec<u8> {
    let mut out = CDR_LE.to_vec();
    // Plain structs of numbers, strings and sequences: serialising cannot fail.
    out.extend(cdr_encoding::to_vec::<T, byteorder::LittleEndian>(value).unwrap_or_default());
    out
}

/// Why a payload off the wire was refused.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum DecodeError {
    /// The body does not decode as the type.
    #[error("not a CDR payload of this type: {0}")]
    Body(String),
    /// Another encapsulation than little-endian plain CDR.
    #[error("encapsulation {0:02x} {1:02x} is not little-endian plain CDR (00 01)")]
    Encapsulation(u8, u8),
    /// Too short for the encapsulation header.
    #[error("a payload of {0} bytes has no CDR header")]
    NoHeader(usize),
}

/// A payload off the wire (little-endian CDR only; ROS 2 writes that on every
/// platform it runs on).
pub fn decode<T: for<'de> Deserialize<'de>>(bytes: &[u8]) -> Result<T, DecodeError> {
    match bytes {
        [0x00, 0x01, _, _, body @ ..] => cdr_encoding::from_bytes::<T, byteorder::LittleEndian>(body)
            .map(|(v, _)| v)
            .map_err(|e| DecodeError::Body(e.to_string())),
        [a, b, ..] => Err(DecodeError::Encapsulation(*a, *b)),
        _ => Err(DecodeError::NoHeader(bytes.len())),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::ros::types::catalog;

    fn names<T: Serialize + Default>() -> Vec<String> {
        match serde_json::to_value(T::default()) {
            Ok(serde_json::Value::Object(map)) => map.keys().cloned().collect(),
            _ => Vec::new(),
        }
    }

    #[test]
    fn every_struct_has_the_fields_of_its_interface_file_in_order() {
        let all = catalog().unwrap();
        let field_names = |t: &str| all[t].fields.iter().map(|f| f.name.clone()).collect::<Vec<_>>();
        let cases: Vec<(&str, Vec<String>)> = vec![
            ("inhand_msgs/msg/StepActions", names::<StepActions>()),
            ("inhand_msgs/msg/GraspSequence", names::<GraspSequence>()),
            ("inhand_msgs/msg/GraspCandidate", names::<GraspCandidate>()),
            ("inhand_msgs/msg/RankedGrasp", names::<RankedGrasp>()),
            ("inhand_msgs/msg/Outcome", names::<Outcome>()),
            ("inhand_msgs/msg/ModelUpdate", names::<ModelUpdate>()),
            (
                "inhand_msgs/srv/PlanGraspSequence_Request",
                names::<PlanGraspSequenceRequest>(),
            ),
            (
                "inhand_msgs/srv/PlanGraspSequence_Response",
                names::<PlanGraspSequenceResponse>(),
            ),
            (
                "inhand_msgs/srv/RankInitialGrasps_Request",
                names::<RankInitialGraspsRequest>(),
            ),
            (
                "inhand_msgs/srv/RankInitialGrasps_Response",
                names::<RankInitialGraspsResponse>(),
            ),
            (
                "inhand_msgs/srv/ClassifyObject_Request",
                names::<ClassifyObjectRequest>(),
            ),
            (
                "inhand_msgs/srv/ClassifyObject_Response",
                names::<ClassifyObjectResponse>(),
            ),
        ];
        for (t, fields) in cases {
            assert_eq!(fields, field_names(t), "{t}");
        }
    }

    #[test]
    fn payloads_round_trip_and_bad_ones_say_why() {
        let r = PlanGraspSequenceRequest {
            object: "test tube".into(),
            start: "8".into(),
            task: "15".into(),
            avoid: vec![22],
            ..Default::default()
        };
        let bytes = encode(&r);
        assert_eq!(&bytes[..4], &[0, 1, 0, 0]);
        // "test tube" is 9 bytes and a NUL: length 10 first.
        assert_eq!(&bytes[4..8], &10u32.to_le_bytes());
        assert_eq!(decode::<PlanGraspSequenceRequest>(&bytes).unwrap(), r);
        assert!(
            decode::<PlanGraspSequenceRequest>(&[0, 0, 0, 0, 1])
                .unwrap_err()
                .to_string()
                .contains("not little-endian")
        );
        assert!(
            decode::<PlanGraspSequenceRequest>(&bytes[..9])
                .unwrap_err()
                .to_string()
                .starts_with("not a CDR payload")
        );
    }
}
