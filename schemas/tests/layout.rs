//! The payloads keep the sizes and alignment the contract had before they derived
//! `Pod` (iceoryx2 compares type name, size and alignment when a client opens a
//! service): every v1 type is byte for byte where it was. `ModelResponse` is v2: it
//! grew the catalog's names; `StatsResponse` is v3: it counts two more request kinds.
//! `WirePlan` v2 carries each step's action codes (4 per step, 128 bytes), and so
//! `PlanResponse`, `WireRanked` and `RankResponse` are v2; `OutcomeRequest` v2 carries
//! the executed action sequence and a reserved word. `StatsResponse` v4 counts posed
//! plans, a new kind; the posed plan's payloads are new (v1). `StatsResponse` v5 has
//! room for 32 kinds (every endpoint counted, and new ones without a new layout) and
//! says how many are in use.

use inhand_schemas::*;
use std::mem::{align_of, size_of};

#[test]
fn payload_sizes_are_the_contracts() {
    let sizes = [
        ("RequestHeader", size_of::<RequestHeader>(), 16),
        ("ResponseHeader", size_of::<ResponseHeader>(), 32),
        ("WirePlan", size_of::<WirePlan>(), 408 + 128),
        ("PlanRequest", size_of::<WirePlanRequest>(), 240),
        ("PlanResponse", size_of::<WirePlanResponse>(), 6568 + 16 * 128),
        ("WireCandidate", size_of::<WireCandidate>(), 32),
        ("RankRequest", size_of::<WireRankRequest>(), 2088),
        ("WireRanked", size_of::<WireRanked>(), 464 + 128),
        ("RankResponse", size_of::<WireRankResponse>(), 29736 + 64 * 128),
        ("ClassifyRequest", size_of::<WireClassifyRequest>(), 32),
        ("PoliciesHeader", size_of::<WirePoliciesHeader>(), 80 + 8),
        ("ClassifyResponse", size_of::<WireClassifyResponse>(), 168),
        ("OutcomeRequest", size_of::<WireOutcomeRequest>(), 32 + 8),
        ("OutcomeResponse", size_of::<WireOutcomeResponse>(), 40),
        ("DemonstrationRequest", size_of::<WireDemonstrationRequest>(), 160),
        (
            "DemonstrationResponse",
            size_of::<WireDemonstrationResponse>(),
            40,
        ),
        (
            "DemonstrationsRequest",
            size_of::<WireDemonstrationsRequest>(),
            24,
        ),
        (
            "DemonstrationsResponse",
            size_of::<WireDemonstrationsResponse>(),
            143808,
        ),
        ("InfoRequest", size_of::<WireInfoRequest>(), 16),
        ("Percentiles", size_of::<WirePercentiles>(), 40),
        // v3: v2's 984 bytes plus two request kinds (import, imports), each a row
        // of 7 status counters and one percentile block; v4 one more (posed-plan).
        (
            "StatsResponse",
            size_of::<WireStatsResponse>(),
            // v4's 1,272 bytes with room for 32 kinds instead of 12, and the kind
            // count and its reserved word.
            1272 + (MAX_KINDS - 12) * (7 * 8 + 40) + 8,
        ),
        // Header, 10 words, 16 transitions, 16 grasps, 16 posed states.
        (
            "PosedPlanRequest",
            size_of::<WirePosedPlanRequest>(),
            16 + 40 + 128 + 64 + 128,
        ),
        // p, count, reserved, 33 grasps, 33 poses, 32 step p, 32 x 4 action codes.
        (
            "WirePosedPlan",
            size_of::<WirePosedPlan>(),
            16 + 2 * 132 + 256 + 128,
        ),
        (
            "PosedPlanResponse",
            size_of::<WirePosedPlanResponse>(),
            32 + 8 + 664,
        ),
        (
            "ImportRequest",
            size_of::<WireImportRequest>(),
            64 + 2 * MODEL_CELLS * 8,
        ),
        ("ImportResponse", size_of::<WireImportResponse>(), 48),
        (
            "ImportsResponse",
            size_of::<WireImportsResponse>(),
            40 + MAX_ORIGINS * 48,
        ),
    ];
    for (name, size, expected) in sizes {
        assert_eq!(size, expected, "{name}");
    }
    assert_eq!(align_of::<WirePlanRequest>(), 8);
    assert_eq!(align_of::<WireModelResponse>(), 8);
    // v3 (objects): a 32-byte header, four count words, six f64s, the prior and its
    // padding word, p and four count arrays per cell, three u64s, per object its
    // cylinder (two f64s), class (u32) and name, the grasp names and class slugs.
    assert_eq!(
        size_of::<WireModelResponse>(),
        32 + 16
            + 48
            + (GRASPS * GRASPS + 1) * 4
            + MODEL_CELLS * (8 + 16)
            + 24
            + MAX_OBJECTS * (16 + 4 + NAME_BYTES)
            + (2 * GRASPS + MAX_CLASSES) * NAME_BYTES
    );
}
