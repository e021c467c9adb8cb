"""The sentence for a refusal, in the same words as the Rust client.

The daemon answers a refusal with three integers (status, field, index). Like the Rust
client (`Call::refusal` in `schemas/src/endpoint/`), this module asks the core's checks
again, in the same order, about what was sent: when they find the fault the daemon
named, the sentence is theirs ("horizon 40 is outside 1..=32"); otherwise it is the
bare rejection ("the daemon refused the request: invalid-field in field reserved").
`tests/test_refusals.py` holds every sentence to `schemas/refusals.json`, which the Rust
side writes from its own types.

Names given as text are resolved as `inhand_policies` does (`grasp_key`, `object_key`,
`slugify`) and refused with the same sentences.
"""

from __future__ import annotations

import decimal
import math
from typing import Optional, Sequence

#: Status codes of the contract (`schemas/src/codes.rs`, `mod status`), by code.
STATUS_NAMES = (
    "ok", "invalid-field", "capacity-exceeded", "unsupported-version", "busy-retry",
    "shutting-down", "storage-failed",
)
OK, INVALID_FIELD, CAPACITY_EXCEEDED, UNSUPPORTED_VERSION, BUSY_RETRY, SHUTTING_DOWN, STORAGE_FAILED = range(7)

#: Field codes (`mod field`), by code: the names `Rejected.field` carries.
FIELD_NAMES = (
    "none", "version", "object", "from", "to", "horizon", "alternatives", "excluded_count",
    "excluded", "avoided_count", "avoided", "method", "parameter", "candidate_count",
    "candidate.grasp", "candidate.quality", "candidate.has_id", "diameter_mm", "length_mm",
    "success", "reserved", "policy", "grasp_count", "grasps", "origin", "sequence", "catalog",
    "counts", "actions", "from_pose", "to_pose", "avoided_state_count", "avoided_states",
    "point_count", "points", "count",
)
(F_NONE, F_VERSION, F_OBJECT, F_FROM, F_TO, F_HORIZON, F_ALTERNATIVES, F_EXCLUDED_COUNT,
 F_EXCLUDED, F_AVOIDED_COUNT, F_AVOIDED, F_METHOD, F_PARAMETER, F_CANDIDATE_COUNT,
 F_CANDIDATE_GRASP, F_CANDIDATE_QUALITY, F_CANDIDATE_ID, F_DIAMETER, F_LENGTH, F_SUCCESS,
 F_RESERVED, F_POLICY, F_GRASP_COUNT, F_GRASPS, F_ORIGIN, F_SEQUENCE, F_CATALOG, F_COUNTS,
 F_ACTIONS, F_FROM_POSE, F_TO_POSE, F_AVOIDED_STATE_COUNT, F_AVOIDED_STATES, F_POINT_COUNT,
 F_POINTS, F_OUTCOME_COUNT) = range(36)

# Limits of the contract (`inhand_policies`, `inhand_schemas`).
GRASP_ID_MAX = 33
MAX_HORIZON = 32
MAX_ALTERNATIVES = 16
MAX_EXCLUDED = 16
MAX_AVOIDED = 16
MAX_CANDIDATES = 64
MAX_PLAN_GRASPS = 33

#: A rejection as the response header carries it: (status, field, index).
Rejection = tuple[int, int, int]


def invalid(field: int, index: int = 0) -> Rejection:
    return (INVALID_FIELD, field, index)


def capacity(field: int) -> Rejection:
    return (CAPACITY_EXCEEDED, field, 0)


def rust_float(x: float) -> str:
    """`x` as Rust's `{}` prints an f64: the shortest digits that round-trip, never an
    exponent, no `.0` on whole numbers, `NaN`, `inf`."""
    if math.isnan(x):
        return "NaN"
    if math.isinf(x):
        return "inf" if x > 0 else "-inf"
    text = format(decimal.Decimal(repr(float(x))), "f")
    return text[:-2] if text.endswith(".0") else text


def bare(rejection: Rejection) -> str:
    """The rejection's own words (Rust: `Display for Rejection`)."""
    status, field, index = rejection
    name = STATUS_NAMES[status] if 0 <= status < len(STATUS_NAMES) else "unknown-status"
    text = f"the daemon refused the request: {name}"
    if field != F_NONE:
        text += f" in field {FIELD_NAMES[field] if 0 <= field < len(FIELD_NAMES) else 'unknown-field'}"
        if index > 0:
            text += f" (entry {index})"
    return text


# The core's checks, each giving the first fault as (rejection, sentence), or None.
Fault = Optional[tuple[Rejection, str]]


def _object_fault(object: int, objects: int) -> Fault:
    if not 0 <= object < objects:
        return invalid(F_OBJECT), f"object {object} is not a known object"
    return None


def _grasp_ok(grasp: int, grasps: int) -> bool:
    return 1 <= grasp <= grasps


def _ends_fault(sent: dict, size: tuple[int, int]) -> Fault:
    """The object, then the from and to grasps, as plans and outcomes check them."""
    grasps, objects = size
    fault = _object_fault(sent["object"], objects)
    if fault:
        return fault
    if not _grasp_ok(sent["from"], grasps):
        return invalid(F_FROM), f"from grasp {sent['from']} is not in the taxonomy"
    if not _grasp_ok(sent["to"], grasps):
        return invalid(F_TO), f"to grasp {sent['to']} is not in the taxonomy"
    return None


def plan_fault(sent: dict, size: tuple[int, int]) -> Fault:
    """`PlanRequest::check`: object, grasps, horizon, counts, each exclusion, each
    avoided grasp. `sent["horizon"]` 0 is the planner's horizon."""
    fault = _ends_fault(sent, size)
    if fault:
        return fault
    grasps = size[0]
    h = sent["horizon"]
    if h is not None and not 1 <= h <= MAX_HORIZON:
        return invalid(F_HORIZON), f"horizon {h} is outside 1..={MAX_HORIZON}"
    k = sent["alternatives"]
    if not 0 <= k <= MAX_ALTERNATIVES:
        return capacity(F_ALTERNATIVES), f"{k} alternatives asked; between 1 and {MAX_ALTERNATIVES} allowed"
    excluded, avoided = sent["excluded"], sent["avoided"]
    if len(excluded) > MAX_EXCLUDED:
        return capacity(F_EXCLUDED_COUNT), f"{len(excluded)} excluded transitions; at most {MAX_EXCLUDED} per request"
    if len(avoided) > MAX_AVOIDED:
        return capacity(F_AVOIDED_COUNT), f"{len(avoided)} avoided grasps; at most {MAX_AVOIDED} per request"
    for i, (a, b) in enumerate(excluded):
        if not (_grasp_ok(a, grasps) and _grasp_ok(b, grasps)):
            return invalid(F_EXCLUDED, i), (
                f"excluded transition {a}-{b} (number {i + 1} of the excluded) names a grasp outside the taxonomy"
            )
        if a == b:
            return invalid(F_EXCLUDED, i), (
                f"excluded transition {a}-{a} (number {i + 1} of the excluded) goes from a grasp to itself: "
                "staying is not a transition"
            )
    for i, g in enumerate(avoided):
        if not _grasp_ok(g, grasps):
            return invalid(F_AVOIDED, i), f"avoided grasp {g} (number {i + 1} of the avoided) is not in the taxonomy"
        if g == sent["to"] and sent["from"] != sent["to"]:
            return invalid(F_AVOIDED, i), (
                f"avoided grasp {g} is the task grasp: a plan cannot avoid the grasp it must reach"
            )
    return None


def _avoided_state(index: int, grasp: int, pose: int) -> str:
    return (
        f"avoided state {grasp}@{pose} (number {index + 1} of the avoided states) names a grasp outside the "
        "taxonomy or a pose that is not one of this object's pose classes"
    )


def posed_fault(sent: dict, size: tuple[int, int]) -> Fault:
    """`PosedRequest::check` as far as a client can judge it without the object's
    pose classes: the plan's checks, the horizon a task in any pose leaves, the
    avoided states' count and grasps. Poses are numbered from 1."""
    fault = plan_fault({**sent, "alternatives": 0}, size)
    if fault:
        return fault
    h = sent["horizon"]
    if h is not None and sent["to_pose"] is None and h >= MAX_HORIZON:
        return invalid(F_HORIZON), f"horizon {h} is outside 1..={MAX_HORIZON}"
    states = sent["avoided_states"]
    if len(states) > MAX_AVOIDED:
        return capacity(F_AVOIDED_STATE_COUNT), f"{len(states)} avoided posed states; at most {MAX_AVOIDED} per request"
    for i, (g, p) in enumerate(states):
        if not _grasp_ok(g, size[0]) or p < 1:
            return invalid(F_AVOIDED_STATES, i), _avoided_state(i, g, p)
    return None


def posed_alternatives_fault(sent: dict, size: tuple[int, int]) -> Fault:
    """The posed alternatives call's `precheck`: the count first, then the posed
    request's checks."""
    k = sent["alternatives"]
    if not 1 <= k <= MAX_ALTERNATIVES:
        return capacity(F_ALTERNATIVES), f"{k} alternatives asked; between 1 and {MAX_ALTERNATIVES} allowed"
    return posed_fault(sent, size)


def _pose_sentence(sent: dict, rejection: Rejection) -> Optional[str]:
    """A refusal in a pose field, in the core's words, from what was sent alone (the
    Rust client's `pose_refusal`)."""
    status, field, index = rejection
    if status != INVALID_FIELD:
        return None
    if field == F_FROM_POSE and sent.get("from_pose") is not None:
        return f"from pose {sent['from_pose']} is not one of this object's pose classes"
    if field == F_TO_POSE and sent.get("to_pose") is not None:
        return f"to pose {sent['to_pose']} is not one of this object's pose classes"
    states = sent.get("avoided_states", [])
    if field == F_AVOIDED_STATES and index < len(states):
        g, p = states[index]
        if g == sent["to"] and sent.get("to_pose") == p:
            return f"avoided state {g}@{p} is the task state: a plan cannot avoid the state it must reach"
        return _avoided_state(index, g, p)
    return None


#: Merge methods: wire code, default parameter and the parameter's name.
METHODS = {
    "quality-first": (0, 0.5, "quality threshold"),
    "relevance-first": (1, 0.1, "relevance threshold"),
    "weighted": (2, 0.5, "quality weight"),
}


def rank_fault(sent: dict, size: tuple[int, int]) -> Fault:
    """`RankRequest::check`: object, task, the method's parameter, the count, the
    qualities, then the candidates' grasps."""
    grasps, objects = size
    fault = _object_fault(sent["object"], objects)
    if fault:
        return fault
    if not _grasp_ok(sent["task"], grasps):
        return invalid(F_TO), f"task grasp {sent['task']} is not in the taxonomy"
    p = sent["parameter"]
    if not 0.0 <= p <= 1.0:
        return invalid(F_PARAMETER), f"{METHODS[sent['method']][2]} {rust_float(p)} is not a number in [0, 1]"
    candidates = sent["candidates"]
    if not candidates:
        return invalid(F_CANDIDATE_COUNT), "no candidates given"
    if len(candidates) > MAX_CANDIDATES:
        return capacity(F_CANDIDATE_COUNT), f"{len(candidates)} candidates; at most {MAX_CANDIDATES} per request"
    for i, (_, q, _) in enumerate(candidates):
        if q is not None and not 0.0 <= q <= 1.0:
            return invalid(F_CANDIDATE_QUALITY, i), f"candidate {i}: quality {rust_float(q)} is not a number in [0, 1]"
    for i, (g, _, _) in enumerate(candidates):
        if not _grasp_ok(g, grasps):
            return invalid(F_CANDIDATE_GRASP, i), f"candidate {i}: grasp {g} is not in the taxonomy"
    return None


def classify_fault(sent: dict) -> Fault:
    """`check_cylinder`: each dimension finite and in (0, 10000] mm (NaN fails)."""
    for field, name in ((F_DIAMETER, "diameter"), (F_LENGTH, "length")):
        x = sent[name]
        if not 0.0 < x <= 10_000.0:
            return invalid(field), f"{name} {rust_float(x)} mm is not a finite length in (0, 10000] mm"
    return None


def outcome_fault(sent: dict, size: tuple[int, int]) -> Fault:
    """`ReportedOutcome::check`: object, from, to; then, without poses, from and to the
    same; with poses (numbered from 1), a rotation to the same pose class or a grasp
    change between two pose classes."""
    fault = _ends_fault(sent, size)
    if fault:
        return fault
    a, b = sent.get("from_pose"), sent.get("to_pose")
    g, h = sent["from"], sent["to"]
    if a is None:
        if g == h:
            return invalid(F_TO), f"from and to are both grasp {g}: staying is not a transition"
        return None
    for field, end, pose in ((F_FROM_POSE, "from", a), (F_TO_POSE, "to", b)):
        if pose < 1:  # the wire's 0 is "not named"; no pose class is numbered below 1
            return invalid(field), f"{end} pose {pose} is not one of this object's pose classes"
    if g == h and a == b:
        return invalid(F_TO_POSE), f"from and to are both {g}@{a}: a trial changes the grasp or the pose class"
    if g != h and a != b:
        return invalid(F_TO_POSE), (
            f"from {g}@{a} to {h}@{b} changes both the grasp and the pose class; one transition changes one of them"
        )
    return None


def demonstration_fault(sent: dict, size: tuple[int, int]) -> Fault:
    """`Demonstration::new` then `check`: the sequence's shape, the object, then each
    grasp (in the taxonomy, not repeating the one before, the task only at the end)."""
    grasps, objects = size
    sequence = sent["grasps"]

    def shape(in_taxonomy) -> Fault:
        n = len(sequence)
        if not 2 <= n <= MAX_PLAN_GRASPS:
            rejection = capacity(F_GRASP_COUNT) if n > MAX_PLAN_GRASPS else invalid(F_GRASP_COUNT)
            return rejection, f"a demonstration has 2 to {MAX_PLAN_GRASPS} grasps, this one has {n}"
        task = sequence[-1]
        for i, g in enumerate(sequence):
            number = f"grasp {g}, number {i + 1} of the sequence,"
            if not in_taxonomy(g):
                return invalid(F_GRASPS, i), f"{number} is not in the taxonomy"
            if i > 0 and sequence[i - 1] == g:
                return invalid(F_GRASPS, i), f"{number} repeats the grasp before it: staying is not a transition"
            if g == task and i + 1 < n:
                return invalid(F_GRASPS, i), f"{number} is the task grasp (the last), reached before the end"
        return None

    # A grasp id outside 1-33 cannot be made in Rust: the taxonomy's own bound first.
    return (
        shape(lambda g: 1 <= g <= GRASP_ID_MAX)
        or _object_fault(sent["object"], objects)
        or shape(lambda g: _grasp_ok(g, grasps))
    )


def _fault(endpoint: str, sent: dict, size: tuple[int, int]) -> Fault:
    if endpoint == "plan":
        return plan_fault(sent, size)
    if endpoint == "posed-plan":
        return posed_fault(sent, size)
    if endpoint == "posed-alternatives":
        return posed_alternatives_fault(sent, size)
    if endpoint == "rank":
        return rank_fault(sent, size)
    if endpoint == "classify":
        return classify_fault(sent)
    if endpoint == "outcome":
        return outcome_fault(sent, size)
    if endpoint == "demonstration":
        return demonstration_fault(sent, size)
    if endpoint == "demonstrations":
        return _object_fault(sent["object"], size[1])
    return None


def _not_held(endpoint: str, sent: dict, rejection: Rejection) -> Optional[str]:
    """What the daemon alone can tell: an outcome's object retired (field object,
    index 1), or a grasp refused although in the taxonomy and well placed, whose only
    remaining reason is that the object's class cannot be held in it (Fig. 4.6)."""
    status, field, index = rejection
    if status != INVALID_FIELD:
        return None
    held = "(its class's compatible grasps, Fig. 4.6)"
    if endpoint == "outcome" and field == F_OBJECT and index == 1:
        return f"object {sent['object']} is retired: its history is kept, it learns no more"
    if endpoint == "outcome" and field in (F_FROM, F_TO):
        end, grasp = ("from", sent["from"]) if field == F_FROM else ("to", sent["to"])
        return f"{end} grasp {grasp} is not a grasp object {sent['object']} can be held in {held}"
    if endpoint == "demonstration" and field == F_GRASPS and index < len(sent["grasps"]):
        grasp = sent["grasps"][index]
        return f"grasp {grasp}, number {index + 1} of the sequence, is not a grasp this object can be held in {held}"
    return None


def sentence(endpoint: str, sent: dict, rejection: Rejection, size: tuple[int, int]) -> str:
    """What the Rust client says about `rejection`, the daemon's answer to `sent`
    (`size`: the catalog's (grasps, objects))."""
    if endpoint in ("posed-plan", "posed-alternatives"):
        text = _pose_sentence(sent, rejection)
        if text:
            return text
    fault = _fault(endpoint, sent, size)
    if fault is not None:
        found, text = fault
        return text if found == rejection else bare(rejection)
    posed = _pose_sentence(sent, rejection) if endpoint == "outcome" else None
    return _not_held(endpoint, sent, rejection) or posed or bare(rejection)


def value(endpoint: str, sent: dict, rejection: Rejection) -> object:
    """The value sent in the field the daemon named (an entry of a list field)."""
    _, field, index = rejection

    def entry(items: Sequence, part: Optional[int] = None) -> object:
        if index >= len(items):
            return None
        return items[index] if part is None else items[index][part]

    by_field = {
        F_OBJECT: lambda: sent.get("object"),
        F_FROM: lambda: sent.get("from"),
        F_TO: lambda: sent.get("task") if endpoint == "rank" else sent.get("to"),
        F_HORIZON: lambda: sent.get("horizon"),
        F_ALTERNATIVES: lambda: sent.get("alternatives"),
        F_EXCLUDED_COUNT: lambda: len(sent["excluded"]),
        F_EXCLUDED: lambda: entry(sent["excluded"]),
        F_AVOIDED_COUNT: lambda: len(sent["avoided"]),
        F_AVOIDED: lambda: entry(sent["avoided"]),
        F_METHOD: lambda: sent.get("method"),
        F_PARAMETER: lambda: sent.get("parameter"),
        F_CANDIDATE_COUNT: lambda: len(sent["candidates"]),
        F_CANDIDATE_GRASP: lambda: entry(sent["candidates"], 0),
        F_CANDIDATE_QUALITY: lambda: entry(sent["candidates"], 1),
        F_CANDIDATE_ID: lambda: entry(sent["candidates"], 2),
        F_DIAMETER: lambda: sent.get("diameter"),
        F_LENGTH: lambda: sent.get("length"),
        F_SUCCESS: lambda: sent.get("success"),
        F_POLICY: lambda: sent.get("policy"),
        F_GRASP_COUNT: lambda: len(sent["grasps"]),
        F_GRASPS: lambda: entry(sent["grasps"]),
        F_FROM_POSE: lambda: sent.get("from_pose"),
        F_TO_POSE: lambda: sent.get("to_pose"),
        F_AVOIDED_STATE_COUNT: lambda: len(sent["avoided_states"]),
        F_AVOIDED_STATES: lambda: entry(sent["avoided_states"]),
    }
    try:
        return by_field[field]()
    except (KeyError, TypeError, IndexError):
        return None


# Names as text ---------------------------------------------------------------------


def slugify(name: str) -> str:
    """`inhand_policies::slugify`: ASCII letters and digits lowercased, runs of space,
    `-`, `_` and `,` as one `-`, trimmed."""
    out = []
    for c in name:
        if c.isascii() and c.isalnum():
            out.append(c.lower())
        elif c in " -_," and not (out and out[-1] == "-"):
            out.append("-")
    return "".join(out).strip("-")


def grasp_key(text: str) -> Optional[object]:
    """`grasp_key`: an int id for a number, a slug for a name, None for text that can
    name no grasp."""
    trimmed = text.strip()
    if trimmed.isascii() and trimmed.isdigit():
        return int(trimmed)
    if all((c.isascii() and c.isalnum()) or c in " -_" for c in trimmed):
        return slugify(trimmed)
    return None


def object_key(text: str) -> Optional[str]:
    """`object_key`: the slug of an object's name, None for text that can name no
    object."""
    if all((c.isascii() and c.isalnum()) or c in " -_'" for c in text):
        return slugify(text)
    return None


def unknown_grasp(text: str, count: int) -> str:
    return f"unknown grasp '{text}': expected an id 1-{count} or a name such as tip-pinch"


def unknown_object(text: str, key: Optional[str], members: dict[str, list[str]]) -> str:
    """Why `text` names no object: a class's slug (with its objects) or no name."""
    if key is not None and key in members:
        return f"'{text}' is a class, not an object: name one of its objects ({', '.join(members[key])})"
    return f"unknown object '{text}': expected an object's name such as can or test tube (`inhand objects` lists them)"
