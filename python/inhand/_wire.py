"""The wire payloads as ctypes structures, laid out as `schemas/layout.json` says.

Written from that file by `tools/wire_gen.py`; `tests/test_layout.py` fails when the two
differ (a field renamed, moved or resized on the Rust side). Each structure reports its
iceoryx2 type name, which iceoryx2 compares with the daemon's along with size and
alignment. A field named like a Python keyword gets a trailing underscore (`from_`).
"""

from __future__ import annotations

import ctypes
from typing import NamedTuple

SCHEMA_VERSION = 2


class U128(ctypes.Structure):
    """The request user header: a listener id (0: the client polls), as two words."""

    _fields_ = [("lo", ctypes.c_uint64), ("hi", ctypes.c_uint64)]

    @staticmethod
    def type_name() -> str:
        return "u128"


class RequestHeader(ctypes.Structure):
    """`inhand.RequestHeader.v1` (16 bytes)."""

    _fields_ = [
        ("version", ctypes.c_uint32),
        ("_reserved", ctypes.c_uint32),
        ("sequence", ctypes.c_uint64),
    ]

    @staticmethod
    def type_name() -> str:
        return "inhand.RequestHeader.v1"


class ResponseHeader(ctypes.Structure):
    """`inhand.ResponseHeader.v1` (32 bytes)."""

    _fields_ = [
        ("sequence", ctypes.c_uint64),
        ("generation", ctypes.c_uint64),
        ("status", ctypes.c_uint32),
        ("bad_field", ctypes.c_uint32),
        ("bad_index", ctypes.c_uint32),
        ("_reserved", ctypes.c_uint32),
    ]

    @staticmethod
    def type_name() -> str:
        return "inhand.ResponseHeader.v1"


class WirePlanRequest(ctypes.Structure):
    """`inhand.PlanRequest.v1` (240 bytes)."""

    _fields_ = [
        ("header", RequestHeader),
        ("object", ctypes.c_uint32),
        ("from_", ctypes.c_uint32),
        ("to", ctypes.c_uint32),
        ("horizon", ctypes.c_uint32),
        ("alternatives", ctypes.c_uint32),
        ("excluded_count", ctypes.c_uint32),
        ("avoided_count", ctypes.c_uint32),
        ("policy", ctypes.c_uint32),
        ("excluded", ((ctypes.c_uint32 * 2) * 16)),
        ("avoided", (ctypes.c_uint32 * 16)),
    ]

    @staticmethod
    def type_name() -> str:
        return "inhand.PlanRequest.v1"


class WirePlan(ctypes.Structure):
    """`inhand.WirePlan.v2` (536 bytes)."""

    _fields_ = [
        ("probability", ctypes.c_double),
        ("grasp_count", ctypes.c_uint32),
        ("_reserved", ctypes.c_uint32),
        ("grasps", (ctypes.c_uint32 * 33)),
        ("_reserved2", ctypes.c_uint32),
        ("step_p", (ctypes.c_double * 32)),
        ("actions", ((ctypes.c_uint8 * 4) * 32)),
    ]

    @staticmethod
    def type_name() -> str:
        return "inhand.WirePlan.v2"


class WirePlanResponse(ctypes.Structure):
    """`inhand.PlanResponse.v2` (8616 bytes)."""

    _fields_ = [
        ("header", ResponseHeader),
        ("plan_count", ctypes.c_uint32),
        ("_reserved", ctypes.c_uint32),
        ("plans", (WirePlan * 16)),
    ]

    @staticmethod
    def type_name() -> str:
        return "inhand.PlanResponse.v2"


class WirePosedPlanRequest(ctypes.Structure):
    """`inhand.PosedPlanRequest.v2` (376 bytes)."""

    _fields_ = [
        ("header", RequestHeader),
        ("object", ctypes.c_uint32),
        ("from_", ctypes.c_uint32),
        ("from_pose", ctypes.c_uint32),
        ("to", ctypes.c_uint32),
        ("to_pose", ctypes.c_uint32),
        ("horizon", ctypes.c_uint32),
        ("excluded_count", ctypes.c_uint32),
        ("avoided_count", ctypes.c_uint32),
        ("avoided_state_count", ctypes.c_uint32),
        ("policy", ctypes.c_uint32),
        ("excluded", ((ctypes.c_uint32 * 2) * 16)),
        ("avoided", (ctypes.c_uint32 * 16)),
        ("avoided_states", ((ctypes.c_uint32 * 2) * 16)),
    ]

    @staticmethod
    def type_name() -> str:
        return "inhand.PosedPlanRequest.v2"


class WirePosedPlan(ctypes.Structure):
    """`inhand.WirePosedPlan.v1` (664 bytes)."""

    _fields_ = [
        ("probability", ctypes.c_double),
        ("state_count", ctypes.c_uint32),
        ("_reserved", ctypes.c_uint32),
        ("grasps", (ctypes.c_uint32 * 33)),
        ("poses", (ctypes.c_uint32 * 33)),
        ("step_p", (ctypes.c_double * 32)),
        ("actions", ((ctypes.c_uint8 * 4) * 32)),
    ]

    @staticmethod
    def type_name() -> str:
        return "inhand.WirePosedPlan.v1"


class WirePosedPlanResponse(ctypes.Structure):
    """`inhand.PosedPlanResponse.v1` (704 bytes)."""

    _fields_ = [
        ("header", ResponseHeader),
        ("pose_classes", ctypes.c_uint32),
        ("from_pose", ctypes.c_uint32),
        ("plan", WirePosedPlan),
    ]

    @staticmethod
    def type_name() -> str:
        return "inhand.PosedPlanResponse.v1"


class WireCandidate(ctypes.Structure):
    """`inhand.WireCandidate.v1` (32 bytes)."""

    _fields_ = [
        ("grasp", ctypes.c_uint32),
        ("has_quality", ctypes.c_uint32),
        ("quality", ctypes.c_double),
        ("id", ctypes.c_uint64),
        ("has_id", ctypes.c_uint32),
        ("_reserved", ctypes.c_uint32),
    ]

    @staticmethod
    def type_name() -> str:
        return "inhand.WireCandidate.v1"


class WireRankRequest(ctypes.Structure):
    """`inhand.RankRequest.v1` (2088 bytes)."""

    _fields_ = [
        ("header", RequestHeader),
        ("object", ctypes.c_uint32),
        ("task", ctypes.c_uint32),
        ("method", ctypes.c_uint32),
        ("candidate_count", ctypes.c_uint32),
        ("parameter", ctypes.c_double),
        ("candidates", (WireCandidate * 64)),
    ]

    @staticmethod
    def type_name() -> str:
        return "inhand.RankRequest.v1"


class WireRanked(ctypes.Structure):
    """`inhand.WireRanked.v2` (592 bytes)."""

    _fields_ = [
        ("candidate", WireCandidate),
        ("request_index", ctypes.c_uint32),
        ("selected", ctypes.c_uint32),
        ("relevance", ctypes.c_double),
        ("score", ctypes.c_double),
        ("plan", WirePlan),
    ]

    @staticmethod
    def type_name() -> str:
        return "inhand.WireRanked.v2"


class WireRankResponse(ctypes.Structure):
    """`inhand.RankResponse.v2` (37928 bytes)."""

    _fields_ = [
        ("header", ResponseHeader),
        ("count", ctypes.c_uint32),
        ("_reserved", ctypes.c_uint32),
        ("ranked", (WireRanked * 64)),
    ]

    @staticmethod
    def type_name() -> str:
        return "inhand.RankResponse.v2"


class WireClassifyRequest(ctypes.Structure):
    """`inhand.ClassifyRequest.v1` (32 bytes)."""

    _fields_ = [
        ("header", RequestHeader),
        ("diameter_mm", ctypes.c_double),
        ("length_mm", ctypes.c_double),
    ]

    @staticmethod
    def type_name() -> str:
        return "inhand.ClassifyRequest.v1"


class WireClassifyResponse(ctypes.Structure):
    """`inhand.ClassifyResponse.v1` (168 bytes)."""

    _fields_ = [
        ("header", ResponseHeader),
        ("class_", ctypes.c_uint32),
        ("class_count", ctypes.c_uint32),
        ("posterior", (ctypes.c_double * 16)),
    ]

    @staticmethod
    def type_name() -> str:
        return "inhand.ClassifyResponse.v1"


class WireInfoRequest(ctypes.Structure):
    """`inhand.InfoRequest.v1` (16 bytes)."""

    _fields_ = [
        ("header", RequestHeader),
    ]

    @staticmethod
    def type_name() -> str:
        return "inhand.InfoRequest.v1"


class WirePercentiles(ctypes.Structure):
    """`inhand.Percentiles.v1` (40 bytes)."""

    _fields_ = [
        ("p50_ns", ctypes.c_uint64),
        ("p90_ns", ctypes.c_uint64),
        ("p99_ns", ctypes.c_uint64),
        ("p999_ns", ctypes.c_uint64),
        ("max_ns", ctypes.c_uint64),
    ]

    @staticmethod
    def type_name() -> str:
        return "inhand.Percentiles.v1"


class WireStatsResponse(ctypes.Structure):
    """`inhand.StatsResponse.v5` (3200 bytes)."""

    _fields_ = [
        ("header", ResponseHeader),
        ("uptime_ns", ctypes.c_uint64),
        ("pid", ctypes.c_uint32),
        ("serving_mode", ctypes.c_uint32),
        ("kind_count", ctypes.c_uint32),
        ("_reserved", ctypes.c_uint32),
        ("requests", ((ctypes.c_uint64 * 7) * 32)),
        ("latency", (WirePercentiles * 32)),
        ("events_folded", ctypes.c_uint64),
        ("last_sequence", ctypes.c_uint64),
        ("queue_depth", ctypes.c_uint32),
        ("queue_capacity", ctypes.c_uint32),
        ("model_fingerprint", ctypes.c_uint64),
        ("catalog_fingerprint", ctypes.c_uint64),
        ("horizon", ctypes.c_uint32),
        ("object_count", ctypes.c_uint32),
        ("prior_weight", ctypes.c_double),
        ("hot_path_allocations", ctypes.c_uint64),
        ("transport_allocations", ctypes.c_uint64),
    ]

    @staticmethod
    def type_name() -> str:
        return "inhand.StatsResponse.v5"


class WireImportedOrigin(ctypes.Structure):
    """`inhand.ImportedOrigin.v1` (48 bytes)."""

    _fields_ = [
        ("origin_hi", ctypes.c_uint64),
        ("origin_lo", ctypes.c_uint64),
        ("last", ctypes.c_uint64),
        ("imported_unix_ns", ctypes.c_uint64),
        ("attempts", ctypes.c_uint64),
        ("transitions", ctypes.c_uint32),
        ("_reserved", ctypes.c_uint32),
    ]

    @staticmethod
    def type_name() -> str:
        return "inhand.ImportedOrigin.v1"


class WireImportsResponse(ctypes.Structure):
    """`inhand.ImportsResponse.v1` (3112 bytes)."""

    _fields_ = [
        ("header", ResponseHeader),
        ("count", ctypes.c_uint32),
        ("total", ctypes.c_uint32),
        ("origins", (WireImportedOrigin * 64)),
    ]

    @staticmethod
    def type_name() -> str:
        return "inhand.ImportsResponse.v1"


class WireOutcomeRequest(ctypes.Structure):
    """`inhand.OutcomeRequest.v3` (40 bytes)."""

    _fields_ = [
        ("header", RequestHeader),
        ("object", ctypes.c_uint32),
        ("from_", ctypes.c_uint32),
        ("to", ctypes.c_uint32),
        ("success", ctypes.c_uint32),
        ("actions", (ctypes.c_uint8 * 4)),
        ("from_pose", ctypes.c_uint16),
        ("to_pose", ctypes.c_uint16),
    ]

    @staticmethod
    def type_name() -> str:
        return "inhand.OutcomeRequest.v3"


class WireOutcomeResponse(ctypes.Structure):
    """`inhand.OutcomeResponse.v1` (40 bytes)."""

    _fields_ = [
        ("header", ResponseHeader),
        ("queue_depth", ctypes.c_uint32),
        ("_reserved", ctypes.c_uint32),
    ]

    @staticmethod
    def type_name() -> str:
        return "inhand.OutcomeResponse.v1"


class WireDemonstrationRequest(ctypes.Structure):
    """`inhand.DemonstrationRequest.v1` (160 bytes)."""

    _fields_ = [
        ("header", RequestHeader),
        ("object", ctypes.c_uint32),
        ("grasp_count", ctypes.c_uint32),
        ("grasps", (ctypes.c_uint32 * 33)),
        ("_reserved", ctypes.c_uint32),
    ]

    @staticmethod
    def type_name() -> str:
        return "inhand.DemonstrationRequest.v1"


class WireDemonstrationResponse(ctypes.Structure):
    """`inhand.DemonstrationResponse.v1` (40 bytes)."""

    _fields_ = [
        ("header", ResponseHeader),
        ("queue_depth", ctypes.c_uint32),
        ("transitions", ctypes.c_uint32),
    ]

    @staticmethod
    def type_name() -> str:
        return "inhand.DemonstrationResponse.v1"


class WireStreamedOutcome(ctypes.Structure):
    """`inhand.StreamedOutcome.v1` (24 bytes)."""

    _fields_ = [
        ("object", ctypes.c_uint32),
        ("from_", ctypes.c_uint32),
        ("to", ctypes.c_uint32),
        ("success", ctypes.c_uint32),
        ("actions", (ctypes.c_uint8 * 4)),
        ("from_pose", ctypes.c_uint16),
        ("to_pose", ctypes.c_uint16),
    ]

    @staticmethod
    def type_name() -> str:
        return "inhand.StreamedOutcome.v1"


class WireOutcomeStreamRequest(ctypes.Structure):
    """`inhand.OutcomeStreamRequest.v1` (1568 bytes)."""

    _fields_ = [
        ("header", RequestHeader),
        ("first", ctypes.c_uint64),
        ("count", ctypes.c_uint32),
        ("_reserved", ctypes.c_uint32),
        ("outcomes", (WireStreamedOutcome * 64)),
    ]

    @staticmethod
    def type_name() -> str:
        return "inhand.OutcomeStreamRequest.v1"


class WireOutcomeStreamResponse(ctypes.Structure):
    """`inhand.OutcomeStreamResponse.v1` (48 bytes)."""

    _fields_ = [
        ("header", ResponseHeader),
        ("acked_through", ctypes.c_uint64),
        ("queue_depth", ctypes.c_uint32),
        ("_reserved", ctypes.c_uint32),
    ]

    @staticmethod
    def type_name() -> str:
        return "inhand.OutcomeStreamResponse.v1"


class WirePosedAlternativesRequest(ctypes.Structure):
    """`inhand.PosedAlternativesRequest.v1` (384 bytes)."""

    _fields_ = [
        ("query", WirePosedPlanRequest),
        ("alternatives", ctypes.c_uint32),
        ("_reserved", ctypes.c_uint32),
    ]

    @staticmethod
    def type_name() -> str:
        return "inhand.PosedAlternativesRequest.v1"


class WirePosedAlternativesResponse(ctypes.Structure):
    """`inhand.PosedAlternativesResponse.v1` (10672 bytes)."""

    _fields_ = [
        ("header", ResponseHeader),
        ("pose_classes", ctypes.c_uint32),
        ("from_pose", ctypes.c_uint32),
        ("plan_count", ctypes.c_uint32),
        ("_reserved", ctypes.c_uint32),
        ("plans", (WirePosedPlan * 16)),
    ]

    @staticmethod
    def type_name() -> str:
        return "inhand.PosedAlternativesResponse.v1"


class WireClassifyCloudRequest(ctypes.Structure):
    """`inhand.ClassifyCloudRequest.v1` (786456 bytes)."""

    _fields_ = [
        ("header", RequestHeader),
        ("point_count", ctypes.c_uint32),
        ("_reserved", ctypes.c_uint32),
        ("points", ((ctypes.c_float * 3) * 65536)),
    ]

    @staticmethod
    def type_name() -> str:
        return "inhand.ClassifyCloudRequest.v1"


class WireClassifyCloudResponse(ctypes.Structure):
    """`inhand.ClassifyCloudResponse.v1` (264 bytes)."""

    _fields_ = [
        ("header", ResponseHeader),
        ("class_", ctypes.c_uint32),
        ("class_count", ctypes.c_uint32),
        ("method", ctypes.c_uint32),
        ("_reserved", ctypes.c_uint32),
        ("diameter_mm", ctypes.c_double),
        ("length_mm", ctypes.c_double),
        ("axis", (ctypes.c_double * 3)),
        ("centre_mm", (ctypes.c_double * 3)),
        ("rms_mm", ctypes.c_double),
        ("inlier_fraction", ctypes.c_double),
        ("arc_degrees", ctypes.c_double),
        ("posterior", (ctypes.c_double * 16)),
    ]

    @staticmethod
    def type_name() -> str:
        return "inhand.ClassifyCloudResponse.v1"


class WireDemonstrationsRequest(ctypes.Structure):
    """`inhand.DemonstrationsRequest.v1` (24 bytes)."""

    _fields_ = [
        ("header", RequestHeader),
        ("object", ctypes.c_uint32),
        ("_reserved", ctypes.c_uint32),
    ]

    @staticmethod
    def type_name() -> str:
        return "inhand.DemonstrationsRequest.v1"


class WireDemonstrationsResponse(ctypes.Structure):
    """`inhand.DemonstrationsResponse.v1` (143808 bytes)."""

    _fields_ = [
        ("header", ResponseHeader),
        ("object", ctypes.c_uint32),
        ("grasp_count", ctypes.c_uint32),
        ("policy_prior_weight", ctypes.c_double),
        ("transitions", ctypes.c_uint64),
        ("counts", (ctypes.c_uint32 * 35937)),
        ("_reserved", ctypes.c_uint32),
    ]

    @staticmethod
    def type_name() -> str:
        return "inhand.DemonstrationsResponse.v1"


class WireModelResponse(ctypes.Structure):
    """`inhand.ModelResponse.v3` (845120 bytes)."""

    _fields_ = [
        ("header", ResponseHeader),
        ("object_count", ctypes.c_uint32),
        ("grasp_count", ctypes.c_uint32),
        ("horizon", ctypes.c_uint32),
        ("class_count", ctypes.c_uint32),
        ("prior_weight", ctypes.c_double),
        ("catalog_fingerprint", ctypes.c_uint64),
        ("model_fingerprint", ctypes.c_uint64),
        ("simple_p", ctypes.c_double),
        ("complex_p", ctypes.c_double),
        ("pool_strength", ctypes.c_double),
        ("prior", (ctypes.c_uint32 * 1089)),
        ("_reserved2", ctypes.c_uint32),
        ("p", (ctypes.c_double * 34848)),
        ("attempts", (ctypes.c_uint32 * 34848)),
        ("successes", (ctypes.c_uint32 * 34848)),
        ("own_attempts", (ctypes.c_uint32 * 34848)),
        ("own_successes", (ctypes.c_uint32 * 34848)),
        ("origin_hi", ctypes.c_uint64),
        ("origin_lo", ctypes.c_uint64),
        ("last_sequence", ctypes.c_uint64),
        ("object_diameter_mm", (ctypes.c_double * 32)),
        ("object_length_mm", (ctypes.c_double * 32)),
        ("object_class", (ctypes.c_uint32 * 32)),
        ("grasp_slugs", ((ctypes.c_uint8 * 32) * 33)),
        ("grasp_names", ((ctypes.c_uint8 * 32) * 33)),
        ("class_slugs", ((ctypes.c_uint8 * 32) * 16)),
        ("object_names", ((ctypes.c_uint8 * 32) * 32)),
    ]

    @staticmethod
    def type_name() -> str:
        return "inhand.ModelResponse.v3"


class WireImportRequest(ctypes.Structure):
    """`inhand.ImportRequest.v1` (557632 bytes)."""

    _fields_ = [
        ("header", RequestHeader),
        ("origin_hi", ctypes.c_uint64),
        ("origin_lo", ctypes.c_uint64),
        ("first", ctypes.c_uint64),
        ("last", ctypes.c_uint64),
        ("catalog_fingerprint", ctypes.c_uint64),
        ("object_count", ctypes.c_uint32),
        ("grasp_count", ctypes.c_uint32),
        ("attempts", (ctypes.c_uint64 * 34848)),
        ("successes", (ctypes.c_uint64 * 34848)),
    ]

    @staticmethod
    def type_name() -> str:
        return "inhand.ImportRequest.v1"


class WireImportResponse(ctypes.Structure):
    """`inhand.ImportResponse.v1` (48 bytes)."""

    _fields_ = [
        ("header", ResponseHeader),
        ("added", ctypes.c_uint32),
        ("transitions", ctypes.c_uint32),
        ("imported_last", ctypes.c_uint64),
    ]

    @staticmethod
    def type_name() -> str:
        return "inhand.ImportResponse.v1"


class WireFleetPeer(ctypes.Structure):
    """`inhand.FleetPeer.v1` (72 bytes)."""

    _fields_ = [
        ("origin_hi", ctypes.c_uint64),
        ("origin_lo", ctypes.c_uint64),
        ("published_last", ctypes.c_uint64),
        ("seen_unix_ns", ctypes.c_uint64),
        ("present", ctypes.c_uint32),
        ("own", ctypes.c_uint32),
        ("name", (ctypes.c_uint8 * 32)),
    ]

    @staticmethod
    def type_name() -> str:
        return "inhand.FleetPeer.v1"


class WireFleetResponse(ctypes.Structure):
    """`inhand.FleetResponse.v1` (4648 bytes)."""

    _fields_ = [
        ("header", ResponseHeader),
        ("count", ctypes.c_uint32),
        ("total", ctypes.c_uint32),
        ("peers", (WireFleetPeer * 64)),
    ]

    @staticmethod
    def type_name() -> str:
        return "inhand.FleetResponse.v1"


class WirePoliciesHeader(ctypes.Structure):
    """`inhand.PoliciesHeader.v2` (88 bytes)."""

    _fields_ = [
        ("version", ctypes.c_uint32),
        ("grasps", ctypes.c_uint32),
        ("objects", ctypes.c_uint32),
        ("horizon", ctypes.c_uint32),
        ("generation", ctypes.c_uint64),
        ("fingerprint", ctypes.c_uint64),
        ("catalog_fingerprint", ctypes.c_uint64),
        ("published_unix_ns", ctypes.c_uint64),
        ("words", ctypes.c_uint64),
        ("probabilities_at", ctypes.c_uint64),
        ("values_at", ctypes.c_uint64),
        ("next_at", ctypes.c_uint64),
        ("actions_at", ctypes.c_uint64),
    ]

    @staticmethod
    def type_name() -> str:
        return "inhand.PoliciesHeader.v2"


class WireModelUpdate(ctypes.Structure):
    """`inhand.ModelUpdate.v1` (72 bytes)."""

    _fields_ = [
        ("version", ctypes.c_uint32),
        ("objects", ctypes.c_uint32),
        ("generation", ctypes.c_uint64),
        ("previous_generation", ctypes.c_uint64),
        ("model_fingerprint", ctypes.c_uint64),
        ("changed", ctypes.c_uint64),
        ("events", ctypes.c_uint64),
        ("events_folded", ctypes.c_uint64),
        ("imports", ctypes.c_uint64),
        ("published_unix_ns", ctypes.c_uint64),
    ]

    @staticmethod
    def type_name() -> str:
        return "inhand.ModelUpdate.v1"


#: Every payload structure, by iceoryx2 type name.
BY_TYPE_NAME: dict[str, type[ctypes.Structure]] = {
    "inhand.RequestHeader.v1": RequestHeader,
    "inhand.ResponseHeader.v1": ResponseHeader,
    "inhand.PlanRequest.v1": WirePlanRequest,
    "inhand.WirePlan.v2": WirePlan,
    "inhand.PlanResponse.v2": WirePlanResponse,
    "inhand.PosedPlanRequest.v2": WirePosedPlanRequest,
    "inhand.WirePosedPlan.v1": WirePosedPlan,
    "inhand.PosedPlanResponse.v1": WirePosedPlanResponse,
    "inhand.RankRequest.v1": WireRankRequest,
    "inhand.WireCandidate.v1": WireCandidate,
    "inhand.RankResponse.v2": WireRankResponse,
    "inhand.WireRanked.v2": WireRanked,
    "inhand.ClassifyRequest.v1": WireClassifyRequest,
    "inhand.ClassifyResponse.v1": WireClassifyResponse,
    "inhand.InfoRequest.v1": WireInfoRequest,
    "inhand.StatsResponse.v5": WireStatsResponse,
    "inhand.Percentiles.v1": WirePercentiles,
    "inhand.ImportedOrigin.v1": WireImportedOrigin,
    "inhand.ImportsResponse.v1": WireImportsResponse,
    "inhand.OutcomeRequest.v3": WireOutcomeRequest,
    "inhand.OutcomeResponse.v1": WireOutcomeResponse,
    "inhand.DemonstrationRequest.v1": WireDemonstrationRequest,
    "inhand.DemonstrationResponse.v1": WireDemonstrationResponse,
    "inhand.OutcomeStreamRequest.v1": WireOutcomeStreamRequest,
    "inhand.StreamedOutcome.v1": WireStreamedOutcome,
    "inhand.OutcomeStreamResponse.v1": WireOutcomeStreamResponse,
    "inhand.PosedAlternativesRequest.v1": WirePosedAlternativesRequest,
    "inhand.PosedAlternativesResponse.v1": WirePosedAlternativesResponse,
    "inhand.ClassifyCloudRequest.v1": WireClassifyCloudRequest,
    "inhand.ClassifyCloudResponse.v1": WireClassifyCloudResponse,
    "inhand.DemonstrationsRequest.v1": WireDemonstrationsRequest,
    "inhand.DemonstrationsResponse.v1": WireDemonstrationsResponse,
    "inhand.ModelResponse.v3": WireModelResponse,
    "inhand.ImportRequest.v1": WireImportRequest,
    "inhand.ImportResponse.v1": WireImportResponse,
    "inhand.FleetPeer.v1": WireFleetPeer,
    "inhand.FleetResponse.v1": WireFleetResponse,
    "inhand.PoliciesHeader.v2": WirePoliciesHeader,
    "inhand.ModelUpdate.v1": WireModelUpdate,
}


class Endpoint(NamedTuple):
    """One endpoint of the contract's list: its service (`P/<service>`), payloads, the
    daemon thread that serves it, the event service to notify after sending (`None`:
    the bridge polls; `wake-server` is not notified when the daemon spins), and the
    request kind `stats` counts it as."""

    service: str
    request: type[ctypes.Structure]
    response: type[ctypes.Structure]
    runs: str
    wake: str | None
    kind: int


#: Every endpoint, by service name, in the list's order.
ENDPOINTS: dict[str, Endpoint] = {
    "plan": Endpoint("plan", WirePlanRequest, WirePlanResponse, "request-thread", "wake-server", 0),
    "posed-plan": Endpoint("posed-plan", WirePosedPlanRequest, WirePosedPlanResponse, "request-thread", "wake-server", 11),
    "rank": Endpoint("rank", WireRankRequest, WireRankResponse, "request-thread", "wake-server", 2),
    "classify": Endpoint("classify", WireClassifyRequest, WireClassifyResponse, "request-thread", "wake-server", 3),
    "stats": Endpoint("stats", WireInfoRequest, WireStatsResponse, "request-thread", "wake-server", 5),
    "imports": Endpoint("imports", WireInfoRequest, WireImportsResponse, "request-thread", "wake-server", 10),
    "outcome": Endpoint("outcome", WireOutcomeRequest, WireOutcomeResponse, "learner", "wake-server", 4),
    "demonstration": Endpoint("demonstration", WireDemonstrationRequest, WireDemonstrationResponse, "learner", "wake-server", 7),
    "outcome-stream": Endpoint("outcome-stream", WireOutcomeStreamRequest, WireOutcomeStreamResponse, "learner", "wake-server", 15),
    "posed-alternatives": Endpoint("posed-alternatives", WirePosedAlternativesRequest, WirePosedAlternativesResponse, "worker", "wake-worker", 13),
    "classify-cloud": Endpoint("classify-cloud", WireClassifyCloudRequest, WireClassifyCloudResponse, "maintenance", "wake-maintenance", 14),
    "demonstrations": Endpoint("demonstrations", WireDemonstrationsRequest, WireDemonstrationsResponse, "maintenance", "wake-maintenance", 8),
    "model": Endpoint("model", WireInfoRequest, WireModelResponse, "maintenance", "wake-maintenance", 6),
    "import": Endpoint("import", WireImportRequest, WireImportResponse, "maintenance", "wake-maintenance", 9),
    "fleet": Endpoint("fleet", WireInfoRequest, WireFleetResponse, "bridge", None, 12),
}

#: The request kinds `stats` counts, by code.
KINDS: dict[int, str] = {
    0: "plan",
    1: "alternatives",
    2: "rank",
    3: "classify",
    4: "outcome",
    5: "stats",
    6: "model",
    7: "demonstration",
    8: "demonstrations",
    9: "import",
    10: "imports",
    11: "posed-plan",
    12: "fleet",
    13: "posed-alternatives",
    14: "classify-cloud",
    15: "outcome-stream",
}

#: Kinds the statistics' arrays hold.
MAX_KINDS = 32
