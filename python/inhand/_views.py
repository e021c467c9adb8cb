"""The hot payloads (plan, rank) written and read in place in shared memory with
precompiled `struct` formats, which cost a fraction of ctypes attribute access.

Offsets come from the ctypes structures of `_wire` (the one Python copy of the
layout, checked against the Rust types); `tests/test_layout.py` checks that each
format covers exactly the fields it names, at their offsets.
"""

from __future__ import annotations

import ctypes
import struct

from . import _wire as w
from .actions import ACTION_NAMES
from .results import PosedPlan, Plan, Ranked

#: `RequestHeader`: version, reserved, sequence.
REQUEST_HEADER = struct.Struct("<IIQ")
#: `ResponseHeader`: sequence, generation, status, bad_field, bad_index (reserved skipped).
RESPONSE_HEADER = struct.Struct("<QQIII4x")
#: `WirePlanRequest` from `object` to `policy`: object, from, to, horizon,
#: alternatives, excluded_count, avoided_count, policy.
PLAN_REQUEST = struct.Struct("<8I")
PLAN_REQUEST_AT = w.WirePlanRequest.object.offset
#: `WireRankRequest` from `object` to `parameter`: object, task, method,
#: candidate_count, parameter.
RANK_REQUEST = struct.Struct("<4Id")
RANK_REQUEST_AT = w.WireRankRequest.object.offset
#: `WireCandidate`: grasp, has_quality, quality, id, has_id (reserved skipped).
CANDIDATE = struct.Struct("<IIdQI4x")
CANDIDATES_AT = w.WireRankRequest.candidates.offset
#: `WirePlan`'s head: probability, grasp_count.
PLAN_HEAD = struct.Struct("<dI")
PLAN_GRASPS_AT = w.WirePlan.grasps.offset
PLAN_STEPS_AT = w.WirePlan.step_p.offset
PLAN_ACTIONS_AT = w.WirePlan.actions.offset
PLAN_SIZE = ctypes.sizeof(w.WirePlan)
#: `WireRanked` before its plan: the candidate (as `CANDIDATE`), request_index,
#: selected, relevance, score.
RANKED_HEAD = struct.Struct("<IIdQI4xIIdd")
RANKED_PLAN_AT = w.WireRanked.plan.offset
RANKED_SIZE = RANKED_PLAN_AT + PLAN_SIZE
#: `RANKED_HEAD` and then its plan's head, in one read.
RANKED_WITH_PLAN_HEAD = struct.Struct("<IIdQI4xIIdddI")
#: Counts and where the lists start in the responses.
PLAN_COUNT_AT = w.WirePlanResponse.plan_count.offset
PLANS_AT = w.WirePlanResponse.plans.offset
RANK_COUNT_AT = w.WireRankResponse.count.offset
RANKED_AT = w.WireRankResponse.ranked.offset
COUNT = struct.Struct("<I")

MAX_GRASPS = 33
MAX_PLANS = 16
MAX_RANKED = 64
_U32S = [struct.Struct(f"<{n}I") for n in range(MAX_GRASPS + 1)]
_F64S = [struct.Struct(f"<{n}d") for n in range(MAX_GRASPS)]
_ACTION_CODES = struct.Struct("<4B")


class Malformed(Exception):
    """A response out of the contract's ranges (raised as InhandError by the client)."""


def action_names(codes: bytes) -> list[str]:
    """One step's action codes (codes, then zeros) as names (`#code` for a code this
    package's library does not have, from a newer daemon)."""
    used = codes.split(b"\0", 1)[0]
    if any(codes[len(used):]):
        raise Malformed("an action code follows a 0")
    return [ACTION_NAMES[c - 1] if c <= len(ACTION_NAMES) else f"#{c}" for c in used]


def plan_at(mem, at: int) -> Plan:
    """The `WirePlan` at offset `at`."""
    probability, count = PLAN_HEAD.unpack_from(mem, at)
    if count > MAX_GRASPS:
        raise Malformed(f"a plan of {count} grasps (at most {MAX_GRASPS})")
    grasps = list(_U32S[count].unpack_from(mem, at + PLAN_GRASPS_AT))
    steps = list(_F64S[count - 1].unpack_from(mem, at + PLAN_STEPS_AT)) if count > 1 else []
    actions = []
    for k in range(max(count - 1, 0)):
        codes = bytes(_ACTION_CODES.unpack_from(mem, at + PLAN_ACTIONS_AT + 4 * k))
        actions.append(action_names(codes))
    return Plan(grasps, probability, steps, actions)


def posed_plan(mem) -> PosedPlan:
    """The plan of a `WirePosedPlanResponse`, every field checked."""
    answer = w.WirePosedPlanResponse.from_buffer_copy(mem)
    return _posed_route(answer.pose_classes, answer.from_pose, answer.plan)


def posed_alternatives(mem) -> list[PosedPlan]:
    """The sequences of a `WirePosedAlternativesResponse`, best first, every field
    checked."""
    answer = w.WirePosedAlternativesResponse.from_buffer_copy(mem)
    count = answer.plan_count
    if count > MAX_PLANS:
        raise Malformed(f"{count} alternatives (at most {MAX_PLANS})")
    found = [_posed_route(answer.pose_classes, answer.from_pose, answer.plans[k]) for k in range(count)]
    if not all(p.reachable for p in found):
        raise Malformed("an unreachable alternative")
    return found


def _posed_route(classes: int, start: int, plan) -> PosedPlan:
    """One `WirePosedPlan` of an object with `classes` pose classes, started in pose
    `start`."""
    if classes < 1 or not 1 <= start <= classes:
        raise Malformed(f"start pose {start} of {classes} pose classes")
    count = plan.state_count
    if count > MAX_GRASPS:
        raise Malformed(f"a plan of {count} states (at most {MAX_GRASPS})")
    states = [(plan.grasps[k], plan.poses[k]) for k in range(count)]
    if any(not 1 <= g <= MAX_GRASPS or not 1 <= p <= classes for g, p in states):
        raise Malformed("a state outside the taxonomy or the object's pose classes")
    steps = [plan.step_p[k] for k in range(max(count - 1, 0))]
    actions = [action_names(bytes(plan.actions[k])) for k in range(max(count - 1, 0))]
    return PosedPlan(states, plan.probability, steps, actions, classes, start)


def plans(mem) -> list[Plan]:
    """The plans of a `WirePlanResponse`."""
    (count,) = COUNT.unpack_from(mem, PLAN_COUNT_AT)
    if count > MAX_PLANS:
        raise Malformed(f"{count} plans (at most {MAX_PLANS})")
    return [plan_at(mem, PLANS_AT + k * PLAN_SIZE) for k in range(count)]


def ranked(mem) -> list[Ranked]:
    """The entries of a `WireRankResponse`, best first. Their plans are decoded later,
    from a copy of the answer's used part (the shared sample is released on return)."""
    (count,) = COUNT.unpack_from(mem, RANK_COUNT_AT)
    if count > MAX_RANKED:
        raise Malformed(f"{count} ranked candidates (at most {MAX_RANKED})")
    answer = ctypes.string_at(ctypes.addressof(mem), RANKED_AT + count * RANKED_SIZE)
    out = []
    head, at = RANKED_WITH_PLAN_HEAD.unpack_from, RANKED_AT
    for _ in range(count):
        grasp, has_q, q, ident, has_id, _, selected, relevance, score, _, n = head(answer, at)
        if n > MAX_GRASPS:  # checked now, so that reading the plan later cannot fail
            raise Malformed(f"a plan of {n} grasps (at most {MAX_GRASPS})")
        out.append(
            Ranked(
                grasp, q if has_q else None, ident if has_id else None, selected == 1, relevance, score,
                answer, at + RANKED_PLAN_AT,
            )
        )
        at += RANKED_SIZE
    return out
