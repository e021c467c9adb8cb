//! The structural checks every endpoint's decoding shares: the request header, and
//! object and grasp ids off the wire (whether the catalog has them is the planner's to
//! say).

use crate::rejection::Rejection;

/// Checks the request header: the schema version and the reserved word.
///
/// # Real-time
/// No allocation.
pub fn check_header(h: &crate::header::RequestHeader) -> Result<(), Rejection> {
    use crate::codes::{SCHEMA_VERSION, field, status};
    if h.version != SCHEMA_VERSION {
        return Err(Rejection {
            status: status::UNSUPPORTED_VERSION,
            field: field::VERSION,
            index: 0,
        });
    }
    if h._reserved != 0 {
        return Err(Rejection::invalid(field::RESERVED, 0));
    }
    Ok(())
}

/// A u32 object index off the wire (structure only: whether the catalog has it is the
/// planner's to say).
pub fn object(value: u32) -> Result<inhand_policies::ObjectId, Rejection> {
    Ok(inhand_policies::ObjectId(value))
}

/// Reads the excluded transitions and avoided grasps of a plan or posed plan request
/// (their counts already checked against the arrays), each entry a grasp id or the
/// entry's field invalid.
///
/// # Real-time
/// No allocation.
pub fn read_grasp_lists(
    wire_excluded: &[[u32; 2]],
    wire_avoided: &[u32],
    excluded: &mut [(inhand_policies::GraspId, inhand_policies::GraspId)],
    avoided: &mut [inhand_policies::GraspId],
) -> Result<(), Rejection> {
    use crate::codes::field;
    for (i, ([a, b], slot)) in wire_excluded.iter().zip(excluded).enumerate() {
        *slot = (grasp(*a, field::EXCLUDED, i)?, grasp(*b, field::EXCLUDED, i)?);
    }
    for (i, (g, slot)) in wire_avoided.iter().zip(avoided).enumerate() {
        *slot = grasp(*g, field::AVOIDED, i)?;
    }
    Ok(())
}

/// A u32 grasp id off the wire: 1 to 33, or the field at `index` is invalid.
pub fn grasp(value: u32, field: u32, index: usize) -> Result<inhand_policies::GraspId, Rejection> {
    inhand_policies::GraspId::try_from(value).map_err(|_| Rejection::invalid(field, index))
}
