//! Core values to wire types, and back (client side, validating what the daemon wrote).

use crate::wire::*;
use inhand_policies::{Plan, RankedCandidate};

/// Writes a plan into its wire form (grasp ids are state index + 1).
///
/// # Real-time
/// No allocation.
pub fn write_plan(plan: &Plan, out: &mut WirePlan) {
    out.probability = plan.probability();
    out.grasp_count = plan.states().len() as u32;
    out._reserved = 0;
    out._reserved2 = 0;
    out.grasps = [0; MAX_PLAN_GRASPS];
    for (slot, s) in out.grasps.iter_mut().zip(plan.states()) {
        *slot = u32::from(*s) + 1;
    }
    out.step_p = [0.0; MAX_TRANSITIONS];
    out.step_p[..plan.transitions()].copy_from_slice(plan.step_probabilities());
}

/// Writes one ranked candidate.
///
/// # Real-time
/// No allocation.
pub fn write_ranked(r: &RankedCandidate, out: &mut WireRanked) {
    out.candidate = WireCandidate {
        grasp: u32::from(r.candidate.grasp.get()),
        has_quality: u32::from(r.candidate.quality.is_some()),
        quality: r.candidate.quality.unwrap_or(0.0),
        id: r.candidate.id.unwrap_or(0),
        has_id: u32::from(r.candidate.id.is_some()),
        _reserved: 0,
    };
    out.request_index = r.index as u32;
    out.selected = u32::from(r.selected);
    out.relevance = r.relevance;
    out.score = r.score;
    write_plan(&r.plan, &mut out.plan);
}

/// What was wrong with a response the daemon wrote.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct BadResponse(pub &'static str);

impl core::fmt::Display for BadResponse {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        write!(f, "malformed response from the daemon: {}", self.0)
    }
}

impl std::error::Error for BadResponse {}

fn probability(p: f64) -> bool {
    (0.0..=1.0).contains(&p)
}

/// Reads a plan the daemon wrote, checking every field.
pub fn read_plan(wire: &WirePlan, grasps: usize) -> Result<Plan, BadResponse> {
    let count = wire.grasp_count as usize;
    if count > MAX_PLAN_GRASPS {
        return Err(BadResponse("plan longer than the contract allows"));
    }
    if !probability(wire.probability) {
        return Err(BadResponse("plan probability outside [0, 1]"));
    }
    if count == 0 {
        return Ok(Plan::UNREACHABLE);
    }
    let mut states = [0u16; MAX_PLAN_GRASPS];
    for (s, g) in states.iter_mut().zip(&wire.grasps[..count]) {
        if *g == 0 || *g as usize > grasps {
            return Err(BadResponse("plan names a grasp outside the taxonomy"));
        }
        *s = (*g - 1) as u16;
    }
    let steps = &wire.step_p[..count - 1];
    if !steps.iter().all(|p| probability(*p)) {
        return Err(BadResponse("step probability outside [0, 1]"));
    }
    Plan::from_parts(&states[..count], steps, wire.probability)
        .ok_or(BadResponse("plan probability is not the product of its steps"))
}
